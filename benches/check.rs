//! Check throughput: time per file on one thread, normalised to 10 KB of source, and the
//! whole-run wall time of `sdf-normals check` over many files (parallel across cores).
//!
//! Run with `cargo bench --bench check`. Target: under 5 ms per 10 KB shader.

use std::path::PathBuf;
use std::time::{Duration, Instant};

use sdf_normals::check::{check_on_this_thread, CheckOptions};
use sdf_normals::source::SourceFile;

fn median(mut v: Vec<Duration>) -> Duration {
    v.sort();
    v[v.len() / 2]
}

fn shaders() -> Vec<PathBuf> {
    let mut out = Vec::new();
    for dir in ["fixtures/check", "fixtures/scenes", "fixtures/measure"] {
        if let Ok(entries) = std::fs::read_dir(dir) {
            for e in entries.flatten() {
                let p = e.path();
                if p.extension().is_some_and(|x| x == "glsl")
                    && !p.to_string_lossy().ends_with(".common.glsl")
                {
                    out.push(p);
                }
            }
        }
    }
    out.sort();
    out
}

fn main() {
    let files: Vec<SourceFile> = shaders()
        .iter()
        .map(|p| SourceFile::load(p).expect("fixture"))
        .collect();
    let opts = CheckOptions {
        allow_no_normals: true,
        ..CheckOptions::default()
    };
    sdf_normals::parse::with_large_stack(move || {
        let mut per_10kb = Vec::new();
        let mut largest = (0usize, Duration::ZERO, String::new());
        for f in &files {
            let runs: Vec<Duration> = (0..15)
                .map(|_| {
                    let t = Instant::now();
                    std::hint::black_box(check_on_this_thread(f, None, &opts));
                    t.elapsed()
                })
                .collect();
            let m = median(runs);
            per_10kb.push(m.as_secs_f64() * 1e3 * 10240.0 / f.text().len() as f64);
            if f.text().len() > largest.0 {
                largest = (f.text().len(), m, f.name().to_string());
            }
        }
        per_10kb.sort_by(f64::total_cmp);
        println!("check, one thread, {} files:", files.len());
        println!(
            "  per 10 KB of source: median {:.2} ms, max {:.2} ms",
            per_10kb[per_10kb.len() / 2],
            per_10kb[per_10kb.len() - 1]
        );
        println!(
            "  largest file {} ({:.1} KB): {:.2} ms",
            largest.2,
            largest.0 as f64 / 1024.0,
            largest.1.as_secs_f64() * 1e3
        );
    });

    // The whole CLI over many files: 8 copies of every fixture in a temporary directory.
    let dir = std::env::temp_dir().join(format!("sdf-normals-bench-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let mut bytes = 0;
    for (i, p) in shaders().iter().enumerate() {
        for copy in 0..8 {
            let dst = dir.join(format!("{i}_{copy}.glsl"));
            std::fs::copy(p, &dst).unwrap();
            bytes += std::fs::metadata(&dst).unwrap().len();
        }
    }
    let count = std::fs::read_dir(&dir).unwrap().count();
    let exe = env!("CARGO_BIN_EXE_sdf-normals");
    let runs: Vec<Duration> = (0..5)
        .map(|_| {
            let t = Instant::now();
            let o = std::process::Command::new(exe)
                .args(["check", "--format", "json", dir.to_str().unwrap()])
                .output()
                .unwrap();
            assert!(o.status.code().is_some());
            t.elapsed()
        })
        .collect();
    let m = median(runs);
    println!(
        "sdf-normals check over {count} files ({:.0} KB) on {} cores: median {:.0} ms ({:.2} ms per 10 KB)",
        bytes as f64 / 1024.0,
        std::thread::available_parallelism().map_or(1, |n| n.get()),
        m.as_secs_f64() * 1e3,
        m.as_secs_f64() * 1e3 * 10240.0 / bytes as f64
    );
    let _ = std::fs::remove_dir_all(&dir);
}
