//! Shaders that never terminate are killed at the deadline. The only test in its binary, so
//! the check that no child process survives sees only the workers it started.

mod gpu_support;

use gpu_support::{compute, fragment, uniform_block, worker};
use sdf_normals::gpu::{ComputeJob, Dispatch, GpuError, GpuRunner, RenderJob, StorageBuffer};
use sdf_normals::shadertoy::{FrameInputs, InputLayout, Uniform};
use std::time::{Duration, Instant};

/// Children of this process that still exist (zombies included).
fn children() -> Vec<String> {
    let mut out = Vec::new();
    for task in std::fs::read_dir("/proc/self/task").unwrap().flatten() {
        let list = std::fs::read_to_string(task.path().join("children")).unwrap_or_default();
        out.extend(list.split_whitespace().map(str::to_string));
    }
    out
}

/// The body of a loop that never terminates *on lavapipe*. llvmpipe (Mesa 22.3) caps the loop
/// iterations of one shader invocation at 65,535 in total (`LP_MAX_TGSI_LOOP_ITERATIONS`), so
/// a bare `while (true)` finishes in milliseconds there. Each iteration therefore does a lot of
/// work, and the loop depends on a uniform so nothing can be proved away: 65,535 iterations of
/// 64 dependent operations on millions of invocations take hours, not seconds.
fn endless_loop(var: &str) -> String {
    let step = format!("{var} = fract({var} * 1.37 + iTime + 0.1);");
    format!(
        "float {var} = 0.5;\n while (iTime >= 0.0) {{ {} }}",
        step.repeat(64)
    )
}

#[test]
fn endless_fragment_and_compute_shaders_time_out_and_the_child_is_gone() {
    let layout = InputLayout::new(&[Uniform::Time].into_iter().collect(), vec![]);
    let frag = fragment(&format!(
        "#version 450
        layout(location = 0) out vec4 fragColor;
        {}
        void main() {{
            {}
            fragColor = vec4(x);
        }}",
        uniform_block(&layout),
        endless_loop("x")
    ));
    let comp = compute(&format!(
        "#version 450
        layout(local_size_x = 64) in;
        {}
        layout(std430, set = 0, binding = 5) buffer Out {{ float x; }};
        void main() {{
            {}
            x = y;
        }}",
        uniform_block(&layout),
        endless_loop("y")
    ));
    let limit = Duration::from_secs(3);
    let w = worker().with_timeout(limit);

    let t = Instant::now();
    let e = w
        .render(&RenderJob::new(frag, layout.clone(), 2048, 1024))
        .unwrap_err();
    let took = t.elapsed();
    assert_eq!(e, GpuError::Timeout { seconds: 3.0 });
    assert!(e.to_string().contains("within the 3 s limit"), "{e}");
    assert!(
        took >= limit && took < limit + Duration::from_secs(3),
        "{took:?}"
    );
    assert_eq!(children(), Vec::<String>::new());

    let job = ComputeJob {
        module: comp,
        layout,
        frames: vec![FrameInputs::at(0.0, 0, 1, 1)],
        channels: vec![],
        storage: vec![StorageBuffer::zeroed(5, 4)],
        dispatch: Dispatch::Invocations(1 << 21),
        count_loops: false,
    };
    let t = Instant::now();
    let e = w.compute(&job).unwrap_err();
    assert_eq!(e, GpuError::Timeout { seconds: 3.0 });
    assert!(t.elapsed() < limit + Duration::from_secs(3));
    assert_eq!(children(), Vec::<String>::new());
}
