//! Offscreen rendering of a harnessed Shadertoy fragment shader.

use super::bindings::{self, map_read};
use super::device::Gpu;
use super::error::GpuError;
use super::job::{ImageReadback, RenderJob, RenderOutput, RenderTimings, StorageBuffer};
use super::loops::{self, LoopCounts};
use crate::image::RgbaImage;
use std::time::Instant;

/// Shadertoy writes straight to an 8-bit target; an sRGB format would re-encode every value.
const TARGET_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Rgba8Unorm;

/// Records one Shadertoy pass: the full-screen triangle of `pipeline` with `group`, into
/// `view` cleared to black first.
pub(crate) fn draw_fullscreen(
    enc: &mut wgpu::CommandEncoder,
    label: &str,
    view: &wgpu::TextureView,
    pipeline: &wgpu::RenderPipeline,
    group: &wgpu::BindGroup,
) {
    let mut pass = enc.begin_render_pass(&wgpu::RenderPassDescriptor {
        label: Some(label),
        color_attachments: &[Some(wgpu::RenderPassColorAttachment {
            view,
            depth_slice: None,
            resolve_target: None,
            ops: wgpu::Operations {
                load: wgpu::LoadOp::Clear(wgpu::Color::BLACK),
                store: wgpu::StoreOp::Store,
            },
        })],
        ..Default::default()
    });
    pass.set_pipeline(pipeline);
    pass.set_bind_group(0, group, &[]);
    pass.draw(0..3, 0..1);
}

/// A buffer an 8-bit RGBA render target is copied into and read back from, its rows padded
/// as wgpu requires.
pub(crate) struct ImageCopy {
    buffer: wgpu::Buffer,
    width: u32,
    height: u32,
    padded_row: usize,
}

impl ImageCopy {
    pub(crate) fn new(gpu: &Gpu, width: u32, height: u32) -> ImageCopy {
        let padded_row =
            (width as usize * 4).next_multiple_of(wgpu::COPY_BYTES_PER_ROW_ALIGNMENT as usize);
        let buffer = gpu.device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("image readback"),
            size: (padded_row * height as usize) as u64,
            usage: wgpu::BufferUsages::MAP_READ | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        ImageCopy {
            buffer,
            width,
            height,
            padded_row,
        }
    }

    /// Records the copy of `texture` (this size) into the buffer.
    pub(crate) fn record(&self, enc: &mut wgpu::CommandEncoder, texture: &wgpu::Texture) {
        enc.copy_texture_to_buffer(
            wgpu::TexelCopyTextureInfo {
                texture,
                mip_level: 0,
                origin: wgpu::Origin3d::ZERO,
                aspect: wgpu::TextureAspect::All,
            },
            wgpu::TexelCopyBufferInfo {
                buffer: &self.buffer,
                layout: wgpu::TexelCopyBufferLayout {
                    offset: 0,
                    bytes_per_row: Some(self.padded_row as u32),
                    rows_per_image: Some(self.height),
                },
            },
            wgpu::Extent3d {
                width: self.width,
                height: self.height,
                depth_or_array_layers: 1,
            },
        );
    }

    /// The image last copied in, once the GPU has finished the copy.
    pub(crate) fn read(&self, gpu: &Gpu) -> Result<RgbaImage, GpuError> {
        let rows = (
            self.width as usize * 4,
            self.padded_row,
            self.height as usize,
        );
        let pixels = map_read(gpu, &self.buffer, Some(rows))?;
        RgbaImage::new(self.width, self.height, pixels)
            .map_err(|e| GpuError::Execution(e.to_string()))
    }
}

pub(crate) fn ms_since(t: Instant) -> f64 {
    t.elapsed().as_secs_f64() * 1e3
}

/// Fails unless the module has an entry point `main` of this stage.
pub(crate) fn require_entry_point(
    module: &naga::Module,
    stage: naga::ShaderStage,
) -> Result<&naga::EntryPoint, GpuError> {
    module
        .entry_points
        .iter()
        .find(|e| e.name == "main" && e.stage == stage)
        .ok_or_else(|| {
            GpuError::Input(format!(
                "the module has no {stage:?} entry point named `main`"
            ))
        })
}

pub(crate) fn render(gpu: &Gpu, job: &RenderJob) -> Result<RenderOutput, GpuError> {
    let max = gpu.limits().max_texture_dimension_2d;
    if job.width == 0 || job.height == 0 || job.width > max || job.height > max {
        return Err(GpuError::Input(format!(
            "image size {}x{} is outside 1..={max}",
            job.width, job.height
        )));
    }
    if job.frames.is_empty() {
        return Err(GpuError::Input(
            "a render needs at least one frame".to_string(),
        ));
    }
    require_entry_point(&job.module, naga::ShaderStage::Fragment)?;
    if job
        .shader_cache
        .as_ref()
        .is_some_and(|c| *c != super::device::ShaderCache::Default)
    {
        return Err(GpuError::Input(
            "a shader cache of its own for one job needs the worker: in this process the cache is the process's"
                .to_string(),
        ));
    }
    let counting = if job.count_loops {
        Some(counting_build(
            &job.module,
            &job.storage,
            naga::ShaderStage::Fragment,
            job.width,
        ))
    } else {
        None
    };
    let module = match &counting {
        Some(Ok((m, _))) => m,
        _ => &job.module,
    };
    let mut storage = job.storage.clone();
    let record_bytes = job.width as usize * job.height as usize * loops::PIXEL_BYTES;
    if let Some(Ok((_, binding))) = &counting {
        storage.push(StorageBuffer::zeroed(*binding, record_bytes));
    }
    let record = matches!(counting, Some(Ok(_)));
    let bindings = bindings::build(
        gpu,
        &job.layout,
        &job.channels,
        &storage,
        wgpu::ShaderStages::FRAGMENT,
    )?;
    let record_readback = record.then(|| {
        gpu.device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("loop record readback"),
            size: record_bytes as u64,
            usage: wgpu::BufferUsages::MAP_READ | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        })
    });

    let (vertex, err) = gpu.scoped(|| gpu.fullscreen_vertex());
    if let Some(e) = err {
        return Err(GpuError::Shader(format!("fullscreen vertex shader: {e}")));
    }

    let (fragment, shader_module_ms) = gpu.naga_shader("shadertoy fragment", module)?;
    let pipeline_layout = gpu.pipeline_layout("shadertoy", &bindings.layout);
    let t = Instant::now();
    let (pipeline, err) = gpu.scoped(|| {
        gpu.fullscreen_pipeline(
            "shadertoy",
            &pipeline_layout,
            &vertex,
            &fragment,
            TARGET_FORMAT,
        )
    });
    let pipeline_ms = ms_since(t);
    if let Some(e) = err {
        return Err(GpuError::Pipeline(e));
    }

    let target = gpu.device.create_texture(&wgpu::TextureDescriptor {
        label: Some("render target"),
        size: wgpu::Extent3d {
            width: job.width,
            height: job.height,
            depth_or_array_layers: 1,
        },
        mip_level_count: 1,
        sample_count: 1,
        dimension: wgpu::TextureDimension::D2,
        format: TARGET_FORMAT,
        usage: wgpu::TextureUsages::RENDER_ATTACHMENT | wgpu::TextureUsages::COPY_SRC,
        view_formats: &[],
    });
    let target_view = target.create_view(&Default::default());
    let readback = ImageCopy::new(gpu, job.width, job.height);

    let mut frame_ms = Vec::with_capacity(job.frames.len());
    let mut images = Vec::new();
    let mut counts = Vec::new();
    let mut storage_out = Vec::new();
    let last = job.frames.len() - 1;
    for (k, frame) in job.frames.iter().enumerate() {
        let want_image = match job.readback {
            ImageReadback::All => true,
            ImageReadback::Last => k == last,
            ImageReadback::None => false,
        };
        let t = Instant::now();
        let ((), err) = gpu.scoped(|| {
            if job.storage_per_frame && k > 0 {
                for (s, b) in job.storage.iter().zip(&bindings.storage) {
                    gpu.queue.write_buffer(b, 0, &s.data);
                }
            }
            bindings.write_uniforms(gpu, &job.layout, frame);
            let mut enc = gpu
                .device
                .create_command_encoder(&wgpu::CommandEncoderDescriptor { label: None });
            if record {
                // Each frame's record starts from zero (a pixel nothing writes counts nothing).
                enc.clear_buffer(&bindings.storage[storage.len() - 1], 0, None);
            }
            draw_fullscreen(
                &mut enc,
                "shadertoy",
                &target_view,
                &pipeline,
                &bindings.group,
            );
            if want_image {
                readback.record(&mut enc, &target);
            }
            if let Some(readback) = &record_readback {
                enc.copy_buffer_to_buffer(
                    &bindings.storage[storage.len() - 1],
                    0,
                    readback,
                    0,
                    record_bytes as u64,
                );
            }
            gpu.queue.submit([enc.finish()]);
        });
        if let Some(e) = err {
            return Err(GpuError::Execution(format!("frame {k}: {e}")));
        }
        gpu.wait()?;
        frame_ms.push(ms_since(t));
        if let Some(readback) = &record_readback {
            let bytes = map_read(gpu, readback, None)?;
            counts.push(LoopCounts::from_bytes(job.width, job.height, &bytes));
        }
        if job.storage_per_frame {
            storage_out.extend(bindings::read_buffers(
                gpu,
                &bindings.storage[..job.storage.len()],
            )?);
        }
        if want_image {
            images.push(readback.read(gpu)?);
        }
    }
    if !job.storage_per_frame {
        storage_out = bindings::read_buffers(gpu, &bindings.storage[..job.storage.len()])?;
    }
    if let Some(e) = gpu.take_stray_errors() {
        return Err(GpuError::Execution(e));
    }
    let loops = counting.map(|c| c.map(|_| counts));
    Ok(RenderOutput {
        adapter: gpu.adapter().clone(),
        timings: RenderTimings {
            shader_module_ms,
            pipeline_ms,
            first_frame_ms: frame_ms[0],
            later_frames_ms: frame_ms[1..].to_vec(),
        },
        images,
        storage: storage_out,
        loops,
    })
}

/// `module` with loop counting added and the binding of its record (after every binding the
/// module and the job's `storage` use), or why not (the job then runs as it is, without counts).
pub(crate) fn counting_build(
    module: &naga::Module,
    storage: &[StorageBuffer],
    stage: naga::ShaderStage,
    width: u32,
) -> Result<(naga::Module, u32), String> {
    let binding = storage
        .iter()
        .map(|s| s.binding + 1)
        .chain([loops::free_binding(module)])
        .max()
        .unwrap_or(0);
    loops::instrument(module, stage, binding, width).map(|m| (m, binding))
}
