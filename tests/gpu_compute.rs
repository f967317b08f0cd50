//! Compute dispatches on the real device: the 2D split, uniforms and textures in compute, and
//! storage readback.

mod gpu_support;

use gpu_support::{channel_decls, compute, gpu, uniform_block};
use sdf_normals::gpu::{ChannelTexture, ComputeJob, Dispatch, GpuError, StorageBuffer};
use sdf_normals::shadertoy::{ChannelKind, FrameInputs, InputLayout, Uniform};

#[test]
fn squares_beyond_65535_workgroups_use_a_2d_grid() {
    let m = compute(
        "#version 450
        layout(local_size_x = 64) in;
        layout(std430, set = 0, binding = 9) buffer Out { uint data[]; };
        void main() {
            uint i = gl_GlobalInvocationID.x + gl_GlobalInvocationID.y * gl_NumWorkGroups.x * 64u;
            if (i >= uint(data.length())) { return; }
            data[i] = i * i;
        }",
    );
    let n = 65_535usize * 64 + 4_321;
    let job = ComputeJob {
        module: m,
        layout: InputLayout::default(),
        frames: vec![FrameInputs::at(0.0, 0, 1, 1); 3],
        channels: vec![],
        storage: vec![StorageBuffer::zeroed(9, n * 4)],
        dispatch: Dispatch::Invocations(n as u64),
        count_loops: false,
    };
    let out = gpu().compute(&job).unwrap();
    assert_eq!(out.workgroups[1], 2, "{:?}", out.workgroups);
    assert_eq!(out.timings.later_dispatches_ms.len(), 2);
    let words: &[u32] = bytemuck::cast_slice(&out.storage[0]);
    assert_eq!(words.len(), n);
    for (i, &w) in words.iter().enumerate() {
        assert_eq!(w, (i as u32).wrapping_mul(i as u32), "element {i}");
    }
}

#[test]
fn compute_sees_uniforms_and_channel_textures() {
    let used = [Uniform::Time, Uniform::Frame].into_iter().collect();
    let layout = InputLayout::new(&used, vec![(0, ChannelKind::Texture2D)]);
    let src = format!(
        "#version 450
        layout(local_size_x = 4) in;
        {}{}
        layout(std430, set = 0, binding = 12) buffer Out {{ vec4 texel[4]; float t; int f; }};
        void main() {{
            uint i = gl_GlobalInvocationID.x;
            texel[i] = textureLod(sampler2D(iChannel0, iChannel0Sampler),
                (vec2(float(i) * 37.0, 5.0) + 0.5) / 256.0, 0.0);
            if (i == 0u) {{ t = iTime; f = iFrame; }}
        }}",
        uniform_block(&layout),
        channel_decls(&layout)
    );
    let job = ComputeJob {
        module: compute(&src),
        layout,
        frames: vec![
            FrameInputs::at(1.25, 3, 1, 1),
            FrameInputs::at(2.5, 4, 1, 1),
        ],
        channels: vec![(0, ChannelTexture::noise_2d())],
        storage: vec![StorageBuffer::zeroed(12, 4 * 16 + 16)],
        dispatch: Dispatch::Workgroups([1, 1, 1]),
        count_loops: false,
    };
    let out = gpu().compute(&job).unwrap();
    let floats: &[f32] = bytemuck::cast_slice(&out.storage[0]);
    // The buffer holds the last dispatch's values.
    assert_eq!(floats[16], 2.5);
    assert_eq!(bytemuck::cast_slice::<u8, i32>(&out.storage[0])[17], 4);
    let tex = ChannelTexture::noise_2d();
    for i in 0..4 {
        let at = (5 * 256 + i * 37) * 4;
        for c in 0..4 {
            let want = tex.levels[0][at + c] as f32 / 255.0;
            assert!(
                (floats[i * 4 + c] - want).abs() < 1e-3,
                "texel {i} channel {c}"
            );
        }
    }
}

#[test]
fn storage_buffers_start_with_their_data() {
    let m = compute(
        "#version 450
        layout(local_size_x = 8) in;
        layout(std430, set = 0, binding = 3) buffer Io { uint v[]; };
        void main() { v[gl_GlobalInvocationID.x] += 1000u; }",
    );
    let init: Vec<u8> = (0u32..8).flat_map(|i| i.to_le_bytes()).collect();
    let job = ComputeJob {
        module: m,
        layout: InputLayout::default(),
        frames: vec![FrameInputs::at(0.0, 0, 1, 1); 2],
        channels: vec![],
        storage: vec![StorageBuffer {
            binding: 3,
            data: init,
        }],
        dispatch: Dispatch::Invocations(8),
        count_loops: false,
    };
    let out = gpu().compute(&job).unwrap();
    let v: &[u32] = bytemuck::cast_slice(&out.storage[0]);
    assert_eq!(v, &[2000, 2001, 2002, 2003, 2004, 2005, 2006, 2007]);
}

#[test]
fn bad_compute_jobs_are_input_errors() {
    let m = compute(
        "#version 450
        layout(local_size_x = 8, local_size_y = 8) in;
        layout(std430, set = 0, binding = 0) buffer Io { uint v[]; };
        void main() { v[0] = 1u; }",
    );
    let mut job = ComputeJob {
        module: m,
        layout: InputLayout::default(),
        frames: vec![FrameInputs::at(0.0, 0, 1, 1)],
        channels: vec![],
        storage: vec![StorageBuffer::zeroed(0, 6)],
        dispatch: Dispatch::Workgroups([1, 1, 1]),
        count_loops: false,
    };
    let e = gpu().compute(&job).unwrap_err().to_string();
    assert!(e.contains("nonzero multiple of 4"), "{e}");
    job.storage = vec![StorageBuffer::zeroed(0, 8)];
    job.dispatch = Dispatch::Invocations(100);
    let e = gpu().compute(&job).unwrap_err().to_string();
    assert!(e.contains("workgroup size (X, 1, 1)"), "{e}");
    // Binding 0 is the uniform block's when the layout has uniforms.
    job.layout = InputLayout::new(&[Uniform::Time].into_iter().collect(), vec![]);
    job.dispatch = Dispatch::Workgroups([1, 1, 1]);
    let e = gpu().compute(&job).unwrap_err();
    assert!(
        matches!(e, GpuError::Input(ref m) if m.contains("already used")),
        "{e}"
    );
}
