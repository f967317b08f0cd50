//! lavapipe's loop limit, seen for real: renders and dispatches that count their loops report
//! each invocation's iterations, and which invocations the driver cut short at 65,535 in total.

mod gpu_support;

use gpu_support::{compute, fragment, gpu, uniform_block, worker};
use sdf_normals::gpu::{ComputeJob, Dispatch, GpuRunner, RenderJob, StorageBuffer, LOOP_LIMIT};
use sdf_normals::shadertoy::{FrameInputs, InputLayout, Uniform};

fn layout() -> InputLayout {
    InputLayout::new(&[Uniform::Time].into_iter().collect(), vec![])
}

/// Column `x` runs a loop of `x * step` iterations; the loop's bound depends on iTime so the
/// compiler cannot fold it. Red is the iterations the loop itself saw (mod 256).
fn columns(step: u32) -> naga::Module {
    fragment(&format!(
        "#version 450
        layout(location = 0) out vec4 fragColor;
        {}
        void main() {{
            int n = int(gl_FragCoord.x) * {step} + int(iTime);
            int k = 0;
            for (int i = 0; i < n; i++) {{ k++; }}
            fragColor = vec4(float(k & 255) / 255.0, 0.0, 0.0, 1.0);
        }}",
        uniform_block(&layout())
    ))
}

#[test]
fn a_render_counts_each_pixels_iterations_and_sees_the_limit() {
    // 32 columns of 0, 2500, ..., 77500 iterations: the limit falls in column 27.
    let (w, h) = (32, 4);
    let mut job = RenderJob::new(columns(2500), layout(), w, h);
    job.frames = vec![
        FrameInputs::at(0.0, 0, w, h),
        FrameInputs::at(1.0, 60, w, h),
    ];
    job.count_loops = true;
    for out in [gpu().render(&job).unwrap(), worker().render(&job).unwrap()] {
        let frames = out
            .loops
            .clone()
            .expect("asked")
            .expect("the counting build");
        assert_eq!(frames.len(), 2, "one record per frame");
        for (f, extra) in frames.iter().zip([0u32, 1]) {
            for x in 0..w {
                let want = x * 2500 + extra;
                let i = x as usize; // row 0
                                    // Counted as the driver counts: every entry of the loop's body, the one that
                                    // finds the condition false included. Below the limit the count is exact;
                                    // above it the driver stopped the loop at 65,535.
                assert_eq!(f.iterations[i], (want + 1).min(LOOP_LIMIT), "column {x}");
                // Column 27 is the first to want more than 65,535. The budget belongs to the
                // SIMD group, 4 columns wide here, so columns 24 to 26, which finished their
                // loops first, are flagged with it: the flag means "may have been cut short".
                assert_eq!(f.limited[i], x >= 24, "column {x}");
            }
            assert_eq!(f.max_iterations(), LOOP_LIMIT);
            assert_eq!(f.limited_pixels(), 8 * h as usize);
        }
        // The image is what the shader computed: truncated columns stopped at 65,535.
        assert_eq!(out.images[0].pixel(27, 0)[0], (LOOP_LIMIT & 255) as u8);
        assert_eq!(out.images[0].pixel(26, 0)[0], (65_000u32 & 255) as u8);
    }
}

#[test]
fn the_limit_is_seen_for_the_whole_simd_group_even_where_a_pixel_counts_little() {
    // One pixel spends the budget; every pixel then runs a short second loop. The driver's
    // budget belongs to a group of lanes (a 4x2 block of pixels with 256-bit vectors), so
    // the pixel's neighbours in that group have their short loop cut too, though their own
    // counts stay small: the sentinel sees it, the counts alone could not.
    let l = layout();
    let m = fragment(&format!(
        "#version 450
        layout(location = 0) out vec4 fragColor;
        {}
        void main() {{
            ivec2 p = ivec2(gl_FragCoord.xy);
            int n = 0;
            if (p.x == 5 && p.y == 5) {{ for (int i = 0; i < 70000 + int(iTime); i++) n++; }}
            int m = 0;
            for (int i = 0; i < 100 + int(iTime); i++) m++;
            fragColor = vec4(float(m) / 255.0, float(n & 1), 0.0, 1.0);
        }}",
        uniform_block(&l)
    ));
    let (w, h) = (16, 16);
    let mut job = RenderJob::new(m, l, w, h);
    job.count_loops = true;
    let out = gpu().render(&job).unwrap();
    let f = &out.loops.unwrap().unwrap()[0];
    let limited: Vec<(u32, u32)> = (0..h)
        .flat_map(|y| (0..w).map(move |x| (x, y)))
        .filter(|&(x, y)| f.limited[(y * w + x) as usize])
        .collect();
    assert!(limited.contains(&(5, 5)), "{limited:?}");
    // Only pixels near (5, 5) are cut short, and every one of them really was: its second
    // loop ran fewer than 100 iterations.
    for &(x, y) in &limited {
        assert!(x.abs_diff(5) < 8 && y.abs_diff(5) < 8, "{limited:?}");
        assert!(out.images[0].pixel(x, y)[0] < 100, "({x}, {y})");
    }
    assert!(
        limited.len() > 1,
        "the group shares the budget: {limited:?}"
    );
    // Every other pixel ran its 100 iterations, and its record says so.
    for y in 0..h {
        for x in 0..w {
            if !limited.contains(&(x, y)) {
                assert_eq!(out.images[0].pixel(x, y)[0], 100, "({x}, {y})");
                assert_eq!(f.iterations[(y * w + x) as usize], 101, "({x}, {y})");
            }
        }
    }
}

#[test]
fn without_asking_nothing_is_counted_and_the_image_is_the_same() {
    let (w, h) = (32, 2);
    let plain = RenderJob::new(columns(2500), layout(), w, h);
    let mut counted = plain.clone();
    counted.count_loops = true;
    let a = gpu().render(&plain).unwrap();
    let b = gpu().render(&counted).unwrap();
    assert_eq!(a.loops, None);
    assert_eq!(a.images, b.images, "counting changes no pixel");
}

#[test]
fn a_dispatch_folds_its_counts_into_a_summary() {
    let l = layout();
    let m = compute(&format!(
        "#version 450
        layout(local_size_x = 64) in;
        {}
        layout(std430, set = 0, binding = 5) buffer Out {{ uint v[]; }};
        void main() {{
            uint i = gl_GlobalInvocationID.x;
            int n = int(i) * 1000 + int(iTime);
            int k = 0;
            for (int j = 0; j < n; j++) {{ k++; }}
            v[i] = uint(k);
        }}",
        uniform_block(&l)
    ));
    let job = ComputeJob {
        module: m,
        layout: l,
        frames: vec![FrameInputs::at(0.0, 0, 1, 1)],
        channels: vec![],
        storage: vec![StorageBuffer::zeroed(5, 128 * 4)],
        dispatch: Dispatch::Invocations(128),
        count_loops: true,
    };
    let out = worker().compute(&job).unwrap();
    let s = out.loops.expect("asked").expect("the counting build");
    assert_eq!(s.invocations, 128);
    assert_eq!(s.max_iterations, LOOP_LIMIT);
    // Invocations 66..128 want 66,000 and more; lanes share a budget in groups, so whole
    // groups are cut short from the one holding invocation 66 on.
    assert!(
        (62..=70).contains(&s.limited_invocations),
        "{}",
        s.limited_invocations
    );
    // The shader's own output is still read back, in its place.
    let v: Vec<u32> = out.storage[0]
        .chunks_exact(4)
        .map(|c| u32::from_le_bytes([c[0], c[1], c[2], c[3]]))
        .collect();
    assert_eq!(v[10], 10_000);
    assert_eq!(v[127], LOOP_LIMIT);
}
