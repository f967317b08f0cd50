//! How fast the f64 interpreter evaluates a scene's SDF: the reference stage of `measure`
//! (`measure::reference`) is nearly all interpreter time: 12 evaluations for each step tried
//! and 6 for the sharp-feature test, per point.
//!
//! For each scene, the reference normal at a fixed set of points (a Fibonacci sphere of radius
//! 2, so every scene is timed at the same points whatever its surface), on one thread, best of
//! `--runs`. It prints the evaluations per second, a checksum of the normals and the count of
//! points near sharp features. Neither may change when the interpreter is made faster: the
//! interpreter's results are part of measure's printed numbers.
//!
//! `cargo bench --bench interp [-- --runs 5 --points 200 SCENE...]` (default: every scene in
//! fixtures/measure)

use std::time::Instant;

use sdf_normals::glsl::shadertoy::FrameInputs;
use sdf_normals::measure::reference::{self, CpuSdf};
use sdf_normals::measure::{load_scene, SdfChoice};
use sdf_normals::source::SourceFile;

fn main() {
    let mut runs = 3usize;
    let mut points = 200usize;
    let mut scenes = Vec::new();
    let mut it = std::env::args().skip(1);
    while let Some(a) = it.next() {
        match a.as_str() {
            "--bench" => {}
            "--runs" => runs = it.next().and_then(|v| v.parse().ok()).unwrap_or(runs),
            "--points" => points = it.next().and_then(|v| v.parse().ok()).unwrap_or(points),
            s => scenes.push(s.to_string()),
        }
    }
    if scenes.is_empty() {
        let mut all: Vec<String> = std::fs::read_dir("fixtures/measure")
            .expect("run from the repository root")
            .filter_map(|e| e.ok())
            .map(|e| e.path().to_string_lossy().into_owned())
            .filter(|p| p.ends_with(".glsl"))
            .collect();
        all.sort();
        scenes = all;
    }
    let golden = std::f64::consts::PI * (3.0 - 5f64.sqrt());
    let pts: Vec<[f64; 3]> = (0..points)
        .map(|i| {
            let y = 1.0 - 2.0 * (i as f64 + 0.5) / points as f64;
            let r = (1.0 - y * y).sqrt();
            let a = golden * i as f64;
            [2.0 * r * a.cos(), 2.0 * y, 2.0 * r * a.sin()]
        })
        .collect();
    let frame = FrameInputs::at(0.0, 0, 800, 450);
    println!("f64 interpreter, reference normals at {points} points, one thread, best of {runs}");
    for path in &scenes {
        let text = match std::fs::read_to_string(path) {
            Ok(t) => t,
            Err(e) => {
                println!("{path}: {e}");
                continue;
            }
        };
        let file = SourceFile::new(path.as_str(), text);
        let scene = match load_scene(&file, None, &SdfChoice::default()) {
            Ok(s) => s,
            Err(e) => {
                println!("{path}: {e}");
                continue;
            }
        };
        let probe = reference::cpu_module(&scene).expect("the probe builds");
        let sdf = match CpuSdf::new(&probe, &frame) {
            Ok(s) => s,
            Err(e) => {
                println!("{path}: not interpreted: {e}");
                continue;
            }
        };
        let evals = std::cell::Cell::new(0u64);
        let f = |q: [f64; 3]| {
            evals.set(evals.get() + 1);
            sdf.eval(q)
        };
        let mut best = f64::INFINITY;
        let mut checksum = 0.0f64;
        let mut sharp = 0;
        let mut per_run = 0;
        for _ in 0..runs {
            evals.set(0);
            checksum = 0.0;
            sharp = 0;
            let t = Instant::now();
            for &p in &pts {
                if let Ok(r) = reference::reference_at(&f, p) {
                    sharp += usize::from(r.sharp);
                    if r.n.iter().all(|c| c.is_finite()) {
                        checksum += r.n[0] + 2.0 * r.n[1] + 3.0 * r.n[2];
                    }
                }
            }
            best = best.min(t.elapsed().as_secs_f64());
            per_run = evals.get();
        }
        println!(
            "{path}: {per_run} evaluations in {:.3} s, {:.0} evaluations/s, checksum {checksum:.15e}, {sharp} sharp",
            best,
            per_run as f64 / best
        );
    }
}
