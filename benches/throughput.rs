//! Many-file throughput: 1,000 generated shaders of about 10 KB each, checked through the
//! same worker pool the CLI uses, then by the CLI itself.
//!
//! Run with `cargo bench --bench throughput`. Target: under 5 ms per 10 KB shader per core.
//! "Per core" is wall time × worker threads ÷ the number of 10 KB units, so it stays
//! comparable between a laptop and a 2-core CI box.

use std::time::{Duration, Instant};

use sdf_normals::check::{check_on_this_thread, CheckOptions};
use sdf_normals::parse::map_on_large_stacks;
use sdf_normals::source::SourceFile;

const SHADERS: usize = 1000;
const TARGET_BYTES: usize = 10 * 1024;

/// A small deterministic generator (64-bit LCG), so every run checks the same files.
struct Rng(u64);

impl Rng {
    fn next(&mut self) -> u64 {
        self.0 = self
            .0
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        self.0 >> 33
    }
    fn float(&mut self) -> f64 {
        (self.next() % 2000) as f64 / 1000.0 - 1.0
    }
    fn pick<'a>(&mut self, items: &[&'a str]) -> &'a str {
        items[self.next() as usize % items.len()]
    }
}

const PRIMITIVES: &[&str] = &[
    "length(q) - R",
    "length(max(abs(q) - vec3(R), 0.0)) - 0.02",
    "length(vec2(length(q.xz) - R, q.y)) - 0.1",
    "max(abs(q.y) - R, length(q.xz) - 0.2)",
    "dot(q, normalize(vec3(1.0, 2.0, 3.0))) - R",
];

const NORMALS: &[&str] = &[
    // Unrolled tetrahedron (SN201).
    "vec3 calcNormal(in vec3 p)\n{\n    vec2 e = vec2(1.0, -1.0)*0.5773*0.0005;\n    return normalize(e.xyy*map(p + e.xyy) + e.yyx*map(p + e.yyx) +\n                     e.yxy*map(p + e.yxy) + e.xxx*map(p + e.xxx));\n}\n",
    // Central differences.
    "vec3 calcNormal(in vec3 p)\n{\n    vec2 e = vec2(0.001, 0.0);\n    return normalize(vec3(map(p + e.xyy) - map(p - e.xyy),\n                          map(p + e.yxy) - map(p - e.yxy),\n                          map(p + e.yyx) - map(p - e.yyx)));\n}\n",
    // Forward differences.
    "vec3 calcNormal(in vec3 p)\n{\n    float d = map(p);\n    vec2 e = vec2(0.001, 0.0);\n    return normalize(vec3(map(p + e.xyy) - d, map(p + e.yxy) - d, map(p + e.yyx) - d));\n}\n",
    // The loop form.
    "vec3 calcNormal(in vec3 p)\n{\n    vec3 n = vec3(0.0);\n    for (int i = ZERO; i < 4; i++)\n    {\n        vec3 e = 0.5773*(2.0*vec3((((i+3)>>1)&1), ((i>>1)&1), (i&1)) - 1.0);\n        n += e*map(p + 0.0005*e);\n    }\n    return normalize(n);\n}\n",
];

fn shader(seed: u64) -> String {
    let mut rng = Rng(seed.wrapping_mul(0x9E3779B97F4A7C15) | 1);
    let mut s = String::from("#define ZERO (min(iFrame,0))\n\n");
    let mut calls = Vec::new();
    let mut k = 0;
    // Primitives until the file is near its size, leaving room for the rest.
    while s.len() < TARGET_BYTES - 2600 {
        let body = rng
            .pick(PRIMITIVES)
            .replace('R', &format!("{:.3}", 0.3 + rng.float().abs() * 0.5));
        s.push_str(&format!(
            "// Primitive {k}: placed by the generator.\nfloat sdPrim{k}(vec3 p)\n{{\n    vec3 q = p - vec3({:.3}, {:.3}, {:.3});\n    q.xz = mat2(0.8, -0.6, 0.6, 0.8)*q.xz;\n    return {body};\n}}\n\n",
            rng.float() * 4.0,
            rng.float(),
            rng.float() * 4.0
        ));
        calls.push(format!("sdPrim{k}(p)"));
        k += 1;
    }
    s.push_str("float map(in vec3 p)\n{\n    float d = p.y + 1.0;\n");
    for c in &calls {
        s.push_str(&format!("    d = min(d, {c});\n"));
    }
    s.push_str("    return d;\n}\n\n");
    s.push_str(rng.pick(NORMALS));
    s.push_str(
        "\nvoid mainImage(out vec4 fragColor, in vec2 fragCoord)\n{\n    vec2 uv = (2.0*fragCoord - iResolution.xy)/iResolution.y;\n    vec3 ro = vec3(0.0, 1.0, 6.0);\n    vec3 rd = normalize(vec3(uv, -1.5));\n    float t = 0.0;\n    for (int i = 0; i < 128; i++)\n    {\n        float h = map(ro + rd*t);\n        if (h < 0.0005*t || t > 40.0) break;\n        t += h;\n    }\n    vec3 col = vec3(0.05);\n    if (t < 40.0)\n    {\n        vec3 n = calcNormal(ro + rd*t);\n        col = vec3(0.8)*clamp(dot(n, normalize(vec3(0.6, 0.7, 0.4))), 0.0, 1.0);\n    }\n    fragColor = vec4(sqrt(col), 1.0);\n}\n",
    );
    s
}

fn median(mut v: Vec<Duration>) -> Duration {
    v.sort();
    v[v.len() / 2]
}

fn main() {
    let files: Vec<SourceFile> = (0..SHADERS as u64)
        .map(|i| SourceFile::new(format!("gen/{i:04}.glsl"), shader(i)))
        .collect();
    let bytes: usize = files.iter().map(|f| f.text().len()).sum();
    let units = bytes as f64 / TARGET_BYTES as f64;
    let opts = CheckOptions::default();
    // Every file must be a real check: a normal function found, no parse error.
    let reports = map_on_large_stacks(&files, 1, |f| check_on_this_thread(f, None, &opts));
    let failed: Vec<&str> = reports
        .iter()
        .filter(|r| r.error.is_some() || r.normals.len() != 1)
        .map(|r| r.path.as_str())
        .collect();
    assert!(
        failed.is_empty(),
        "generated shaders not checked: {failed:?}"
    );
    let findings: usize = reports.iter().map(|r| r.diagnostics.len()).sum();
    println!(
        "{} generated shaders, {:.0} KB ({:.1} KB each on average), {findings} findings",
        files.len(),
        bytes as f64 / 1024.0,
        bytes as f64 / 1024.0 / files.len() as f64
    );

    let cores = std::thread::available_parallelism().map_or(1, |n| n.get());
    let mut thread_counts = vec![1];
    if cores > 1 {
        thread_counts.push(cores);
    }
    for threads in thread_counts {
        let runs: Vec<Duration> = (0..5)
            .map(|_| {
                let t = Instant::now();
                std::hint::black_box(map_on_large_stacks(&files, threads, |f| {
                    check_on_this_thread(f, None, &opts)
                }));
                t.elapsed()
            })
            .collect();
        let m = median(runs);
        println!(
            "  library, {threads} thread{}: median {:.0} ms, {:.2} ms per 10 KB per core",
            if threads == 1 { "" } else { "s" },
            m.as_secs_f64() * 1e3,
            m.as_secs_f64() * 1e3 * threads as f64 / units
        );
    }

    // The CLI end to end: reading the files, checking, printing, process start.
    let dir = std::env::temp_dir().join(format!("sdf-normals-throughput-{}", std::process::id()));
    std::fs::create_dir_all(dir.join("gen")).unwrap();
    for f in &files {
        std::fs::write(dir.join(f.name()), f.text()).unwrap();
    }
    let exe = env!("CARGO_BIN_EXE_sdf-normals");
    let runs: Vec<Duration> = (0..5)
        .map(|_| {
            let t = Instant::now();
            let o = std::process::Command::new(exe)
                .args(["check", "--quiet", "--no-config"])
                .arg(dir.join("gen"))
                .output()
                .unwrap();
            assert!(matches!(o.status.code(), Some(0 | 1)), "{o:?}");
            t.elapsed()
        })
        .collect();
    let m = median(runs);
    println!(
        "  sdf-normals check on {cores} cores: median {:.0} ms, {:.2} ms per 10 KB per core",
        m.as_secs_f64() * 1e3,
        m.as_secs_f64() * 1e3 * cores as f64 / units
    );
    let _ = std::fs::remove_dir_all(&dir);
}
