//! Recommendations compile (issue 27.4), on every fixture of `fixtures/measure`,
//! `fixtures/check` and `fixtures/scenes` that `measure` measures: the printed code pasted in
//! place of the user's normal function, with the caller edits it lists, compiles (`emit`), and
//! `check` reports none of the trade rules' findings on it (SN201 unrolled tetrahedron, SN401
//! central where a tetrahedron would do, SN103 fixed epsilon where the callers have `t`, unless
//! no `k*t` candidate as cheap met the bound). Before, a `k*t` recommendation for a function not
//! passed `t` added a parameter no caller passed, and the pass failed in `emit`.

use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};

use measure_support::definition;
use serde_json::Value;

mod measure_support;

fn bin() -> Command {
    Command::new(env!("CARGO_BIN_EXE_sdf-normals"))
}

fn fixtures() -> Vec<PathBuf> {
    let mut out = Vec::new();
    for dir in ["fixtures/measure", "fixtures/check", "fixtures/scenes"] {
        let mut files: Vec<PathBuf> = std::fs::read_dir(dir)
            .unwrap()
            .map(|e| e.unwrap().path())
            .filter(|p| {
                p.extension().is_some_and(|x| x == "glsl")
                    && !p.to_string_lossy().ends_with(".common.glsl")
            })
            .collect();
        files.sort();
        out.extend(files);
    }
    out
}

/// The Common tab a scene fixture comes with (`NAME.common.glsl`), if any.
fn common_of(p: &Path) -> Option<PathBuf> {
    let c = p.with_extension("common.glsl");
    c.exists().then_some(c)
}

fn run_json(cmd: &mut Command) -> (Option<Value>, String) {
    let out = cmd.stdin(Stdio::null()).output().unwrap();
    (
        serde_json::from_slice(&out.stdout).ok(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

#[test]
fn every_recommendation_pasted_in_compiles_and_passes_the_trade_rules() {
    let dir = std::env::temp_dir().join(format!("sn-paste-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let (mut pasted_n, mut skipped) = (0, Vec::new());
    for path in fixtures() {
        let name = path.to_string_lossy().into_owned();
        let common = common_of(&path);
        let mut m = bin();
        m.args(["measure", &name, "--format", "json", "--points", "16"])
            .args(["--no-cost", "--no-extremes", "--quiet", "--no-config"]);
        if let Some(c) = &common {
            m.arg("--common").arg(c);
        }
        let (Some(m), err) = run_json(&mut m) else {
            // Not measurable (no normal function or SDF, a broken one): said on stderr.
            skipped.push(name);
            continue;
        };
        // A fixture measure refuses says why on stderr; it is skipped by name below.
        let _ = err;
        let rec = &m["recommendation"];
        let (Some(function), Some(line)) = (
            m["current"]["function"].as_str(),
            m["current"]["line"].as_u64(),
        ) else {
            skipped.push(name);
            continue;
        };
        let code = rec["code"].as_str().unwrap();
        if code.is_empty() {
            skipped.push(name);
            continue;
        }
        let text = std::fs::read_to_string(&path).unwrap();
        // The caller edits first (their lines are the original's; calls follow the definition).
        let mut lines: Vec<String> = text.split_inclusive('\n').map(String::from).collect();
        for e in rec["caller_edits"].as_array().unwrap() {
            let l = e["line"].as_u64().unwrap() as usize - 1;
            let (b, a) = (e["before"].as_str().unwrap(), e["after"].as_str().unwrap());
            assert!(lines[l].contains(b), "{name}:{}: `{b}`", l + 1);
            lines[l] = lines[l].replacen(b, a, 1);
        }
        let text: String = lines.concat();
        let range = definition(&text, function, line as usize);
        let pasted = format!("{}{code}{}", &text[..range.start], &text[range.end..]);
        let file = dir.join(path.file_name().unwrap());
        std::fs::write(&file, &pasted).unwrap();

        let mut emit = bin();
        emit.arg("emit").arg(&file).args(["-o", "-"]);
        if let Some(c) = &common {
            emit.arg("--common").arg(c);
        }
        let out = emit.stdout(Stdio::null()).output().unwrap();
        assert!(
            out.status.success(),
            "{name}: the pass with the recommendation pasted in does not compile:\n{}\n{code}",
            String::from_utf8_lossy(&out.stderr)
        );

        let mut check = bin();
        check
            .args(["check", "--format", "json", "--no-config"])
            .arg(&file);
        if let Some(c) = &common {
            check.arg("--common").arg(c);
        }
        let c = match run_json(&mut check) {
            (Some(c), _) => c,
            (None, err) => panic!("{name}: check gave no JSON: {err}"),
        };
        let samples = rec["samples"].as_u64();
        let adaptive_met = m["estimators"].as_array().unwrap().iter().any(|r| {
            r["epsilon"] == "adaptive"
                && r["meets_bound"] == true
                && r["samples"].as_u64() == samples
        });
        let flagged: Vec<&Value> = c["files"]
            .as_array()
            .unwrap()
            .iter()
            .flat_map(|f| f["diagnostics"].as_array().into_iter().flatten())
            .filter(|d| {
                let on_it = d["message"]
                    .as_str()
                    .is_some_and(|s| s.contains(&format!("`{function}`")));
                on_it
                    && (d["code"] == "SN201"
                        || d["code"] == "SN401"
                        || (d["code"] == "SN103" && adaptive_met))
            })
            .collect();
        assert!(
            flagged.is_empty(),
            "{name}: measure recommended\n{code}\nand check reports {flagged:#?}"
        );
        pasted_n += 1;
    }
    // Most fixtures are measurable; the rest are said by name.
    assert!(
        pasted_n >= 60,
        "only {pasted_n} fixtures pasted; skipped: {skipped:?}"
    );
    eprintln!("{pasted_n} recommendations pasted and compiled; skipped {skipped:?}");
}
