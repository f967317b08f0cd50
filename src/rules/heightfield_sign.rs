//! SN006: a heightfield normal whose horizontal differences have the wrong signs.

use super::{Context, Rule};
use crate::analysis::height::{surface_of, Surface};
use crate::analysis::NormalFunction;
use crate::diagnostic::{Diagnostic, Severity};

pub struct HeightfieldSign;

const EXPLANATION: &str = "\
## What it does
Checks the signs of a heightfield normal (two horizontal differences of a height function,
the vertical component set to the step: `vec3(h(x - e) - h(x + e), 2.0*e, h(z - e) - h(z +
e))`), where they can be judged.

- the two horizontal differences taken in **opposite directions** (`h(x + e) - h(x - e)` for
  x but `h(z - e) - h(z + e)` for z): an error;
- both taken in the direction that is wrong for the surface the pass builds from the function
  (a warning): where the pass writes `p.y - h(p.xz)` (or `h(...) - p.y`, or a march's
  `dist = pos.y - height` with `height = h(pos.x, pos.z)`), the ground is at `y = h` and its
  normal is `(h(x - e) - h(x + e), 2e, h(z - e) - h(z + e))`; where it writes `p.y + h(p.xz)`,
  the ground is at `y = -h` and both differences turn round.

## Why is this bad?
The normal of the ground `y = h(x, z)` is `(-∂h/∂x, 1, -∂h/∂z)`; that of `y = -h` is
`(∂h/∂x, 1, ∂h/∂z)`. Which one a function is, its samples do not say, so either direction on
its own may be right. But the two horizontal components always share it: with one reversed,
the normal is mirrored along that axis under either reading, so every slope facing +z is lit
as if it faced -z. That is certainly wrong, hence an error (a hint where nothing calls the
function).

Both reversed is wrong only for the surface the pass actually marches, and then the normal is
mirrored through the vertical: hills are lit from the side away from the light, and shadows
(marched towards the real light) disagree with the shading. Negating the normal at the caller
does not help: it flips the vertical component too. Where the pass says which surface the
function is (one `p.y - h` or `p.y + h` beside the point it is sampled at, and no use that
says otherwise), that is a warning; a normal used only for its steepness (`n.y`) shows
nothing, so it is not an error. Without such a use, the sign is not judged.

## Example
```glsl
return normalize(vec3(h(p.x + e, p.z) - h(p.x - e, p.z), 2.0 * e,
                      h(p.x, p.z - e) - h(p.x, p.z + e)));   // z the other way
```
Use instead (for `p.y - h(p.x, p.z)`, ground at y = h):
```glsl
return normalize(vec3(h(p.x - e, p.z) - h(p.x + e, p.z), 2.0 * e,
                      h(p.x, p.z - e) - h(p.x, p.z + e)));
```
";

impl Rule for HeightfieldSign {
    fn code(&self) -> &'static str {
        "SN006"
    }
    fn name(&self) -> &'static str {
        "heightfield-sign"
    }
    fn severity(&self) -> Severity {
        Severity::Error
    }
    fn summary(&self) -> &'static str {
        "heightfield normal whose horizontal differences disagree in sign, or are both reversed for the surface the pass marches"
    }
    fn explanation(&self) -> &'static str {
        EXPLANATION
    }

    fn check(&self, ctx: &Context<'_>, n: &NormalFunction) -> Vec<Diagnostic> {
        let g = &n.geometry;
        if n.bail.is_some() {
            return Vec::new();
        }
        let (Some(up), Some([(a, sa), (b, sb)])) = (g.up, g.heightfield_slopes()) else {
            return Vec::new();
        };
        // A mirror in the horizontal changes nothing for a caller that reads only the vertical
        // component (steepness for grass and snow, `dot(n, vec3(0, 1, 0))` as light from
        // above): where every caller does, the signs show nothing.
        let calls = ctx.calls(n);
        if !calls.is_empty() && calls.iter().all(|c| c.up_only) {
            return Vec::new();
        }
        let axis = |i: usize| ["x", "y", "z"][i];
        let h = &n.sdf.callee;
        // What the pass says the function is, and whether that tells which way is right.
        let surface = surface_of(&ctx.analysis.program, h, up);
        let right = match (&surface, g.up_sign) {
            // The outward normal of `up = h` has the set component and the slopes of opposite
            // signs; that of `up = -h`, of the same sign.
            (Some((Surface::Height, _)), Some(c)) => Some(-c),
            (Some((Surface::Depth, _)), Some(c)) => Some(c),
            _ => None,
        };
        let said_by = |d: Diagnostic| match &surface {
            Some((s, range)) if right.is_some() => d.with_secondary(
                ctx.span(range.clone(), &n.name_range),
                match s {
                    Surface::Height => format!(
                        "`{h}` is a height here: the ground is at {} = {h}",
                        axis(up)
                    ),
                    Surface::Depth => format!(
                        "`{h}` is a depth here: the ground is at {} = -{h}",
                        axis(up)
                    ),
                },
            ),
            _ => d,
        };
        let surface_words = |s: Surface| match s {
            Surface::Height => format!("the ground at {} = {h}", axis(up)),
            Surface::Depth => format!("the ground at {} = -{h}", axis(up)),
        };
        if sa != sb {
            // Which of the two is reversed, where the surface says; otherwise either.
            let (wrong, good) = match right {
                Some(r) if sa == r => (b, a),
                Some(_) => (a, b),
                None => (b, a),
            };
            let message = format!(
                "the {} difference is {} but the {} difference is {}: one of them is reversed",
                axis(wrong),
                self.written(ctx, n, wrong),
                axis(good),
                self.written(ctx, n, good),
            );
            let help = match (right, &surface) {
                (Some(_), Some((s, _))) => format!(
                    "for {}, swap the two samples of the {} difference",
                    surface_words(*s),
                    axis(wrong)
                ),
                _ => {
                    let height_way = match g.up_sign {
                        Some(c) if c > 0 => format!(
                            ": for a height (ground at {} = {h}) both are {h}(-e) - {h}(+e)",
                            axis(up)
                        ),
                        Some(_) => format!(
                            ": for a height (ground at {} = {h}) both are {h}(+e) - {h}(-e)",
                            axis(up)
                        ),
                        None => String::new(),
                    };
                    format!("swap the two samples of one of them, so that both go the same way{height_way}")
                }
            };
            let d = Diagnostic::new(self.code(), Severity::Error, message, ctx.name_span(n))
                .with_label("differences in opposite directions")
                .with_help(help);
            return vec![said_by(d)];
        }
        // Both reversed shows only through a caller (and SN004 is likewise quiet where
        // nothing calls the function).
        let (Some(r), Some((s, _)), false) = (right, &surface, calls.is_empty()) else {
            return Vec::new();
        };
        if sa == r {
            return Vec::new();
        }
        let message = format!(
            "`{}` takes both slopes of {} the wrong way round ({} and {}): its normal is mirrored through the vertical",
            n.name,
            surface_words(*s),
            self.written(ctx, n, a),
            self.written(ctx, n, b),
        );
        let d = Diagnostic::new(self.code(), Severity::Warning, message, ctx.name_span(n))
            .with_label("slopes reversed")
            .with_help(format!(
                "swap the two samples of both the {} and the {} difference (negating the normal would flip {} too)",
                axis(a),
                axis(b),
                axis(up)
            ));
        vec![said_by(d)]
    }
}

impl HeightfieldSign {
    /// The difference of plane axis `axis` as written: `` `h(p.x + e, p.z) - h(p.x - e, p.z)` ``,
    /// its sample added first.
    fn written(&self, ctx: &Context<'_>, n: &NormalFunction, axis: usize) -> String {
        let g = &n.geometry;
        let text = |i: usize| ctx.sample_text(n, i);
        // `heightfield_slopes` holds each plane axis's difference in its own component.
        let row = axis;
        let plus: Vec<_> = g.taps.iter().filter(|t| t.weight[row] > 0.0).collect();
        let minus: Vec<_> = g.taps.iter().filter(|t| t.weight[row] < 0.0).collect();
        match (plus.as_slice(), minus.as_slice()) {
            ([p], [m]) => format!("`{} - {}`", text(p.sample), text(m.sample)),
            _ => {
                let sign = if g.m[row][axis] > 0.0 {
                    ("+", "-")
                } else {
                    ("-", "+")
                };
                format!(
                    "`{h}({x} {} e) - {h}({x} {} e)`",
                    sign.0,
                    sign.1,
                    h = n.sdf.callee,
                    x = ["x", "y", "z"][axis]
                )
            }
        }
    }
}
