//! Channel inputs: deterministic procedural textures (so no asset files are needed and every
//! machine renders the same picture) and PNG files given with `--channel N=path.png`.
//!
//! The generators use only integer hashing, `+ - * /` and `sqrt`, which are exact in IEEE
//! arithmetic, never `sin`/`pow` whose last bits vary between math libraries.

use super::error::GpuError;
use crate::glsl::shadertoy::{ChannelKind, InputLayout};
use crate::image::RgbaImage;
use std::path::{Path, PathBuf};

/// Texel data for one channel: RGBA8, level 0 first. Each level holds its layers (cube faces in
/// Vulkan order +X, -X, +Y, -Y, +Z, -Z) or depth slices one after another, rows in upload order.
#[derive(Clone, PartialEq, Eq)]
pub struct ChannelTexture {
    pub kind: ChannelKind,
    pub width: u32,
    pub height: u32,
    /// 1 for 2D, 6 for a cube map, the depth for 3D.
    pub layers: u32,
    pub levels: Vec<Vec<u8>>,
}

impl std::fmt::Debug for ChannelTexture {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "ChannelTexture({} {}x{}x{}, {} levels)",
            self.kind.as_str(),
            self.width,
            self.height,
            self.layers,
            self.levels.len()
        )
    }
}

impl ChannelTexture {
    /// The procedural default for a kind of channel.
    pub fn procedural(kind: ChannelKind) -> ChannelTexture {
        match kind {
            ChannelKind::Texture2D => ChannelTexture::noise_2d(),
            ChannelKind::Cube => ChannelTexture::sky_cube(),
            ChannelKind::Texture3D => ChannelTexture::noise_3d(),
        }
    }

    /// 256x256, mipmapped: colourful value noise with a grid of dots and thin lines, so that any
    /// change in texture coordinates shows up.
    pub fn noise_2d() -> ChannelTexture {
        let n = 256u32;
        let mut px = Vec::with_capacity((n * n * 4) as usize);
        for y in 0..n {
            for x in 0..n {
                let (u, v) = (x as f32 + 0.5, y as f32 + 0.5);
                let r = fbm2(u, v, n, 11);
                let g = fbm2(u, v, n, 23);
                let b = fbm2(u, v, n, 37);
                let mut c = [0.15 + 0.8 * r, 0.1 + 0.7 * g * r, 0.2 + 0.75 * b];
                // A dot every 32 texels, its colour cycling with the cell.
                let (cx, cy) = (x % 32, y % 32);
                let (dx, dy) = (cx as f32 - 15.5, cy as f32 - 15.5);
                if dx * dx + dy * dy < 36.0 {
                    let cell = (x / 32 + 8 * (y / 32)) as usize;
                    c = PALETTE[cell % PALETTE.len()];
                }
                if x % 64 == 0 || y % 64 == 0 {
                    c = [c[0] * 0.3, c[1] * 0.3, c[2] * 0.3];
                }
                px.extend_from_slice(&rgba(c));
            }
        }
        ChannelTexture::mipmapped(ChannelKind::Texture2D, n, n, 1, px)
    }

    /// 128x128 per face, mipmapped: a sky gradient over a darker ground, tinted by azimuth, with
    /// a sun and cloud noise. Colours are a function of direction, so faces meet seamlessly, and
    /// every face looks different.
    pub fn sky_cube() -> ChannelTexture {
        let n = 128u32;
        let mut px = Vec::with_capacity((n * n * 4 * 6) as usize);
        for face in 0..6 {
            for j in 0..n {
                for i in 0..n {
                    let sc = 2.0 * (i as f32 + 0.5) / n as f32 - 1.0;
                    let tc = 2.0 * (j as f32 + 0.5) / n as f32 - 1.0;
                    px.extend_from_slice(&rgba(sky(cube_direction(face, sc, tc))));
                }
            }
        }
        ChannelTexture::mipmapped(ChannelKind::Cube, n, n, 6, px)
    }

    /// 32x32x32, one level: independent tiling value noise in each channel.
    pub fn noise_3d() -> ChannelTexture {
        let n = 32u32;
        let mut px = Vec::with_capacity((n * n * n * 4) as usize);
        for z in 0..n {
            for y in 0..n {
                for x in 0..n {
                    let p = [x as f32 + 0.5, y as f32 + 0.5, z as f32 + 0.5];
                    let c = [
                        fbm3(p, n, 101),
                        fbm3(p, n, 202),
                        fbm3(p, n, 303),
                        fbm3(p, n, 404),
                    ];
                    px.extend_from_slice(&c.map(unorm8));
                }
            }
        }
        ChannelTexture {
            kind: ChannelKind::Texture3D,
            width: n,
            height: n,
            layers: n,
            levels: vec![px],
        }
    }

    /// A 2D channel from an image whose row 0 is the top. Like Shadertoy's default "vflip", the
    /// bottom row becomes texture row 0, so `texture(iChannel0, fragCoord / iResolution.xy)`
    /// shows the picture upright.
    pub fn from_image(image: &RgbaImage) -> ChannelTexture {
        let flipped = image.flipped_vertically();
        ChannelTexture::mipmapped(
            ChannelKind::Texture2D,
            image.width,
            image.height,
            1,
            flipped.pixels,
        )
    }

    pub fn load_png(path: &Path) -> Result<ChannelTexture, GpuError> {
        let image = RgbaImage::read_png(path).map_err(|e| GpuError::Texture {
            path: path.display().to_string(),
            reason: match e {
                crate::image::ImageError::Io { source, .. } => source.to_string(),
                crate::image::ImageError::Decode { reason, .. } => reason,
                other => other.to_string(),
            },
        })?;
        if image.width == 0 || image.height == 0 {
            return Err(GpuError::Texture {
                path: path.display().to_string(),
                reason: "the image is empty".to_string(),
            });
        }
        Ok(ChannelTexture::from_image(&image))
    }

    /// The `iChannelResolution` entry for this channel.
    pub fn resolution(&self) -> [f32; 3] {
        let depth = match self.kind {
            ChannelKind::Texture3D => self.layers as f32,
            _ => 1.0,
        };
        [self.width as f32, self.height as f32, depth]
    }

    /// Size of level `level` (width, height).
    pub fn level_size(&self, level: usize) -> (u32, u32) {
        ((self.width >> level).max(1), (self.height >> level).max(1))
    }

    /// Builds the mip chain by averaging 2x2 blocks (integer, rounded), layer by layer.
    fn mipmapped(kind: ChannelKind, width: u32, height: u32, layers: u32, base: Vec<u8>) -> Self {
        let mut levels = vec![base];
        let (mut w, mut h) = (width as usize, height as usize);
        while w > 1 || h > 1 {
            let (nw, nh) = ((w / 2).max(1), (h / 2).max(1));
            let prev = &levels[levels.len() - 1];
            let mut next = Vec::with_capacity(nw * nh * 4 * layers as usize);
            for layer in 0..layers as usize {
                let src = &prev[layer * w * h * 4..(layer + 1) * w * h * 4];
                for y in 0..nh {
                    for x in 0..nw {
                        for c in 0..4 {
                            let (x0, y0) = (2 * x, 2 * y);
                            let (x1, y1) = ((x0 + 1).min(w - 1), (y0 + 1).min(h - 1));
                            let at = |xx: usize, yy: usize| src[(yy * w + xx) * 4 + c] as u32;
                            let sum = at(x0, y0) + at(x1, y0) + at(x0, y1) + at(x1, y1);
                            next.push(((sum + 2) / 4) as u8);
                        }
                    }
                }
            }
            levels.push(next);
            (w, h) = (nw, nh);
        }
        ChannelTexture {
            kind,
            width,
            height,
            layers,
            levels,
        }
    }

    /// Checks that sizes and byte counts agree, so uploads cannot fail half-way.
    pub(crate) fn check(&self) -> Result<(), String> {
        if self.width == 0 || self.height == 0 || self.layers == 0 || self.levels.is_empty() {
            return Err(format!("{self:?} is empty"));
        }
        match self.kind {
            ChannelKind::Texture2D if self.layers != 1 => {
                return Err(format!("{self:?}: a 2D texture has 1 layer"))
            }
            ChannelKind::Cube if self.layers != 6 || self.width != self.height => {
                return Err(format!("{self:?}: a cube map has 6 square faces"))
            }
            _ => {}
        }
        for (l, data) in self.levels.iter().enumerate() {
            let (w, h) = self.level_size(l);
            let layers = match self.kind {
                ChannelKind::Texture3D => (self.layers >> l).max(1),
                _ => self.layers,
            };
            let want = w as usize * h as usize * layers as usize * 4;
            if data.len() != want {
                return Err(format!(
                    "{self:?}: level {l} has {} bytes, expected {want}",
                    data.len()
                ));
            }
        }
        Ok(())
    }
}

/// Parses a `--channel N=path.png` argument.
pub fn parse_channel_arg(arg: &str) -> Result<(u8, PathBuf), GpuError> {
    let bad = |why: &str| {
        GpuError::Input(format!(
            "--channel {arg}: {why} (expected N=path.png, N in 0..=3)"
        ))
    };
    let (n, path) = arg.split_once('=').ok_or_else(|| bad("missing '='"))?;
    let n: u8 = n.trim().parse().map_err(|_| bad("bad channel number"))?;
    if n > 3 {
        return Err(bad("channel number out of range"));
    }
    if path.is_empty() {
        return Err(bad("missing path"));
    }
    Ok((n, PathBuf::from(path)))
}

/// The textures for every channel a layout reads: the PNG given for it, or the procedural
/// default for its kind. Files for channels the shader does not read are ignored.
pub fn channel_textures(
    layout: &InputLayout,
    files: &[(u8, PathBuf)],
) -> Result<Vec<(u8, ChannelTexture)>, GpuError> {
    let mut out = Vec::new();
    for &(index, kind) in &layout.channels {
        let tex = match files.iter().rev().find(|(i, _)| *i == index) {
            Some((_, path)) if kind == ChannelKind::Texture2D => ChannelTexture::load_png(path)?,
            Some((_, path)) => {
                return Err(GpuError::Texture {
                    path: path.display().to_string(),
                    reason: format!(
                        "iChannel{index} is sampled as {}; only 2d channels can be loaded from PNG",
                        kind.as_str()
                    ),
                })
            }
            None => ChannelTexture::procedural(kind),
        };
        out.push((index, tex));
    }
    Ok(out)
}

/// Sets each frame's `iChannelResolution` from the textures actually bound (`FrameInputs::at`
/// assumes 256x256 everywhere; the procedural cube map is 128 and the 3D texture 32).
pub fn set_channel_resolutions(
    frames: &mut [crate::glsl::shadertoy::FrameInputs],
    channels: &[(u8, ChannelTexture)],
) {
    for f in frames {
        for (i, t) in channels {
            if let Some(r) = f.channel_resolution.get_mut(*i as usize) {
                *r = t.resolution();
            }
        }
    }
}

/// Uploads a channel texture with all its levels and returns the view the shader binds.
pub(crate) fn upload(
    device: &wgpu::Device,
    queue: &wgpu::Queue,
    tex: &ChannelTexture,
) -> Result<(wgpu::Texture, wgpu::TextureView), GpuError> {
    tex.check().map_err(GpuError::Input)?;
    let (dimension, view_dimension) = match tex.kind {
        ChannelKind::Texture2D => (wgpu::TextureDimension::D2, wgpu::TextureViewDimension::D2),
        ChannelKind::Cube => (wgpu::TextureDimension::D2, wgpu::TextureViewDimension::Cube),
        ChannelKind::Texture3D => (wgpu::TextureDimension::D3, wgpu::TextureViewDimension::D3),
    };
    let texture = device.create_texture(&wgpu::TextureDescriptor {
        label: Some("channel"),
        size: wgpu::Extent3d {
            width: tex.width,
            height: tex.height,
            depth_or_array_layers: tex.layers,
        },
        mip_level_count: tex.levels.len() as u32,
        sample_count: 1,
        dimension,
        format: wgpu::TextureFormat::Rgba8Unorm,
        usage: wgpu::TextureUsages::TEXTURE_BINDING | wgpu::TextureUsages::COPY_DST,
        view_formats: &[],
    });
    for (level, data) in tex.levels.iter().enumerate() {
        let (w, h) = tex.level_size(level);
        let layers = match tex.kind {
            ChannelKind::Texture3D => (tex.layers >> level).max(1),
            _ => tex.layers,
        };
        queue.write_texture(
            wgpu::TexelCopyTextureInfo {
                texture: &texture,
                mip_level: level as u32,
                origin: wgpu::Origin3d::ZERO,
                aspect: wgpu::TextureAspect::All,
            },
            data,
            wgpu::TexelCopyBufferLayout {
                offset: 0,
                bytes_per_row: Some(w * 4),
                rows_per_image: Some(h),
            },
            wgpu::Extent3d {
                width: w,
                height: h,
                depth_or_array_layers: layers,
            },
        );
    }
    let view = texture.create_view(&wgpu::TextureViewDescriptor {
        label: Some("channel view"),
        dimension: Some(view_dimension),
        ..Default::default()
    });
    Ok((texture, view))
}

/// Linear filtering with repeat addressing, trilinear across the generated mips (Shadertoy's
/// "mipmap" filter, its default for textures).
pub(crate) fn channel_sampler(device: &wgpu::Device) -> wgpu::Sampler {
    device.create_sampler(&wgpu::SamplerDescriptor {
        label: Some("channel sampler"),
        address_mode_u: wgpu::AddressMode::Repeat,
        address_mode_v: wgpu::AddressMode::Repeat,
        address_mode_w: wgpu::AddressMode::Repeat,
        mag_filter: wgpu::FilterMode::Linear,
        min_filter: wgpu::FilterMode::Linear,
        mipmap_filter: wgpu::MipmapFilterMode::Linear,
        ..Default::default()
    })
}

const PALETTE: [[f32; 3]; 7] = [
    [0.95, 0.2, 0.15],
    [0.2, 0.85, 0.3],
    [0.2, 0.35, 0.95],
    [0.95, 0.85, 0.2],
    [0.85, 0.25, 0.85],
    [0.2, 0.9, 0.9],
    [0.98, 0.98, 0.98],
];

fn unorm8(v: f32) -> u8 {
    (v.clamp(0.0, 1.0) * 255.0 + 0.5) as u8
}

fn rgba(c: [f32; 3]) -> [u8; 4] {
    [unorm8(c[0]), unorm8(c[1]), unorm8(c[2]), 255]
}

fn hash(mut x: u32) -> u32 {
    x ^= x >> 16;
    x = x.wrapping_mul(0x7feb_352d);
    x ^= x >> 15;
    x = x.wrapping_mul(0x846c_a68b);
    x ^ (x >> 16)
}

fn lattice(coords: &[u32], seed: u32) -> f32 {
    let h = coords
        .iter()
        .fold(hash(seed), |h, &c| hash(h ^ c.wrapping_mul(0x9e37_79b9)));
    (h >> 8) as f32 / (1u32 << 24) as f32
}

fn smooth(t: f32) -> f32 {
    t * t * (3.0 - 2.0 * t)
}

fn lerp(a: f32, b: f32, t: f32) -> f32 {
    a + (b - a) * t
}

/// Value noise in [0, 1) with `cells` lattice cells across `size` texels, wrapping, so the
/// texture tiles under repeat addressing.
fn value2(u: f32, v: f32, size: u32, cells: u32, seed: u32) -> f32 {
    let s = cells as f32 / size as f32;
    let (x, y) = (u * s, v * s);
    let (xi, yi) = (x as u32, y as u32);
    let (tx, ty) = (smooth(x - xi as f32), smooth(y - yi as f32));
    let at = |i: u32, j: u32| lattice(&[i % cells, j % cells], seed);
    lerp(
        lerp(at(xi, yi), at(xi + 1, yi), tx),
        lerp(at(xi, yi + 1), at(xi + 1, yi + 1), tx),
        ty,
    )
}

fn fbm2(u: f32, v: f32, size: u32, seed: u32) -> f32 {
    let mut sum = 0.0;
    let mut amp = 0.5;
    let mut norm = 0.0;
    for (octave, cells) in [4u32, 8, 16, 32, 64].into_iter().enumerate() {
        sum += amp * value2(u, v, size, cells, seed + octave as u32);
        norm += amp;
        amp *= 0.5;
    }
    sum / norm
}

fn value3(p: [f32; 3], size: u32, cells: u32, seed: u32) -> f32 {
    let s = cells as f32 / size as f32;
    let q = p.map(|c| c * s);
    let i = q.map(|c| c as u32);
    let t = [0, 1, 2].map(|k| smooth(q[k] - i[k] as f32));
    let at = |dx: u32, dy: u32, dz: u32| {
        lattice(
            &[
                (i[0] + dx) % cells,
                (i[1] + dy) % cells,
                (i[2] + dz) % cells,
            ],
            seed,
        )
    };
    let plane = |dz: u32| {
        lerp(
            lerp(at(0, 0, dz), at(1, 0, dz), t[0]),
            lerp(at(0, 1, dz), at(1, 1, dz), t[0]),
            t[1],
        )
    };
    lerp(plane(0), plane(1), t[2])
}

fn fbm3(p: [f32; 3], size: u32, seed: u32) -> f32 {
    (2.0 * value3(p, size, 4, seed)
        + value3(p, size, 8, seed + 1)
        + 0.5 * value3(p, size, 16, seed + 2))
        / 3.5
}

/// The direction through texel coordinates (sc, tc) in [-1, 1] of a cube face (Vulkan's
/// face selection table, inverted).
fn cube_direction(face: u32, sc: f32, tc: f32) -> [f32; 3] {
    let d = match face {
        0 => [1.0, -tc, -sc],
        1 => [-1.0, -tc, sc],
        2 => [sc, 1.0, tc],
        3 => [sc, -1.0, -tc],
        4 => [sc, -tc, 1.0],
        _ => [-sc, -tc, -1.0],
    };
    let len = (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]).sqrt();
    d.map(|c| c / len)
}

fn sky(d: [f32; 3]) -> [f32; 3] {
    let [x, y, z] = d;
    let mut c = if y >= 0.0 {
        let t = smooth(y);
        [lerp(0.85, 0.2, t), lerp(0.8, 0.4, t), lerp(0.7, 0.9, t)]
    } else {
        let t = smooth(-y);
        [lerp(0.45, 0.2, t), lerp(0.38, 0.15, t), lerp(0.3, 0.1, t)]
    };
    // Azimuth tint: warm towards +x, green towards +z, so the four side faces differ.
    c[0] += 0.12 * x;
    c[1] += 0.08 * z;
    c[2] -= 0.05 * x;
    // Clouds above the horizon, from 3D noise on the direction (continuous across faces).
    if y > 0.0 {
        let p = [x * 24.0 + 64.0, y * 24.0 + 64.0, z * 24.0 + 64.0];
        let cloud = value3(p, 128, 128, 7) * 0.6 + value3(p, 128, 256, 8) * 0.4;
        let amount = smooth(((cloud - 0.45) * 2.5).clamp(0.0, 1.0)) * smooth(y.min(0.5) * 2.0);
        c = [0, 1, 2].map(|k| lerp(c[k], 0.95, amount * 0.8));
    }
    // A sun: the dot product with a fixed unit direction, no transcendental functions.
    let s = [0.48, 0.6, 0.64];
    let cos = x * s[0] + y * s[1] + z * s[2];
    if cos > 0.995 {
        c = [1.0, 0.95, 0.8];
    } else if cos > 0.97 {
        let t = (cos - 0.97) / 0.025;
        c = [lerp(c[0], 1.0, t), lerp(c[1], 0.9, t), lerp(c[2], 0.7, t)];
    }
    c
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn procedural_textures_are_consistent_and_deterministic() {
        for kind in [
            ChannelKind::Texture2D,
            ChannelKind::Cube,
            ChannelKind::Texture3D,
        ] {
            let a = ChannelTexture::procedural(kind);
            a.check().unwrap();
            assert_eq!(a, ChannelTexture::procedural(kind));
        }
        let t = ChannelTexture::noise_2d();
        assert_eq!(t.levels.len(), 9);
        assert_eq!(t.levels[8].len(), 4);
        assert_eq!(t.resolution(), [256.0, 256.0, 1.0]);
        assert_eq!(ChannelTexture::noise_3d().resolution(), [32.0, 32.0, 32.0]);
    }

    #[test]
    fn noise_texture_varies_and_tiles() {
        let t = ChannelTexture::noise_2d();
        let base = &t.levels[0];
        let distinct: std::collections::BTreeSet<&[u8]> = base.chunks(4).collect();
        assert!(distinct.len() > 5000, "{} colours", distinct.len());
        // The noise wraps at the texture size, so repeat addressing shows no seam.
        for v in [0.5f32, 77.5, 200.5] {
            let d = (fbm2(255.5 + 1.0, v, 256, 11) - fbm2(0.5, v, 256, 11)).abs();
            assert!(d < 1e-4, "{d}");
        }
    }

    #[test]
    fn cube_faces_differ_and_meet() {
        let t = ChannelTexture::sky_cube();
        let n = 128usize;
        let face = |f: usize| &t.levels[0][f * n * n * 4..(f + 1) * n * n * 4];
        for a in 0..6 {
            for b in a + 1..6 {
                assert_ne!(face(a), face(b), "faces {a} and {b}");
            }
        }
        // +X's left edge (sc = -1) is the +Z face's right edge (sc = +1) under Vulkan's table.
        let row = 64;
        let px_x = &face(0)[(row * n) * 4..(row * n) * 4 + 3];
        let px_z = &face(4)[(row * n + n - 1) * 4..(row * n + n - 1) * 4 + 3];
        let d = px_x.iter().zip(px_z).map(|(a, b)| a.abs_diff(*b)).max();
        assert!(d.unwrap() <= 6, "{px_x:?} vs {px_z:?}");
    }

    #[test]
    fn png_channels_are_flipped_like_shadertoy() {
        let mut img = RgbaImage::filled(2, 2, [0, 0, 0, 255]);
        img.set_pixel(0, 0, [255, 0, 0, 255]); // top-left of the picture
        let t = ChannelTexture::from_image(&img);
        // Texture row 0 is the picture's bottom row; the red texel is in the last row.
        assert_eq!(&t.levels[0][8..12], &[255, 0, 0, 255]);
    }

    #[test]
    fn channel_args_parse_with_clear_errors() {
        assert_eq!(
            parse_channel_arg("2=a/b.png").unwrap(),
            (2, PathBuf::from("a/b.png"))
        );
        for bad in ["x.png", "7=x.png", "a=x.png", "1="] {
            let e = parse_channel_arg(bad).unwrap_err().to_string();
            assert!(e.contains(bad) && e.contains("expected N=path.png"), "{e}");
        }
    }

    #[test]
    fn missing_or_bad_png_names_the_file() {
        let e = ChannelTexture::load_png(Path::new("/nonexistent/tex.png")).unwrap_err();
        let msg = e.to_string();
        assert!(
            msg.starts_with("cannot load channel texture /nonexistent/tex.png: "),
            "{msg}"
        );
        let layout = InputLayout::new(&Default::default(), vec![(1, ChannelKind::Cube)]);
        let e = channel_textures(&layout, &[(1, PathBuf::from("sky.png"))]).unwrap_err();
        assert!(e.to_string().contains("only 2d channels"), "{e}");
        let ok = channel_textures(&layout, &[(0, PathBuf::from("unused.png"))]).unwrap();
        assert_eq!(ok.len(), 1);
        assert_eq!(ok[0].1.kind, ChannelKind::Cube);
    }
}
