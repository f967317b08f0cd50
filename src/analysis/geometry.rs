//! What an estimator computes, from its samples and its result: the offset directions, the
//! common epsilon, the weight of each sample in the result, and the linear response.
//!
//! For `f(p + h·k_i) ≈ f(p) + h·∇f·k_i` the result `Σ w_i f(p + h·k_i)` is
//! `f(p)·S + h·M·∇f` with `S = Σ w_i` and `M = Σ w_i k_iᵀ`. A consistent gradient estimator has
//! `S = 0` and `M = λI` with `λ > 0`; every mistake the rules report (a wrong vertex, a
//! mismatched axis, a missing centre sample) shows up as a violation of one of those.

use super::eval::Interpretation;
use super::poly::{Atom, Poly};
use super::value::Value;

/// The sample pattern, before any judgement of whether it is right.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Family {
    /// Offsets along the axes, mostly one sign: forward differences (or their reverse).
    Forward,
    /// Offsets along the axes in both directions.
    Central,
    /// Offsets to cube corners `(±1, ±1, ±1)`.
    Tetrahedron,
    /// Anything else, or offsets that are not one epsilon times constant vectors.
    Unknown,
}

/// One sample of the estimator's SDF, as the geometry sees it.
#[derive(Debug, Clone)]
pub struct Tap {
    /// Index into [`Interpretation::samples`].
    pub sample: usize,
    /// Offset in units of the common epsilon scale `P0` (see [`Geometry::scale`]).
    pub k: [f64; 3],
    /// Weight of this sample in each result component (non-sample atoms set to 1).
    pub weight: [f64; 3],
}

impl Tap {
    pub fn length(&self) -> f64 {
        norm(&self.k)
    }

    pub fn is_centre(&self) -> bool {
        self.length() == 0.0
    }

    /// Unit direction of the offset (zero for the centre).
    pub fn direction(&self) -> [f64; 3] {
        let l = self.length();
        if l == 0.0 {
            [0.0; 3]
        } else {
            [self.k[0] / l, self.k[1] / l, self.k[2] / l]
        }
    }

    /// `Some((axis, sign))` when the offset is along one axis.
    pub fn axis(&self) -> Option<(usize, i8)> {
        let d = self.direction();
        let i = (0..3).find(|&i| (d[i].abs() - 1.0).abs() < 1e-6)?;
        Some((i, if d[i] > 0.0 { 1 } else { -1 }))
    }

    /// `Some(signs)` when the offset points at a cube corner.
    pub fn corner(&self) -> Option<[i8; 3]> {
        let d = self.direction();
        let c = 1.0 / 3f64.sqrt();
        d.iter()
            .all(|x| (x.abs() - c).abs() < 2e-3)
            .then(|| d.map(|x| if x > 0.0 { 1 } else { -1 }))
    }
}

/// The estimator's geometry and linear response.
#[derive(Debug, Clone)]
pub struct Geometry {
    pub family: Family,
    pub taps: Vec<Tap>,
    /// The common scalar factor of every offset (one of the offset components as written).
    pub scale: Poly,
    /// The distance from the evaluation point to the (non-centre) samples, in units of
    /// `scale`; `None` when the samples are at different distances.
    pub radius: Option<f64>,
    /// `true` when the result is a linear combination of the samples.
    pub linear: bool,
    /// `Σ w_i k_iᵀ`, rows are result components.
    pub m: [[f64; 3]; 3],
    /// `Σ w_i`.
    pub s: [f64; 3],
}

impl Geometry {
    /// `λ` of `M ≈ λI`.
    pub fn lambda(&self) -> f64 {
        (self.m[0][0] + self.m[1][1] + self.m[2][2]) / 3.0
    }

    /// `‖M − λI‖ / ‖M‖`: 0 for an isotropic estimator.
    pub fn anisotropy(&self) -> f64 {
        let l = self.lambda();
        let mut dev = 0.0;
        let mut total = 0.0;
        for r in 0..3 {
            for c in 0..3 {
                let ideal = if r == c { l } else { 0.0 };
                dev += (self.m[r][c] - ideal).powi(2);
                total += self.m[r][c].powi(2);
            }
        }
        if total == 0.0 {
            1.0
        } else {
            (dev / total).sqrt()
        }
    }

    /// `‖S‖ / Σ‖w_i‖`: 0 when a constant offset of the field cancels out.
    pub fn imbalance(&self) -> f64 {
        let total: f64 = self.taps.iter().map(|t| norm(&t.weight)).sum();
        if total == 0.0 {
            0.0
        } else {
            norm(&self.s) / total
        }
    }

    /// `true` when the estimator is consistent: `S = 0`, `M = λI`, `λ > 0`.
    pub fn is_consistent(&self) -> bool {
        self.linear && self.imbalance() < 1e-3 && self.anisotropy() < 1e-3 && self.lambda() > 0.0
    }
}

pub fn norm(v: &[f64; 3]) -> f64 {
    (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt()
}

/// Builds the geometry of `samples` (indices into the interpretation) against `result`.
pub fn analyse(interp: &Interpretation, samples: &[usize], result: Option<&Value>) -> Geometry {
    let unknown = |taps: Vec<Tap>| Geometry {
        family: Family::Unknown,
        taps,
        scale: Poly::zero(),
        radius: None,
        linear: false,
        m: [[0.0; 3]; 3],
        s: [0.0; 3],
    };
    let offsets: Vec<&[Poly; 3]> = samples.iter().map(|&i| &interp.samples[i].offset).collect();
    let Some(scale) = offsets
        .iter()
        .flat_map(|o| o.iter())
        .find(|p| !p.is_zero())
        .cloned()
    else {
        return unknown(Vec::new());
    };
    // Directions are read against a positive scale, so `p - h` is a negative offset.
    let scale = match scale.terms().first() {
        Some((_, c)) if *c < 0.0 => scale.neg(),
        _ => scale,
    };
    let mut taps = Vec::with_capacity(samples.len());
    for (&sample, off) in samples.iter().zip(&offsets) {
        let mut k = [0.0; 3];
        for c in 0..3 {
            match off[c].ratio_to(&scale) {
                Some(r) => k[c] = r,
                None => return unknown(Vec::new()),
            }
        }
        taps.push(Tap {
            sample,
            k,
            weight: [0.0; 3],
        });
    }

    let comps = match result {
        Some(Value::Num { comps, .. }) if comps.len() == 3 => Some(comps),
        _ => None,
    };
    let mut linear = comps.is_some();
    if let Some(comps) = comps {
        for (c, comp) in comps.iter().enumerate() {
            for (mono, coef) in comp.terms() {
                let sample_atoms: Vec<_> = mono
                    .0
                    .iter()
                    .filter(|(a, _)| interp.atoms.uses_samples(*a))
                    .collect();
                match sample_atoms.as_slice() {
                    [] => {}
                    [(a, 1)] => match interp.atoms.get(*a) {
                        Atom::Sample(i) => {
                            let rest = mono.0.iter().filter(|(b, _)| b != a);
                            let mut w = *coef;
                            for (b, _) in rest {
                                if interp.atoms.uses_position(*b) {
                                    linear = false;
                                }
                            }
                            // Remaining atoms are epsilon scales and parameters: positive.
                            w *= 1.0;
                            match taps.iter_mut().find(|t| t.sample == *i) {
                                Some(t) => t.weight[c] += w,
                                None => linear = false,
                            }
                        }
                        _ => linear = false,
                    },
                    _ => linear = false,
                }
            }
        }
    }

    let mut m = [[0.0; 3]; 3];
    let mut s = [0.0; 3];
    for t in &taps {
        for (r, row) in m.iter_mut().enumerate() {
            s[r] += t.weight[r];
            for (c, cell) in row.iter_mut().enumerate() {
                *cell += t.weight[r] * t.k[c];
            }
        }
    }

    let lengths: Vec<f64> = taps.iter().map(Tap::length).filter(|l| *l > 0.0).collect();
    let radius = lengths
        .first()
        .copied()
        .filter(|l0| lengths.iter().all(|l| (l - l0).abs() <= 1e-3 * l0));

    let off_centre: Vec<&Tap> = taps.iter().filter(|t| !t.is_centre()).collect();
    let family = if !off_centre.is_empty() && off_centre.iter().all(|t| t.corner().is_some()) {
        Family::Tetrahedron
    } else if !off_centre.is_empty() && off_centre.iter().all(|t| t.axis().is_some()) {
        let positive = off_centre
            .iter()
            .filter(|t| t.axis().is_some_and(|a| a.1 > 0))
            .count();
        let negative = off_centre.len() - positive;
        if positive >= 2 && negative >= 2 {
            Family::Central
        } else {
            Family::Forward
        }
    } else {
        Family::Unknown
    };
    Geometry {
        family,
        taps,
        scale,
        radius,
        linear,
        m,
        s,
    }
}

/// The coefficient of sample `sample` in one result component, as a polynomial over the other
/// atoms (`0.5773*h` when the epsilon is folded into the weight).
pub fn weight_poly(interp: &Interpretation, comp: &Poly, sample: usize) -> Poly {
    let Some(atom) = interp.atoms.find(&Atom::Sample(sample)) else {
        return Poly::zero();
    };
    let mut out = Poly::zero();
    for (mono, coef) in comp.terms() {
        if mono.0.iter().any(|&(a, e)| a == atom && e == 1) {
            let rest =
                super::poly::Monomial(mono.0.iter().copied().filter(|(a, _)| *a != atom).collect());
            let term = Poly::from_term(rest, *coef);
            out = out.add(&term).unwrap_or(out);
        }
    }
    out
}
