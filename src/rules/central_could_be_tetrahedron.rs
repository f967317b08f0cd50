//! SN401: central differences where the tetrahedron would do with 4 samples.

use super::{Context, Rule};
use crate::analysis::{Estimator, NormalFunction};
use crate::diagnostic::{Diagnostic, Severity};

pub struct CentralCouldBeTetrahedron;

const EXPLANATION: &str = "\
## What it does
A performance hint on central-difference normals (6 samples of the SDF).

## Why is this bad?
It is not wrong: central differences are second-order accurate, the most accurate of the common
forms. But normals rarely need that: at a good epsilon the tetrahedron estimator (4 samples,
first-order like forward differences) is within about 0.01° of the true normal on smooth
surfaces, far below what shading can show. Six SDF evaluations become four, in the function
that runs once per pixel. If the scene does need the extra accuracy, keep central and allow
this hint; `sdf-normals measure` reports both on your scene.

## Example
```glsl
vec2 e = vec2(0.001, 0.0);
return normalize(vec3(map(p+e.xyy)-map(p-e.xyy), map(p+e.yxy)-map(p-e.yxy), map(p+e.yyx)-map(p-e.yyx)));
```
Use instead (the tetrahedron in the loop form SN201 asks for; `sdf-normals fix --estimator
tetrahedron_loop` writes it in your function's terms):
```glsl
#define ZERO (min(iFrame,0))
vec3 n = vec3(0.0);
for (int i = ZERO; i < 4; i++) {
    vec3 e = 0.5773*(2.0*vec3((((i+3)>>1)&1), ((i>>1)&1), (i&1)) - 1.0);
    n += e*map(p + 0.0005*e);
}
return normalize(n);
```
";

impl Rule for CentralCouldBeTetrahedron {
    fn code(&self) -> &'static str {
        "SN401"
    }
    fn name(&self) -> &'static str {
        "central-could-be-tetrahedron"
    }
    fn severity(&self) -> Severity {
        Severity::Hint
    }
    fn summary(&self) -> &'static str {
        "central difference (6 samples) where the tetrahedron (4) gives the needed accuracy"
    }
    fn explanation(&self) -> &'static str {
        EXPLANATION
    }

    fn check(&self, ctx: &Context<'_>, n: &NormalFunction) -> Vec<Diagnostic> {
        if n.estimator != Estimator::Central || !n.geometry.is_consistent() {
            return Vec::new();
        }
        vec![Diagnostic::new(
            self.code(),
            self.severity(),
            format!("`{}` samples `{}` 6 times; a tetrahedron estimator needs 4", n.name, n.sdf.callee),
            ctx.name_span(n),
        )
        .with_label("central difference")
        .with_help("use the tetrahedron form unless the scene needs second-order normals (`sdf-normals measure` shows the error of both)")]
    }
}
