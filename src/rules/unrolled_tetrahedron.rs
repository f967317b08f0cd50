//! SN201: an unrolled tetrahedron normal where the loop form cuts compile time.

use super::{Context, Rule};
use crate::analysis::{Estimator, NormalFunction};
use crate::diagnostic::{Diagnostic, Severity};

pub struct UnrolledTetrahedron;

/// The smallest SDF, in calls per inlined copy of it (see [`crate::analysis::inline_size`]),
/// for which the loop form is expected to pay: measured, the loop's first frame (the driver's
/// compile) is faster beyond the spread of five cold processes at 472 and 548 calls, and the
/// same within that spread at 65 calls and below (`unrolled_tetrahedron_measured.txt`). 200
/// lies in that gap. `measure` reads it too, through [`loop_form_pays`].
pub const LOOP_PAYS_FROM_CALLS: usize = 200;

/// Whether an SDF of this inlined size is big enough for the tetrahedron's loop form to pay:
/// from here SN201 is a warning that the loop compiles faster, below it a hint.
pub fn loop_form_pays(sdf_inlined_calls: usize) -> bool {
    sdf_inlined_calls >= LOOP_PAYS_FROM_CALLS
}

// The measured numbers live in one file that docs/benchmark.md quotes verbatim (a test holds the
// two together), so `explain` and the benchmark table cannot drift apart.
const EXPLANATION: &str = concat!(
    "\
## What it does
Finds tetrahedron normals written out as four calls of the SDF. `sdf-normals fix` rewrites them
into the loop form, keeping the vertex order, the epsilon and the SDF call as they are.

## Why is this bad?
The shader compiler inlines `map()` at each of the four calls. For a scene of a few dozen
primitives that is four copies of the whole scene in the normal function, and pipeline
creation and first-frame times grow accordingly (",
    include_str!("unrolled_tetrahedron_measured.txt"),
    "). A loop whose bound the compiler cannot see (`ZERO` is
`min(iFrame,0)`, always 0 at run time) keeps one copy. The loop may run a little slower per
frame; `sdf-normals measure` shows the trade on your scene, in your whole pass.

## When it fires, and how loudly
On every unrolled tetrahedron whose four samples are a consistent estimate. How much the loop
saves depends on the size of one inlined copy of the SDF: the calls in `map()` once every user
function it reaches is inlined (each call site counts one, and a call of a user function also
counts that function's own inlined size; a loop's body counts once, as written). From 200
calls SN201 is a **warning** whose message gives the size: there the loop's first frame, which
holds the driver's compile, is faster beyond the spread of repeated cold measurements. Below
200 it is a **hint**: both forms cost the same within that spread, so the loop costs nothing
either, `fix` makes it safely, and it is ready for when `map()` grows. `sdf-normals measure`
follows the same policy, from the same threshold: it prints a recommended tetrahedron in the
loop form and says on which side of 200 calls your SDF is.

## Example
```glsl
vec2 e = vec2(1.0, -1.0) * 0.5773 * 0.0005;
return normalize(e.xyy*map(pos + e.xyy) + e.yyx*map(pos + e.yyx) +
                 e.yxy*map(pos + e.yxy) + e.xxx*map(pos + e.xxx));
```
Use instead:
```glsl
#define ZERO (min(iFrame,0))
vec3 n = vec3(0.0);
for (int i = ZERO; i < 4; i++) {
    vec3 e = 0.5773*(2.0*vec3((((i+3)>>1)&1),((i>>1)&1),(i&1))-1.0);
    n += e*map(pos + 0.0005*e);
}
return normalize(n);
```
"
);

impl Rule for UnrolledTetrahedron {
    fn code(&self) -> &'static str {
        "SN201"
    }
    fn name(&self) -> &'static str {
        "unrolled-tetrahedron"
    }
    fn severity(&self) -> Severity {
        Severity::Hint
    }
    fn summary(&self) -> &'static str {
        "unrolled tetrahedron normal: the anti-inlining loop form cuts compile time"
    }
    fn explanation(&self) -> &'static str {
        EXPLANATION
    }

    fn check(&self, ctx: &Context<'_>, n: &NormalFunction) -> Vec<Diagnostic> {
        // With an edge term beside it the function is more than the four samples the
        // rewrite replaces.
        if n.estimator != Estimator::Tetrahedron
            || !n.geometry.is_consistent()
            || !n.extra_samples.is_empty()
        {
            return Vec::new();
        }
        // From the threshold on the three copies the loop saves are enough code for the
        // compile to notice: a warning with the size. Below it both forms cost the same within
        // measurement noise, and the hint stays as it was: the loop costs nothing there either,
        // `fix` makes it safely, and it is ready for when map() grows.
        let size = ctx.inline_size(n);
        let (severity, message) = if loop_form_pays(size) {
            (
                Severity::Warning,
                format!(
                    "`{}` inlines `{}` ({size} calls once inlined) four times; the loop form keeps one copy and compiles faster",
                    n.name, n.sdf.callee
                ),
            )
        } else {
            (
                self.severity(),
                format!(
                    "`{}` inlines `{}` four times; the loop form keeps one copy",
                    n.name, n.sdf.callee
                ),
            )
        };
        let d = Diagnostic::new(self.code(), severity, message, ctx.name_span(n))
        .with_label("unrolled tetrahedron")
        .with_help(
            "rewrite it as `for (int i = ZERO; i < 4; i++)` with `#define ZERO (min(iFrame,0))`",
        );
        vec![super::offered(d, ctx.fix_for(self.code(), n))]
    }
}
