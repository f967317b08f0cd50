//! The bind group of a job: the harness's uniform block and channels (from `InputLayout`) plus
//! any storage buffers, all in set `BIND_GROUP`.

use super::device::Gpu;
use super::error::GpuError;
use super::job::StorageBuffer;
use super::textures::{self, ChannelTexture};
use crate::glsl::shadertoy::{
    channel_sampler_binding, channel_texture_binding, ChannelKind, FrameInputs, InputLayout,
    UNIFORM_BINDING,
};
use std::num::NonZeroU64;

pub(crate) struct Bindings {
    pub layout: wgpu::BindGroupLayout,
    pub group: wgpu::BindGroup,
    uniform: Option<wgpu::Buffer>,
    pub storage: Vec<wgpu::Buffer>,
    // Kept alive for the bind group.
    _textures: Vec<wgpu::Texture>,
}

impl Bindings {
    /// Writes one frame's uniform values (before the submit that reads them).
    pub fn write_uniforms(&self, gpu: &Gpu, layout: &InputLayout, frame: &FrameInputs) {
        if let Some(buf) = &self.uniform {
            gpu.queue.write_buffer(buf, 0, &layout.uniform_bytes(frame));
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

/// Checks the job's inputs against each other and the device, then creates everything.
pub(crate) fn build(
    gpu: &Gpu,
    layout: &InputLayout,
    channels: &[(u8, ChannelTexture)],
    storage: &[StorageBuffer],
    visibility: wgpu::ShaderStages,
) -> Result<Bindings, GpuError> {
    let limits = gpu.limits();
    let mut used = Vec::new();
    if layout.block_size > 0 {
        used.push(UNIFORM_BINDING);
    }
    let mut textures_for = Vec::new();
    for &(index, kind) in &layout.channels {
        let tex = channels
            .iter()
            .find(|(i, _)| *i == index)
            .map(|(_, t)| t)
            .ok_or_else(|| GpuError::Input(format!("no texture for iChannel{index}")))?;
        if tex.kind != kind {
            return Err(GpuError::Input(format!(
                "iChannel{index} is sampled as {} but its texture is {}",
                kind.as_str(),
                tex.kind.as_str()
            )));
        }
        used.push(channel_texture_binding(index));
        used.push(channel_sampler_binding(index));
        textures_for.push((index, tex));
    }
    for s in storage {
        if used.contains(&s.binding) {
            return Err(GpuError::Input(format!(
                "storage buffer binding {} is already used by the Shadertoy inputs",
                s.binding
            )));
        }
        if s.data.is_empty() || s.data.len() % 4 != 0 {
            return Err(GpuError::Input(format!(
                "storage buffer {} has {} bytes; it needs a nonzero multiple of 4",
                s.binding,
                s.data.len()
            )));
        }
        if s.data.len() as u64 > limits.max_storage_buffer_binding_size {
            return Err(GpuError::Input(format!(
                "storage buffer {} has {} bytes; the device allows {}",
                s.binding,
                s.data.len(),
                limits.max_storage_buffer_binding_size
            )));
        }
        used.push(s.binding);
    }

    let mut entries = Vec::new();
    if layout.block_size > 0 {
        entries.push(wgpu::BindGroupLayoutEntry {
            binding: UNIFORM_BINDING,
            visibility,
            ty: wgpu::BindingType::Buffer {
                ty: wgpu::BufferBindingType::Uniform,
                has_dynamic_offset: false,
                min_binding_size: NonZeroU64::new(layout.block_size as u64),
            },
            count: None,
        });
    }
    for &(index, tex) in &textures_for {
        entries.push(wgpu::BindGroupLayoutEntry {
            binding: channel_texture_binding(index),
            visibility,
            ty: wgpu::BindingType::Texture {
                sample_type: wgpu::TextureSampleType::Float { filterable: true },
                view_dimension: view_dimension(tex.kind),
                multisampled: false,
            },
            count: None,
        });
        entries.push(wgpu::BindGroupLayoutEntry {
            binding: channel_sampler_binding(index),
            visibility,
            ty: wgpu::BindingType::Sampler(wgpu::SamplerBindingType::Filtering),
            count: None,
        });
    }
    for s in storage {
        entries.push(wgpu::BindGroupLayoutEntry {
            binding: s.binding,
            visibility,
            ty: wgpu::BindingType::Buffer {
                ty: wgpu::BufferBindingType::Storage { read_only: false },
                has_dynamic_offset: false,
                min_binding_size: None,
            },
            count: None,
        });
    }

    let (built, err) = gpu.scoped(|| -> Result<_, GpuError> {
        let bgl = gpu
            .device
            .create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
                label: Some("shadertoy inputs"),
                entries: &entries,
            });
        let uniform = (layout.block_size > 0).then(|| {
            gpu.device.create_buffer(&wgpu::BufferDescriptor {
                label: Some("uniforms"),
                size: layout.block_size as u64,
                usage: wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
                mapped_at_creation: false,
            })
        });
        let mut textures = Vec::new();
        let mut views = Vec::new();
        for &(index, tex) in &textures_for {
            let (t, v) = textures::upload(&gpu.device, &gpu.queue, tex)?;
            textures.push(t);
            views.push((index, v));
        }
        let sampler = textures::channel_sampler(&gpu.device);
        let buffers: Vec<wgpu::Buffer> = storage
            .iter()
            .map(|s| {
                let b = gpu.device.create_buffer(&wgpu::BufferDescriptor {
                    label: Some("storage"),
                    size: s.data.len() as u64,
                    usage: wgpu::BufferUsages::STORAGE
                        | wgpu::BufferUsages::COPY_SRC
                        | wgpu::BufferUsages::COPY_DST,
                    mapped_at_creation: false,
                });
                gpu.queue.write_buffer(&b, 0, &s.data);
                b
            })
            .collect();

        let mut group_entries = Vec::new();
        if let Some(u) = &uniform {
            group_entries.push(wgpu::BindGroupEntry {
                binding: UNIFORM_BINDING,
                resource: u.as_entire_binding(),
            });
        }
        for (index, view) in &views {
            group_entries.push(wgpu::BindGroupEntry {
                binding: channel_texture_binding(*index),
                resource: wgpu::BindingResource::TextureView(view),
            });
            group_entries.push(wgpu::BindGroupEntry {
                binding: channel_sampler_binding(*index),
                resource: wgpu::BindingResource::Sampler(&sampler),
            });
        }
        for (s, b) in storage.iter().zip(&buffers) {
            group_entries.push(wgpu::BindGroupEntry {
                binding: s.binding,
                resource: b.as_entire_binding(),
            });
        }
        let group = gpu.device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("shadertoy inputs"),
            layout: &bgl,
            entries: &group_entries,
        });
        Ok(Bindings {
            layout: bgl,
            group,
            uniform,
            storage: buffers,
            _textures: textures,
        })
    });
    let bindings = built?;
    if let Some(e) = err {
        return Err(GpuError::Input(format!("cannot create the bindings: {e}")));
    }
    Ok(bindings)
}

/// Copies buffers back to the CPU (after the work that wrote them has been submitted).
pub(crate) fn read_buffers(gpu: &Gpu, buffers: &[wgpu::Buffer]) -> Result<Vec<Vec<u8>>, GpuError> {
    let (staging, err) = gpu.scoped(|| {
        let mut enc = gpu
            .device
            .create_command_encoder(&wgpu::CommandEncoderDescriptor { label: None });
        let staging: Vec<wgpu::Buffer> = buffers
            .iter()
            .map(|b| {
                let s = gpu.device.create_buffer(&wgpu::BufferDescriptor {
                    label: Some("storage readback"),
                    size: b.size(),
                    usage: wgpu::BufferUsages::MAP_READ | wgpu::BufferUsages::COPY_DST,
                    mapped_at_creation: false,
                });
                enc.copy_buffer_to_buffer(b, 0, &s, 0, b.size());
                s
            })
            .collect();
        gpu.queue.submit([enc.finish()]);
        staging
    });
    if let Some(e) = err {
        return Err(GpuError::Execution(e));
    }
    gpu.wait()?;
    staging.iter().map(|s| map_read(gpu, s, None)).collect()
}

/// Maps a MAP_READ buffer and copies its contents out. With `rows = Some((row_bytes,
/// padded_row_bytes, rows))`, strips wgpu's 256-byte row padding on the way.
pub(crate) fn map_read(
    gpu: &Gpu,
    buffer: &wgpu::Buffer,
    rows: Option<(usize, usize, usize)>,
) -> Result<Vec<u8>, GpuError> {
    let (tx, rx) = std::sync::mpsc::channel();
    buffer.map_async(wgpu::MapMode::Read, .., move |r| {
        let _ = tx.send(r);
    });
    gpu.wait()?;
    rx.recv()
        .map_err(|_| GpuError::Execution("buffer mapping was never answered".to_string()))?
        .map_err(|e| GpuError::Execution(format!("cannot map a readback buffer: {e}")))?;
    let out = {
        let view = buffer
            .get_mapped_range(..)
            .map_err(|e| GpuError::Execution(format!("cannot read a mapped buffer: {e}")))?;
        match rows {
            None => view.to_vec(),
            Some((row, padded, n)) => {
                let mut out = Vec::with_capacity(row * n);
                for r in 0..n {
                    out.extend_from_slice(&view[r * padded..r * padded + row]);
                }
                out
            }
        }
    };
    buffer.unmap();
    Ok(out)
}
