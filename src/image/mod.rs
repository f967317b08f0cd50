//! 8-bit RGBA images: what renders read back, what the comparison works on, and what the tool
//! writes as PNG evidence.
//!
//! Rows are stored top to bottom (row 0 is the top of the picture as it is displayed), the same
//! order PNG uses, so no flip happens between a render and its file.

pub mod compare;

use std::fmt;
use std::io::{BufWriter, Read, Write};
use std::path::{Path, PathBuf};

/// An 8-bit RGBA image, rows top to bottom, 4 bytes per pixel, no row padding.
#[derive(Clone, PartialEq, Eq)]
pub struct RgbaImage {
    pub width: u32,
    pub height: u32,
    pub pixels: Vec<u8>,
}

// The derived Debug would print every byte; a size is what a failing assertion needs.
impl fmt::Debug for RgbaImage {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "RgbaImage({}x{})", self.width, self.height)
    }
}

/// Why an image could not be built, read or written.
#[derive(Debug)]
pub enum ImageError {
    /// `pixels` does not hold `width * height * 4` bytes.
    Size {
        width: u32,
        height: u32,
        bytes: usize,
    },
    Io {
        path: PathBuf,
        source: std::io::Error,
    },
    Decode {
        path: PathBuf,
        reason: String,
    },
    Encode {
        path: PathBuf,
        reason: String,
    },
}

impl fmt::Display for ImageError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            ImageError::Size {
                width,
                height,
                bytes,
            } => write!(
                f,
                "a {width}x{height} RGBA image needs {} bytes, got {bytes}",
                *width as usize * *height as usize * 4
            ),
            ImageError::Io { path, source } => write!(f, "{}: {source}", path.display()),
            ImageError::Decode { path, reason } => {
                write!(f, "{}: not a readable PNG: {reason}", path.display())
            }
            ImageError::Encode { path, reason } => {
                write!(f, "{}: cannot write PNG: {reason}", path.display())
            }
        }
    }
}

impl std::error::Error for ImageError {}

impl RgbaImage {
    pub fn new(width: u32, height: u32, pixels: Vec<u8>) -> Result<RgbaImage, ImageError> {
        if pixels.len() != width as usize * height as usize * 4 {
            return Err(ImageError::Size {
                width,
                height,
                bytes: pixels.len(),
            });
        }
        Ok(RgbaImage {
            width,
            height,
            pixels,
        })
    }

    /// An image filled with one colour.
    pub fn filled(width: u32, height: u32, rgba: [u8; 4]) -> RgbaImage {
        let n = width as usize * height as usize;
        RgbaImage {
            width,
            height,
            pixels: rgba.repeat(n),
        }
    }

    /// The pixel at column `x`, row `y` (row 0 = top). Panics outside the image, like slice
    /// indexing.
    pub fn pixel(&self, x: u32, y: u32) -> [u8; 4] {
        let i = self.index(x, y);
        [
            self.pixels[i],
            self.pixels[i + 1],
            self.pixels[i + 2],
            self.pixels[i + 3],
        ]
    }

    pub fn set_pixel(&mut self, x: u32, y: u32, rgba: [u8; 4]) {
        let i = self.index(x, y);
        self.pixels[i..i + 4].copy_from_slice(&rgba);
    }

    fn index(&self, x: u32, y: u32) -> usize {
        assert!(x < self.width && y < self.height, "pixel outside image");
        (y as usize * self.width as usize + x as usize) * 4
    }

    /// The same picture upside down (row 0 becomes the last row).
    pub fn flipped_vertically(&self) -> RgbaImage {
        let row = self.width as usize * 4;
        let mut pixels = Vec::with_capacity(self.pixels.len());
        if row > 0 {
            for r in self.pixels.chunks_exact(row).rev() {
                pixels.extend_from_slice(r);
            }
        }
        RgbaImage {
            width: self.width,
            height: self.height,
            pixels,
        }
    }

    /// PNG bytes (8-bit RGBA). `path` only names the target in errors.
    pub fn encode_png(&self, path: &Path) -> Result<Vec<u8>, ImageError> {
        let mut out = Vec::new();
        let encode_err = |e: png::EncodingError| ImageError::Encode {
            path: path.to_path_buf(),
            reason: e.to_string(),
        };
        {
            let mut enc = png::Encoder::new(&mut out, self.width, self.height);
            enc.set_color(png::ColorType::Rgba);
            enc.set_depth(png::BitDepth::Eight);
            let mut w = enc.write_header().map_err(encode_err)?;
            w.write_image_data(&self.pixels).map_err(encode_err)?;
            w.finish().map_err(encode_err)?;
        }
        Ok(out)
    }

    pub fn write_png(&self, path: &Path) -> Result<(), ImageError> {
        let bytes = self.encode_png(path)?;
        let io = |source| ImageError::Io {
            path: path.to_path_buf(),
            source,
        };
        let file = std::fs::File::create(path).map_err(io)?;
        let mut w = BufWriter::new(file);
        w.write_all(&bytes).map_err(io)?;
        w.flush().map_err(io)
    }

    /// Reads any PNG (grey, grey+alpha, RGB, RGBA, palette; 1 to 16 bits) as 8-bit RGBA. Rows
    /// keep the file's order (row 0 = top).
    pub fn read_png(path: &Path) -> Result<RgbaImage, ImageError> {
        let mut bytes = Vec::new();
        std::fs::File::open(path)
            .and_then(|mut f| f.read_to_end(&mut bytes))
            .map_err(|source| ImageError::Io {
                path: path.to_path_buf(),
                source,
            })?;
        RgbaImage::decode_png(&bytes, path)
    }

    /// Decodes PNG bytes; `path` only names the source in errors.
    pub fn decode_png(bytes: &[u8], path: &Path) -> Result<RgbaImage, ImageError> {
        let decode_err = |reason: String| ImageError::Decode {
            path: path.to_path_buf(),
            reason,
        };
        let mut dec = png::Decoder::new(bytes);
        dec.set_transformations(png::Transformations::EXPAND | png::Transformations::STRIP_16);
        let mut reader = dec.read_info().map_err(|e| decode_err(e.to_string()))?;
        let mut buf = vec![0u8; reader.output_buffer_size()];
        let info = reader
            .next_frame(&mut buf)
            .map_err(|e| decode_err(e.to_string()))?;
        if info.bit_depth != png::BitDepth::Eight {
            return Err(decode_err(format!(
                "unsupported bit depth {:?} after expansion",
                info.bit_depth
            )));
        }
        let (w, h) = (info.width as usize, info.height as usize);
        let channels = match info.color_type {
            png::ColorType::Grayscale => 1,
            png::ColorType::GrayscaleAlpha => 2,
            png::ColorType::Rgb => 3,
            png::ColorType::Rgba => 4,
            png::ColorType::Indexed => {
                return Err(decode_err("palette was not expanded".to_string()));
            }
        };
        let mut pixels = Vec::with_capacity(w * h * 4);
        for row in buf.chunks(info.line_size).take(h) {
            for px in row[..w * channels].chunks_exact(channels) {
                let rgba = match *px {
                    [g] => [g, g, g, 255],
                    [g, a] => [g, g, g, a],
                    [r, g, b] => [r, g, b, 255],
                    [r, g, b, a] => [r, g, b, a],
                    _ => unreachable!("chunks_exact yields 1 to 4 channels"),
                };
                pixels.extend_from_slice(&rgba);
            }
        }
        RgbaImage::new(info.width, info.height, pixels)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn png_round_trip_keeps_pixels_and_orientation() {
        let mut img = RgbaImage::filled(3, 2, [10, 20, 30, 255]);
        img.set_pixel(0, 0, [255, 0, 0, 255]);
        img.set_pixel(2, 1, [0, 0, 255, 128]);
        let bytes = img.encode_png(Path::new("mem.png")).unwrap();
        let back = RgbaImage::decode_png(&bytes, Path::new("mem.png")).unwrap();
        assert_eq!(back, img);
        assert_eq!(back.pixel(0, 0), [255, 0, 0, 255]);
    }

    #[test]
    fn grey_png_expands_to_rgba() {
        let mut out = Vec::new();
        {
            let mut enc = png::Encoder::new(&mut out, 2, 1);
            enc.set_color(png::ColorType::Grayscale);
            enc.set_depth(png::BitDepth::Eight);
            let mut w = enc.write_header().unwrap();
            w.write_image_data(&[7, 200]).unwrap();
        }
        let img = RgbaImage::decode_png(&out, Path::new("g.png")).unwrap();
        assert_eq!(img.pixels, vec![7, 7, 7, 255, 200, 200, 200, 255]);
    }

    #[test]
    fn garbage_is_a_decode_error_naming_the_file() {
        let err = RgbaImage::decode_png(b"not a png", Path::new("x/y.png")).unwrap_err();
        let msg = err.to_string();
        assert!(msg.starts_with("x/y.png: not a readable PNG"), "{msg}");
    }

    #[test]
    fn wrong_pixel_count_is_rejected() {
        let err = RgbaImage::new(2, 2, vec![0; 15]).unwrap_err();
        assert_eq!(err.to_string(), "a 2x2 RGBA image needs 16 bytes, got 15");
    }

    #[test]
    fn flip_reverses_rows() {
        let mut img = RgbaImage::filled(1, 2, [0, 0, 0, 255]);
        img.set_pixel(0, 0, [1, 2, 3, 4]);
        assert_eq!(img.flipped_vertically().pixel(0, 1), [1, 2, 3, 4]);
    }
}
