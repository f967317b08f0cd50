//! Shadertoy's inputs: the uniforms and channels a pass can read, how the harness lays them out
//! (std140, set 0) and the deterministic values the GPU runs feed them.
//!
//! The harness (which declares them) and the GPU code (which binds them) both read this module,
//! so the two can never disagree on a binding or an offset; the analysis and the harness's
//! typed walk type the inputs from it ([`input_type`]), so a channel is one thing everywhere.

use std::collections::BTreeSet;
use std::fmt;

use super::ty::{Dim, Scalar, Ty};

/// A Shadertoy uniform.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub enum Uniform {
    Resolution,
    Time,
    TimeDelta,
    FrameRate,
    Frame,
    ChannelTime,
    ChannelResolution,
    Mouse,
    Date,
    SampleRate,
}

/// Names Shadertoy still accepts for a uniform: `iGlobalTime` is the old `iTime`. The harness
/// declares the uniform under its own name and `#define`s the alias a pass reads.
pub const ALIASES: &[(&str, Uniform)] = &[("iGlobalTime", Uniform::Time)];

/// Object macros defined before a pass: `HW_PERFORMANCE`, Shadertoy's, is 1 on desktop (0 on
/// mobile); `GL_ES`, which every GLSL ES compiler (WebGL2's included) defines as 1, so that
/// `#ifdef GL_ES` branches are what Shadertoy compiles. Every command reads a pass that does not
/// define them as Shadertoy's desktop does: the front end parses the branch they select, and
/// the harness `#define`s them for naga.
pub const PREDEFINED_MACROS: &[(&str, i64)] = &[("HW_PERFORMANCE", 1), ("GL_ES", 1)];

/// Functions Shadertoy defines for every pass: `st_assert(cond)` and `st_assert(cond, n)`, its
/// debugging aid, which marks the pixels where `cond` is false. A pass calling one lacks no
/// definition.
pub const FUNCTIONS: &[&str] = &["st_assert"];

/// Whether Shadertoy defines the function `name` for every pass ([`FUNCTIONS`]).
pub fn is_function(name: &str) -> bool {
    FUNCTIONS.contains(&name)
}

/// The names of the four channels.
pub const CHANNELS: [&str; 4] = ["iChannel0", "iChannel1", "iChannel2", "iChannel3"];

/// Shadertoy has four channels, `iChannel0` to `iChannel3`.
pub const CHANNEL_COUNT: u8 = CHANNELS.len() as u8;

/// The channel a name is: `iChannel2` is 2.
pub fn channel_index(name: &str) -> Option<u8> {
    CHANNELS.iter().position(|c| *c == name).map(|i| i as u8)
}

/// The type of a Shadertoy input a pass reads without declaring it: a uniform's from its
/// table, a channel's the combined sampler of its kind, which `kind` says (`None`: a 2D
/// texture, Shadertoy's default, as [`ChannelKind::default`]).
pub fn input_type(name: &str, kind: impl Fn(u8) -> Option<ChannelKind>) -> Option<Ty> {
    if let Some(i) = channel_index(name) {
        return Some(kind(i).unwrap_or_default().ty());
    }
    Uniform::from_name(name).map(Ty::of_uniform)
}

impl Ty {
    /// The type of a Shadertoy uniform, from the one table here.
    pub fn of_uniform(u: Uniform) -> Ty {
        use UniformType as U;
        let float = || Ty::Scalar(Scalar::Float);
        match u.ty() {
            U::Float => float(),
            U::Int => Ty::Scalar(Scalar::Int),
            U::Vec3 => Ty::Vector(Scalar::Float, 3),
            U::Vec4 => Ty::Vector(Scalar::Float, 4),
            U::FloatArray4 => Ty::Array(Box::new(float()), Some(4)),
            U::Vec3Array4 => Ty::Array(Box::new(Ty::Vector(Scalar::Float, 3)), Some(4)),
        }
    }
}

/// GLSL type of a uniform as declared in the harness.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum UniformType {
    Float,
    Int,
    Vec3,
    Vec4,
    FloatArray4,
    Vec3Array4,
}

impl UniformType {
    /// (alignment, size) under std140; arrays have a 16-byte element stride.
    fn std140(self) -> (usize, usize) {
        match self {
            UniformType::Float | UniformType::Int => (4, 4),
            UniformType::Vec3 => (16, 12),
            UniformType::Vec4 => (16, 16),
            UniformType::FloatArray4 | UniformType::Vec3Array4 => (16, 64),
        }
    }
}

impl Uniform {
    pub const ALL: [Uniform; 10] = [
        Uniform::Resolution,
        Uniform::Time,
        Uniform::TimeDelta,
        Uniform::FrameRate,
        Uniform::Frame,
        Uniform::ChannelTime,
        Uniform::ChannelResolution,
        Uniform::Mouse,
        Uniform::Date,
        Uniform::SampleRate,
    ];

    pub fn name(self) -> &'static str {
        match self {
            Uniform::Resolution => "iResolution",
            Uniform::Time => "iTime",
            Uniform::TimeDelta => "iTimeDelta",
            Uniform::FrameRate => "iFrameRate",
            Uniform::Frame => "iFrame",
            Uniform::ChannelTime => "iChannelTime",
            Uniform::ChannelResolution => "iChannelResolution",
            Uniform::Mouse => "iMouse",
            Uniform::Date => "iDate",
            Uniform::SampleRate => "iSampleRate",
        }
    }

    /// The uniform a name reads: its own name or a deprecated alias ([`ALIASES`]).
    pub fn from_name(name: &str) -> Option<Uniform> {
        Uniform::ALL
            .into_iter()
            .find(|u| u.name() == name)
            .or_else(|| ALIASES.iter().find(|(a, _)| *a == name).map(|&(_, u)| u))
    }

    /// Never negative, so `min(u, 0)` is 0 on every frame: the anti-inlining `ZERO` idiom.
    pub fn is_non_negative(self) -> bool {
        matches!(
            self,
            Uniform::Frame | Uniform::Time | Uniform::TimeDelta | Uniform::FrameRate
        )
    }

    pub fn ty(self) -> UniformType {
        match self {
            Uniform::Resolution => UniformType::Vec3,
            Uniform::Time | Uniform::TimeDelta | Uniform::FrameRate | Uniform::SampleRate => {
                UniformType::Float
            }
            Uniform::Frame => UniformType::Int,
            Uniform::ChannelTime => UniformType::FloatArray4,
            Uniform::ChannelResolution => UniformType::Vec3Array4,
            Uniform::Mouse | Uniform::Date => UniformType::Vec4,
        }
    }

    /// The member declaration inside the harness's uniform block.
    pub fn glsl_member(self) -> String {
        let (ty, suffix) = match self.ty() {
            UniformType::Float => ("float", ""),
            UniformType::Int => ("int", ""),
            UniformType::Vec3 => ("vec3", ""),
            UniformType::Vec4 => ("vec4", ""),
            UniformType::FloatArray4 => ("float", "[4]"),
            UniformType::Vec3Array4 => ("vec3", "[4]"),
        };
        format!("{ty} {}{suffix};", self.name())
    }
}

impl fmt::Display for Uniform {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

/// How a channel is sampled. A pass that says nothing else reads a 2D texture, Shadertoy's
/// most common input.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash, Default)]
pub enum ChannelKind {
    #[default]
    Texture2D,
    Cube,
    Texture3D,
}

impl ChannelKind {
    pub fn parse(s: &str) -> Option<ChannelKind> {
        match s {
            "2d" => Some(ChannelKind::Texture2D),
            "cube" => Some(ChannelKind::Cube),
            "3d" => Some(ChannelKind::Texture3D),
            _ => None,
        }
    }

    pub fn as_str(self) -> &'static str {
        match self {
            ChannelKind::Texture2D => "2d",
            ChannelKind::Cube => "cube",
            ChannelKind::Texture3D => "3d",
        }
    }

    /// The dimensionality of its textures.
    pub fn dim(self) -> Dim {
        match self {
            ChannelKind::Texture2D => Dim::D2,
            ChannelKind::Cube => Dim::Cube,
            ChannelKind::Texture3D => Dim::D3,
        }
    }

    /// The kind whose textures have this dimensionality.
    pub fn of_dim(d: Dim) -> Option<ChannelKind> {
        match d {
            Dim::D2 => Some(ChannelKind::Texture2D),
            Dim::Cube => Some(ChannelKind::Cube),
            Dim::D3 => Some(ChannelKind::Texture3D),
            Dim::Other => None,
        }
    }

    /// What `iChannelN` is in a pass: the combined sampler of this kind.
    pub fn ty(self) -> Ty {
        Ty::Sampler(self.dim())
    }

    /// GLSL texture type (separate from its sampler, as naga requires).
    pub fn glsl_texture_type(self) -> &'static str {
        match self {
            ChannelKind::Texture2D => "texture2D",
            ChannelKind::Cube => "textureCube",
            ChannelKind::Texture3D => "texture3D",
        }
    }

    /// GLSL combined sampler constructor matching the texture type.
    pub fn glsl_sampler_type(self) -> &'static str {
        match self {
            ChannelKind::Texture2D => "sampler2D",
            ChannelKind::Cube => "samplerCube",
            ChannelKind::Texture3D => "sampler3D",
        }
    }
}

/// Descriptor set of every harness binding.
pub const BIND_GROUP: u32 = 0;
/// Binding of the uniform block.
pub const UNIFORM_BINDING: u32 = 0;

/// Binding of channel `index`'s texture.
pub fn channel_texture_binding(index: u8) -> u32 {
    1 + 2 * index as u32
}

/// Binding of channel `index`'s sampler.
pub fn channel_sampler_binding(index: u8) -> u32 {
    2 + 2 * index as u32
}

/// The inputs one pass reads: the layout the harness declares and the GPU code binds.
#[derive(Debug, Clone, PartialEq, Eq, Default)]
pub struct InputLayout {
    /// Uniforms in block order, each with its std140 byte offset.
    pub uniforms: Vec<(Uniform, usize)>,
    /// Size of the uniform block in bytes (a multiple of 16; 0 when there are no uniforms).
    pub block_size: usize,
    /// Channels read, by index, with how each is sampled.
    pub channels: Vec<(u8, ChannelKind)>,
}

impl InputLayout {
    /// Lays out the given uniforms std140 (widest first, so little is lost to padding).
    pub fn new(uniforms: &BTreeSet<Uniform>, channels: Vec<(u8, ChannelKind)>) -> InputLayout {
        let mut order: Vec<Uniform> = uniforms.iter().copied().collect();
        order.sort_by_key(|u| std::cmp::Reverse(u.ty().std140().0));
        let mut offset = 0usize;
        let mut placed = Vec::with_capacity(order.len());
        for u in order {
            let (align, size) = u.ty().std140();
            offset = offset.next_multiple_of(align);
            placed.push((u, offset));
            offset += size;
        }
        let mut channels = channels;
        channels.sort();
        channels.dedup_by_key(|c| c.0);
        InputLayout {
            uniforms: placed,
            block_size: offset.next_multiple_of(16),
            channels,
        }
    }

    pub fn uses(&self, u: Uniform) -> bool {
        self.uniforms.iter().any(|(v, _)| *v == u)
    }

    pub fn channel(&self, index: u8) -> Option<ChannelKind> {
        self.channels
            .iter()
            .find(|(i, _)| *i == index)
            .map(|(_, k)| *k)
    }

    /// The std140 bytes of the uniform block for one frame's values.
    pub fn uniform_bytes(&self, v: &FrameInputs) -> Vec<u8> {
        let mut out = vec![0u8; self.block_size];
        fn put(out: &mut [u8], at: usize, x: &[f32]) {
            for (i, f) in x.iter().enumerate() {
                out[at + 4 * i..at + 4 * i + 4].copy_from_slice(&f.to_le_bytes());
            }
        }
        for &(u, at) in &self.uniforms {
            match u {
                Uniform::Resolution => put(&mut out, at, &v.resolution),
                Uniform::Time => put(&mut out, at, &[v.time]),
                Uniform::TimeDelta => put(&mut out, at, &[v.time_delta]),
                Uniform::FrameRate => put(&mut out, at, &[v.frame_rate]),
                Uniform::SampleRate => put(&mut out, at, &[v.sample_rate]),
                Uniform::Mouse => put(&mut out, at, &v.mouse),
                Uniform::Date => put(&mut out, at, &v.date),
                Uniform::Frame => out[at..at + 4].copy_from_slice(&v.frame.to_le_bytes()),
                Uniform::ChannelTime => {
                    for (i, t) in v.channel_time.iter().enumerate() {
                        put(&mut out, at + 16 * i, &[*t]);
                    }
                }
                Uniform::ChannelResolution => {
                    for (i, r) in v.channel_resolution.iter().enumerate() {
                        put(&mut out, at + 16 * i, r);
                    }
                }
            }
        }
        out
    }
}

/// One frame's uniform values.
#[derive(Debug, Clone, PartialEq)]
pub struct FrameInputs {
    pub resolution: [f32; 3],
    pub time: f32,
    pub time_delta: f32,
    pub frame_rate: f32,
    pub frame: i32,
    pub channel_time: [f32; 4],
    pub channel_resolution: [[f32; 3]; 4],
    pub mouse: [f32; 4],
    pub date: [f32; 4],
    pub sample_rate: f32,
}

impl FrameInputs {
    /// The value of `u` this frame, its components in order (an array's elements one after
    /// another; `iFrame` as the integer it is): what a loose `uniform` is set to (WebGL2).
    pub fn value(&self, u: Uniform) -> Vec<f64> {
        let f = |x: &[f32]| x.iter().map(|&v| f64::from(v)).collect::<Vec<f64>>();
        match u {
            Uniform::Resolution => f(&self.resolution),
            Uniform::Time => f(&[self.time]),
            Uniform::TimeDelta => f(&[self.time_delta]),
            Uniform::FrameRate => f(&[self.frame_rate]),
            Uniform::SampleRate => f(&[self.sample_rate]),
            Uniform::Mouse => f(&self.mouse),
            Uniform::Date => f(&self.date),
            Uniform::Frame => vec![f64::from(self.frame)],
            Uniform::ChannelTime => f(&self.channel_time),
            Uniform::ChannelResolution => f(&self.channel_resolution.concat()),
        }
    }

    /// Deterministic inputs for a frame: 60 fps timing, the mouse fixed at the centre (not
    /// pressed), a fixed date (2024-01-01 12:00:00).
    pub fn at(time: f32, frame: i32, width: u32, height: u32) -> FrameInputs {
        FrameInputs {
            resolution: [width as f32, height as f32, 1.0],
            time,
            time_delta: 1.0 / 60.0,
            frame_rate: 60.0,
            frame,
            channel_time: [time; 4],
            channel_resolution: [[256.0, 256.0, 1.0]; 4],
            mouse: [width as f32 * 0.5, height as f32 * 0.5, 0.0, 0.0],
            date: [2024.0, 0.0, 1.0, 43200.0],
            sample_rate: 44100.0,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn std140_layout_packs_float_after_vec3() {
        let used: BTreeSet<Uniform> = [Uniform::Time, Uniform::Resolution, Uniform::Mouse]
            .into_iter()
            .collect();
        let l = InputLayout::new(&used, vec![]);
        assert_eq!(
            l.uniforms,
            vec![
                (Uniform::Resolution, 0),
                (Uniform::Mouse, 16),
                (Uniform::Time, 32)
            ]
        );
        assert_eq!(l.block_size, 48);
        let bytes = l.uniform_bytes(&FrameInputs::at(1.5, 3, 320, 180));
        assert_eq!(&bytes[32..36], &1.5f32.to_le_bytes());
        assert_eq!(&bytes[0..4], &320f32.to_le_bytes());
    }

    #[test]
    fn arrays_use_sixteen_byte_stride() {
        let used: BTreeSet<Uniform> = [Uniform::ChannelTime, Uniform::Frame].into_iter().collect();
        let l = InputLayout::new(&used, vec![]);
        assert_eq!(
            l.uniforms,
            vec![(Uniform::ChannelTime, 0), (Uniform::Frame, 64)]
        );
        let bytes = l.uniform_bytes(&FrameInputs::at(2.0, 7, 4, 4));
        assert_eq!(&bytes[16..20], &2.0f32.to_le_bytes());
        assert_eq!(&bytes[64..68], &7i32.to_le_bytes());
    }

    #[test]
    fn channels_are_named_and_typed_alike() {
        assert_eq!(channel_index("iChannel3"), Some(3));
        for not in ["iChannel4", "iChannel", "iChannel01", "xiChannel0"] {
            assert_eq!(channel_index(not), None, "{not}");
        }
        assert_eq!(
            input_type("iChannel1", |_| None),
            Some(Ty::Sampler(Dim::D2))
        );
        assert_eq!(
            input_type("iChannel1", |i| (i == 1).then_some(ChannelKind::Cube)),
            Some(Ty::Sampler(Dim::Cube))
        );
        assert_eq!(
            input_type("iGlobalTime", |_| None),
            Some(Ty::Scalar(Scalar::Float))
        );
        assert_eq!(input_type("time", |_| None), None);
    }

    #[test]
    fn bindings_do_not_collide() {
        let mut all = vec![UNIFORM_BINDING];
        for i in 0..4 {
            all.push(channel_texture_binding(i));
            all.push(channel_sampler_binding(i));
        }
        let n = all.len();
        all.sort();
        all.dedup();
        assert_eq!(all.len(), n);
    }
}
