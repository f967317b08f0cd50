//! Emit time per scene against bare naga on the same wrapped text.
//!
//! `emit` is what `sdf-normals emit` does after reading the files: build the harness (token
//! scan, wrapping, naga's check, the gap passes when naga rejects the text), compile, write
//! SPIR-V. `naga` is naga alone on the final harness text: GLSL front end, validation, SPIR-V
//! back end. Both are medians over repetitions, and minimums: on a loaded machine a run of a few
//! milliseconds is often preempted, which the median then shows and the minimum does not.
//! `parse min` is the front end's glsl-lang parse of the composed pass alone
//! ([`sdf_normals::parse::parse_text`]), the largest part of what the gap passes add to naga.
//! Run with `cargo bench --bench emit`.

use std::path::{Path, PathBuf};
use std::time::Instant;

use sdf_normals::harness::{self, HarnessOptions};
use sdf_normals::source::SourceFile;
use sdf_normals::{emit, naga_front};

const REPS: usize = 31;

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(|a, b| a.total_cmp(b));
    v[v.len() / 2]
}

fn scenes() -> Vec<PathBuf> {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("fixtures/scenes");
    let mut v: Vec<PathBuf> = std::fs::read_dir(&dir)
        .expect("fixtures/scenes")
        .map(|e| e.unwrap().path())
        .filter(|p| {
            let n = p.file_name().unwrap().to_str().unwrap();
            n.ends_with(".glsl") && !n.ends_with(".common.glsl")
        })
        .collect();
    v.sort();
    v
}

fn bare_naga(text: &str) -> Vec<u32> {
    let module = naga::front::glsl::Frontend::default()
        .parse(
            &naga::front::glsl::Options::from(naga::ShaderStage::Fragment),
            text,
        )
        .expect("naga parses the final harness");
    let info = naga::valid::Validator::new(
        naga::valid::ValidationFlags::all(),
        naga_front::capabilities(),
    )
    .validate(&module)
    .expect("naga validates the final harness");
    naga::back::spv::write_vec(&module, &info, &emit::spirv_options(), None).expect("SPIR-V")
}

fn main() {
    let filter = std::env::args().skip(1).find(|a| !a.starts_with('-'));
    println!(
        "{:<24} {:>10} {:>10} {:>7} {:>9} {:>9} {:>7} {:>9}  passes",
        "scene", "emit ms", "naga ms", "ratio", "emit min", "naga min", "ratio", "parse min"
    );
    let (mut fast, mut slow) = (Vec::new(), Vec::new());
    let (mut fast_min, mut slow_min) = (Vec::new(), Vec::new());
    for path in scenes() {
        let name = path.file_stem().unwrap().to_str().unwrap().to_string();
        if filter.as_ref().is_some_and(|f| !name.contains(f.as_str())) {
            continue;
        }
        let user = SourceFile::load(&path).unwrap();
        let common_path = path.with_extension("common.glsl");
        let common = common_path
            .exists()
            .then(|| SourceFile::load(&common_path).unwrap());
        let opts = HarnessOptions::default();
        let run = || {
            let mut h = harness::build(&user, common.as_ref(), &opts).unwrap();
            let c = emit::compile(&mut h).unwrap();
            (h, emit::to_spirv(&c).unwrap())
        };
        let (h, _) = run();
        let text = h.text.text().to_string();
        let composed = sdf_normals::source::compose::compose(&user, common.as_ref());
        let mut emit_ms = Vec::new();
        let mut naga_ms = Vec::new();
        let mut parse_ms = Vec::new();
        for _ in 0..REPS {
            let t = Instant::now();
            std::hint::black_box(run());
            emit_ms.push(t.elapsed().as_secs_f64() * 1e3);
            let t = Instant::now();
            std::hint::black_box(bare_naga(&text));
            naga_ms.push(t.elapsed().as_secs_f64() * 1e3);
        }
        // Apart from the loop above, whose allocations it would otherwise disturb.
        for _ in 0..REPS {
            let t = Instant::now();
            let parsed = sdf_normals::parse::parse_text(
                composed.text(),
                sdf_normals::parse::Dialect::Shadertoy,
                &[],
            );
            std::hint::black_box(parsed.is_ok());
            parse_ms.push(t.elapsed().as_secs_f64() * 1e3);
        }
        let min = |v: &[f64]| v.iter().copied().fold(f64::INFINITY, f64::min);
        let (em, nm) = (min(&emit_ms), min(&naga_ms));
        let pm = min(&parse_ms);
        let (e, n) = (median(emit_ms), median(naga_ms));
        println!(
            "{name:<24} {e:>10.3} {n:>10.3} {:>6.2}x {em:>9.3} {nm:>9.3} {:>6.2}x {pm:>9.3}  {}",
            e / n,
            em / nm,
            if h.passes.is_empty() {
                "-".to_string()
            } else {
                h.passes.join(",")
            }
        );
        if h.passes.is_empty() {
            fast.push(e / n);
            fast_min.push(em / nm);
        } else {
            slow.push(e / n);
            slow_min.push(em / nm);
        }
    }
    let show = |label: &str, v: Vec<f64>| {
        if !v.is_empty() {
            println!(
                "{label}: median ratio {:.2}x over {} scenes",
                median(v.clone()),
                v.len()
            );
        }
    };
    show("no gap passes needed", fast);
    show("gap passes applied", slow);
    show("no gap passes needed, minimums", fast_min);
    show("gap passes applied, minimums", slow_min);
}
