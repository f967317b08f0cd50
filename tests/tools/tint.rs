//! The WGSL `emit` writes is WGSL WebGPU accepts, checked with a WGSL compiler that is not naga:
//! Tint (Chrome's), over the emitted module of every fixture that compiles.
//!
//! naga reading its own output back (the `emit_*` tests) misses what naga does not check: Tint
//! rejects a derivative in non-uniform control flow (`textureSample` in a branch, as Shadertoy
//! code does all the time) unless the module turns that diagnostic off, and rejects a pointer to
//! a vector component.

use std::path::{Path, PathBuf};
use std::process::Command;

use sdf_normals::emit;
use sdf_normals::harness::{self, HarnessOptions};

use crate::support::*;
use crate::tint_gaps::{tint_gaps, TINT_GAPS};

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

pub fn tint_accepts_the_wgsl_of_every_fixture(tint: &Path) {
    let mut emitted = 0;
    let mut rejected = Vec::new();
    let mut not_emitted = Vec::new();
    for p in all_fixtures() {
        let rel = p.strip_prefix(FIXTURES).unwrap().display().to_string();
        match wgsl_of(&p) {
            Ok(wgsl) => {
                emitted += 1;
                if let Err(e) = tint_accepts(tint, &wgsl) {
                    rejected.push(format!("{rel}: {e}"));
                }
            }
            Err(e) => not_emitted.push((rel, e)),
        }
    }
    eprintln!(
        "tint: Tint accepted {} of {emitted} emitted WGSL modules ({} fixtures gave no WGSL)",
        emitted - rejected.len(),
        not_emitted.len()
    );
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

/// Tint rejects naga's own WGSL of each construct of `fixtures/gaps/tint/` (no repair after
/// naga's front end), all but the control: so each repair `tests/emit_tint.rs` checks is needed.
pub fn naga_alone_fails_tint_on_each_gap(tint: &Path) {
    for (name, _, gap) in TINT_GAPS {
        let user = load(&tint_gaps().join(name));
        let h = harness::build(&user, None, &HarnessOptions::default()).unwrap();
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
            tint_accepts(tint, &bare).is_err(),
            *gap,
            "{name}: Tint's verdict on naga's own WGSL (a gap: {gap})\n{bare}"
        );
    }
}

/// The opt-out is written exactly where Tint needs it, over every fixture: a module with it
/// fails Tint without it, a module without it passes Tint.
pub fn the_uniformity_opt_out_is_written_exactly_where_tint_needs_it(tint: &Path) {
    let (mut with, mut without, mut wrong) = (0, 0, Vec::new());
    for p in all_fixtures() {
        let Ok(wgsl) = wgsl_of(&p) else { continue };
        let rel = p.strip_prefix(FIXTURES).unwrap().display().to_string();
        if wgsl.contains(emit::DERIVATIVE_UNIFORMITY_OFF) {
            with += 1;
            let stripped = wgsl.replace(emit::DERIVATIVE_UNIFORMITY_OFF, "");
            match tint_accepts(tint, &stripped) {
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
    eprintln!("tint: {with} modules carry the uniformity opt-out, {without} do not");
    assert!(wrong.is_empty(), "{}", wrong.join("\n"));
    assert!(with >= 2 && without >= 10, "{with} with, {without} without");
}
