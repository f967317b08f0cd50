//! Jobs through the child process: same results as in-process, errors keep their kind.

mod gpu_support;

use gpu_support::{channel_decls, compute, fragment, gpu, uniform_block, worker};
use sdf_normals::gpu::{
    ComputeJob, Dispatch, GpuError, GpuOptions, GpuRunner, RenderJob, ShaderCache, StorageBuffer,
    WireFormat, NO_DEVICE_MESSAGE,
};
use sdf_normals::shadertoy::{ChannelKind, FrameInputs, InputLayout, Uniform};

/// A small raymarcher with a texture, so the round trip exercises loops, functions and
/// bindings rather than a one-liner.
fn scene_job() -> RenderJob {
    let used = [Uniform::Resolution, Uniform::Time].into_iter().collect();
    let layout = InputLayout::new(&used, vec![(0, ChannelKind::Texture2D)]);
    let src = format!(
        "#version 450
        layout(location = 0) out vec4 fragColor;
        {}{}
        layout(std430, set = 0, binding = 9) buffer Steps {{ uint steps[]; }};
        float map(vec3 p) {{ return length(p - vec3(0.0, 0.0, 3.0)) - 1.0; }}
        vec3 normal(vec3 p) {{
            const vec2 k = vec2(1.0, -1.0);
            const float h = 0.001;
            return normalize(k.xyy * map(p + k.xyy * h) + k.yyx * map(p + k.yyx * h)
                + k.yxy * map(p + k.yxy * h) + k.xxx * map(p + k.xxx * h));
        }}
        void main() {{
            vec2 fragCoord = vec2(gl_FragCoord.x, iResolution.y - gl_FragCoord.y);
            vec2 uv = (2.0 * fragCoord - iResolution.xy) / iResolution.y;
            vec3 rd = normalize(vec3(uv, 1.5));
            float t = 0.0;
            uint i = 0u;
            for (; i < 64u; i++) {{
                float d = map(rd * t);
                if (d < 1e-4) break;
                t += d;
                if (t > 10.0) break;
            }}
            uvec2 p = uvec2(gl_FragCoord.xy);
            steps[p.y * uint(iResolution.x) + p.x] = i;
            vec3 col = texture(sampler2D(iChannel0, iChannel0Sampler), uv + iTime).rgb * 0.3;
            if (t < 10.0) {{
                vec3 n = normal(rd * t);
                col = vec3(0.5 + 0.5 * n) * max(dot(n, normalize(vec3(1.0, 1.0, -1.0))), 0.1);
            }}
            fragColor = vec4(col, 1.0);
        }}",
        uniform_block(&layout),
        channel_decls(&layout)
    );
    let mut job = RenderJob::new(fragment(&src), layout, 96, 64);
    job.frames = vec![
        FrameInputs::at(0.0, 0, 96, 64),
        FrameInputs::at(0.5, 1, 96, 64),
    ];
    job.storage = vec![StorageBuffer::zeroed(9, 96 * 64 * 4)];
    job
}

#[test]
fn worker_renders_what_the_in_process_gpu_renders() {
    let job = scene_job();
    let local = gpu().render(&job).unwrap();
    for wire in [WireFormat::Auto, WireFormat::SpirV] {
        let mut w = worker();
        w.wire = wire;
        let remote = w.render(&job).unwrap();
        assert_eq!(remote.images.len(), 2);
        for (a, b) in local.images.iter().zip(&remote.images) {
            let c = sdf_normals::image::compare::compare(a, b, &Default::default()).unwrap();
            assert_eq!(
                c.verdict,
                sdf_normals::image::compare::Verdict::Identical,
                "{wire:?}: {c:?}"
            );
        }
        assert_eq!(remote.storage, local.storage, "{wire:?}");
        assert_eq!(remote.adapter, local.adapter);
        assert_eq!(remote.timings.later_frames_ms.len(), 1);
    }
    // The sphere is hit in the middle, so capture recorded real step counts.
    let steps: &[u32] = bytemuck::cast_slice(&local.storage[0]);
    assert!(steps[32 * 96 + 48] > 1 && steps[32 * 96 + 48] < 64);
}

#[test]
fn worker_runs_compute_with_a_fresh_shader_cache() {
    let m = compute(
        "#version 450
        layout(local_size_x = 32) in;
        layout(std430, set = 0, binding = 1) buffer Out { uint data[]; };
        void main() { data[gl_GlobalInvocationID.x] = gl_GlobalInvocationID.x * 3u; }",
    );
    let job = ComputeJob {
        module: m,
        layout: InputLayout::default(),
        frames: vec![FrameInputs::at(0.0, 0, 1, 1)],
        channels: vec![],
        storage: vec![StorageBuffer::zeroed(1, 64 * 4)],
        dispatch: Dispatch::Invocations(64),
        count_loops: false,
    };
    let w = worker().with_options(GpuOptions {
        adapter: Some("LLVMPIPE".to_string()),
        shader_cache: ShaderCache::Fresh,
    });
    let out = w.compute(&job).unwrap();
    assert_eq!(out.workgroups, [2, 1, 1]);
    let v: &[u32] = bytemuck::cast_slice(&out.storage[0]);
    assert!(v.iter().enumerate().all(|(i, &x)| x == 3 * i as u32));
}

#[test]
fn missing_device_in_the_child_is_no_device() {
    let job = RenderJob::new(
        fragment("#version 450\nlayout(location = 0) out vec4 c;\nvoid main() { c = vec4(1.0); }"),
        InputLayout::default(),
        4,
        4,
    );
    let w = worker()
        .with_env("VK_ICD_FILENAMES", "/nonexistent/icd.json")
        .with_env("VK_DRIVER_FILES", "/nonexistent/icd.json");
    let e = w.render(&job).unwrap_err();
    assert_eq!(e, GpuError::NoDevice);
    assert_eq!(e.to_string(), NO_DEVICE_MESSAGE);

    let w = worker().with_options(GpuOptions {
        adapter: Some("no-such-adapter".to_string()),
        ..Default::default()
    });
    match w.render(&job).unwrap_err() {
        GpuError::AdapterNotFound { wanted, available } => {
            assert_eq!(wanted, "no-such-adapter");
            assert!(
                available.iter().any(|n| n.contains("llvmpipe")),
                "{available:?}"
            );
        }
        other => panic!("{other:?}"),
    }
}

#[test]
fn shader_errors_and_a_missing_executable_are_reported() {
    // Valid for naga, rejected by wgpu: the texture is not in the layout.
    let src = "#version 450
        layout(location = 0) out vec4 c;
        layout(set = 0, binding = 1) uniform texture2D t;
        layout(set = 0, binding = 2) uniform sampler s;
        void main() { c = texture(sampler2D(t, s), vec2(0.5)); }";
    let job = RenderJob::new(fragment(src), InputLayout::default(), 4, 4);
    let e = worker().render(&job).unwrap_err();
    assert!(matches!(e, GpuError::Pipeline(_)), "{e:?}");

    let e = sdf_normals::gpu::Worker::new("/nonexistent/sdf-normals")
        .render(&job)
        .unwrap_err();
    assert!(matches!(e, GpuError::Worker(_)), "{e:?}");
    assert!(
        e.to_string()
            .contains("cannot start /nonexistent/sdf-normals"),
        "{e}"
    );
}
