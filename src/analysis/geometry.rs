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
    /// Offsets in one plane only, with the result's component along the remaining ("up") axis
    /// a sample-free constant such as `2.0*e.x` or `eps`: the normal of a heightfield
    /// `y = h(x, z)` (or of `f = p.y - h(p.xz)`, whose derivative along y is 1). See
    /// [`Geometry::up`].
    Heightfield,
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
    /// The axis a heightfield normal does not sample (its y component is set, not measured).
    pub up: Option<usize>,
    /// The sign of a heightfield normal's set component (`+1` for `2.0*e.x`, with the step
    /// read as positive); `None` without [`Geometry::up`] or when it cannot be told.
    pub up_sign: Option<i8>,
    /// A scalar parameter that stands in for the centre sample: it enters each component with
    /// minus the weight of that component's samples (`len - map(p - e.xyy)`, `vec3(...) - d`),
    /// so the estimator is balanced when the caller passes `f(p)`, which it does (the march's
    /// last distance, a `map(p)` of its own).
    pub centre_param: Option<String>,
    /// Result components that are zero (`vec3(fx, fy, 0.0)`).
    pub zero_comps: [bool; 3],
    /// The one sample (index into the interpretation) of an axis form that is offset along
    /// two axes by the step (`p - e.yxx` beside `e.xyy` and `e.yyx`): a swizzle typo.
    pub stray: Option<usize>,
    /// With a [`Geometry::stray`] sample: the axis that no sample moves along (the stray
    /// included) and whose result component is set to a constant of the step, as a
    /// heightfield's `2.0*e` is (`hf(p.x - e, p.z + e)` for `hf(p.x, p.z + e)`): the stray then
    /// belongs to the plane's differences, not to that axis.
    pub stray_up: Option<usize>,
}

impl Geometry {
    /// The samples' distance from the evaluation point, in units of `scale`: [`Geometry::radius`],
    /// or where the samples lie at different distances the first nonzero one.
    pub fn sample_radius(&self) -> f64 {
        self.radius.unwrap_or_else(|| {
            self.taps
                .iter()
                .map(|t| t.length())
                .find(|l| *l > 0.0)
                .unwrap_or(0.0)
        })
    }

    /// The axes the estimator measures: all three, or the two of a heightfield's plane.
    pub fn measured_axes(&self) -> Vec<usize> {
        (0..3).filter(|a| Some(*a) != self.up).collect()
    }

    /// `λ` of `M ≈ λI` (over the measured axes).
    pub fn lambda(&self) -> f64 {
        let axes = self.measured_axes();
        axes.iter().map(|&a| self.m[a][a]).sum::<f64>() / axes.len() as f64
    }

    /// `‖M − λI‖ / ‖M‖` over the measured axes: 0 for an isotropic estimator.
    pub fn anisotropy(&self) -> f64 {
        let l = self.lambda();
        let mut dev = 0.0;
        let mut total = 0.0;
        let axes = self.measured_axes();
        for &r in &axes {
            for &c in &axes {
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
        let axes = self.measured_axes();
        let s = axes.iter().map(|&a| self.s[a].powi(2)).sum::<f64>().sqrt();
        if total == 0.0 {
            0.0
        } else {
            s / total
        }
    }

    /// `true` when the estimator is consistent: `S = 0`, `M = λI`, `λ > 0`. A heightfield
    /// normal may have either sign of `λ`: differencing a height (`h(p - e) - h(p + e)`) and
    /// differencing a distance `p.y - h` (`f(p + e) - f(p)`) are both right.
    pub fn is_consistent(&self) -> bool {
        let sign_ok = if self.up.is_some() {
            self.lambda() != 0.0
        } else {
            self.lambda() > 0.0
        };
        self.linear && self.imbalance() < 1e-3 && self.anisotropy() < 1e-3 && sign_ok
    }

    /// A heightfield normal's two horizontal differences, when each component of the plane is
    /// a whole difference along its own axis, balanced, of one magnitude: per plane axis (in
    /// order), the axis and the direction it is differenced in (`1` for `h(x + e) - h(x - e)`
    /// or `h(x + e) - h`, `-1` for the reverse). `None` for anything else, which is another
    /// finding's or none.
    pub fn heightfield_slopes(&self) -> Option<[(usize, i8); 2]> {
        let up = self.up?;
        if !self.linear || self.imbalance() >= 1e-3 {
            return None;
        }
        let [a, b] = match up {
            0 => [1, 2],
            1 => [0, 2],
            _ => [0, 1],
        };
        let (da, db) = (self.m[a][a], self.m[b][b]);
        let magnitude = da.abs().max(db.abs());
        let across = self.m[a][b].abs().max(self.m[b][a].abs());
        if magnitude == 0.0
            || (da.abs() - db.abs()).abs() > 1e-3 * magnitude
            || across > 1e-3 * magnitude
        {
            return None;
        }
        let sign = |d: f64| if d > 0.0 { 1 } else { -1 };
        Some([(a, sign(da)), (b, sign(db))])
    }

    /// Whether the estimator is the gradient with its axes swapped or flipped: balanced
    /// (`S = 0`), linear, and `M` a signed permutation times one magnitude (every component a
    /// full difference along one axis, no two along the same). Such a result is a normal in
    /// another frame (`-(n.z, n.y, n.x)`, a z flipped by `-vec3(0, 0, -eps)`): wrong for the
    /// lighting unless that frame is the author's, which nothing in the function can show.
    pub fn is_signed_permutation(&self) -> bool {
        if !self.linear || self.up.is_some() || self.imbalance() >= 1e-3 {
            return false;
        }
        let magnitude = self.m.iter().flatten().fold(0.0f64, |a, x| a.max(x.abs()));
        if magnitude == 0.0 {
            return false;
        }
        let mut used = [false; 3];
        for row in &self.m {
            let big: Vec<usize> = (0..3)
                .filter(|&c| row[c].abs() > 1e-3 * magnitude)
                .collect();
            let [c] = big.as_slice() else {
                return false;
            };
            if used[*c] || (row[*c].abs() - magnitude).abs() > 1e-3 * magnitude {
                return false;
            }
            used[*c] = true;
        }
        true
    }

    /// Whether the estimator is consistent once its result components are taken in the order
    /// `rows` (component `r` of the normal used is component `rows[r]` of this result).
    pub fn consistent_with_rows(&self, rows: [usize; 3]) -> bool {
        let mut g = self.clone();
        for (r, &from) in rows.iter().enumerate() {
            g.m[r] = self.m[from];
            g.s[r] = self.s[from];
        }
        g.up = self.up.and_then(|u| rows.iter().position(|&r| r == u));
        g.is_consistent()
    }

    /// Whether some reordering of the result components is consistent: a normal written in
    /// another frame (`normalize(n).zyx`).
    pub fn consistent_reordered(&self) -> bool {
        const ORDERS: [[usize; 3]; 6] = [
            [0, 1, 2],
            [0, 2, 1],
            [1, 0, 2],
            [1, 2, 0],
            [2, 0, 1],
            [2, 1, 0],
        ];
        ORDERS.iter().any(|&o| self.consistent_with_rows(o))
    }

    /// The rank (0 to 3) of the differences between the sample offsets: 0 when every sample
    /// is at the same point, 1 when they lie on one line. A gradient estimator needs offsets
    /// that span the space it measures (2 for a heightfield, 3 otherwise).
    pub fn offset_rank(&self) -> usize {
        let Some(first) = self.taps.first() else {
            return 0;
        };
        let rows: Vec<[f64; 3]> = self.taps[1..]
            .iter()
            .map(|t| {
                [
                    t.k[0] - first.k[0],
                    t.k[1] - first.k[1],
                    t.k[2] - first.k[2],
                ]
            })
            .collect();
        rank(rows)
    }

    /// `true` for the curl of a field (or another mix of its partial derivatives) rather than
    /// its gradient: no component measures its own axis, each differences the samples of
    /// others (`vec3(fy, -fx, 0)`, curl noise). A typo in a normal leaves the other
    /// components measuring their own axes.
    pub fn is_curl(&self) -> bool {
        let scale = self.m.iter().flatten().fold(0.0f64, |a, x| a.max(x.abs()));
        if !self.linear || scale == 0.0 {
            return false;
        }
        (0..3).all(|i| self.m[i][i].abs() <= 1e-6 * scale)
    }

    /// `true` for the gradient of a function of two coordinates, with the third component
    /// zero: no sample is offset along that axis and the result has nothing there
    /// (`vec3(fx, fy, 0.0)`, the 2D bump of a screen-space texture). A heightfield normal sets
    /// that component instead, to the step.
    pub fn is_planar_gradient(&self) -> bool {
        self.linear
            && self.up.is_none()
            && !self.taps.is_empty()
            && (0..3).any(|a| self.zero_comps[a] && self.taps.iter().all(|t| t.k[a] == 0.0))
    }

    /// `true` when some component of the result combines samples with opposite signs: a
    /// difference. Vector helpers (`vec3(hash(p), hash(p + 1.5), hash(p + 2.5))`) never do.
    pub fn differences(&self) -> bool {
        (0..3).any(|c| {
            let pos = self.taps.iter().any(|t| t.weight[c] > 0.0);
            let neg = self.taps.iter().any(|t| t.weight[c] < 0.0);
            pos && neg
        })
    }

    /// `true` when each result component is exactly one sample, taken along that component's
    /// axis: the forward difference that skips the centre (`vec3(f(p + e.xyy), f(p + e.yxy),
    /// f(p + e.yyx))`), or its reverse.
    pub fn skips_centre(&self) -> bool {
        // All on one side, all of one sign: `f(p + e)` (the usual shortcut) or `f(p - e)` (its
        // mirror, an inward normal too).
        let side = self.taps.first().and_then(Tap::axis).map_or(1, |a| a.1);
        let sign = self
            .taps
            .first()
            .map_or(1.0, |t| t.weight.iter().sum::<f64>().signum());
        self.linear
            && self.centre_param.is_none()
            && self.taps.len() == 3
            && self.taps.iter().all(|t| {
                t.axis().is_some_and(|(a, s)| {
                    s == side
                        && t.weight[a] * sign > 0.0
                        && (0..3).all(|c| c == a || t.weight[c] == 0.0)
                })
            })
            && (0..3).all(|a| {
                self.taps
                    .iter()
                    .filter(|t| t.axis().map(|x| x.0) == Some(a))
                    .count()
                    == 1
            })
    }
}

/// Rank of a set of 3-vectors by Gaussian elimination, with a tolerance relative to the
/// largest entry.
fn rank(mut rows: Vec<[f64; 3]>) -> usize {
    let scale = rows
        .iter()
        .flat_map(|r| r.iter())
        .fold(0.0f64, |m, x| m.max(x.abs()));
    if scale == 0.0 {
        return 0;
    }
    let tol = 1e-6 * scale;
    let mut rank = 0;
    for col in 0..3 {
        let Some(pivot) =
            (rank..rows.len()).max_by(|&a, &b| rows[a][col].abs().total_cmp(&rows[b][col].abs()))
        else {
            break;
        };
        if rows[pivot][col].abs() <= tol {
            continue;
        }
        rows.swap(rank, pivot);
        let p = rows[rank];
        for r in rows.iter_mut().skip(rank + 1) {
            let f = r[col] / p[col];
            for c in 0..3 {
                r[c] -= f * p[c];
            }
        }
        rank += 1;
    }
    rank
}

pub fn norm(v: &[f64; 3]) -> f64 {
    (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt()
}

/// Builds the geometry of `samples` (indices into the interpretation) against `result`.
pub fn analyse(interp: &Interpretation, samples: &[usize], result: Option<&Value>) -> Geometry {
    // `scale` is kept when there is one, so that an epsilon the offsets do not share (`d.x`
    // beside `d.y`) reads as that expression rather than as zero.
    let unknown = |scale: Poly| Geometry {
        family: Family::Unknown,
        taps: Vec::new(),
        scale,
        radius: None,
        linear: false,
        m: [[0.0; 3]; 3],
        s: [0.0; 3],
        up: None,
        up_sign: None,
        centre_param: None,
        zero_comps: [false; 3],
        stray: None,
        stray_up: None,
    };
    let offsets: Vec<&[Poly; 3]> = samples.iter().map(|&i| &interp.samples[i].offset).collect();
    let Some(scale) = offsets
        .iter()
        .flat_map(|o| o.iter())
        .find(|p| !p.is_zero())
        .cloned()
    else {
        return unknown(Poly::zero());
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
                None => return unknown(scale),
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
    // Terms that are one scalar parameter, per parameter and component: a centre sample
    // passed in (see `Geometry::centre_param`).
    let mut params: Vec<(super::poly::AtomId, [f64; 3])> = Vec::new();
    if let Some(comps) = comps {
        for (c, comp) in comps.iter().enumerate() {
            for (mono, coef) in comp.terms() {
                let sample_atoms: Vec<_> = mono
                    .0
                    .iter()
                    .filter(|(a, _)| interp.atoms.uses_samples(*a))
                    .collect();
                match sample_atoms.as_slice() {
                    [] => {
                        if let [(a, 1)] = mono.0.as_slice() {
                            if matches!(interp.atoms.get(*a), Atom::Param(_)) {
                                match params.iter_mut().find(|(b, _)| b == a) {
                                    Some((_, w)) => w[c] += coef,
                                    None => {
                                        let mut w = [0.0; 3];
                                        w[c] = *coef;
                                        params.push((*a, w));
                                    }
                                }
                            }
                        }
                    }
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

    // The same axis offset sampled twice into the same components (a macro that repeats the
    // sample, `tex(p) + tex(p)*k`) is one tap of the summed weight. Repeats into other
    // components, and a tetrahedron vertex written twice, are kept apart: typos the rules
    // must see.
    let mut merged: Vec<Tap> = Vec::with_capacity(taps.len());
    for t in taps {
        let parallel = |a: &[f64; 3], b: &[f64; 3]| {
            let dot: f64 = (0..3).map(|i| a[i] * b[i]).sum();
            dot > 0.0 && (dot * dot - norm(a).powi(2) * norm(b).powi(2)).abs() <= 1e-9 * dot * dot
        };
        match merged
            .iter_mut()
            .find(|m| m.k == t.k && t.corner().is_none() && parallel(&m.weight, &t.weight))
        {
            Some(m) => (0..3).for_each(|c| m.weight[c] += t.weight[c]),
            None => merged.push(t),
        }
    }
    let taps = merged;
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

    // A parameter that balances every component the samples leave unbalanced stands for the
    // centre sample.
    let mut centre_param = None;
    if linear {
        let balances = |w: &[f64; 3]| {
            let total: f64 = taps.iter().map(|t| norm(&t.weight)).sum();
            total > 0.0
                && s.iter().any(|x| x.abs() > 1e-6 * total)
                && (0..3).all(|c| (s[c] + w[c]).abs() <= 1e-6 * total)
        };
        if let Some((a, w)) = params.iter().find(|(_, w)| balances(w)) {
            centre_param = Some(interp.atoms.name(*a));
            for c in 0..3 {
                s[c] += w[c];
            }
        }
    }
    let zero_comps = match comps {
        Some(comps) => [0, 1, 2].map(|c| comps[c].is_zero()),
        None => [false; 3],
    };
    let lengths: Vec<f64> = taps.iter().map(Tap::length).filter(|l| *l > 0.0).collect();
    let radius = lengths
        .first()
        .copied()
        .filter(|l0| lengths.iter().all(|l| (l - l0).abs() <= 1e-3 * l0));

    let off_centre: Vec<&Tap> = taps.iter().filter(|t| !t.is_centre()).collect();
    let up = comps.and_then(|comps| heightfield_up(interp, &off_centre, comps));
    let up_sign = up
        .zip(comps)
        .and_then(|(u, comps)| set_sign(&comps[u], &scale));
    // One sample offset along two axes by the others' step, where every other sample is on one
    // axis: the swizzle typo `p - e.yxx` for `e.yxy`. The estimator is still an axis form,
    // with that sample the rules name.
    let on_axis = off_centre.iter().filter(|t| t.axis().is_some()).count();
    let stray = (on_axis >= 2 && on_axis + 1 == off_centre.len())
        .then(|| off_centre.iter().find(|t| t.axis().is_none()))
        .flatten()
        .filter(|t| {
            let step = off_centre
                .iter()
                .find(|o| o.axis().is_some())
                .map_or(0.0, |o| o.length());
            let nonzero: Vec<f64> = t.k.iter().copied().filter(|x| *x != 0.0).collect();
            nonzero.len() == 2
                && nonzero
                    .iter()
                    .all(|x| (x.abs() - step).abs() <= 1e-6 * step)
        })
        .map(|t| t.sample);
    let stray_up = stray.and(comps).and_then(|comps| {
        (0..3).find(|&u| off_centre.iter().all(|t| t.k[u] == 0.0) && is_set(interp, &comps[u]))
    });
    // A heightfield with one sample on both axes of its plane is still a heightfield (SN003
    // names the sample).
    let family = if up.is_some() || stray_up.is_some() {
        Family::Heightfield
    } else if !off_centre.is_empty() && off_centre.iter().all(|t| t.corner().is_some()) {
        Family::Tetrahedron
    } else if !off_centre.is_empty()
        && off_centre
            .iter()
            .all(|t| t.axis().is_some() || Some(t.sample) == stray)
    {
        let positive = off_centre
            .iter()
            .filter(|t| t.axis().is_some_and(|a| a.1 > 0))
            .count();
        let negative = on_axis - positive;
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
        up,
        up_sign,
        centre_param,
        zero_comps,
        stray,
        stray_up,
    }
}

/// The unsampled axis of a heightfield normal: no offset has a component along it, the other
/// two axes are both sampled, and the result's component along it is a non-zero value made of
/// constants and epsilons only (`2.0*e.x`, `eps`, `4*e*e` from a cross product of tangents).
fn heightfield_up(interp: &Interpretation, off_centre: &[&Tap], comps: &[Poly]) -> Option<usize> {
    if off_centre.is_empty() || off_centre.iter().any(|t| t.axis().is_none()) {
        return None;
    }
    (0..3).find(|&up| {
        let flat = off_centre.iter().all(|t| t.k[up] == 0.0);
        let spans = (0..3)
            .filter(|&a| a != up)
            .all(|a| off_centre.iter().any(|t| t.axis().map(|x| x.0) == Some(a)));
        flat && spans && is_set(interp, &comps[up])
    })
}

/// Whether a result component is set rather than measured: non-zero, and made of constants and
/// epsilons only (`2.0*e.x`, `eps`).
fn is_set(interp: &Interpretation, comp: &Poly) -> bool {
    !comp.is_zero()
        && !comp.any_atom(|a| interp.atoms.uses_samples(a) || interp.atoms.uses_position(a))
}

/// The sign of a sample-free component against the step `scale` (read as positive): of a
/// constant (`1.0`), a multiple of the step (`2.0*e.x`) or of its square (`4*e*e`, a cross
/// product of the tangents). `None` for anything else, whose sign depends on values unknown.
fn set_sign(comp: &Poly, scale: &Poly) -> Option<i8> {
    let k = comp
        .as_const()
        .or_else(|| comp.ratio_to(scale))
        .or_else(|| comp.ratio_to(&scale.mul(scale)?))?;
    (k != 0.0).then_some(if k > 0.0 { 1 } else { -1 })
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
