//! Does the anti-inlining loop pay off? For each scene, its pass with the unrolled tetrahedron
//! and with the loop form in place of its normal function (as `measure` substitutes them, so
//! these are the numbers `measure` reports), beside the pass as written, on lavapipe with a
//! cold shader cache: a fresh worker process with its own empty `MESA_SHADER_CACHE_DIR` per
//! measurement, so every first frame pays the whole LLVM compile. Reports medians over the
//! processes and the unrolled / loop ratios of pipeline creation, the first frame (which holds
//! the compile on lavapipe) and the steady frame, with the SDF's inlined size (calls in one
//! inlined copy of `map()`, what SN201's policy reads) for the table in
//! `src/rules/unrolled_tetrahedron_measured.txt`.
//!
//! Each scene also gets a self-check line: the pass as written against itself, which must show
//! no measurable difference (issue 27).
//!
//! `cargo bench --bench measure [-- --runs 5 --sizes SCENE...]` (`--sizes`: the sizes only,
//! nothing rendered)

use std::time::Duration;

use sdf_normals::analysis::Estimator;
use sdf_normals::gpu::{GpuOptions, ShaderCache, Worker};
use sdf_normals::measure::cost::{self, FormCost};
use sdf_normals::measure::estimators::EpsilonChoice;
use sdf_normals::measure::{load_scene, NoProgress, SdfChoice};
use sdf_normals::rules::loop_form_pays;
use sdf_normals::source::SourceFile;

struct Args {
    runs: usize,
    sizes_only: bool,
    scenes: Vec<String>,
}

fn args() -> Args {
    let mut a = Args {
        runs: 5,
        sizes_only: false,
        scenes: Vec::new(),
    };
    let mut it = std::env::args().skip(1);
    while let Some(s) = it.next() {
        match s.as_str() {
            "--bench" => {}
            "--runs" => a.runs = it.next().and_then(|v| v.parse().ok()).unwrap_or(a.runs),
            "--sizes" => a.sizes_only = true,
            other if !other.starts_with('-') => a.scenes.push(other.to_string()),
            _ => {}
        }
    }
    if a.scenes.is_empty() {
        a.scenes = vec![
            "fixtures/check/tetrahedron.glsl".into(),
            "fixtures/measure/box.glsl".into(),
            "fixtures/scenes/rounded_boxes.glsl".into(),
            "fixtures/scenes/temple_columns.glsl".into(),
            "fixtures/scenes/complex_city.glsl".into(),
            "fixtures/measure/complex.glsl".into(),
        ];
    }
    a
}

fn cold() -> Worker {
    Worker::new(env!("CARGO_BIN_EXE_sdf-normals"))
        .with_timeout(Duration::from_secs(600))
        .with_options(GpuOptions {
            adapter: None,
            shader_cache: ShaderCache::Fresh,
        })
}

fn range(c: &FormCost) -> String {
    format!(
        "{:.0}-{:.0}",
        c.first_frame_ms_range[0], c.first_frame_ms_range[1]
    )
}

fn main() {
    let a = args();
    if !a.sizes_only {
        println!(
            "unrolled tetrahedron vs the loop form in each scene's pass, lavapipe, {}x{}, cold Mesa shader cache per process, medians of {} processes",
            cost::PASS_WIDTH,
            cost::PASS_HEIGHT,
            a.runs
        );
    }
    println!(
        "{:<44} {:>9} {:>9} {:>6} | {:>14} {:>14} | unrolled over loop, with the spread",
        "scene", "map calls", "pass", "SN201", "first unrolled", "first loop",
    );
    for path in &a.scenes {
        let text = match std::fs::read_to_string(path) {
            Ok(t) => t,
            Err(e) => {
                println!("{path}: {e}");
                continue;
            }
        };
        let scene = match load_scene(&SourceFile::new(path, &text), None, &SdfChoice::default()) {
            Ok(s) => s,
            Err(e) => {
                println!("{path}: {e}");
                continue;
            }
        };
        let head = format!(
            "{:<44} {:>9} {:>9} {:>6}",
            path,
            scene.sdf.inlined_calls,
            scene.pass_inlined_calls,
            if loop_form_pays(scene.sdf.inlined_calls) {
                "warn"
            } else {
                "hint"
            }
        );
        if a.sizes_only {
            println!("{head}");
            continue;
        }
        let forms = [Estimator::Tetrahedron, Estimator::TetrahedronLoop];
        // One render at a time, each compiling cold: the first-frame samples are the point.
        let plan = cost::CostPlan {
            rounds: a.runs,
            parallel: 1,
            cold_every_round: true,
            steady_frames: 5,
            warm_up: cost::WarmUp::Pass,
        };
        let measured = cost::measure_pass_costs(
            &scene,
            &cold(),
            &forms,
            EpsilonChoice::Fixed(5e-4),
            // Both forms are rendered, even where the scene's own normal is the unrolled form at
            // 5e-4 (only a pass with the very SPIR-V of the scene's takes the self-check copy's
            // numbers: the same code).
            None,
            plan,
            0.0,
            &NoProgress,
        );
        match measured {
            Ok(Ok(c)) => {
                // The self-check: the pass as written measured again beside itself. Identical
                // code must come out as no measurable difference; where it does not, the
                // machine is too noisy for the other columns to mean anything.
                if let Some(s) = &c.self_check {
                    let t = |r: Option<cost::Ratio>| r.map_or("-".to_string(), |r| r.text());
                    let apart = [s.pipeline, s.first_frame, s.frame]
                        .iter()
                        .any(|r| r.is_some_and(|r| r.significant));
                    println!(
                        "{:<44} self-check (as written vs itself): pipeline {}, first frame {}, frame {}{}",
                        "",
                        t(s.pipeline),
                        t(s.first_frame),
                        t(s.frame),
                        if apart {
                            "  FAILED: identical code measured apart, the numbers are noise"
                        } else {
                            ""
                        }
                    );
                }
                let (u, l) = (&c.forms[0], &c.forms[1]);
                // Unrolled over loop, each ratio with its spread over the processes (widened by
                // the self-check): `no measurable difference (lo-hi x)` where it holds 1.
                let r = u.ratios(l, cost::Noise::of(c.self_check.as_ref()));
                let t = |r: Option<cost::Ratio>| r.map_or("-".to_string(), |r| r.text());
                println!(
                    "{head} | {:>8.0} ({:>5}) {:>8.0} ({:>5}) | first {} | pipeline {} | frame {}",
                    u.first_frame_ms,
                    range(u),
                    l.first_frame_ms,
                    range(l),
                    t(r.first_frame),
                    t(r.pipeline),
                    t(r.frame)
                );
            }
            Ok(Err(why)) => println!("{head} | not measured: {why}"),
            Err(e) => println!("{head} | failed: {e}"),
        }
    }
}
