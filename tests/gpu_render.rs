//! Offscreen renders on the real device: coordinates, orientation, uniforms, textures, capture.

mod gpu_support;

use gpu_support::{channel_decls, fragment, gpu, uniform_block, worker};
use sdf_normals::gpu::{
    ChannelTexture, GpuError, GpuRunner, ImageReadback, RenderJob, StorageBuffer,
};
use sdf_normals::shadertoy::{ChannelKind, FrameInputs, InputLayout, Uniform};
use std::collections::BTreeSet;

fn layout(uniforms: &[Uniform], channels: Vec<(u8, ChannelKind)>) -> InputLayout {
    let used: BTreeSet<Uniform> = uniforms.iter().copied().collect();
    InputLayout::new(&used, channels)
}

fn shader(layout: &InputLayout, body: &str) -> naga::Module {
    let src = format!(
        "#version 450\nlayout(location = 0) out vec4 fragColor;\n{}{}{body}",
        uniform_block(layout),
        channel_decls(layout)
    );
    fragment(&src)
}

#[test]
fn pixel_values_follow_frag_coord_and_time_with_row_0_on_top() {
    let l = layout(&[Uniform::Resolution, Uniform::Time], vec![]);
    // R: column; G: Shadertoy's fragCoord.y (y up, as the harness computes it); B: Vulkan's raw
    // gl_FragCoord.y (y down); A: fract(iTime).
    let m = shader(
        &l,
        "void main() {
            vec2 fragCoord = vec2(gl_FragCoord.x, iResolution.y - gl_FragCoord.y);
            fragColor = vec4(floor(fragCoord.x), floor(fragCoord.y), floor(gl_FragCoord.y), 0.0)
                / 255.0 + vec4(0.0, 0.0, 0.0, fract(iTime));
        }",
    );
    let (w, h) = (64, 32);
    let mut job = RenderJob::new(m, l, w, h);
    job.frames = vec![
        FrameInputs::at(2.0 + 40.0 / 255.0, 0, w, h),
        FrameInputs::at(7.0 + 200.0 / 255.0, 1, w, h),
    ];
    let out = gpu().render(&job).unwrap();
    assert_eq!(out.images.len(), 2);
    for (img, alpha) in out.images.iter().zip([40, 200]) {
        assert_eq!((img.width, img.height), (w, h));
        assert_eq!(img.pixel(0, 0), [0, 31, 0, alpha], "top-left");
        assert_eq!(img.pixel(63, 0), [63, 31, 0, alpha], "top-right");
        assert_eq!(img.pixel(0, 31), [0, 0, 31, alpha], "bottom-left");
        assert_eq!(img.pixel(17, 9), [17, 22, 9, alpha]);
    }
    assert_eq!(
        out.adapter.device_type, "Cpu",
        "lavapipe is preferred: {:?}",
        out.adapter
    );
}

#[test]
fn every_shadertoy_uniform_arrives_at_its_std140_offset() {
    let l = layout(&Uniform::ALL, vec![]);
    let m = shader(
        &l,
        "void main() {
            float v[16] = float[16](iResolution.x, iResolution.y, iTime, iTimeDelta,
                iFrameRate, float(iFrame), iChannelTime[2], iChannelResolution[1].y,
                iChannelResolution[3].z, iMouse.x, iMouse.w, iDate.x, iDate.w, iSampleRate,
                iChannelTime[0], iChannelResolution[0].x);
            fragColor = vec4(v[int(gl_FragCoord.x)] / 255.0, 0.0, 0.0, 1.0);
        }",
    );
    let mut f = FrameInputs::at(3.0, 7, 16, 1);
    f.time_delta = 11.0;
    f.frame_rate = 12.0;
    f.sample_rate = 13.0;
    f.date = [14.0, 15.0, 16.0, 17.0];
    f.mouse = [18.0, 19.0, 20.0, 21.0];
    f.channel_time = [22.0, 23.0, 24.0, 25.0];
    f.channel_resolution = [
        [26.0, 27.0, 28.0],
        [29.0, 30.0, 31.0],
        [32.0, 33.0, 34.0],
        [35.0, 36.0, 37.0],
    ];
    let mut job = RenderJob::new(m, l, 16, 1);
    job.frames = vec![f];
    let img = &gpu().render(&job).unwrap().images[0];
    let got: Vec<u8> = (0..16).map(|x| img.pixel(x, 0)[0]).collect();
    assert_eq!(
        got,
        vec![16, 1, 3, 11, 12, 7, 24, 30, 37, 18, 21, 14, 17, 13, 22, 26]
    );
}

fn max_diff(a: &[u8], b: &[u8]) -> u8 {
    assert_eq!(a.len(), b.len());
    a.iter()
        .zip(b)
        .map(|(x, y)| x.abs_diff(*y))
        .max()
        .unwrap_or(0)
}

#[test]
fn procedural_2d_texture_is_sampled_texel_for_texel_with_mipmaps() {
    let l = layout(&[], vec![(0, ChannelKind::Texture2D)]);
    let tex = ChannelTexture::noise_2d();
    // Level 0 at texel centres, then an implicit-LOD lookup shrinking 4:1, which must read
    // level 2 (proves the mips exist and the sampler uses them).
    let exact = shader(
        &l,
        "void main() {
            fragColor = textureLod(sampler2D(iChannel0, iChannel0Sampler),
                gl_FragCoord.xy / 256.0, 0.0);
        }",
    );
    let img = &gpu()
        .render(&RenderJob::new(exact, l.clone(), 256, 256))
        .unwrap()
        .images[0];
    assert_eq!(max_diff(&img.pixels, &tex.levels[0]), 0);

    let minified = shader(
        &l,
        "void main() {
            fragColor = texture(sampler2D(iChannel0, iChannel0Sampler), gl_FragCoord.xy / 64.0);
        }",
    );
    let img = &gpu()
        .render(&RenderJob::new(minified, l, 64, 64))
        .unwrap()
        .images[0];
    assert!(max_diff(&img.pixels, &tex.levels[2]) <= 2);
}

#[test]
fn cubemap_faces_are_in_vulkan_order_and_orientation() {
    let l = layout(&[], vec![(1, ChannelKind::Cube)]);
    // Six 128x128 faces stacked vertically; each pixel looks through its texel's centre.
    let m = shader(
        &l,
        "void main() {
            int face = int(gl_FragCoord.y) / 128;
            float sc = 2.0 * gl_FragCoord.x / 128.0 - 1.0;
            float tc = 2.0 * mod(gl_FragCoord.y, 128.0) / 128.0 - 1.0;
            vec3 d = face == 0 ? vec3(1.0, -tc, -sc)
                : face == 1 ? vec3(-1.0, -tc, sc)
                : face == 2 ? vec3(sc, 1.0, tc)
                : face == 3 ? vec3(sc, -1.0, -tc)
                : face == 4 ? vec3(sc, -tc, 1.0)
                : vec3(-sc, -tc, -1.0);
            fragColor = textureLod(samplerCube(iChannel1, iChannel1Sampler), d, 0.0);
        }",
    );
    let img = &gpu()
        .render(&RenderJob::new(m, l.clone(), 128, 768))
        .unwrap()
        .images[0];
    let tex = ChannelTexture::sky_cube();
    assert!(max_diff(&img.pixels, &tex.levels[0]) <= 1);
    let job = RenderJob::new(
        fragment("#version 450\nlayout(location = 0) out vec4 c;\nvoid main() { c = vec4(1.0); }"),
        l,
        4,
        4,
    );
    assert_eq!(job.frames[0].channel_resolution[1], [128.0, 128.0, 1.0]);
}

#[test]
fn texture_3d_slices_are_sampled() {
    let l = layout(&[], vec![(2, ChannelKind::Texture3D)]);
    let m = shader(
        &l,
        "void main() {
            fragColor = textureLod(sampler3D(iChannel2, iChannel2Sampler),
                vec3(gl_FragCoord.xy / 32.0, 5.5 / 32.0), 0.0);
        }",
    );
    let img = &gpu().render(&RenderJob::new(m, l, 32, 32)).unwrap().images[0];
    let tex = ChannelTexture::noise_3d();
    let slice = &tex.levels[0][5 * 32 * 32 * 4..6 * 32 * 32 * 4];
    assert!(max_diff(&img.pixels, slice) <= 1);
}

#[test]
fn fragment_shader_can_capture_into_a_storage_buffer() {
    let l = layout(&[Uniform::Resolution], vec![]);
    let m = shader(
        &l,
        "layout(std430, set = 0, binding = 9) buffer Capture { uint data[]; };
        void main() {
            uvec2 p = uvec2(gl_FragCoord.xy);
            data[p.y * uint(iResolution.x) + p.x] = p.x | (p.y << 16u);
            fragColor = vec4(1.0);
        }",
    );
    let (w, h) = (40u32, 30u32);
    let mut job = RenderJob::new(m, l, w, h);
    job.storage = vec![StorageBuffer::zeroed(9, (w * h * 4) as usize)];
    job.readback = ImageReadback::None;
    let out = gpu().render(&job).unwrap();
    assert!(out.images.is_empty());
    let words: Vec<u32> = bytemuck::cast_slice::<u8, u32>(&out.storage[0]).to_vec();
    for y in 0..h {
        for x in 0..w {
            assert_eq!(words[(y * w + x) as usize], x | (y << 16));
        }
    }
}

#[test]
fn storage_per_frame_starts_each_frame_afresh_and_reads_each_back() {
    // Each pixel adds iFrame to its slot: kept across frames the slots would sum the frames;
    // per frame each holds its own frame's value over the buffer's initial contents.
    let l = layout(&[Uniform::Resolution, Uniform::Frame], vec![]);
    let m = shader(
        &l,
        "layout(std430, set = 0, binding = 9) buffer Capture { uint data[]; };
        void main() {
            uvec2 p = uvec2(gl_FragCoord.xy);
            data[p.y * uint(iResolution.x) + p.x] += uint(iFrame);
            fragColor = vec4(1.0);
        }",
    );
    let (w, h) = (8u32, 4u32);
    let mut job = RenderJob::new(m, l, w, h);
    job.frames = [3, 40, 500]
        .iter()
        .map(|&f| FrameInputs::at(0.0, f, w, h))
        .collect();
    let start: Vec<u8> = (0..w * h).flat_map(|_| 7u32.to_le_bytes()).collect();
    job.storage = vec![StorageBuffer {
        binding: 9,
        data: start.clone(),
    }];
    job.readback = ImageReadback::None;
    for per_frame in [true, false] {
        job.storage_per_frame = per_frame;
        for out in [gpu().render(&job).unwrap(), worker().render(&job).unwrap()] {
            let sums: Vec<u32> = out
                .storage
                .iter()
                .map(|b| bytemuck::cast_slice::<u8, u32>(b)[5])
                .collect();
            if per_frame {
                assert_eq!(sums, [10, 47, 507]);
            } else {
                assert_eq!(sums, [7 + 3 + 40 + 500]);
            }
        }
    }
}

#[test]
fn a_320x180_render_reports_timings() {
    let l = layout(&[Uniform::Resolution, Uniform::Time], vec![]);
    let m = shader(
        &l,
        "void main() {
            vec2 uv = gl_FragCoord.xy / iResolution.xy;
            fragColor = vec4(0.5 + 0.5 * cos(iTime + uv.xyx + vec3(0.0, 2.0, 4.0)), 1.0);
        }",
    );
    let mut job = RenderJob::new(m, l, 320, 180);
    job.frames = (0..5)
        .map(|i| FrameInputs::at(i as f32 / 60.0, i, 320, 180))
        .collect();
    job.readback = ImageReadback::Last;
    let out = gpu().render(&job).unwrap();
    let t = &out.timings;
    eprintln!("320x180 on {}: {t:?}", out.adapter.name);
    assert_eq!(out.images.len(), 1);
    assert_eq!(t.later_frames_ms.len(), 4);
    assert!(t.pipeline_ms >= 0.0 && t.first_frame_ms > 0.0);
}

#[test]
fn bad_jobs_are_clear_errors() {
    let l = layout(&[Uniform::Time], vec![(0, ChannelKind::Texture2D)]);
    let m = shader(
        &l,
        "void main() { fragColor = texture(sampler2D(iChannel0, iChannel0Sampler), vec2(iTime)); }",
    );
    let mut job = RenderJob::new(m.clone(), l.clone(), 8, 8);
    job.channels.clear();
    let e = gpu().render(&job).unwrap_err();
    assert_eq!(e, GpuError::Input("no texture for iChannel0".to_string()));

    let mut job = RenderJob::new(m.clone(), l.clone(), 8, 8);
    job.channels = vec![(0, ChannelTexture::sky_cube())];
    let e = gpu().render(&job).unwrap_err().to_string();
    assert!(
        e.contains("iChannel0 is sampled as 2d but its texture is cube"),
        "{e}"
    );

    let e = gpu()
        .render(&RenderJob::new(m.clone(), l.clone(), 0, 8))
        .unwrap_err();
    assert!(matches!(e, GpuError::Input(_)), "{e}");

    // The shader reads a channel the layout does not bind: wgpu rejects the pipeline.
    let narrow = layout(&[Uniform::Time], vec![]);
    let e = gpu().render(&RenderJob::new(m, narrow, 8, 8)).unwrap_err();
    assert!(matches!(e, GpuError::Pipeline(_)), "{e:?}");
    assert!(!e.to_string().contains('\n'));

    let cs = gpu_support::compute("#version 450\nlayout(local_size_x = 1) in;\nvoid main() {}");
    let e = gpu()
        .render(&RenderJob::new(cs, InputLayout::default(), 8, 8))
        .unwrap_err();
    assert!(
        e.to_string()
            .contains("no Fragment entry point named `main`"),
        "{e}"
    );
}

#[test]
fn a_global_initialised_by_a_user_function_has_its_value_when_rendered() {
    // Vulkan GLSL allows it; naga accepts it but drops the store, so the harness must run the
    // gap pass that moves the initializer into main() even though naga raised no error.
    let text = "#version 450\nlayout(location=0) out vec4 o;\nfloat half_of(float x) { return 0.5 * x; }\nfloat K = half_of(1.0);\nvoid main() { o = vec4(K, 0.0, 0.0, 1.0); }\n";
    let user = sdf_normals::source::SourceFile::new("user_init.frag", text);
    let h = sdf_normals::harness::build(&user, None, &Default::default()).unwrap();
    assert!(h.passes.contains(&"const_builtin_init"), "{:?}", h.passes);
    let module = h.validated.expect("validated").module;
    let img = &gpu()
        .render(&RenderJob::new(module, h.layout, 4, 4))
        .unwrap()
        .images[0];
    let red = img.pixels[0];
    assert!((127..=128).contains(&red), "K reads {red}/255, not 0.5");
}
