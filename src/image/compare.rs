//! Image comparison for verifying rewrites.
//!
//! A correct rewrite of a normal estimator changes the floating-point evaluation order, so on
//! lavapipe a few hundred pixels of a 256x256 render move by 1/255; a wrong rewrite (say, a bad
//! tetrahedron vertex) shades a large area visibly differently. Exact equality would reject the
//! first, and a plain per-pixel threshold would reject legitimate one-pixel shifts along
//! silhouettes, so the verdict uses a fuzzy metric in the spirit of GraphicsFuzz's image
//! comparison: a pixel is *bad* when no pixel within a square neighbourhood of radius `d` in the
//! other image matches it with every channel within `c`. It is evaluated both ways so that
//! a feature missing from either image counts.

use super::RgbaImage;
use std::fmt;

/// Mean and PSNR of the colour difference of one frame (RGB; alpha is not shown).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ColourDifference {
    /// Mean absolute difference of the R, G, B channels over every pixel, of 255.
    pub mean: f64,
    /// Peak signal-to-noise ratio in dB; `None` when the images are the same (infinite).
    pub psnr_db: Option<f64>,
}

/// The colour difference of two images of the same size.
pub fn colour_difference(a: &RgbaImage, b: &RgbaImage) -> ColourDifference {
    let (mut abs, mut sq, mut n) = (0u64, 0u64, 0u64);
    for (pa, pb) in a.pixels.chunks_exact(4).zip(b.pixels.chunks_exact(4)) {
        for c in 0..3 {
            let d = u64::from(pa[c].abs_diff(pb[c]));
            abs += d;
            sq += d * d;
        }
        n += 3;
    }
    if n == 0 {
        return ColourDifference {
            mean: 0.0,
            psnr_db: None,
        };
    }
    let mse = sq as f64 / n as f64;
    ColourDifference {
        mean: abs as f64 / n as f64,
        psnr_db: (sq > 0).then(|| 10.0 * (255.0f64 * 255.0 / mse).log10()),
    }
}

/// How lenient the fuzzy comparison is.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub struct Tolerance {
    /// Largest per-channel difference (0..=255) for two pixels to count as matching.
    pub channel: u8,
    /// Radius of the square neighbourhood searched in the other image (clamped at borders).
    pub radius: u32,
    /// Bad pixels allowed in each direction before the verdict is `Different`.
    pub allowed_bad: usize,
}

impl Default for Tolerance {
    fn default() -> Self {
        Tolerance {
            channel: 25,
            radius: 4,
            allowed_bad: 0,
        }
    }
}

/// The outcome of a comparison.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub enum Verdict {
    /// Every byte is equal.
    Identical,
    /// Some pixels differ, but no more than `allowed_bad` are bad in either direction.
    WithinTolerance,
    Different,
    /// Not a comparison's outcome but verify's: the images differ where the driver cut the
    /// renders short (lavapipe's loop limit), or a render did not finish, so they say nothing
    /// either way.
    Unverified,
}

impl Verdict {
    /// Worse verdicts rank higher: a frame proven different outweighs one that could not be
    /// compared, which outweighs agreement.
    pub fn rank(self) -> u8 {
        match self {
            Verdict::Identical => 0,
            Verdict::WithinTolerance => 1,
            Verdict::Unverified => 2,
            Verdict::Different => 3,
        }
    }
}

impl fmt::Display for Verdict {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            Verdict::Identical => "identical",
            Verdict::WithinTolerance => "within tolerance",
            Verdict::Different => "different",
            Verdict::Unverified => "unverified",
        })
    }
}

#[derive(Debug, Clone, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub struct Comparison {
    pub width: u32,
    pub height: u32,
    /// Pixels where any channel differs at all.
    pub differing_pixels: usize,
    /// Largest absolute difference of any channel of any pixel.
    pub max_channel_diff: u8,
    /// Pixels of A with no match near the same place in B.
    pub bad_a_vs_b: usize,
    /// Pixels of B with no match near the same place in A.
    pub bad_b_vs_a: usize,
    /// Bad pixels (of either direction, counted once) that are isolated or part of a line one
    /// pixel thin, on an edge of either image: a ray that hits the surface in one render and
    /// misses it (or grazes it) in the other. See [`classify`].
    pub silhouette_flips: usize,
    /// The other bad pixels: a patch shaded differently.
    pub shading_bad: usize,
    pub tolerance: Tolerance,
    pub verdict: Verdict,
}

#[derive(Debug, Clone, PartialEq, Eq)]
pub enum CompareError {
    SizeMismatch { a: (u32, u32), b: (u32, u32) },
}

impl fmt::Display for CompareError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            CompareError::SizeMismatch { a, b } => write!(
                f,
                "cannot compare a {}x{} image with a {}x{} image",
                a.0, a.1, b.0, b.1
            ),
        }
    }
}

impl std::error::Error for CompareError {}

fn check_sizes(a: &RgbaImage, b: &RgbaImage) -> Result<(), CompareError> {
    if (a.width, a.height) != (b.width, b.height) || a.pixels.len() != b.pixels.len() {
        return Err(CompareError::SizeMismatch {
            a: (a.width, a.height),
            b: (b.width, b.height),
        });
    }
    Ok(())
}

/// Compares two images of the same size.
pub fn compare(a: &RgbaImage, b: &RgbaImage, tol: &Tolerance) -> Result<Comparison, CompareError> {
    check_sizes(a, b)?;
    let mut differing_pixels = 0;
    let mut max_channel_diff = 0u8;
    for (pa, pb) in a.pixels.chunks_exact(4).zip(b.pixels.chunks_exact(4)) {
        let d = pa
            .iter()
            .zip(pb)
            .map(|(x, y)| x.abs_diff(*y))
            .max()
            .unwrap_or(0);
        if d > 0 {
            differing_pixels += 1;
            max_channel_diff = max_channel_diff.max(d);
        }
    }
    // Bad pixels can only exist where some channel differs by more than the tolerance.
    let (mut bad_a_vs_b, mut bad_b_vs_a, mut silhouette_flips, mut shading_bad) = (0, 0, 0, 0);
    if max_channel_diff > tol.channel {
        let (ma, mb) = (bad_mask(a, b, tol), bad_mask(b, a, tol));
        bad_a_vs_b = ma.iter().filter(|&&m| m).count();
        bad_b_vs_a = mb.iter().filter(|&&m| m).count();
        let union: Vec<bool> = ma.iter().zip(&mb).map(|(x, y)| *x || *y).collect();
        (silhouette_flips, shading_bad) = classify(a, b, &union, tol.channel);
    }
    let verdict = if differing_pixels == 0 {
        Verdict::Identical
    } else if bad_a_vs_b.max(bad_b_vs_a) <= tol.allowed_bad {
        Verdict::WithinTolerance
    } else {
        Verdict::Different
    };
    Ok(Comparison {
        width: a.width,
        height: a.height,
        differing_pixels,
        max_channel_diff,
        bad_a_vs_b,
        bad_b_vs_a,
        silhouette_flips,
        shading_bad,
        tolerance: *tol,
        verdict,
    })
}

fn close(p: &[u8], q: &[u8], c: u8) -> bool {
    p.iter().zip(q).all(|(x, y)| x.abs_diff(*y) <= c)
}

/// Pixels of `a` with no pixel of `b` within the neighbourhood that matches them.
#[cfg(test)]
fn count_bad(a: &RgbaImage, b: &RgbaImage, tol: &Tolerance) -> usize {
    bad_mask(a, b, tol).iter().filter(|&&m| m).count()
}

fn at(img: &RgbaImage, w: usize, x: usize, y: usize) -> &[u8] {
    let i = (y * w + x) * 4;
    &img.pixels[i..i + 4]
}

/// The 8-neighbours of `(x, y)` inside a `w`x`h` image.
fn neighbours(x: usize, y: usize, w: usize, h: usize) -> impl Iterator<Item = (usize, usize)> {
    let (x0, x1) = (x.saturating_sub(1), (x + 1).min(w - 1));
    let (y0, y1) = (y.saturating_sub(1), (y + 1).min(h - 1));
    (y0..=y1)
        .flat_map(move |qy| (x0..=x1).map(move |qx| (qx, qy)))
        .filter(move |&q| q != (x, y))
}

/// Splits the bad pixels (`bad`, one flag per pixel) into `(silhouette flips, shading)`.
///
/// A correct rewrite leaves the march alone, but where a ray grazes the surface the last bit of
/// the normal (or of a distance the shading reads) can tip a pixel from surface to background
/// or to a very different rim colour: such a pixel is isolated, or one of a line one pixel
/// two pixels wide along the outline (no 3x3 square of bad pixels holds it), and sits on an edge (a
/// neighbour in A or in B differs from it by more than the channel tolerance). A wrong normal
/// shades a patch, whose bad pixels form such squares, so they count as shading. The flip count alone decides nothing; the
/// verify report excuses flips only where the normal probe found the normals the same.
pub fn classify(a: &RgbaImage, b: &RgbaImage, bad: &[bool], channel: u8) -> (usize, usize) {
    let (w, h) = (a.width as usize, a.height as usize);
    let (mut flips, mut shading) = (0, 0);
    for y in 0..h {
        for x in 0..w {
            if !bad[y * w + x] {
                continue;
            }
            let is_bad = |dx: isize, dy: isize| {
                let (qx, qy) = (x as isize + dx, y as isize + dy);
                qx >= 0
                    && qy >= 0
                    && (qx as usize) < w
                    && (qy as usize) < h
                    && bad[qy as usize * w + qx as usize]
            };
            // Thin: no 3x3 square of bad pixels holds this one. An outline crossed at a
            // shallow angle flips a staircase of runs that overlap row to row (a band up to
            // two pixels wide); a patch shaded differently is made of such squares.
            let square_at =
                |ox: isize, oy: isize| (0..3).all(|j| (0..3).all(|i| is_bad(ox + i, oy + j)));
            let thin = !(-2..=0).any(|oy| (-2..=0).any(|ox| square_at(ox, oy)));
            let on_edge = [a, b].iter().any(|img| {
                let p = at(img, w, x, y);
                neighbours(x, y, w, h).any(|(qx, qy)| !close(p, at(img, w, qx, qy), channel))
            });
            if thin && on_edge {
                flips += 1;
            } else {
                shading += 1;
            }
        }
    }
    (flips, shading)
}

/// The bad pixels of each image against the other, one flag per pixel (row-major): what
/// [`compare`] counts in `bad_a_vs_b` and `bad_b_vs_a`.
pub fn bad_masks(
    a: &RgbaImage,
    b: &RgbaImage,
    tol: &Tolerance,
) -> Result<(Vec<bool>, Vec<bool>), CompareError> {
    check_sizes(a, b)?;
    Ok((bad_mask(a, b, tol), bad_mask(b, a, tol)))
}

/// `mask` grown by `radius` pixels in every direction (a square neighbourhood, as the bad-pixel
/// search uses): the pixels whose match could have been changed by a flagged one.
pub fn dilate(mask: &[bool], width: u32, height: u32, radius: u32) -> Vec<bool> {
    let (w, h, r) = (width as usize, height as usize, radius as usize);
    // Rows first, then columns: two passes of a running window instead of (2r+1)^2 lookups.
    let mut rows = vec![false; w * h];
    for y in 0..h {
        for x in 0..w {
            let (x0, x1) = (x.saturating_sub(r), (x + r).min(w - 1));
            rows[y * w + x] = (x0..=x1).any(|q| mask[y * w + q]);
        }
    }
    let mut out = vec![false; w * h];
    for y in 0..h {
        for x in 0..w {
            let (y0, y1) = (y.saturating_sub(r), (y + r).min(h - 1));
            out[y * w + x] = (y0..=y1).any(|q| rows[q * w + x]);
        }
    }
    out
}

/// One flag per pixel of `a`: no pixel of `b` within the neighbourhood matches it.
fn bad_mask(a: &RgbaImage, b: &RgbaImage, tol: &Tolerance) -> Vec<bool> {
    let (w, h) = (a.width as usize, a.height as usize);
    let r = tol.radius as usize;
    // Indices are in range: x < w, y < h and the sizes were checked.
    let mut bad = vec![false; w * h];
    for y in 0..h {
        for x in 0..w {
            let p = at(a, w, x, y);
            // The same position matches almost always; try it before the neighbourhood.
            if close(p, at(b, w, x, y), tol.channel) {
                continue;
            }
            let (y0, y1) = (y.saturating_sub(r), (y + r).min(h - 1));
            let (x0, x1) = (x.saturating_sub(r), (x + r).min(w - 1));
            let found =
                (y0..=y1).any(|qy| (x0..=x1).any(|qx| close(p, at(b, w, qx, qy), tol.channel)));
            bad[y * w + x] = !found;
        }
    }
    bad
}

/// A picture of where and how much two images differ: pixels that differ show their absolute
/// per-channel difference stretched so that even 1/255 is bright (any nonzero difference maps to
/// at least 64); equal pixels show image A as a dim grey (at most 31) so the differences can be
/// located. A difference in alpha alone shows as grey.
pub fn difference_image(a: &RgbaImage, b: &RgbaImage) -> Result<RgbaImage, CompareError> {
    check_sizes(a, b)?;
    let stretch = |d: u8| -> u8 {
        if d == 0 {
            0
        } else {
            (64 + 3 * d as u32).min(255) as u8
        }
    };
    let mut pixels = Vec::with_capacity(a.pixels.len());
    for (pa, pb) in a.pixels.chunks_exact(4).zip(b.pixels.chunks_exact(4)) {
        let d: Vec<u8> = pa.iter().zip(pb).map(|(x, y)| x.abs_diff(*y)).collect();
        let out = if d.iter().all(|&v| v == 0) {
            let luma = (pa[0] as u32 * 77 + pa[1] as u32 * 150 + pa[2] as u32 * 29) >> 8;
            let g = (luma / 8) as u8;
            [g, g, g, 255]
        } else if d[..3].iter().all(|&v| v == 0) {
            let g = stretch(d[3]);
            [g, g, g, 255]
        } else {
            [stretch(d[0]), stretch(d[1]), stretch(d[2]), 255]
        };
        pixels.extend_from_slice(&out);
    }
    Ok(RgbaImage {
        width: a.width,
        height: a.height,
        pixels,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A smooth-ish deterministic test picture with some edges, like a shaded SDF scene.
    fn scene(w: u32, h: u32) -> RgbaImage {
        let mut img = RgbaImage::filled(w, h, [0, 0, 0, 255]);
        for y in 0..h {
            for x in 0..w {
                let (fx, fy) = (x as i32 - w as i32 / 2, y as i32 - h as i32 / 2);
                let inside = fx * fx + fy * fy < (w as i32 / 3).pow(2);
                let px = if inside {
                    [(x * 255 / w) as u8, (y * 255 / h) as u8, 180, 255]
                } else {
                    [20, 30, (40 + y % 7) as u8, 255]
                };
                img.set_pixel(x, y, px);
            }
        }
        img
    }

    #[test]
    fn dilation_grows_a_mask_by_the_radius_and_stops_at_the_borders() {
        let (w, h) = (9, 5);
        let mut m = vec![false; w * h];
        m[2 * w + 4] = true; // (4, 2)
        m[8] = true; // (8, 0), a corner
        let d = dilate(&m, w as u32, h as u32, 1);
        let set: Vec<(usize, usize)> = (0..h)
            .flat_map(|y| (0..w).map(move |x| (x, y)))
            .filter(|&(x, y)| d[y * w + x])
            .collect();
        let mut want: Vec<(usize, usize)> = (1..=3)
            .flat_map(|y| (3..=5).map(move |x| (x, y)))
            .chain([(7, 0), (8, 0), (7, 1), (8, 1)])
            .collect();
        want.sort_by_key(|&(x, y)| (y, x));
        assert_eq!(set, want);
        assert_eq!(dilate(&m, w as u32, h as u32, 0), m);
    }

    #[test]
    fn identical_images() {
        let a = scene(64, 48);
        let c = compare(&a, &a.clone(), &Tolerance::default()).unwrap();
        assert_eq!(c.verdict, Verdict::Identical);
        assert_eq!((c.differing_pixels, c.max_channel_diff), (0, 0));
        assert_eq!((c.bad_a_vs_b, c.bad_b_vs_a), (0, 0));
    }

    #[test]
    fn one_level_noise_in_a_few_hundred_pixels_is_within_tolerance() {
        let a = scene(256, 256);
        let mut b = a.clone();
        // 300 scattered pixels moved by exactly 1/255, as a correct rewrite does on lavapipe.
        let mut s = 12345u32;
        for _ in 0..300 {
            s = s.wrapping_mul(1664525).wrapping_add(1013904223);
            let (x, y) = ((s >> 8) % 256, (s >> 20) % 256);
            let mut p = b.pixel(x, y);
            p[(s % 3) as usize] = p[(s % 3) as usize].saturating_add(1).max(1);
            b.set_pixel(x, y, p);
        }
        let c = compare(&a, &b, &Tolerance::default()).unwrap();
        assert_eq!(c.verdict, Verdict::WithinTolerance);
        assert!(c.differing_pixels > 250 && c.differing_pixels <= 300);
        assert_eq!(c.max_channel_diff, 1);
    }

    #[test]
    fn recoloured_region_is_different() {
        let a = scene(128, 128);
        let mut b = a.clone();
        for y in 30..90 {
            for x in 30..90 {
                let p = b.pixel(x, y);
                b.set_pixel(x, y, [p[0].saturating_add(60), p[1], p[2] / 2, 255]);
            }
        }
        let c = compare(&a, &b, &Tolerance::default()).unwrap();
        assert_eq!(c.verdict, Verdict::Different);
        assert!(c.bad_a_vs_b > 1000 && c.bad_b_vs_a > 1000, "{c:?}");
    }

    #[test]
    fn rotated_scene_is_different_but_small_shift_is_tolerated() {
        let a = scene(96, 96);
        let mut rotated = a.clone();
        let mut shifted = a.clone();
        for y in 0..96 {
            for x in 0..96 {
                rotated.set_pixel(x, y, a.pixel(y, 95 - x));
                shifted.set_pixel(x, y, a.pixel(x.saturating_sub(2), y));
            }
        }
        let tol = Tolerance::default();
        assert_eq!(
            compare(&a, &rotated, &tol).unwrap().verdict,
            Verdict::Different
        );
        assert_eq!(
            compare(&a, &shifted, &tol).unwrap().verdict,
            Verdict::WithinTolerance
        );
    }

    #[test]
    fn allowed_bad_count_is_a_parameter() {
        let a = RgbaImage::filled(20, 20, [0, 0, 0, 255]);
        let mut b = a.clone();
        b.set_pixel(10, 10, [255, 255, 255, 255]);
        let strict = Tolerance::default();
        assert_eq!(
            compare(&a, &b, &strict).unwrap().verdict,
            Verdict::Different
        );
        let c = compare(
            &a,
            &b,
            &Tolerance {
                allowed_bad: 1,
                ..strict
            },
        )
        .unwrap();
        // The white pixel finds no match in A, but every pixel of A finds black in B.
        assert_eq!((c.bad_a_vs_b, c.bad_b_vs_a), (0, 1));
        assert_eq!(c.verdict, Verdict::WithinTolerance);
    }

    #[test]
    fn neighbourhood_is_clamped_at_the_borders() {
        let tol = Tolerance {
            channel: 0,
            radius: 2,
            allowed_bad: 0,
        };
        // A's corner pixel is red; B has red exactly `radius` away diagonally: found.
        let mut a = RgbaImage::filled(5, 5, [0, 0, 0, 255]);
        a.set_pixel(0, 0, [255, 0, 0, 255]);
        let mut b = RgbaImage::filled(5, 5, [0, 0, 0, 255]);
        b.set_pixel(2, 2, [255, 0, 0, 255]);
        assert_eq!(count_bad(&a, &b, &tol), 0);
        // One further and the bottom-right corner search must not wrap or overrun.
        let mut far = RgbaImage::filled(5, 5, [0, 0, 0, 255]);
        far.set_pixel(3, 0, [255, 0, 0, 255]);
        assert_eq!(count_bad(&a, &far, &tol), 1);
        let mut corner = RgbaImage::filled(5, 5, [0, 0, 0, 255]);
        corner.set_pixel(4, 4, [0, 255, 0, 255]);
        assert_eq!(count_bad(&corner, &a, &tol), 1);
        // A radius larger than the image is fine too.
        let huge = Tolerance { radius: 100, ..tol };
        assert_eq!(count_bad(&a, &far, &huge), 0);
    }

    #[test]
    fn size_mismatch_is_an_error() {
        let a = RgbaImage::filled(2, 2, [0; 4]);
        let b = RgbaImage::filled(2, 3, [0; 4]);
        let e = compare(&a, &b, &Tolerance::default()).unwrap_err();
        assert_eq!(e.to_string(), "cannot compare a 2x2 image with a 2x3 image");
        assert!(difference_image(&a, &b).is_err());
    }

    #[test]
    fn difference_image_makes_one_level_visible() {
        let a = RgbaImage::filled(2, 1, [100, 100, 100, 255]);
        let mut b = a.clone();
        b.set_pixel(1, 0, [101, 100, 100, 255]);
        let d = difference_image(&a, &b).unwrap();
        assert_eq!(d.pixel(0, 0), [12, 12, 12, 255]);
        assert_eq!(d.pixel(1, 0), [67, 0, 0, 255]);
        let mut alpha = a.clone();
        alpha.set_pixel(0, 0, [100, 100, 100, 0]);
        assert_eq!(difference_image(&a, &alpha).unwrap().pixel(0, 0), [255; 4]);
    }
}

#[cfg(test)]
mod classify_tests {
    use super::*;

    /// A dark background with a bright disc, as a scene's silhouette.
    fn disc() -> RgbaImage {
        let mut img = RgbaImage::filled(64, 64, [0, 0, 0, 255]);
        for y in 0..64i32 {
            for x in 0..64i32 {
                if (x - 32).pow(2) + (y - 32).pow(2) < 400 {
                    img.set_pixel(x as u32, y as u32, [200, 120, 60, 255]);
                }
            }
        }
        img
    }

    #[test]
    fn isolated_rim_pixels_are_flips_and_a_patch_is_shading() {
        let a = disc();
        let mut b = a.clone();
        // Two rim pixels of the disc turn to a colour found nowhere near: a grazing ray.
        b.set_pixel(12, 32, [90, 250, 10, 255]);
        b.set_pixel(52, 32, [90, 250, 10, 255]);
        let c = compare(&a, &b, &Tolerance::default()).unwrap();
        assert_eq!(c.verdict, Verdict::Different);
        assert_eq!((c.silhouette_flips, c.shading_bad), (2, 0), "{c:?}");
        // A 4x4 patch inside the disc shaded differently: no edge, squares of bad pixels.
        let mut p = a.clone();
        for y in 30..34 {
            for x in 30..34 {
                p.set_pixel(x, y, [90, 250, 10, 255]);
            }
        }
        let c = compare(&a, &p, &Tolerance::default()).unwrap();
        assert_eq!(c.silhouette_flips, 0, "{c:?}");
        assert!(c.shading_bad >= 16, "{c:?}");
    }

    #[test]
    fn a_thin_line_on_an_edge_is_flips_a_thick_band_is_not() {
        let a = RgbaImage::filled(40, 20, [0, 0, 0, 255]);
        let mut line = a.clone();
        let mut band = a.clone();
        for x in 5..35 {
            line.set_pixel(x, 10, [128, 255, 128, 255]);
            for y in 8..12 {
                band.set_pixel(x, y, [128, 255, 128, 255]);
            }
        }
        let c = compare(&a, &line, &Tolerance::default()).unwrap();
        assert_eq!((c.silhouette_flips, c.shading_bad), (30, 0), "{c:?}");
        let c = compare(&a, &band, &Tolerance::default()).unwrap();
        assert!(c.shading_bad > c.silhouette_flips, "{c:?}");
    }
}
