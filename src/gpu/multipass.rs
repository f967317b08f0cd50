//! A whole Shadertoy shader rendered as Shadertoy does: each frame its buffer passes in order,
//! each into a float target of its own, then the Image pass into the 8-bit target; a channel
//! that reads a buffer sees what that buffer wrote this frame when it has already run, else
//! (itself, or a later buffer) what it wrote the frame before. Every buffer starts as zeros,
//! as Shadertoy's do after a reset.
//!
//! Each buffer has two targets, swapped every frame: the pass writes one while the other
//! holds the previous frame. The targets are `Rgba16Float`, which every device filters and
//! renders to (Shadertoy's buffers are 32-bit float: values that need more than half
//! precision can differ).

use std::num::NonZeroU64;
use std::time::Instant;

use super::device::Gpu;
use super::error::GpuError;
use super::render::{draw_fullscreen, ms_since, require_entry_point, ImageCopy};
use super::textures::{self, ChannelTexture};
use crate::glsl::shadertoy::{
    channel_sampler_binding, channel_texture_binding, ChannelKind, FrameInputs, InputLayout,
    UNIFORM_BINDING,
};
use crate::image::RgbaImage;

const BUFFER_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Rgba16Float;
const IMAGE_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Rgba8Unorm;

/// What one channel of a pass reads.
#[derive(Debug, Clone)]
pub enum ChannelInput {
    Texture(ChannelTexture),
    /// The output of pass `n` of the job (a buffer pass, before the last).
    Buffer(usize),
}

/// One pass: a harnessed module and what its channels read.
#[derive(Debug, Clone)]
pub struct PassJob {
    pub module: naga::Module,
    pub layout: InputLayout,
    pub channels: Vec<(u8, ChannelInput)>,
}

/// A whole shader: its passes in frame order, the buffers first, the Image pass last.
#[derive(Debug, Clone)]
pub struct MultipassJob {
    pub passes: Vec<PassJob>,
    pub width: u32,
    pub height: u32,
    /// Every frame rendered, in order (each pass gets the same uniforms).
    pub frames: Vec<FrameInputs>,
    /// The frames (indices into `frames`) whose Image output is read back.
    pub read: Vec<usize>,
}

#[derive(Debug, Clone)]
pub struct MultipassOutput {
    /// One per entry of `read`, in order.
    pub images: Vec<RgbaImage>,
    /// Each frame, all passes, submit to completion (the first includes the compiles).
    pub frame_ms: Vec<f64>,
}

/// One pass, made: its pipeline, its uniform buffer, and a bind group for each parity of the
/// frame (which of each buffer's two targets is this frame's).
struct Made {
    pipeline: wgpu::RenderPipeline,
    uniform: Option<wgpu::Buffer>,
    groups: [wgpu::BindGroup; 2],
}

impl Gpu {
    /// Renders `job` (see the module's documentation).
    pub fn render_multipass(&self, job: &MultipassJob) -> Result<MultipassOutput, GpuError> {
        let max = self.limits().max_texture_dimension_2d;
        if job.width == 0 || job.height == 0 || job.width > max || job.height > max {
            return Err(GpuError::Input(format!(
                "image size {}x{} is outside 1..={max}",
                job.width, job.height
            )));
        }
        let Some(last) = job.passes.len().checked_sub(1) else {
            return Err(GpuError::Input("a shader needs an Image pass".into()));
        };
        if job.read.iter().any(|&f| f >= job.frames.len()) {
            return Err(GpuError::Input("a frame to read is not rendered".into()));
        }
        let size = wgpu::Extent3d {
            width: job.width,
            height: job.height,
            depth_or_array_layers: 1,
        };
        let target = |label, format| {
            self.device.create_texture(&wgpu::TextureDescriptor {
                label: Some(label),
                size,
                mip_level_count: 1,
                sample_count: 1,
                dimension: wgpu::TextureDimension::D2,
                format,
                usage: wgpu::TextureUsages::RENDER_ATTACHMENT
                    | wgpu::TextureUsages::TEXTURE_BINDING
                    | wgpu::TextureUsages::COPY_SRC,
                view_formats: &[],
            })
        };
        // [pass][parity]: pass n writes `targets[n][p]` in a frame of parity p.
        let targets: Vec<[wgpu::Texture; 2]> = (0..last)
            .map(|_| {
                [
                    target("buffer", BUFFER_FORMAT),
                    target("buffer", BUFFER_FORMAT),
                ]
            })
            .collect();
        let views: Vec<[wgpu::TextureView; 2]> = targets
            .iter()
            .map(|t| [0, 1].map(|p| t[p].create_view(&Default::default())))
            .collect();
        let image = target("image", IMAGE_FORMAT);
        let image_view = image.create_view(&Default::default());
        // Buffers start as zeros (a new texture's contents are zeroed by wgpu).
        let sampler = buffer_sampler(&self.device);
        let channel_sampler = textures::channel_sampler(&self.device);
        let vertex = self.fullscreen_vertex();
        let mut uploaded = Vec::new();
        let mut made = Vec::new();
        for (n, pass) in job.passes.iter().enumerate() {
            require_entry_point(&pass.module, naga::ShaderStage::Fragment)?;
            let format = if n == last {
                IMAGE_FORMAT
            } else {
                BUFFER_FORMAT
            };
            made.push(self.make_pass(
                n,
                pass,
                format,
                &vertex,
                &views,
                &sampler,
                &channel_sampler,
                &mut uploaded,
            )?);
        }
        let readback = ImageCopy::new(self, job.width, job.height);
        let mut images = Vec::new();
        let mut frame_ms = Vec::new();
        for (k, frame) in job.frames.iter().enumerate() {
            let parity = k % 2;
            let t = Instant::now();
            let ((), err) = self.scoped(|| {
                let mut enc = self
                    .device
                    .create_command_encoder(&wgpu::CommandEncoderDescriptor { label: None });
                for (n, (pass, m)) in job.passes.iter().zip(&made).enumerate() {
                    if let Some(u) = &m.uniform {
                        let mut f = frame.clone();
                        for (i, c) in &pass.channels {
                            if let Some(r) = f.channel_resolution.get_mut(*i as usize) {
                                *r = match c {
                                    ChannelInput::Buffer(_) => {
                                        [job.width as f32, job.height as f32, 1.0]
                                    }
                                    ChannelInput::Texture(t) => t.resolution(),
                                };
                            }
                        }
                        // Each pass has its own buffer: a write is seen by the next submit, so
                        // one encoder per frame keeps every pass's values apart.
                        self.queue
                            .write_buffer(u, 0, &pass.layout.uniform_bytes(&f));
                    }
                    let view = if n == last {
                        &image_view
                    } else {
                        &views[n][parity]
                    };
                    draw_fullscreen(
                        &mut enc,
                        "shadertoy pass",
                        view,
                        &m.pipeline,
                        &m.groups[parity],
                    );
                }
                if job.read.contains(&k) {
                    readback.record(&mut enc, &image);
                }
                self.queue.submit([enc.finish()]);
            });
            if let Some(e) = err {
                return Err(GpuError::Execution(format!("frame {k}: {e}")));
            }
            self.wait()?;
            frame_ms.push(ms_since(t));
            if job.read.contains(&k) {
                images.push(readback.read(self)?);
            }
        }
        if let Some(e) = self.take_stray_errors() {
            return Err(GpuError::Execution(e));
        }
        Ok(MultipassOutput { images, frame_ms })
    }

    /// One pass's pipeline and bind groups. Pass `n`'s writes uniform values per frame; what a
    /// buffer channel binds depends on the frame's parity (see [`MultipassJob`]).
    #[allow(clippy::too_many_arguments)]
    fn make_pass(
        &self,
        n: usize,
        pass: &PassJob,
        format: wgpu::TextureFormat,
        vertex: &wgpu::ShaderModule,
        views: &[[wgpu::TextureView; 2]],
        sampler: &wgpu::Sampler,
        channel_sampler: &wgpu::Sampler,
        uploaded: &mut Vec<(wgpu::Texture, wgpu::TextureView)>,
    ) -> Result<Made, GpuError> {
        let layout = &pass.layout;
        let mut entries = Vec::new();
        if layout.block_size > 0 {
            entries.push(wgpu::BindGroupLayoutEntry {
                binding: UNIFORM_BINDING,
                visibility: wgpu::ShaderStages::FRAGMENT,
                ty: wgpu::BindingType::Buffer {
                    ty: wgpu::BufferBindingType::Uniform,
                    has_dynamic_offset: false,
                    min_binding_size: NonZeroU64::new(layout.block_size as u64),
                },
                count: None,
            });
        }
        // For each channel the module declares: where its view comes from.
        enum From {
            Uploaded(usize),
            Buffer { pass: usize, previous: bool },
        }
        let mut from = Vec::new();
        for &(index, kind) in &layout.channels {
            let input = pass
                .channels
                .iter()
                .find(|(i, _)| *i == index)
                .map(|(_, c)| c)
                .ok_or_else(|| GpuError::Input(format!("no input for iChannel{index}")))?;
            let (dimension, source) = match input {
                ChannelInput::Texture(t) => {
                    if t.kind != kind {
                        return Err(GpuError::Input(format!(
                            "iChannel{index} is sampled as {} but its texture is {}",
                            kind.as_str(),
                            t.kind.as_str()
                        )));
                    }
                    uploaded.push(textures::upload(&self.device, &self.queue, t)?);
                    (view_dimension(kind), From::Uploaded(uploaded.len() - 1))
                }
                ChannelInput::Buffer(b) => {
                    if *b >= views.len() {
                        return Err(GpuError::Input(format!(
                            "iChannel{index} reads pass {b}, which is not a buffer"
                        )));
                    }
                    if kind != ChannelKind::Texture2D {
                        return Err(GpuError::Input(format!(
                            "iChannel{index} reads a buffer but is sampled as {}",
                            kind.as_str()
                        )));
                    }
                    let src = From::Buffer {
                        pass: *b,
                        previous: *b >= n,
                    };
                    (wgpu::TextureViewDimension::D2, src)
                }
            };
            entries.push(wgpu::BindGroupLayoutEntry {
                binding: channel_texture_binding(index),
                visibility: wgpu::ShaderStages::FRAGMENT,
                ty: wgpu::BindingType::Texture {
                    sample_type: wgpu::TextureSampleType::Float { filterable: true },
                    view_dimension: dimension,
                    multisampled: false,
                },
                count: None,
            });
            entries.push(wgpu::BindGroupLayoutEntry {
                binding: channel_sampler_binding(index),
                visibility: wgpu::ShaderStages::FRAGMENT,
                ty: wgpu::BindingType::Sampler(wgpu::SamplerBindingType::Filtering),
                count: None,
            });
            from.push((index, source));
        }
        let (made, err) = self.scoped(|| -> Result<Made, GpuError> {
            let bgl = self
                .device
                .create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
                    label: Some("shadertoy pass inputs"),
                    entries: &entries,
                });
            let uniform = (layout.block_size > 0).then(|| {
                self.device.create_buffer(&wgpu::BufferDescriptor {
                    label: Some("uniforms"),
                    size: layout.block_size as u64,
                    usage: wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
                    mapped_at_creation: false,
                })
            });
            let group = |parity: usize| {
                let mut g = Vec::new();
                if let Some(u) = &uniform {
                    g.push(wgpu::BindGroupEntry {
                        binding: UNIFORM_BINDING,
                        resource: u.as_entire_binding(),
                    });
                }
                for (index, source) in &from {
                    let (view, smp) = match source {
                        From::Uploaded(u) => (&uploaded[*u].1, channel_sampler),
                        // This frame's target when the buffer has run, the other otherwise.
                        From::Buffer { pass, previous } => {
                            let p = if *previous { 1 - parity } else { parity };
                            (&views[*pass][p], sampler)
                        }
                    };
                    g.push(wgpu::BindGroupEntry {
                        binding: channel_texture_binding(*index),
                        resource: wgpu::BindingResource::TextureView(view),
                    });
                    g.push(wgpu::BindGroupEntry {
                        binding: channel_sampler_binding(*index),
                        resource: wgpu::BindingResource::Sampler(smp),
                    });
                }
                self.device.create_bind_group(&wgpu::BindGroupDescriptor {
                    label: Some("shadertoy pass inputs"),
                    layout: &bgl,
                    entries: &g,
                })
            };
            let groups = [group(0), group(1)];
            let (fragment, _) = self.naga_shader("shadertoy pass", &pass.module)?;
            let pipeline_layout = self.pipeline_layout("shadertoy pass", &bgl);
            let pipeline = self.fullscreen_pipeline(
                "shadertoy pass",
                &pipeline_layout,
                vertex,
                &fragment,
                format,
            );
            Ok(Made {
                pipeline,
                uniform,
                groups,
            })
        });
        match err {
            Some(e) => Err(GpuError::Pipeline(e)),
            None => made,
        }
    }
}

fn view_dimension(kind: ChannelKind) -> wgpu::TextureViewDimension {
    match kind {
        ChannelKind::Texture2D => wgpu::TextureViewDimension::D2,
        ChannelKind::Cube => wgpu::TextureViewDimension::Cube,
        ChannelKind::Texture3D => wgpu::TextureViewDimension::D3,
    }
}

/// Shadertoy's default for a buffer input: linear filtering, clamped, no mipmaps.
fn buffer_sampler(device: &wgpu::Device) -> wgpu::Sampler {
    device.create_sampler(&wgpu::SamplerDescriptor {
        label: Some("buffer"),
        address_mode_u: wgpu::AddressMode::ClampToEdge,
        address_mode_v: wgpu::AddressMode::ClampToEdge,
        address_mode_w: wgpu::AddressMode::ClampToEdge,
        mag_filter: wgpu::FilterMode::Linear,
        min_filter: wgpu::FilterMode::Linear,
        mipmap_filter: wgpu::MipmapFilterMode::Nearest,
        ..Default::default()
    })
}
