//! SN002: a central difference whose offsets do not mirror.

use super::{axis_name, Context, Rule};
use crate::analysis::geometry::Family;
use crate::analysis::NormalFunction;
use crate::diagnostic::{Diagnostic, Severity};

pub struct CentralAsymmetric;

const EXPLANATION: &str = "\
## What it does
Checks a central-difference normal: each axis must be sampled once at `+h` and once at `-h`
with the same `h` on every axis, and component `k` of the result must be
`f(p + h·eₖ) - f(p - h·eₖ)`.

## Why is this bad?
Central differences are second-order accurate only because the two samples of an axis mirror
each other: the `h²` terms cancel. With a missing or repeated sample, a swizzle that points
along another axis, or different offsets on the two sides, the cancellation is gone and the
estimate is first-order at best; with different `h` per axis the normal tilts towards the axis
with the smallest offset, and a component that differences the wrong axis is simply wrong.

## Example
```glsl
vec2 e = vec2(0.001, 0.0);
return normalize(vec3(map(p + e.xyy) - map(p - e.xyy),
                      map(p + e.yxy) - map(p - e.yxy),
                      map(p + e.yyx) - map(p - e.yxy)));   // z differences the y sample
```
Use instead:
```glsl
                      map(p + e.yyx) - map(p - e.yyx)));
```
";

impl Rule for CentralAsymmetric {
    fn code(&self) -> &'static str {
        "SN002"
    }
    fn name(&self) -> &'static str {
        "central-asymmetric"
    }
    fn severity(&self) -> Severity {
        Severity::Error
    }
    fn summary(&self) -> &'static str {
        "central difference whose axes or offsets do not mirror"
    }
    fn explanation(&self) -> &'static str {
        EXPLANATION
    }

    fn check(&self, ctx: &Context<'_>, n: &NormalFunction) -> Vec<Diagnostic> {
        let g = &n.geometry;
        if !super::misshapen(ctx, n, Family::Central) {
            return Vec::new();
        }
        // Help text speaks of the user's own function and position.
        let (f, p) = (&n.sdf.callee, &n.position_param);
        let reframed = g.is_signed_permutation();
        let diag = |message: String, span, label: &str, help: &str| {
            super::axis_finding(self, reframed, message, span, label, help)
        };
        // Each axis: one sample on each side.
        let at = |axis: usize, sign: i8| -> Vec<&crate::analysis::geometry::Tap> {
            g.taps
                .iter()
                .filter(|t| t.axis() == Some((axis, sign)))
                .collect()
        };
        let sides: Vec<(usize, i8)> = (0..3).flat_map(|a| [(a, 1i8), (a, -1i8)]).collect();
        let missing: Vec<(usize, i8)> = sides
            .iter()
            .copied()
            .filter(|&(a, s)| at(a, s).is_empty())
            .collect();
        let step = g
            .taps
            .iter()
            .find(|t| t.axis().is_some())
            .map_or(1.0, |t| t.length());
        let toward = |(axis, sign): (usize, i8)| {
            let mut want = [0.0; 3];
            want[axis] = sign as f64 * step;
            want
        };
        // A sample offset along two axes (`p + e.yxx` for `e.yxy`): it should be at the side no
        // other sample covers.
        if let (Some(stray), [only]) = (g.stray, missing.as_slice()) {
            let tap = g.taps.iter().find(|t| t.sample == stray).expect("a tap");
            let axes: Vec<&str> = (0..3)
                .filter(|&c| tap.k[c] != 0.0)
                .map(|c| ["x", "y", "z"][c])
                .collect();
            let (message, help) = match super::respell::respelled(ctx, n, stray, toward(*only)) {
                Some(r) => (
                    format!(
                        "the sample `{}` is offset along {} at once; the {} sample should be `{}`",
                        r.written,
                        axes.join(" and "),
                        axis_name(only.0, only.1),
                        r.meant
                    ),
                    format!(
                        "`{}`: a central difference moves one axis per sample",
                        r.meant
                    ),
                ),
                None => (
                    format!(
                        "a sample is offset along {} at once; it should be at {}",
                        axes.join(" and "),
                        axis_name(only.0, only.1)
                    ),
                    format!(
                        "offset it along {} only: a central difference moves one axis per sample",
                        axis_name(only.0, only.1)
                    ),
                ),
            };
            return diag(
                message,
                ctx.sample_span(n, stray),
                "offset on two axes",
                &help,
            );
        }
        if let Some(&(axis, sign)) = sides.iter().find(|&&(a, s)| at(a, s).len() > 1) {
            let dup = at(axis, sign)[1];
            let (message, help) = match missing.first() {
                Some(&(ma, ms)) => (
                    format!(
                        "central difference samples {} twice and never {}",
                        axis_name(axis, sign),
                        axis_name(ma, ms)
                    ),
                    match super::respell::respelled(ctx, n, dup.sample, toward((ma, ms))) {
                        Some(r) => format!(
                            "`{}` repeats the {} sample; it should be `{}`",
                            r.written,
                            axis_name(axis, sign),
                            r.meant
                        ),
                        None => format!(
                            "this sample was probably meant to be at {}",
                            axis_name(ma, ms)
                        ),
                    },
                ),
                None => (
                    format!("central difference samples {} twice", axis_name(axis, sign)),
                    "sample each side of each axis once".to_string(),
                ),
            };
            return diag(
                message,
                ctx.sample_span(n, dup.sample),
                "repeated offset",
                &help,
            );
        }
        // An axis sampled on neither side whose component differences another axis's samples
        // (a heightfield's components swapped by a swizzle): name the mix-up, not the gap.
        if let Some(&(axis, _)) = missing.first() {
            let unsampled = missing.iter().filter(|m| m.0 == axis).count() == 2;
            let scale = g.m.iter().flatten().fold(0.0f64, |a, x| a.max(x.abs()));
            let other = (0..3).find(|&c| c != axis && g.m[axis][c].abs() > 1e-3 * scale);
            if let (true, Some(col), true) = (unsampled, other, g.linear) {
                return diag(
                    format!(
                        "the {} component differences the samples along {}, and nothing samples along {}",
                        ["x", "y", "z"][axis],
                        ["x", "y", "z"][col],
                        ["x", "y", "z"][axis]
                    ),
                    ctx.name_span(n),
                    "mismatched axes",
                    "the components are swapped: check the swizzle of the result",
                );
            }
        }
        if let Some(&(axis, sign)) = missing.first() {
            // The sample is there but nothing reads it (`distY1 - distX2` for `- distY2`).
            let unused = n.extra_samples.iter().copied().find(|&i| {
                let off = &n.interpretation.samples[i].offset;
                let k: Option<Vec<f64>> = off.iter().map(|c| c.ratio_to(&g.scale)).collect();
                k.is_some_and(|k| {
                    (0..3).all(|c| {
                        if c == axis {
                            k[c] * sign as f64 > 0.0
                        } else {
                            k[c] == 0.0
                        }
                    })
                })
            });
            if let Some(i) = unused {
                let text = ctx.sample_text(n, i);
                return diag(
                    format!(
                        "the {} sample `{text}` is computed but never used: the {} component differences another sample",
                        axis_name(axis, sign),
                        ["x", "y", "z"][axis]
                    ),
                    ctx.sample_span(n, i),
                    "never used",
                    &format!(
                        "the {} component should subtract this sample",
                        ["x", "y", "z"][axis]
                    ),
                );
            }
            return diag(
                format!(
                    "central difference has no sample at {}",
                    axis_name(axis, sign)
                ),
                ctx.name_span(n),
                "asymmetric central difference",
                &format!("sample both sides of every axis: {f}({p} + h·eₖ) - {f}({p} - h·eₖ) for k = x, y, z"),
            );
        }
        // Mirrored pairs at the same distance, the same on every axis.
        let len = |axis: usize, sign: i8| {
            g.taps
                .iter()
                .find(|t| t.axis() == Some((axis, sign)))
                .map(|t| t.length())
                .unwrap_or(0.0)
        };
        let show =
            |l: f64| crate::analysis::normal::render_scale(&g.scale.scale(l), &n.interpretation);
        for axis in 0..3 {
            let (a, b) = (len(axis, 1), len(axis, -1));
            if (a - b).abs() > 1e-3 * a.max(b) {
                let tap = g
                    .taps
                    .iter()
                    .find(|t| t.axis() == Some((axis, -1)))
                    .expect("checked above");
                return diag(
                    format!(
                        "the {} and {} offsets differ ({} and {})",
                        axis_name(axis, 1),
                        axis_name(axis, -1),
                        show(a),
                        show(b)
                    ),
                    ctx.sample_span(n, tap.sample),
                    "mismatched offset",
                    "use the same epsilon on both sides; the h² error cancels only for mirrored samples",
                );
            }
        }
        let x = len(0, 1);
        for axis in 1..3 {
            let a = len(axis, 1);
            if (a - x).abs() > 1e-3 * a.max(x) {
                let tap = g
                    .taps
                    .iter()
                    .find(|t| t.axis() == Some((axis, 1)))
                    .expect("checked above");
                return diag(
                    format!("axis {} uses a different epsilon than x ({} and {})", ["x", "y", "z"][axis], show(a), show(x)),
                    ctx.sample_span(n, tap.sample),
                    "different epsilon per axis",
                    "use one epsilon for all axes; otherwise the normal tilts towards the axis with the smaller offset",
                );
            }
        }
        // Component k must difference the samples of axis k: first any component that reads
        // another axis, then one whose difference is reversed or unbalanced against the others.
        if g.linear && g.lambda().abs() > 0.0 {
            let scale = (0..3).map(|r| g.m[r][r].abs()).fold(0.0f64, f64::max);
            for (row, m) in g.m.iter().enumerate() {
                for (col, v) in m.iter().enumerate() {
                    if col != row && v.abs() > 1e-3 * scale {
                        return diag(
                            format!(
                                "the {} component differences the samples along {}",
                                ["x", "y", "z"][row],
                                ["x", "y", "z"][col]
                            ),
                            ctx.name_span(n),
                            "mismatched axes",
                            &format!(
                                "component k of the gradient is {f}({p} + h·eₖ) - {f}({p} - h·eₖ)"
                            ),
                        );
                    }
                }
            }
            // The sign most components take; the odd one out is reversed.
            let positive = (0..3).filter(|&r| g.m[r][r] > 0.0).count();
            let majority = if positive >= 2 { 1.0 } else { -1.0 };
            if let Some(row) = (0..3).find(|&r| g.m[r][r] * majority < 0.0) {
                let others: Vec<&str> = (0..3)
                    .filter(|&r| r != row)
                    .map(|r| ["x", "y", "z"][r])
                    .collect();
                return diag(
                    format!(
                        "the {} component subtracts its two samples the other way round from {}",
                        ["x", "y", "z"][row],
                        others.join(" and ")
                    ),
                    ctx.name_span(n),
                    "reversed difference",
                    &format!(
                        "swap the two samples of the {} component",
                        ["x", "y", "z"][row]
                    ),
                );
            }
            let typical = {
                let mut d: Vec<f64> = (0..3).map(|r| g.m[r][r].abs()).collect();
                d.sort_by(f64::total_cmp);
                d[1]
            };
            for row in 0..3 {
                if (g.m[row][row].abs() - typical).abs() > 1e-3 * typical || g.imbalance() > 1e-3 {
                    let row = if g.imbalance() > 1e-3 {
                        (0..3)
                            .find(|&r| g.s[r].abs() > 1e-3 * typical)
                            .unwrap_or(row)
                    } else {
                        row
                    };
                    return diag(
                        format!(
                            "the {} component is not the difference of its two samples",
                            ["x", "y", "z"][row]
                        ),
                        ctx.name_span(n),
                        "unbalanced difference",
                        &format!(
                            "component k of the gradient is {f}({p} + h·eₖ) - {f}({p} - h·eₖ)"
                        ),
                    );
                }
            }
        }
        Vec::new()
    }
}
