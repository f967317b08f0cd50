//! Does the anti-inlining loop pay off? For each scene, the unrolled tetrahedron normal as
//! written against `sdf-normals fix`'s loop rewrite, on lavapipe with a cold shader cache: a
//! fresh worker process with its own empty `MESA_SHADER_CACHE_DIR` per measurement, so every
//! first frame pays the whole LLVM compile. Reports medians over the processes and the
//! unrolled / loop ratios of pipeline creation, the first frame (which holds the compile on
//! lavapipe) and the steady frame, both for the whole pass rendered as a fragment shader and
//! for the normal alone as a compute dispatch (512 x 512 normals at surface points).
//!
//! `cargo bench --bench measure [-- --runs 5 --size 320x180 --frames 3 SCENE...]`

use std::time::Duration;

use sdf_normals::analysis::Estimator;
use sdf_normals::gpu::{GpuOptions, GpuRunner, ImageReadback, RenderJob, ShaderCache, Worker};
use sdf_normals::measure::cost::{cost_probe, COST_PIXELS};
use sdf_normals::measure::jobs::{self, vec4_bytes, FIRST_BINDING};
use sdf_normals::measure::run::surface_points;
use sdf_normals::measure::{load_scene, probe_shader, MeasureOptions, Scene, SdfChoice};
use sdf_normals::source::SourceFile;

struct Args {
    runs: usize,
    size: (u32, u32),
    frames: usize,
    scenes: Vec<String>,
}

fn args() -> Args {
    let mut a = Args {
        runs: 5,
        size: (320, 180),
        frames: 3,
        scenes: Vec::new(),
    };
    let mut it = std::env::args().skip(1);
    while let Some(s) = it.next() {
        match s.as_str() {
            "--bench" => {}
            "--runs" => a.runs = it.next().and_then(|v| v.parse().ok()).unwrap_or(a.runs),
            "--frames" => a.frames = it.next().and_then(|v| v.parse().ok()).unwrap_or(a.frames),
            "--size" => {
                if let Some((w, h)) = it.next().as_deref().and_then(|v| v.split_once('x')) {
                    a.size = (w.parse().unwrap_or(320), h.parse().unwrap_or(180));
                }
            }
            other if !other.starts_with('-') => a.scenes.push(other.to_string()),
            _ => {}
        }
    }
    if a.scenes.is_empty() {
        a.scenes = vec![
            "fixtures/check/tetrahedron.glsl".into(),
            "fixtures/measure/box.glsl".into(),
            "fixtures/measure/complex.glsl".into(),
        ];
    }
    a
}

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    let n = v.len();
    if n == 0 {
        f64::NAN
    } else if n % 2 == 1 {
        v[n / 2]
    } else {
        0.5 * (v[n / 2 - 1] + v[n / 2])
    }
}

fn cold() -> Worker {
    Worker::new(env!("CARGO_BIN_EXE_sdf-normals"))
        .with_timeout(Duration::from_secs(600))
        .with_options(GpuOptions {
            adapter: None,
            shader_cache: ShaderCache::Fresh,
        })
}

/// (pipeline, first frame, median steady frame) in ms, per run.
type Samples = Vec<[f64; 3]>;

fn render(scene: &Scene, a: &Args) -> Result<[f64; 3], String> {
    let probe = probe_shader::build_fragment(scene).map_err(|e| e.to_string())?;
    let mut job = RenderJob::new(probe.module, probe.layout, a.size.0, a.size.1);
    let first = job.frames[0].clone();
    job.frames = (0..1 + a.frames)
        .map(|k| {
            let mut f = first.clone();
            f.frame = k as i32;
            f
        })
        .collect();
    job.readback = ImageReadback::None;
    let out = cold().render(&job).map_err(|e| e.to_string())?;
    let t = out.timings;
    Ok([t.pipeline_ms, t.first_frame_ms, median(t.later_frames_ms)])
}

fn compute(
    scene: &Scene,
    form: Estimator,
    points: &[[f32; 4]],
    a: &Args,
) -> Result<[f64; 3], String> {
    let probe = cost_probe(scene, form).map_err(|e| e.to_string())?;
    let storage = vec![
        sdf_normals::gpu::StorageBuffer {
            binding: FIRST_BINDING,
            data: vec4_bytes(points),
        },
        sdf_normals::gpu::StorageBuffer::zeroed(FIRST_BINDING + 1, COST_PIXELS * 4),
    ];
    let out = jobs::run(
        &cold(),
        &probe,
        storage,
        COST_PIXELS as u64,
        1 + a.frames,
        0.0,
    )
    .map_err(|e| e.to_string())?;
    let t = out.timings;
    Ok([
        t.pipeline_ms,
        t.first_dispatch_ms,
        median(t.later_dispatches_ms),
    ])
}

fn report(title: &str, names: [&str; 3], u: &Samples, l: &Samples) {
    println!("  {title}");
    println!(
        "    {:<26} {:>12} {:>12} {:>14}",
        "", "unrolled", "loop", "unrolled/loop"
    );
    // The compile alone: the first frame less a steady one.
    let with_compile = |v: &Samples| -> Vec<[f64; 4]> {
        v.iter().map(|s| [s[0], s[1], s[2], s[1] - s[2]]).collect()
    };
    let (u, l) = (with_compile(u), with_compile(l));
    let names = [names[0], names[1], names[2], "compile (first - steady)"];
    for (k, name) in names.iter().enumerate() {
        let mu = median(u.iter().map(|s| s[k]).collect());
        let ml = median(l.iter().map(|s| s[k]).collect());
        let spread = |v: &Vec<[f64; 4]>| {
            let xs: Vec<f64> = v.iter().map(|s| s[k]).collect();
            let lo = xs.iter().cloned().fold(f64::INFINITY, f64::min);
            let hi = xs.iter().cloned().fold(0.0, f64::max);
            format!("{lo:.0}-{hi:.0}")
        };
        println!(
            "    {:<26} {:>9.1} ms {:>9.1} ms {:>13.2}x   (ranges {} / {} ms)",
            name,
            mu,
            ml,
            mu / ml,
            spread(&u),
            spread(&l)
        );
    }
}

fn main() {
    let a = args();
    println!(
        "unrolled tetrahedron vs the loop rewrite on lavapipe, cold Mesa shader cache per process, {} processes each, medians",
        a.runs
    );
    for path in &a.scenes {
        let text = match std::fs::read_to_string(path) {
            Ok(t) => t,
            Err(e) => {
                println!("{path}: {e}");
                continue;
            }
        };
        let fixed = match sdf_normals::fix::fix(&text, &Default::default()) {
            Ok(out) if out.changed() => out.text,
            Ok(_) => {
                println!("{path}: no unrolled tetrahedron to rewrite, skipped");
                continue;
            }
            Err(e) => {
                println!("{path}: fix failed: {e}");
                continue;
            }
        };
        let load = |name: &str, t: &str| {
            load_scene(&SourceFile::new(name, t), None, &SdfChoice::default())
                .unwrap_or_else(|e| panic!("{e}"))
        };
        let unrolled = load(path, &text);
        let looped = load(path, &fixed);
        println!("\n{path}");

        let (mut ru, mut rl): (Samples, Samples) = (Vec::new(), Vec::new());
        for _ in 0..a.runs {
            // Alternate, so drift in the machine's load hits both alike.
            match (render(&unrolled, &a), render(&looped, &a)) {
                (Ok(u), Ok(l)) => {
                    ru.push(u);
                    rl.push(l);
                }
                (Err(e), _) | (_, Err(e)) => {
                    println!("  render failed: {e}");
                    break;
                }
            }
        }
        report(
            &format!(
                "fragment render of the whole pass, {}x{}, {} steady frames",
                a.size.0, a.size.1, a.frames
            ),
            [
                "create_render_pipeline",
                "first frame (compile)",
                "steady frame",
            ],
            &ru,
            &rl,
        );

        let w =
            Worker::new(env!("CARGO_BIN_EXE_sdf-normals")).with_timeout(Duration::from_secs(600));
        let opts = MeasureOptions {
            points: 256,
            ..MeasureOptions::default()
        };
        let points: Vec<[f32; 4]> = match surface_points(&unrolled, &w, &opts) {
            Ok((hits, _, _)) => hits
                .iter()
                .map(|h| [h.p[0], h.p[1], h.p[2], 5e-4])
                .collect(),
            Err(e) => {
                println!("  no surface points: {e}");
                continue;
            }
        };
        let (mut cu, mut cl): (Samples, Samples) = (Vec::new(), Vec::new());
        for _ in 0..a.runs {
            match (
                compute(&unrolled, Estimator::Tetrahedron, &points, &a),
                compute(&unrolled, Estimator::TetrahedronLoop, &points, &a),
            ) {
                (Ok(u), Ok(l)) => {
                    cu.push(u);
                    cl.push(l);
                }
                (Err(e), _) | (_, Err(e)) => {
                    println!("  compute failed: {e}");
                    break;
                }
            }
        }
        report(
            "compute dispatch of the normal alone, 512x512 normals",
            [
                "create_compute_pipeline",
                "first dispatch (compile)",
                "steady dispatch",
            ],
            &cu,
            &cl,
        );
    }
}
