//! The fixes of the rules about how a pass uses its normals (SN502 AO along a raw normal,
//! SN503 a bumped normal lit unnormalized, SN505 the fresnel sign): unsafe, since each changes
//! the image; applied with `--unsafe-fixes`, after which check no longer reports the finding.

mod cli_support;

use cli_support::{bin, err};

const CASES: [(&str, &str, &[&str]); 3] = [
    (
        "sn502_raw_normal.glsl",
        "SN502",
        &[
            "calcAO(pos, normalize(calcNormal(pos)))",
            "vec3 n = normalize(calcNormal(pos));",
        ],
    ),
    (
        "sn503_bump_unnormalized.glsl",
        "SN503",
        &[
            "vec3 bn = normalize(nor + 0.3 * grad);",
            "dot(normalize(nor - grad * 0.2), -rd)",
        ],
    ),
    (
        "sn505_fresnel_view_ray.glsl",
        "SN505",
        &[
            "pow(1.0 + dot(nor, rd), 5.0)",
            "clamp(1.0 + dot(rd, nor), 0.0, 1.0)",
        ],
    ),
];

fn findings(path: &std::path::Path, code: &str) -> usize {
    let o = bin()
        .args(["check", "--format", "json", "--exit-zero", "--select", code])
        .arg(path)
        .output()
        .unwrap();
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).expect("json");
    v["files"][0]["diagnostics"].as_array().unwrap().len()
}

#[test]
fn unsafe_usage_fixes_apply_on_request_and_clear_the_finding() {
    for (fixture, code, expected) in CASES {
        let dir = tempfile::tempdir().unwrap();
        let file = dir.path().join(fixture);
        std::fs::copy(cli_support::fixture(fixture), &file).unwrap();
        let before = findings(&file, code);
        assert!(before > 0, "{fixture}: no {code} to fix");

        // Without --unsafe-fixes the finding stays (other, safe fixes may apply).
        let o = bin().arg("fix").arg(&file).output().unwrap();
        assert!(
            o.status.success() || o.status.code() == Some(1),
            "{}",
            err(&o)
        );
        assert_eq!(
            findings(&file, code),
            before,
            "{fixture}: applied without --unsafe-fixes"
        );

        let o = bin()
            .args(["fix", "--unsafe-fixes"])
            .arg(&file)
            .output()
            .unwrap();
        assert!(o.status.success(), "{fixture}: {}", err(&o));
        let text = std::fs::read_to_string(&file).unwrap();
        for e in expected {
            assert!(text.contains(e), "{fixture}: no `{e}` in\n{text}");
        }
        assert_eq!(findings(&file, code), 0, "{fixture}: {code} still reported");
    }
}
