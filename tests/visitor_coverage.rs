//! A normal call, its hit position and a naga gap inside a `switch` case, a `while` condition
//! and a `for` initialiser are seen by every pass that needs them: check's call sites and ray
//! distance (SN103), fix's rewrite of the normal, and emit's gap pass. Each place once hid code
//! from one of the hand-written walkers that `parse::visit` replaced.

mod cli_support;

use std::path::{Path, PathBuf};

use cli_support::{bin, err, out};

const SITES: [&str; 3] = ["in_switch", "in_while_condition", "in_for_init"];

fn site(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("fixtures/visit")
        .join(format!("{name}.glsl"))
}

#[test]
fn check_sees_the_call_and_its_ray_distance() {
    for name in SITES {
        let o = bin()
            .args(["check", "--format", "json", "--exit-zero"])
            .arg(site(name))
            .output()
            .unwrap();
        let report: serde_json::Value = serde_json::from_slice(&o.stdout).expect("json");
        let codes: Vec<&str> = report["files"][0]["diagnostics"]
            .as_array()
            .unwrap()
            .iter()
            .map(|d| d["code"].as_str().unwrap())
            .collect();
        // SN103 needs the call site (inside the construct) and `pos = ro + rd*t` (inside the
        // `switch` case in the first file).
        assert!(codes.contains(&"SN103"), "{name}: {codes:?}\n{}", err(&o));
        assert!(codes.contains(&"SN201"), "{name}: {codes:?}");
    }
}

#[test]
fn fix_rewrites_the_normal_called_there() {
    for name in SITES {
        let dir = tempfile::tempdir().unwrap();
        let file = dir.path().join(format!("{name}.glsl"));
        std::fs::copy(site(name), &file).unwrap();
        let o = bin().arg("fix").arg(&file).output().unwrap();
        assert!(o.status.success(), "{name}: {}", err(&o));
        let fixed = std::fs::read_to_string(&file).unwrap();
        assert!(
            fixed.contains("for( int i=ZERO; i<4; i++ )"),
            "{name}: not rewritten:\n{fixed}"
        );
        // The call inside the construct is untouched.
        assert!(fixed.contains("calcNormal(pos)"), "{name}");
    }
}

#[test]
fn emit_repairs_the_gap_there() {
    for name in SITES {
        let dir = tempfile::tempdir().unwrap();
        let spv = dir.path().join("out.spv");
        let o = bin()
            .arg("emit")
            .arg(site(name))
            .args(["--report", "json", "-o"])
            .arg(&spv)
            .output()
            .unwrap();
        assert!(o.status.success(), "{name}: {}", err(&o));
        let report: serde_json::Value = serde_json::from_str(err(&o).lines().next().unwrap_or(""))
            .unwrap_or_else(|e| panic!("{name}: no JSON report ({e}): {}{}", out(&o), err(&o)));
        let passes: Vec<&str> = report["passes"]
            .as_array()
            .unwrap()
            .iter()
            .map(|p| p.as_str().unwrap())
            .collect();
        assert!(passes.contains(&"int_vector_mod"), "{name}: {passes:?}");
        assert!(std::fs::metadata(&spv).unwrap().len() > 0);
    }
}
