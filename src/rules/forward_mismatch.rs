//! SN003: a forward difference with mismatched axes or without its centre sample.

use super::{axis_name, Context, Rule};
use crate::analysis::geometry::Family;
use crate::analysis::NormalFunction;
use crate::diagnostic::{Diagnostic, Severity};

pub struct ForwardMismatch;

const EXPLANATION: &str = "\
## What it does
Checks a forward (or reverse-offset forward) difference: one sample per axis on the same side,
`f(p)` subtracted from each, and component `k` of the result built from the sample along
axis `k`. It also names the one sample of a heightfield normal that moves along both axes of
its plane at once (`h(p.x - e, p.z + e)` for `h(p.x, p.z + e)`), in the coordinates the
function is called with.

## Why is this bad?
`f(p + h·eₖ) - f(p)` is `h·∂f/∂xₖ + O(h²)`. Without the subtraction each component carries
`f(p)` itself, which is about as large as the surface distance where the normal is taken and
dominates the `h·∂f` term: the normal swings with every march step. A component built from
another axis's sample (a swizzle typo such as `e.xyy` twice) gives a normal that is wrong by a
constant rotation, and a sample on the wrong side flips that component.

## Example
```glsl
vec2 e = vec2(0.001, 0.0);
return normalize(vec3(map(p + e.xyy), map(p + e.yxy), map(p + e.yyx)));  // no - map(p)
```
Use instead:
```glsl
float d = map(p);
return normalize(vec3(map(p + e.xyy) - d, map(p + e.yxy) - d, map(p + e.yyx) - d));
```
";

impl Rule for ForwardMismatch {
    fn code(&self) -> &'static str {
        "SN003"
    }
    fn name(&self) -> &'static str {
        "forward-mismatch"
    }
    fn severity(&self) -> Severity {
        Severity::Error
    }
    fn summary(&self) -> &'static str {
        "forward difference with mismatched axes or without the centre sample subtracted"
    }
    fn explanation(&self) -> &'static str {
        EXPLANATION
    }

    fn check(&self, ctx: &Context<'_>, n: &NormalFunction) -> Vec<Diagnostic> {
        let g = &n.geometry;
        let stray_heightfield =
            g.stray_up.is_some() && super::misshapen(ctx, n, Family::Heightfield);
        if !super::misshapen(ctx, n, Family::Forward) && !stray_heightfield {
            return Vec::new();
        }
        // Help text speaks of the user's own function and position.
        let (f, p) = (&n.sdf.callee, &n.position_param);
        let reframed = g.is_signed_permutation();
        let diag = |message, span, label, help: &str| {
            super::axis_finding(self, reframed, message, span, label, help)
        };
        let side = if n.estimator == crate::analysis::Estimator::ReverseForward {
            -1
        } else {
            1
        };
        // The axis no sample lies along, if one.
        let unsampled =
            (0..3).find(|&a| !g.taps.iter().any(|t| t.axis().is_some_and(|x| x.0 == a)));
        let step = g
            .taps
            .iter()
            .find(|t| t.axis().is_some())
            .map_or(1.0, |t| t.length());
        // A heightfield's sample offset along both axes of its plane (`hf(p.x - e, p.z + e)`):
        // it belongs to the plane's differences, not to the axis whose component is set.
        if let (Some(stray), Some(_)) = (g.stray, g.stray_up) {
            return heightfield_stray(ctx, n, stray)
                .map(|(message, help)| {
                    diag(
                        message,
                        ctx.sample_span(n, stray),
                        "offset on two axes",
                        &help,
                    )
                })
                .unwrap_or_default();
        }
        // A sample offset along two axes (`p - e.yxx` for `e.yxy`): it should move along the
        // axis no other sample covers.
        if let (Some(stray), Some(axis)) = (g.stray, unsampled) {
            let tap = g.taps.iter().find(|t| t.sample == stray).expect("a tap");
            let mut want = [0.0; 3];
            want[axis] = if tap.k[axis] != 0.0 {
                tap.k[axis]
            } else {
                side as f64 * step
            };
            let axes: Vec<&str> = (0..3)
                .filter(|&c| tap.k[c] != 0.0)
                .map(|c| ["x", "y", "z"][c])
                .collect();
            let sign = if want[axis] > 0.0 { 1 } else { -1 };
            let (message, help) = match super::respell::respelled(ctx, n, stray, want) {
                Some(r) => (
                    format!(
                        "the sample `{}` is offset along {} at once; the {} sample should be `{}`",
                        r.written,
                        axes.join(" and "),
                        ["x", "y", "z"][axis],
                        r.meant
                    ),
                    format!(
                        "`{}`: a forward difference moves one axis per sample",
                        r.meant
                    ),
                ),
                None => (
                    format!(
                        "a sample is offset along {} at once; the {} sample should be at {}",
                        axes.join(" and "),
                        ["x", "y", "z"][axis],
                        axis_name(axis, sign)
                    ),
                    format!(
                        "offset it along {} only: a forward difference moves one axis per sample",
                        axis_name(axis, sign)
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
        for axis in 0..3 {
            let at: Vec<_> = g
                .taps
                .iter()
                .filter(|t| t.axis().is_some_and(|a| a.0 == axis))
                .collect();
            if at.is_empty() {
                return diag(
                    format!(
                        "forward difference has no sample along {}",
                        ["x", "y", "z"][axis]
                    ),
                    ctx.name_span(n),
                    "missing axis",
                    &format!("sample {f}({p} + h·eₖ) once for each axis k"),
                );
            }
            if at.len() > 1 {
                // The repeat was most likely meant for the axis nothing samples.
                let meant = unsampled.and_then(|m| {
                    let mut want = [0.0; 3];
                    want[m] = at[1].k[axis];
                    super::respell::respelled(ctx, n, at[1].sample, want).map(|r| (m, r))
                });
                let help = match &meant {
                    Some((m, r)) => format!(
                        "`{}` repeats the {} offset; the {} sample should be `{}`",
                        r.written,
                        ["x", "y", "z"][axis],
                        ["x", "y", "z"][*m],
                        r.meant
                    ),
                    None => "each axis needs its own offset (e.xyy, e.yxy, e.yyx)".to_string(),
                };
                return diag(
                    format!(
                        "forward difference samples the {} axis {} times",
                        ["x", "y", "z"][axis],
                        at.len()
                    ),
                    ctx.sample_span(n, at[1].sample),
                    "repeated axis",
                    &help,
                );
            }
            if let Some((_, sign)) = at[0].axis() {
                if sign != side {
                    let k = at[0].k;
                    let help = match super::respell::respelled(ctx, n, at[0].sample, k.map(|x| -x))
                    {
                        Some(r) => format!(
                            "it should be `{}`, on the side of the other samples",
                            r.meant
                        ),
                        None => {
                            "offset every axis in the same direction (or use a central difference)"
                                .to_string()
                        }
                    };
                    return diag(
                        format!(
                            "the {} sample is on the other side ({})",
                            ["x", "y", "z"][axis],
                            axis_name(axis, sign)
                        ),
                        ctx.sample_span(n, at[0].sample),
                        "offset on the wrong side",
                        &help,
                    );
                }
            }
        }
        if !g.linear {
            return Vec::new();
        }
        let lambda = g.lambda().abs();
        for (row, m) in g.m.iter().enumerate() {
            for (col, v) in m.iter().enumerate() {
                if col != row && v.abs() > 1e-3 * lambda {
                    return diag(
                        format!(
                            "the {} component uses the sample along {}",
                            ["x", "y", "z"][row],
                            ["x", "y", "z"][col]
                        ),
                        ctx.name_span(n),
                        "mismatched axes",
                        &format!("component k of the gradient is {f}({p} + h·eₖ) - {f}({p})"),
                    );
                }
            }
        }
        if g.imbalance() > 1e-3 {
            let has_centre = g.taps.iter().any(|t| t.is_centre());
            let centre_unused = n.extra_samples.iter().any(|&i| {
                n.interpretation.samples[i]
                    .offset
                    .iter()
                    .all(|c| c.is_zero())
            });
            let message = if has_centre {
                "the centre sample is not subtracted from every component".to_string()
            } else if g.skips_centre() {
                // The shortcut without `f(p)`, on purpose or with `f(p)` computed and left
                // unused: the same bias, which SN005 reports by its size.
                return Vec::new();
            } else if centre_unused {
                format!("the centre sample {f}({p}) is computed but never subtracted")
            } else {
                format!("the centre sample {f}({p}) is never subtracted")
            };
            return diag(
                message,
                ctx.name_span(n),
                "biased by the distance itself",
                &format!("subtract the centre sample {f}({p}) from each component"),
            );
        }
        Vec::new()
    }
}

/// The message and help for a heightfield sample offset along both axes of its plane. The
/// sample meant is the one whose side no other sample covers, keeping the stray's own offset
/// along that axis, where the stray's other offset repeats a covered side (`hf(p.x - e, p.z +
/// e)` beside `hf(p.x - e, p.z)`: meant `hf(p.x, p.z + e)`).
fn heightfield_stray(
    ctx: &Context<'_>,
    n: &NormalFunction,
    stray: usize,
) -> Option<(String, String)> {
    let g = &n.geometry;
    let tap = g.taps.iter().find(|t| t.sample == stray)?;
    let axes: Vec<usize> = (0..3).filter(|&c| tap.k[c] != 0.0).collect();
    let covered = |axis: usize, sign: i8| {
        g.taps
            .iter()
            .any(|t| t.sample != stray && t.axis() == Some((axis, sign)))
    };
    let sign = |x: f64| if x > 0.0 { 1i8 } else { -1 };
    let meant: Vec<usize> = axes
        .iter()
        .copied()
        .filter(|&c| {
            !covered(c, sign(tap.k[c]))
                && axes
                    .iter()
                    .filter(|&&d| d != c)
                    .all(|&d| covered(d, sign(tap.k[d])))
        })
        .collect();
    let names: Vec<&str> = axes.iter().map(|&c| ["x", "y", "z"][c]).collect();
    let along = names.join(" and ");
    let [c] = meant.as_slice() else {
        return Some((
            format!("a sample is offset along {along} at once"),
            format!(
                "offset it along {} only: a heightfield difference moves one coordinate per sample",
                names.join(" or ")
            ),
        ));
    };
    let mut want = [0.0; 3];
    want[*c] = tap.k[*c];
    let side = super::axis_name(*c, sign(tap.k[*c]));
    Some(match super::respell::respelled(ctx, n, stray, want) {
        Some(r) => (
            format!(
                "the sample `{}` is offset along {along} at once; the {side} sample should be `{}`",
                r.written, r.meant
            ),
            format!(
                "`{}`: a heightfield difference moves one coordinate per sample",
                r.meant
            ),
        ),
        None => (
            format!("a sample is offset along {along} at once; it should be the {side} sample"),
            format!(
                "offset it along {} only: a heightfield difference moves one coordinate per sample",
                ["x", "y", "z"][*c]
            ),
        ),
    })
}
