//! The WGSL `emit` writes is WGSL WebGPU accepts, checked with a WGSL compiler that is not naga:
//! Tint (Chrome's), over the emitted module of every fixture that compiles.
//!
//! naga reading its own output back (the other `emit_*` tests) misses what naga does not check:
//! Tint rejects a derivative in non-uniform control flow (`textureSample` in a branch, as
//! Shadertoy code does all the time) unless the module turns that diagnostic off, and rejects a
//! pointer to a vector component. When `tint` is not on PATH (or at `TINT`), the test says so on
//! the terminal, past the test harness's capture, and checks nothing else.

mod support;

use std::io::Write;
use std::path::{Path, PathBuf};
use std::process::Command;

use sdf_normals::emit;
use sdf_normals::harness::{self, HarnessOptions};
use support::*;

fn tint() -> Option<PathBuf> {
    let mut candidates = std::env::var_os("TINT")
        .map(PathBuf::from)
        .into_iter()
        .chain(std::env::var_os("PATH").into_iter().flat_map(|p| {
            std::env::split_paths(&p)
                .map(|d| d.join("tint"))
                .collect::<Vec<_>>()
        }));
    candidates.find(|c| c.is_file())
}

/// Visible even when the test passes (libtest captures `print!`, not the stream itself).
fn loud(line: &str) {
    let _ = writeln!(std::io::stderr(), "{line}");
}

/// Every shader under `fixtures/`, Common tabs aside.
fn all_fixtures() -> Vec<PathBuf> {
    fn walk(dir: &Path, out: &mut Vec<PathBuf>) {
        let mut entries: Vec<PathBuf> = std::fs::read_dir(dir)
            .unwrap_or_else(|e| panic!("{}: {e}", dir.display()))
            .map(|e| e.unwrap().path())
            .collect();
        entries.sort();
        for p in entries {
            let name = p.file_name().and_then(|n| n.to_str()).unwrap_or("");
            if p.is_dir() {
                walk(&p, out);
            } else if (name.ends_with(".glsl") || name.ends_with(".frag"))
                && !name.ends_with(".common.glsl")
            {
                out.push(p);
            }
        }
    }
    let mut out = Vec::new();
    walk(Path::new(FIXTURES), &mut out);
    out
}

/// The WGSL of `path`, or why there is none.
fn wgsl_of(path: &Path) -> Result<String, String> {
    let user = load(path);
    let common = common_for(path);
    let mut h = harness::build(&user, common.as_ref(), &HarnessOptions::default())
        .map_err(|e| e.to_string())?;
    let c = emit::compile(&mut h).map_err(|e| e.to_string())?;
    emit::to_wgsl(&c).map_err(|e| e.to_string())
}

/// Tint's verdict: `Err(its first error lines)` when it rejects the module.
fn tint_accepts(tint: &Path, wgsl: &str) -> Result<(), String> {
    let dir = tempfile::tempdir().expect("temp dir");
    let path = dir.path().join("module.wgsl");
    std::fs::write(&path, wgsl).expect("write WGSL");
    let out = Command::new(tint)
        .arg(&path)
        .args(["--format", "wgsl", "-o"])
        .arg(dir.path().join("out.wgsl"))
        .output()
        .unwrap_or_else(|e| panic!("cannot run {}: {e}", tint.display()));
    if out.status.success() {
        Ok(())
    } else {
        let text = format!(
            "{}{}",
            String::from_utf8_lossy(&out.stdout),
            String::from_utf8_lossy(&out.stderr)
        );
        Err(text.lines().take(3).collect::<Vec<_>>().join("\n"))
    }
}

#[test]
fn tint_accepts_the_wgsl_of_every_fixture() {
    let Some(tint) = tint() else {
        loud("SKIPPED emit_tint: `tint` is not on PATH (nor at $TINT); the emitted WGSL was NOT checked against a WebGPU compiler");
        return;
    };
    let mut emitted = 0;
    let mut rejected = Vec::new();
    let mut not_emitted = Vec::new();
    for p in all_fixtures() {
        let rel = p.strip_prefix(FIXTURES).unwrap().display().to_string();
        match wgsl_of(&p) {
            Ok(wgsl) => {
                emitted += 1;
                if let Err(e) = tint_accepts(&tint, &wgsl) {
                    rejected.push(format!("{rel}: {e}"));
                }
            }
            Err(e) => not_emitted.push((rel, e)),
        }
    }
    loud(&format!(
        "emit_tint: Tint accepted {} of {emitted} emitted WGSL modules ({} fixtures gave no WGSL)",
        emitted - rejected.len(),
        not_emitted.len()
    ));
    assert!(
        rejected.is_empty(),
        "Tint rejects the WGSL of:\n{}",
        rejected.join("\n")
    );
    // The shaders meant to compile all did: scenes and gap repros.
    let missing: Vec<_> = not_emitted
        .iter()
        .filter(|(r, _)| r.starts_with("scenes/") || r.starts_with("gaps/"))
        .collect();
    assert!(missing.is_empty(), "no WGSL for {missing:?}");
    assert!(emitted >= 30, "only {emitted} fixtures emitted WGSL");
}

/// What shows in `emit`'s WGSL that it repaired a construct of `fixtures/gaps/tint/`: the IR
/// pass that ran, or text the WGSL holds.
enum Repair {
    Pass(&'static str),
    Holds(&'static str),
    Lacks(&'static str),
}

/// Each file, what shows its repair, and whether Tint rejects naga's own WGSL of it (the one
/// file that it does not is the control: samples in uniform control flow, no opt-out needed).
const TINT_GAPS: &[(&str, &[Repair], bool)] = &[
    (
        "prototype_without_definition.frag",
        &[
            Repair::Pass("prototype_returns"),
            Repair::Holds("return vec2<f32>();"),
        ],
        true,
    ),
    (
        "smoothstep_equal_edges.frag",
        &[
            Repair::Pass("const_smoothstep_edges"),
            Repair::Lacks("smoothstep(0f, 0f,"),
        ],
        true,
    ),
    (
        "f32_max_literal.frag",
        &[
            Repair::Holds("0x1.fffffep+127f"),
            Repair::Lacks("340282350000000000000000000000000000000f"),
        ],
        true,
    ),
    (
        "sample_in_branch.glsl",
        &[
            Repair::Holds("diagnostic(off, derivative_uniformity);"),
            Repair::Holds("// sdf-normals: `shade` samples a texture with implicit derivatives in control flow that is not uniform"),
        ],
        true,
    ),
    ("sample_uniform.glsl", &[Repair::Lacks("diagnostic(")], false),
];

fn tint_gaps() -> PathBuf {
    Path::new(FIXTURES).join("gaps/tint")
}

/// Each construct of `fixtures/gaps/tint/` is repaired in `emit`'s WGSL (checked without Tint),
/// and Tint rejects naga's own WGSL of it (checked when Tint is installed).
#[test]
fn each_tint_gap_is_repaired_and_naga_alone_fails_tint() {
    let dir = tint_gaps();
    let mut listed = 0;
    for (name, repairs, gap) in TINT_GAPS {
        let p = dir.join(name);
        let user = load(&p);
        let mut h = harness::build(&user, None, &HarnessOptions::default()).unwrap();
        let c = emit::compile(&mut h).unwrap_or_else(|e| panic!("{name}: {e}"));
        let wgsl = emit::to_wgsl(&c).unwrap_or_else(|e| panic!("{name}: {e}"));
        for r in *repairs {
            match r {
                Repair::Pass(pass) => assert!(c.passes.contains(pass), "{name}: {:?}", c.passes),
                Repair::Holds(t) => assert!(wgsl.contains(t), "{name}: no `{t}` in\n{wgsl}"),
                Repair::Lacks(t) => assert!(!wgsl.contains(t), "{name}: `{t}` in\n{wgsl}"),
            }
        }
        listed += 1;
        let Some(tint) = tint() else { continue };
        // naga alone on the same harness text, no repair after its front end.
        let text = h.text.text();
        let module = naga::front::glsl::Frontend::default()
            .parse(&naga::front::glsl::Options::from(h.stage), text)
            .unwrap_or_else(|e| panic!("{name}: {e:?}"));
        let info = naga::valid::Validator::new(
            naga::valid::ValidationFlags::all(),
            sdf_normals::naga_front::capabilities(),
        )
        .validate(&module)
        .unwrap_or_else(|e| panic!("{name}: {e:?}"));
        let bare =
            naga::back::wgsl::write_string(&module, &info, naga::back::wgsl::WriterFlags::empty())
                .unwrap();
        assert_eq!(
            tint_accepts(&tint, &bare).is_err(),
            *gap,
            "{name}: Tint's verdict on naga's own WGSL (a gap: {gap})\n{bare}"
        );
    }
    let files = files(dir.to_str().unwrap(), "");
    assert_eq!(
        listed,
        files.len(),
        "every file of gaps/tint/ is listed: {files:?}"
    );
}

/// The opt-out is written exactly where Tint needs it, over every fixture: a module with it
/// fails Tint without it, a module without it passes Tint.
#[test]
fn the_uniformity_opt_out_is_written_exactly_where_tint_needs_it() {
    let Some(tint) = tint() else {
        loud("SKIPPED emit_tint (uniformity): `tint` is not on PATH (nor at $TINT); whether the WGSL needs `diagnostic(off, derivative_uniformity)` was NOT checked against a WebGPU compiler");
        return;
    };
    let (mut with, mut without, mut wrong) = (0, 0, Vec::new());
    for p in all_fixtures() {
        let Ok(wgsl) = wgsl_of(&p) else { continue };
        let rel = p.strip_prefix(FIXTURES).unwrap().display().to_string();
        if wgsl.contains(emit::DERIVATIVE_UNIFORMITY_OFF) {
            with += 1;
            let stripped = wgsl.replace(emit::DERIVATIVE_UNIFORMITY_OFF, "");
            match tint_accepts(&tint, &stripped) {
                Ok(()) => wrong.push(format!("{rel}: the opt-out is not needed")),
                Err(e) if !e.contains("uniform control flow") => {
                    wrong.push(format!("{rel}: without the opt-out Tint says {e}"))
                }
                Err(_) => {}
            }
        } else {
            without += 1;
        }
    }
    loud(&format!(
        "emit_tint: {with} modules carry the uniformity opt-out, {without} do not"
    ));
    assert!(wrong.is_empty(), "{}", wrong.join("\n"));
    assert!(with >= 2 && without >= 10, "{with} with, {without} without");
}

#[test]
fn the_uniformity_opt_out_is_written_only_where_a_derivative_is_not_uniform() {
    let branch = wgsl_of(&tint_gaps().join("sample_in_branch.glsl")).unwrap();
    assert!(
        branch.starts_with("// sdf-normals: `shade` samples"),
        "{branch}"
    );
    wgsl_roundtrip(&branch, "sample_in_branch");
    let uniform = wgsl_of(&tint_gaps().join("sample_uniform.glsl")).unwrap();
    assert!(uniform.contains("textureSample("), "{uniform}");
    assert!(!uniform.contains("diagnostic("), "{uniform}");
    let plain = wgsl_of(&Path::new(FIXTURES).join("gaps/scalar_dot.frag")).unwrap();
    assert!(!plain.contains("diagnostic("), "{plain}");
}
