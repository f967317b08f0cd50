//! How much two shaders differ, as numbers rather than a verdict: the graded result a
//! deliberate change (another estimator, another epsilon: `fix --estimator`) is judged by.
//!
//! The verdict asks "is the rewrite equivalent?", which an estimator change is not meant to
//! be. The grade says what it bought: pixels changed, the largest and mean channel difference
//! and the PSNR of the images, and the angle between the normals at the points the render
//! evaluates them. It is computed for every verification; `estimator_changes` says when the
//! compared normal functions are different forms or steps, so the report reads as a graded
//! change, not as a broken rewrite.

use serde::Serialize;

pub use crate::image::compare::{colour_difference, ColourDifference};

use super::Shader;
use crate::analysis::{Estimator, NormalFunction};

/// A normal function whose estimator or epsilon differs between the two shaders.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct EstimatorDelta {
    pub function: String,
    pub original: FormStep,
    pub rewritten: FormStep,
}

/// An estimator form and its step, as `check` describes them.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct FormStep {
    pub estimator: &'static str,
    /// The sample distance (`0.0005*t`, `0.001`).
    pub epsilon: String,
}

/// The images over every compared frame.
#[derive(Debug, Clone, Default, PartialEq, Serialize)]
pub struct ImageGrade {
    /// Pixels (summed over frames) where any channel differs.
    pub pixels_changed: usize,
    /// Pixels compared (width x height x frames).
    pub pixels: usize,
    /// `pixels_changed / pixels`.
    pub changed_share: f64,
    pub max_channel_diff: u8,
    /// Mean absolute RGB difference over every pixel of every frame, of 255.
    pub mean_channel_diff: f64,
    /// The worst (lowest) frame's PSNR in dB; `null` when every frame is identical.
    pub psnr_db: Option<f64>,
}

/// The normals of one probed function.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct NormalGrade {
    pub function: String,
    /// Points compared (both normals finite and non-zero).
    pub points: usize,
    pub mean_deg: f64,
    pub p99_deg: f64,
    pub max_deg: f64,
}

/// How much the rewrite changed the picture and the normals (built from the report's frames
/// and probes, [`Grade::new`], defined beside the report that holds their types).
#[derive(Debug, Clone, Default, PartialEq, Serialize)]
pub struct Grade {
    /// Normal functions that are another form or step in the rewrite: non-empty for a
    /// deliberate estimator change.
    pub estimator_changes: Vec<EstimatorDelta>,
    pub image: ImageGrade,
    /// The probed functions with points compared.
    pub normals: Vec<NormalGrade>,
}

impl Grade {
    /// Whether the two shaders compare different forms or steps on purpose.
    pub fn is_estimator_change(&self) -> bool {
        !self.estimator_changes.is_empty()
    }

    /// The terminal lines (indented, each ending in a newline); `with_normals` adds a line per
    /// probed function (where the report's own normal lines are not shown).
    pub fn human(&self, with_normals: bool) -> String {
        let mut s = String::new();
        for d in &self.estimator_changes {
            s.push_str(&format!(
                "  estimator change: `{}` {} (epsilon {}) -> {} (epsilon {}): graded, not an equivalence check\n",
                d.function,
                d.original.estimator,
                d.original.epsilon,
                d.rewritten.estimator,
                d.rewritten.epsilon
            ));
        }
        let i = &self.image;
        s.push_str(&format!(
            "  image change: {} of {} pixels ({:.2} %), max {}/255, mean {:.3}/255, PSNR {}\n",
            i.pixels_changed,
            i.pixels,
            i.changed_share * 100.0,
            i.max_channel_diff,
            i.mean_channel_diff,
            i.psnr_db.map_or("inf (identical)".to_string(), |p| format!(
                "{p:.1} dB (worst frame)"
            ))
        ));
        for n in self.normals.iter().filter(|_| with_normals) {
            s.push_str(&format!(
                "  normal change of `{}` at {} points: mean {:.4}°, p99 {:.4}°, max {:.4}°\n",
                n.function, n.points, n.mean_deg, n.p99_deg, n.max_deg
            ));
        }
        s
    }
}

/// The two forms are one estimator: the unrolled tetrahedron and its loop compute one sum
/// (`fix`'s SN201 rewrite), so turning one into the other is not an estimator change.
fn family(e: Estimator) -> Estimator {
    match e {
        Estimator::TetrahedronLoop => Estimator::Tetrahedron,
        e => e,
    }
}

fn form_step(n: &NormalFunction) -> FormStep {
    FormStep {
        estimator: n.estimator.as_str(),
        epsilon: n.epsilon.expr.clone(),
    }
}

/// The normal functions compared (`functions`, or those both shaders have, or the only one of
/// each) whose estimator or sample distance differs between `a` and `b`. A shader the analysis
/// cannot read (one naga renders but glsl-lang does not parse, with `--probe off`) has no
/// estimator to compare: none, and the verification goes on.
pub fn estimator_changes(
    a: &Shader,
    b: &Shader,
    functions: Option<&[String]>,
) -> Vec<EstimatorDelta> {
    let normals = |s: &Shader| super::analyse(s, |an| an.normals.clone()).unwrap_or_default();
    let (na, nb) = (normals(a), normals(b));
    let mut pairs: Vec<(&NormalFunction, &NormalFunction)> = Vec::new();
    for x in &na {
        let wanted = functions.is_none_or(|f| f.contains(&x.name));
        if let Some(y) = nb.iter().find(|y| y.name == x.name).filter(|_| wanted) {
            if !pairs.iter().any(|(p, _)| p.name == x.name) {
                pairs.push((x, y));
            }
        }
    }
    if pairs.is_empty() && na.len() == 1 && nb.len() == 1 {
        pairs.push((&na[0], &nb[0]));
    }
    pairs
        .into_iter()
        .filter(|(x, y)| {
            let step_differs = match (x.epsilon.value, y.epsilon.value) {
                (Some(u), Some(v)) => ((u - v) / u).abs() > 1e-6,
                _ => x.epsilon.expr != y.epsilon.expr,
            };
            family(x.estimator) != family(y.estimator) || step_differs
        })
        .map(|(x, y)| EstimatorDelta {
            function: x.name.clone(),
            original: form_step(x),
            rewritten: form_step(y),
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::image::RgbaImage;

    fn image(rgb: [u8; 3], n: usize) -> RgbaImage {
        RgbaImage {
            width: n as u32,
            height: 1,
            pixels: (0..n).flat_map(|_| [rgb[0], rgb[1], rgb[2], 255]).collect(),
        }
    }

    #[test]
    fn psnr_and_mean_of_a_known_difference() {
        let a = image([100, 100, 100], 4);
        let same = colour_difference(&a, &a);
        assert_eq!((same.mean, same.psnr_db), (0.0, None));
        // Every channel off by 5: MSE 25, PSNR = 10 log10(65025 / 25) = 34.15 dB.
        let b = image([105, 95, 105], 4);
        let d = colour_difference(&a, &b);
        assert_eq!(d.mean, 5.0);
        assert!((d.psnr_db.unwrap() - 34.151).abs() < 1e-3, "{d:?}");
        // Alpha is not part of the picture.
        let mut c = a.clone();
        c.pixels[3] = 0;
        assert_eq!(colour_difference(&a, &c).psnr_db, None);
    }
}
