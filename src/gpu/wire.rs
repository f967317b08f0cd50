//! The worker protocol: a JSON header followed by raw byte blobs (shader, texels, buffers,
//! images), so megabytes of pixels do not go through JSON.
//!
//! Layout: the magic, then the header as u64-LE length + JSON bytes, then u32-LE blob count and
//! each blob as u64-LE length + bytes. Floats of the frame inputs travel as their bit patterns,
//! so the child sees exactly the values the parent had.

use super::device::{AdapterSummary, GpuOptions};
use super::error::GpuError;
use super::job::{ComputeTimings, Dispatch, ImageReadback, RenderTimings};
use super::loops::LoopSummary;
use super::textures::ChannelTexture;
use crate::glsl::shadertoy::{ChannelKind, FrameInputs, InputLayout, Uniform};
use serde::{de::DeserializeOwned, Deserialize, Serialize};
use std::io::Write;

const MAGIC: &[u8; 8] = b"SDFNGPU1";

pub(crate) fn write_message(
    w: &mut dyn Write,
    header: &impl Serialize,
    blobs: &[&[u8]],
) -> std::io::Result<()> {
    let json = serde_json::to_vec(header).map_err(std::io::Error::other)?;
    w.write_all(MAGIC)?;
    w.write_all(&(json.len() as u64).to_le_bytes())?;
    w.write_all(&json)?;
    w.write_all(&(blobs.len() as u32).to_le_bytes())?;
    for b in blobs {
        w.write_all(&(b.len() as u64).to_le_bytes())?;
        w.write_all(b)?;
    }
    w.flush()
}

pub(crate) fn read_message<T: DeserializeOwned>(bytes: &[u8]) -> Result<(T, Vec<Vec<u8>>), String> {
    let mut rest = bytes
        .strip_prefix(MAGIC.as_slice())
        .ok_or("not a worker message")?;
    let mut take = |n: usize| -> Result<&[u8], String> {
        if rest.len() < n {
            return Err("truncated worker message".to_string());
        }
        let (head, tail) = rest.split_at(n);
        rest = tail;
        Ok(head)
    };
    let len = u64::from_le_bytes(take(8)?.try_into().map_err(|_| "bad length")?);
    let header: T = serde_json::from_slice(take(len as usize)?)
        .map_err(|e| format!("bad worker message header: {e}"))?;
    let count = u32::from_le_bytes(take(4)?.try_into().map_err(|_| "bad count")?);
    let mut blobs = Vec::with_capacity(count.min(1024) as usize);
    for _ in 0..count {
        let len = u64::from_le_bytes(take(8)?.try_into().map_err(|_| "bad length")?);
        blobs.push(take(len as usize)?.to_vec());
    }
    Ok((header, blobs))
}

/// How the module is sent. WGSL comes first: naga writes it straight from the IR and reads it
/// back nearly 1:1; SPIR-V goes through naga's SPIR-V reader, which restructures control flow.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
pub enum WireFormat {
    /// WGSL, or SPIR-V when naga's WGSL writer cannot express the module.
    #[default]
    Auto,
    Wgsl,
    SpirV,
}

#[derive(Debug, Serialize, Deserialize)]
pub(crate) struct Request {
    pub options: GpuOptions,
    /// Blob 0 holds the module in this format; `Auto` is never sent.
    pub shader: WireFormat,
    pub job: JobHeader,
}

/// Blobs after the shader: each texture's levels in order, then each storage buffer's data.
#[derive(Debug, Serialize, Deserialize)]
pub(crate) enum JobHeader {
    Render {
        layout: LayoutWire,
        width: u32,
        height: u32,
        frames: Vec<FrameWire>,
        channels: Vec<TextureWire>,
        storage: Vec<u32>,
        storage_per_frame: bool,
        readback: ImageReadback,
        count_loops: bool,
    },
    Compute {
        layout: LayoutWire,
        frames: Vec<FrameWire>,
        channels: Vec<TextureWire>,
        storage: Vec<u32>,
        dispatch: Dispatch,
        count_loops: bool,
    },
}

/// Blobs: images (for a render) then storage buffers, then (for a render that counted its
/// loops) one loop record per frame.
#[derive(Debug, Serialize, Deserialize)]
pub(crate) enum Response {
    Render {
        adapter: AdapterSummary,
        timings: RenderTimings,
        images: Vec<(u32, u32)>,
        /// Frames with a loop record, or why the counting build failed; `None`: not asked.
        loops: Option<Result<usize, String>>,
    },
    Compute {
        adapter: AdapterSummary,
        timings: ComputeTimings,
        workgroups: [u32; 3],
        loops: Option<Result<LoopSummary, String>>,
    },
    Failed(GpuError),
}

#[derive(Debug, Serialize, Deserialize)]
pub(crate) struct LayoutWire {
    uniforms: Vec<(String, usize)>,
    block_size: usize,
    channels: Vec<(u8, String)>,
}

impl LayoutWire {
    pub fn from_layout(l: &InputLayout) -> LayoutWire {
        LayoutWire {
            uniforms: l
                .uniforms
                .iter()
                .map(|(u, at)| (u.name().to_string(), *at))
                .collect(),
            block_size: l.block_size,
            channels: l
                .channels
                .iter()
                .map(|(i, k)| (*i, k.as_str().to_string()))
                .collect(),
        }
    }

    pub fn to_layout(&self) -> Result<InputLayout, String> {
        let uniforms = self
            .uniforms
            .iter()
            .map(|(n, at)| {
                Uniform::from_name(n)
                    .map(|u| (u, *at))
                    .ok_or(format!("unknown uniform {n}"))
            })
            .collect::<Result<_, _>>()?;
        let channels = self
            .channels
            .iter()
            .map(|(i, k)| kind(k).map(|k| (*i, k)))
            .collect::<Result<_, _>>()?;
        Ok(InputLayout {
            uniforms,
            block_size: self.block_size,
            channels,
        })
    }
}

fn kind(s: &str) -> Result<ChannelKind, String> {
    ChannelKind::parse(s).ok_or(format!("unknown channel kind {s}"))
}

#[derive(Debug, Serialize, Deserialize)]
pub(crate) struct TextureWire {
    index: u8,
    kind: String,
    width: u32,
    height: u32,
    layers: u32,
    levels: usize,
}

impl TextureWire {
    pub fn new(index: u8, t: &ChannelTexture) -> TextureWire {
        TextureWire {
            index,
            kind: t.kind.as_str().to_string(),
            width: t.width,
            height: t.height,
            layers: t.layers,
            levels: t.levels.len(),
        }
    }

    /// Rebuilds the texture from the next `levels` blobs.
    pub fn take(
        &self,
        blobs: &mut impl Iterator<Item = Vec<u8>>,
    ) -> Result<(u8, ChannelTexture), String> {
        let levels = (0..self.levels)
            .map(|_| blobs.next().ok_or("missing texture data"))
            .collect::<Result<_, _>>()?;
        let t = ChannelTexture {
            kind: kind(&self.kind)?,
            width: self.width,
            height: self.height,
            layers: self.layers,
            levels,
        };
        Ok((self.index, t))
    }
}

#[derive(Debug, Serialize, Deserialize)]
pub(crate) struct FrameWire {
    resolution: [u32; 3],
    time: u32,
    time_delta: u32,
    frame_rate: u32,
    frame: i32,
    channel_time: [u32; 4],
    channel_resolution: [[u32; 3]; 4],
    mouse: [u32; 4],
    date: [u32; 4],
    sample_rate: u32,
}

impl From<&FrameInputs> for FrameWire {
    fn from(f: &FrameInputs) -> FrameWire {
        FrameWire {
            resolution: f.resolution.map(f32::to_bits),
            time: f.time.to_bits(),
            time_delta: f.time_delta.to_bits(),
            frame_rate: f.frame_rate.to_bits(),
            frame: f.frame,
            channel_time: f.channel_time.map(f32::to_bits),
            channel_resolution: f.channel_resolution.map(|r| r.map(f32::to_bits)),
            mouse: f.mouse.map(f32::to_bits),
            date: f.date.map(f32::to_bits),
            sample_rate: f.sample_rate.to_bits(),
        }
    }
}

impl From<&FrameWire> for FrameInputs {
    fn from(f: &FrameWire) -> FrameInputs {
        FrameInputs {
            resolution: f.resolution.map(f32::from_bits),
            time: f32::from_bits(f.time),
            time_delta: f32::from_bits(f.time_delta),
            frame_rate: f32::from_bits(f.frame_rate),
            frame: f.frame,
            channel_time: f.channel_time.map(f32::from_bits),
            channel_resolution: f.channel_resolution.map(|r| r.map(f32::from_bits)),
            mouse: f.mouse.map(f32::from_bits),
            date: f.date.map(f32::from_bits),
            sample_rate: f32::from_bits(f.sample_rate),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn messages_round_trip_with_blobs() {
        let mut buf = Vec::new();
        write_message(&mut buf, &("hello", 3u32), &[b"abc", b"", &[0u8; 300]]).unwrap();
        let ((s, n), blobs): ((String, u32), _) = read_message(&buf).unwrap();
        assert_eq!((s.as_str(), n), ("hello", 3));
        assert_eq!(blobs, vec![b"abc".to_vec(), vec![], vec![0u8; 300]]);
        assert!(read_message::<(String, u32)>(&buf[..buf.len() - 1]).is_err());
        assert!(read_message::<(String, u32)>(b"garbage").is_err());
    }

    #[test]
    fn frame_inputs_survive_bit_exactly() {
        let mut f = FrameInputs::at(1.0 / 3.0, 7, 320, 180);
        f.mouse[3] = -0.0;
        let back = FrameInputs::from(&FrameWire::from(&f));
        assert_eq!(back, f);
        assert!(back.mouse[3].is_sign_negative());
    }

    #[test]
    fn layouts_survive() {
        let used = [Uniform::Time, Uniform::Mouse].into_iter().collect();
        let l = InputLayout::new(&used, vec![(2, ChannelKind::Cube)]);
        assert_eq!(LayoutWire::from_layout(&l).to_layout().unwrap(), l);
    }
}
