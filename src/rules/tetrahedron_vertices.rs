//! SN001: a tetrahedron estimator whose vertices are not a regular tetrahedron.

use super::{signs, Context, Rule};
use crate::analysis::geometry::Family;
use crate::analysis::NormalFunction;
use crate::diagnostic::{Diagnostic, Severity};

pub struct TetrahedronVertices;

const EXPLANATION: &str = "\
## What it does
Checks the four offsets of a tetrahedron normal estimator. They must be the vertices of one
regular tetrahedron: `(+,+,+), (+,-,-), (-,+,-), (-,-,+)` (written `e.xxx, e.xyy, e.yxy, e.yyx`
with `vec2 e = vec2(1,-1)*0.5773`), or the mirrored set `(-,-,-), (-,+,+), (+,-,+), (+,+,-)`,
each used once, each weighted by its own offset.

## Why is this bad?
The estimator `Σ vᵢ·f(p + h·vᵢ)` equals the gradient only because the four vertices sum to zero
and `Σ vᵢvᵢᵀ` is a multiple of the identity. A missing, duplicated or sign-flipped vertex breaks
both: the normal tilts towards the wrong vertex everywhere, and the constant part of the
field no longer cancels, so the bias grows as `1/h`. A swizzle typo (`e.yxy` for `e.yyx`) is
enough, and the picture still looks almost right.

## Example
```glsl
vec2 e = vec2(1.0, -1.0) * 0.5773 * 0.0005;
return normalize(e.xyy*map(p + e.xyy) + e.yyx*map(p + e.yyx) +
                 e.yxy*map(p + e.yxy) + e.xyx*map(p + e.xyx));  // (+,-,+) is from the other set
```
Use instead:
```glsl
return normalize(e.xyy*map(p + e.xyy) + e.yyx*map(p + e.yyx) +
                 e.yxy*map(p + e.yxy) + e.xxx*map(p + e.xxx));
```
";

impl Rule for TetrahedronVertices {
    fn code(&self) -> &'static str {
        "SN001"
    }
    fn name(&self) -> &'static str {
        "tetrahedron-vertices"
    }
    fn severity(&self) -> Severity {
        Severity::Error
    }
    fn summary(&self) -> &'static str {
        "tetrahedron normal with a missing, duplicated or sign-flipped vertex"
    }
    fn explanation(&self) -> &'static str {
        EXPLANATION
    }

    fn check(&self, ctx: &Context<'_>, n: &NormalFunction) -> Vec<Diagnostic> {
        let g = &n.geometry;
        // A consistent estimator (`S = 0`, `M = λI`, `λ > 0`) has nothing wrong with it,
        // whatever its vertices: eight cube corners, or a forward difference taken from a
        // point shifted off the position. Nor is one reordered on purpose, or one the
        // interpreter could not follow to its end (its samples are not all there).
        if g.family != Family::Tetrahedron
            || n.bail.is_some()
            || g.is_consistent()
            || super::deliberately_reordered(ctx, n)
        {
            return Vec::new();
        }
        let diag = |message: String, span, label: &str, help: String| {
            Diagnostic::new(self.code(), self.severity(), message, span)
                .with_label(label)
                .with_help(help)
        };
        let corners: Vec<(usize, [i8; 3])> = g
            .taps
            .iter()
            .filter_map(|t| t.corner().map(|c| (t.sample, c)))
            .collect();
        let parity = |c: &[i8; 3]| c[0] * c[1] * c[2];
        let plus = corners.iter().filter(|(_, c)| parity(c) > 0).count();
        let majority = if plus * 2 >= corners.len() { 1 } else { -1 };
        let set: Vec<[i8; 3]> = [[1, 1, 1], [1, -1, -1], [-1, 1, -1], [-1, -1, 1]]
            .into_iter()
            .map(|v| v.map(|x| x * majority))
            .collect();
        let missing: Vec<[i8; 3]> = set
            .iter()
            .copied()
            .filter(|v| !corners.iter().any(|(_, c)| c == v))
            .collect();
        let missing_text = missing
            .iter()
            .map(|v| signs(*v))
            .collect::<Vec<_>>()
            .join(" and ");

        // The sample respelled at vertex `v`, in the author's text (`map(p + e.xxx*EPS)`).
        let at_vertex = |sample: usize, v: [i8; 3]| {
            let k = g.taps.iter().find(|t| t.sample == sample)?.k;
            let want = [0, 1, 2].map(|c| k[c].abs() * v[c] as f64);
            super::respell::respelled(ctx, n, sample, want)
        };
        // A vertex of the other tetrahedron.
        if let Some((sample, c)) = corners.iter().find(|(_, c)| parity(c) != majority) {
            let target = match missing.as_slice() {
                [only] => *only,
                _ => c.map(|x| -x),
            };
            let meant = match at_vertex(*sample, target) {
                Some(r) => format!(" (`{}`, weighted by that vertex)", r.meant),
                None => String::new(),
            };
            return vec![diag(
                format!("tetrahedron vertex {} is from the mirrored vertex set", signs(*c)),
                ctx.sample_span(n, *sample),
                "sign-flipped vertex",
                format!(
                    "the other vertices are one regular tetrahedron; this sample should be at {}{meant} so the offsets sum to zero",
                    if missing.is_empty() { signs(c.map(|x| -x)) } else { missing_text.clone() }
                ),
            )];
        }
        // The same vertex twice.
        for (i, (sample, c)) in corners.iter().enumerate() {
            if corners[..i].iter().any(|(_, d)| d == c) {
                let help = match missing.as_slice() {
                    [only] => match at_vertex(*sample, *only) {
                        Some(r) => format!(
                            "`{}` repeats vertex {}; it should be `{}`, weighted by {}",
                            r.written,
                            signs(*c),
                            r.meant,
                            signs(*only)
                        ),
                        None => format!("sample {missing_text} instead"),
                    },
                    _ => format!("sample {missing_text} instead"),
                };
                return vec![diag(
                    format!("tetrahedron vertex {} is sampled twice", signs(*c)),
                    ctx.sample_span(n, *sample),
                    "duplicated vertex",
                    help,
                )];
            }
        }
        // One term weighted by the missing vertex but reading another vertex's sample
        // (`e.xxx*yxy` for `e.xxx*xxx`).
        if let ([m], true) = (missing.as_slice(), g.linear) {
            let mf = m.map(|x| x as f64);
            // The weight as `a·k + b·m` (its own vertex and the missing one), by least squares;
            // an exact fit with some `b` is a term weighted by `m` that reads this sample.
            let reads_for = g.taps.iter().filter(|t| !t.is_centre()).find(|t| {
                let (kk, km, mm) = (dot(&t.k, &t.k), dot(&t.k, &mf), dot(&mf, &mf));
                let (wk, wm) = (dot(&t.weight, &t.k), dot(&t.weight, &mf));
                let det = kk * mm - km * km;
                if det.abs() < 1e-12 {
                    return false;
                }
                let a = (wk * mm - wm * km) / det;
                let b = (kk * wm - km * wk) / det;
                let fits = (0..3).all(|c| {
                    (t.weight[c] - a * t.k[c] - b * mf[c]).abs() <= 1e-6 * (a.abs() + b.abs())
                });
                fits && b.abs() > 1e-6 * a.abs().max(1e-12)
            });
            if let Some(t) = reads_for {
                let v = t.corner().unwrap_or([1, 1, 1]);
                return vec![diag(
                    format!(
                        "the term weighted by vertex {} reads the sample at {}, which another term reads too; {} is never sampled",
                        signs(*m),
                        signs(v),
                        signs(*m)
                    ),
                    ctx.sample_span(n, t.sample),
                    "read by two terms",
                    format!("the term weighted by {} should read a sample at {}", signs(*m), signs(*m)),
                )];
            }
        }
        // The missing term left in a comment beside the sum (`// + e.xxx*map(p + e.xxx)`,
        // "comment to get white aura"): left out on purpose.
        if !missing.is_empty() && super::commented_sample(ctx, n) {
            return Vec::new();
        }
        if !missing.is_empty() {
            return vec![diag(
                format!(
                    "tetrahedron estimator has {} of its 4 vertices; {missing_text} is missing",
                    corners.len()
                ),
                ctx.name_span(n),
                "incomplete vertex set",
                format!("add the term for vertex {missing_text}"),
            )];
        }
        // Right vertices, wrong weights: each term must be weighted by its own offset.
        if g.linear {
            let mu: Vec<f64> = g
                .taps
                .iter()
                .filter(|t| !t.is_centre())
                .map(|t| dot(&t.weight, &t.k) / dot(&t.k, &t.k))
                .collect();
            for t in g.taps.iter().filter(|t| !t.is_centre()) {
                let m = mu[0];
                let expected = t.k.map(|x| x * m);
                let off = t
                    .weight
                    .iter()
                    .zip(&expected)
                    .any(|(w, e)| (w - e).abs() > 1e-6 * m.abs().max(1e-12));
                if off {
                    let wsigns = t.weight.map(|x| if x >= 0.0 { 1 } else { -1 });
                    let vertex = t.corner().unwrap_or([1, 1, 1]);
                    // The term subtracted where the others are added (`- e.yxy*map(...)`).
                    let reversed = t
                        .weight
                        .iter()
                        .zip(&expected)
                        .all(|(w, e)| (w + e).abs() <= 1e-6 * m.abs().max(1e-12));
                    let help = if reversed {
                        format!(
                            "the term for vertex {} is subtracted where the other three are added; add it",
                            signs(vertex)
                        )
                    } else {
                        format!("weight each sample by the vertex it is offset along (`k*{}({} + k*h)`)", n.sdf.callee, n.position_param)
                    };
                    return vec![diag(
                        format!(
                            "the sample at vertex {} is weighted by {}",
                            signs(vertex),
                            signs(wsigns)
                        ),
                        ctx.sample_span(n, t.sample),
                        "weight does not match the offset",
                        help,
                    )];
                }
            }
        }
        Vec::new()
    }
}

fn dot(a: &[f64; 3], b: &[f64; 3]) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}
