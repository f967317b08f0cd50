//! Frames lavapipe's loop limit cut short. The driver gives a group of invocations 65,535 loop
//! iterations for all its loops; the loop form spends iterations the unrolled form does not,
//! so a scene whose loops run that long is cut at different points in the two renders, and the
//! images differ for that alone (see [`crate::gpu::LoopCounts`]). A frame is `unverified`, not
//! `different`, when its bad pixels are all near pixels either render had cut short: nothing
//! outside them shows a difference, and inside them the images are not comparable.

use crate::gpu::LoopCounts;
use crate::image::compare::{self, CompareError, Tolerance, Verdict};
use crate::image::RgbaImage;

use super::report::{FrameLoops, FrameResult};

/// `f` with its loop counts, and `unverified` when the driver's cut explains its difference.
pub(super) fn judge(
    mut f: FrameResult,
    a: &RgbaImage,
    b: &RgbaImage,
    loops: [&LoopCounts; 2],
    tol: &Tolerance,
) -> Result<FrameResult, CompareError> {
    let pixels = a.width as usize * a.height as usize;
    if loops.iter().any(|l| l.limited.len() != pixels) {
        return Ok(f);
    }
    let mut record = FrameLoops {
        max_iterations: loops.map(LoopCounts::max_iterations),
        limited_pixels: loops.map(LoopCounts::limited_pixels),
        bad_near_limit: 0,
    };
    let limited: Vec<bool> = loops[0]
        .limited
        .iter()
        .zip(&loops[1].limited)
        .map(|(x, y)| *x || *y)
        .collect();
    if f.verdict == Verdict::Different && limited.contains(&true) {
        let (ma, mb) = compare::bad_masks(a, b, tol)?;
        // A bad pixel is one without a match within the radius, so a cut pixel that far away
        // can be what made it bad.
        let near = compare::dilate(&limited, a.width, a.height, tol.radius);
        let outside = |m: &[bool]| m.iter().zip(&near).filter(|(bad, n)| **bad && !**n).count();
        record.bad_near_limit = ma
            .iter()
            .zip(&mb)
            .zip(&near)
            .filter(|((x, y), n)| (**x || **y) && **n)
            .count();
        if outside(&ma).max(outside(&mb)) <= tol.allowed_bad {
            f.verdict = Verdict::Unverified;
        }
    }
    f.loops = Some(record);
    Ok(f)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::image::compare::compare;

    fn counts(w: u32, h: u32, limited: impl Fn(u32, u32) -> bool) -> LoopCounts {
        let mut c = LoopCounts {
            width: w,
            height: h,
            iterations: vec![100; (w * h) as usize],
            limited: vec![false; (w * h) as usize],
        };
        for y in 0..h {
            for x in 0..w {
                if limited(x, y) {
                    c.limited[(y * w + x) as usize] = true;
                    c.iterations[(y * w + x) as usize] = 65_535;
                }
            }
        }
        c
    }

    /// Two 40x20 images that differ in the rectangle `xs` x `ys`.
    fn pair(xs: std::ops::Range<u32>, ys: std::ops::Range<u32>) -> (RgbaImage, RgbaImage) {
        let a = RgbaImage::filled(40, 20, [10, 20, 30, 255]);
        let mut b = a.clone();
        for y in ys {
            for x in xs.clone() {
                b.set_pixel(x, y, [200, 20, 30, 255]);
            }
        }
        (a, b)
    }

    fn judged(a: &RgbaImage, b: &RgbaImage, la: &LoopCounts, lb: &LoopCounts) -> FrameResult {
        let tol = Tolerance::default();
        let f = FrameResult::new(0.0, 0, &compare(a, b, &tol).unwrap());
        judge(f, a, b, [la, lb], &tol).unwrap()
    }

    #[test]
    fn a_difference_only_where_a_render_was_cut_short_is_unverified() {
        let (a, b) = pair(0..20, 0..20);
        let cut = counts(40, 20, |x, _| x < 20);
        let whole = counts(40, 20, |_, _| false);
        // Either side's cut counts, and the counts travel with the frame.
        for (la, lb) in [(&cut, &whole), (&whole, &cut)] {
            let f = judged(&a, &b, la, lb);
            assert_eq!(f.verdict, Verdict::Unverified);
            let l = f.loops.unwrap();
            assert_eq!(l.bad_near_limit, 400);
            assert_eq!(l.limited_pixels.iter().sum::<usize>(), 400);
            assert_eq!(l.max_iterations.iter().max(), Some(&65_535));
        }
    }

    #[test]
    fn a_difference_away_from_the_cut_stays_different() {
        // The first render's loops reached their limit in the left half, the second's nowhere.
        let cut_left = |a: &RgbaImage, b: &RgbaImage| {
            judged(
                a,
                b,
                &counts(40, 20, |x, _| x < 20),
                &counts(40, 20, |_, _| false),
            )
        };
        // Cut in the left half, but the images also differ at the far right: proven different.
        let (a, mut b) = pair(0..20, 0..20);
        b.set_pixel(38, 10, [0, 255, 0, 255]);
        let f = cut_left(&a, &b);
        assert_eq!(f.verdict, Verdict::Different);
        // Within the search radius of a cut pixel is near it; 5 pixels away is not.
        let (a, b) = pair(24..26, 5..6);
        let f = cut_left(&a, &b);
        assert_eq!(f.verdict, Verdict::Different);
        let (a, b) = pair(23..24, 5..6);
        let f = cut_left(&a, &b);
        assert_eq!(f.verdict, Verdict::Unverified);
    }

    #[test]
    fn frames_that_agree_keep_their_verdict_however_long_their_loops() {
        let (a, _) = pair(0..0, 0..0);
        let cut = counts(40, 20, |_, _| true);
        let f = judged(&a, &a.clone(), &cut, &cut);
        assert_eq!(f.verdict, Verdict::Identical);
        assert_eq!(f.loops.unwrap().limited_pixels, [800, 800]);
    }
}
