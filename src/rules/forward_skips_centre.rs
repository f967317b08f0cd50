//! SN005: a forward difference that leaves out the centre sample on purpose.

use super::{eps, Context, Rule};
use crate::analysis::{Estimator, NormalFunction};
use crate::diagnostic::{Diagnostic, Severity};

pub struct ForwardSkipsCentre;

const EXPLANATION: &str = "\
## What it does
Finds the forward-difference shortcut that returns `normalize(vec3(f(p + e.xyy),
f(p + e.yxy), f(p + e.yyx)))` without subtracting `f(p)`, and says how far it can tilt the
normal at the scene's hit threshold.

## Why is this bad?
Each component is `f(p) + h·∂f/∂xₖ`: the gradient plus the distance itself, the same in all
three components. On the surface `f(p)` is near zero and the shortcut saves a sample, which is
why it is widely copied; but the march stops at `f(p) < threshold`, not at zero, so every
normal leans towards `(1,1,1)` by up to `asin(√3·threshold/h)`. With a threshold close to the
step the tilt is tens of degrees, and it changes from pixel to pixel with where the march
stopped, which shows as noise in the shading. It is not an error: it is a known bias whose
size depends on numbers the scene chooses, and the threshold the tool reads from the march is
not always the one the shading sees: so it is a hint, with the tilt where the scene's numbers
tell it. It stays quiet where the centre sample is passed in instead (`vec3 nrm(vec3 p,
float d)` returning `... - d`, the caller's `map(p)` or the march's last distance).

## Example
```glsl
vec2 e = vec2(0.005, 0.0);
return normalize(vec3(map(p + e.xyy), map(p + e.yxy), map(p + e.yyx)));
```
Use instead:
```glsl
float d = map(p);
return normalize(vec3(map(p + e.xyy), map(p + e.yxy), map(p + e.yyx)) - d);
```
or shrink the hit threshold well below the step.
";

impl Rule for ForwardSkipsCentre {
    fn code(&self) -> &'static str {
        "SN005"
    }
    fn name(&self) -> &'static str {
        "forward-skips-centre"
    }
    fn severity(&self) -> Severity {
        Severity::Hint
    }
    fn summary(&self) -> &'static str {
        "forward difference without f(p): biased by f(p)/eps, reported at the hit threshold"
    }
    fn explanation(&self) -> &'static str {
        EXPLANATION
    }

    fn check(&self, ctx: &Context<'_>, n: &NormalFunction) -> Vec<Diagnostic> {
        let g = &n.geometry;
        let forward = matches!(n.estimator, Estimator::Forward | Estimator::ReverseForward);
        let centre_computed = n.extra_samples.iter().any(|&i| {
            n.interpretation.samples[i]
                .offset
                .iter()
                .all(|c| c.is_zero())
        });
        if !forward || !g.skips_centre() {
            return Vec::new();
        }
        let f = &n.sdf.callee;
        let p = &n.position_param;
        let step = &n.epsilon.written_expr;
        let tilt = tilt(ctx, n);
        // `f(p)` computed and never subtracted is the same shortcut, most likely not meant.
        let leaves = if centre_computed {
            format!("computes {f}({p}) but never subtracts it")
        } else {
            format!("leaves out {f}({p})")
        };
        let message = match &tilt {
            Some((threshold, degrees)) => format!(
                "`{}` {leaves}: at the hit threshold {threshold} the normal can tilt by up to {degrees:.0}° (step {step})",
                n.name
            ),
            None => format!(
                "`{}` {leaves}: each component is off by {f}({p})/{step}, small only where {f}({p}) is well below {step}",
                n.name
            ),
        };
        // A hint, however large the tilt: the hit threshold read from the march is not
        // always the one the shading sees (a shadow loop's, a march that steps once more after
        // the test, a normal used only as a colour), and on the public shaders 3 of 5 findings
        // that were warnings from a 5° tilt were not problems (the other 2 quoted the wrong
        // threshold).
        let severity = Severity::Hint;
        vec![
            Diagnostic::new(self.code(), severity, message, ctx.name_span(n))
                .with_label("forward difference without the centre sample")
                .with_help(format!(
                    "subtract {f}({p}) from each component, or keep the hit threshold well below {step}"
                )),
        ]
    }
}

/// The hit threshold as written and the largest tilt (degrees) a distance that large causes:
/// `asin(√3·threshold/step)`, when both are constants or both scale with a ray distance.
fn tilt(ctx: &Context<'_>, n: &NormalFunction) -> Option<(String, f64)> {
    let t = ctx.analysis.scene.hit_threshold.as_ref()?;
    let (ratio, written) = match (&t.per, n.epsilon.value) {
        (None, Some(h)) if h > 0.0 => (t.value / h, eps(t.value)),
        (Some(var), None) if n.epsilon.adaptive => {
            let k = super::epsilon_too_small::relative_factor(n)?;
            (t.value / k, format!("{}*{var}", eps(t.value)))
        }
        _ => return None,
    };
    let s = (3f64.sqrt() * ratio).min(1.0);
    Some((written, s.asin().to_degrees()))
}
