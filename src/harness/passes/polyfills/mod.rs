//! Polyfills: a builtin naga lacks (or cannot write as WGSL) replaced by a helper function of
//! the same meaning, as naga keeps its own polyfills. Each is a row of [`POLYFILLS`], one gap
//! pass: the builtin, the overloads a call can need (its [`Shape`]) and the helper's text.
//!
//! The pass finds the builtin's calls in the round's walk (none when the text defines a
//! function of that name: then it is the user's), renames them (a call spelled in a macro body
//! is renamed in the body, once for every expansion), and defines the overloads the calls
//! need, right after the `#version` lines. A call whose argument types are not known (an
//! expression the checker cannot type, or a macro body, whose expansions may differ) gets
//! every overload of the shape.

pub mod compute_implicit_lod;

use std::collections::BTreeSet;
use std::ops::Range;

use glsl_lang::ast::{self, ExprData};

use super::{Ctx, Family, Gap, Pass, Start};
use crate::harness::syntax::{self, span};
use crate::harness::types::{Env, Scalar, Ty, Visit};
use crate::source::edit::Edits;

/// A builtin replaced by a helper.
pub struct Polyfill {
    /// The gap pass's name (as `emit -v` reports it).
    pub pass: &'static str,
    /// What naga does wrong, in a few words.
    pub gap: &'static str,
    /// The builtin replaced.
    pub builtin: &'static str,
    /// The helper's name is a fresh name from this base.
    pub helper: &'static str,
    /// The comment above the helpers.
    pub why: &'static str,
    pub shape: Shape,
    /// One overload of the helper. `{h}` is its name, `{t}` the type of the overload (`float`,
    /// `vec3`, `mat3`, `mat2x3`), `{n}` a vector's size, `{rows}` and `{cols}` a matrix's;
    /// `{each|PATTERN}` is PATTERN once per column (`#` the column's index, `@` its letter,
    /// `xyzw`), joined by `, `.
    pub text: &'static str,
    /// The scalar overload, where it is written otherwise (`{t}` is `float`).
    pub scalar: Option<&'static str>,
}

/// The overloads a polyfill's calls may need, from their argument types.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Shape {
    /// `genType`: `float` or `vec2`..`vec4`, the first argument's.
    Float,
    /// A square matrix, the first argument's.
    SquareMatrix,
    /// `matCxR` from a `vecR` and a `vecC` (`outerProduct`).
    Outer,
    /// Two scalars (`dot(float, float)`): only calls that are not certainly of vectors are
    /// renamed, and where one's types are not known, vector overloads that call the builtin
    /// are defined too, so a renamed call computes what it did.
    ScalarPair,
}

/// One overload: the type and its sizes (a vector's `n`, a matrix's `cols` x `rows`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord)]
struct Overload {
    n: u8,
    rows: u8,
    cols: u8,
}

impl Shape {
    /// The overload a call with these argument types needs, when they are known.
    fn overload(self, args: &[Option<Ty>]) -> Option<Overload> {
        let float = |n: u8| Overload {
            n,
            cols: 0,
            rows: 0,
        };
        match self {
            Shape::Float | Shape::ScalarPair => float_size(args.first()?).map(float),
            Shape::SquareMatrix => match args.first()? {
                Some(Ty::Matrix(c, r)) if c == r => Some(Overload {
                    n: 0,
                    cols: *c,
                    rows: *r,
                }),
                _ => None,
            },
            Shape::Outer => match (args.first()?, args.get(1)?) {
                (Some(Ty::Vector(_, r)), Some(Ty::Vector(_, c))) => Some(Overload {
                    n: 0,
                    cols: *c,
                    rows: *r,
                }),
                _ => None,
            },
        }
    }

    /// Every overload of the shape.
    fn all(self) -> Vec<Overload> {
        let o = |n, cols, rows| Overload { n, cols, rows };
        match self {
            Shape::Float => (1..=4).map(|n| o(n, 0, 0)).collect(),
            Shape::ScalarPair => vec![o(1, 0, 0)],
            Shape::SquareMatrix => (2..=4).map(|c| o(0, c, c)).collect(),
            Shape::Outer => (2..=4)
                .flat_map(|r| (2..=4).map(move |c| o(0, c, r)))
                .collect(),
        }
    }
}

impl Overload {
    fn ty(&self) -> String {
        if self.n > 0 {
            float_type(self.n)
        } else {
            mat_type(self.cols, self.rows)
        }
    }
}

/// The helper's text for one overload (see [`Polyfill::text`]).
fn spell(template: &str, helper: &str, o: Overload) -> String {
    let mut out = template
        .replace("{h}", helper)
        .replace("{t}", &o.ty())
        .replace("{n}", &o.n.to_string())
        .replace("{rows}", &o.rows.to_string())
        .replace("{cols}", &o.cols.to_string());
    while let Some(at) = out.find("{each|") {
        let Some(len) = out[at..].find('}') else {
            break;
        };
        let pattern = out[at + "{each|".len()..at + len].to_string();
        let items: Vec<String> = (0..o.cols as usize)
            .map(|c| {
                pattern
                    .replace('#', &c.to_string())
                    .replace('@', &"xyzw"[c..c + 1])
            })
            .collect();
        out.replace_range(at..at + len + 1, &items.join(", "));
    }
    out
}

pub const MODF: Polyfill = Polyfill {
    pass: "modf_helper",
    gap: "`modf` is unknown to naga",
    builtin: "modf",
    helper: "sdfn_modf",
    why: "naga has no modf",
    shape: Shape::Float,
    // For every finite `x` this is GLSL's `modf`: the integral part truncates toward zero and
    // keeps the sign of `x`, and the subtraction is exact (both operands share `x`'s leading
    // bits). Only for `x = ±inf`, where GLSL leaves the fractional part unspecified in
    // practice, it returns NaN.
    text: "{t} {h}({t} x, out {t} i) { i = trunc(x); return x - i; }",
    scalar: None,
};

pub const MATRIX_COMP_MULT: Polyfill = Polyfill {
    pass: "matrix_comp_mult",
    gap: "`matrixCompMult` is unknown to naga",
    builtin: "matrixCompMult",
    helper: "sdfn_matrixCompMult",
    why: "naga has no matrixCompMult",
    shape: Shape::SquareMatrix,
    // Column by column: the same products, element for element.
    text: "{t} {h}({t} a, {t} b) { return {t}({each|a[#] * b[#]}); }",
    scalar: None,
};

pub const OUTER_PRODUCT: Polyfill = Polyfill {
    pass: "outer_product",
    gap: "`outerProduct` cannot be written as WGSL",
    builtin: "outerProduct",
    helper: "sdfn_outerProduct",
    why: "naga cannot write outerProduct as WGSL",
    shape: Shape::Outer,
    // Column `j` is `c * r[j]`: exactly the products `c[i] * r[j]` the builtin defines. naga
    // compiles the builtin to SPIR-V, but both outputs come from one module.
    text: "{t} {h}(vec{rows} c, vec{cols} r) { return {t}({each|c * r.@}); }",
    scalar: None,
};

/// `x != x` is no test for NaN: WGSL lets an implementation assume there are none and fold it
/// to `false`. The bits say it exactly: with the sign cleared, a NaN is above the pattern of
/// infinity (`0x7f800000`), an infinity equal to it.
pub const ISNAN: Polyfill = Polyfill {
    pass: "nan_inf_helpers",
    gap: "`isnan` / `isinf` cannot be written as WGSL",
    builtin: "isnan",
    helper: "sdfn_isnan",
    why: "naga cannot write isnan as WGSL",
    shape: Shape::Float,
    text: "bvec{n} {h}({t} x) { return greaterThan(floatBitsToUint(x) & uvec{n}(0x7fffffffu), uvec{n}(0x7f800000u)); }",
    scalar: Some("bool {h}(float x) { return (floatBitsToUint(x) & 0x7fffffffu) > 0x7f800000u; }"),
};

pub const ISINF: Polyfill = Polyfill {
    pass: "nan_inf_helpers",
    gap: "`isnan` / `isinf` cannot be written as WGSL",
    builtin: "isinf",
    helper: "sdfn_isinf",
    why: "naga cannot write isinf as WGSL",
    shape: Shape::Float,
    text: "bvec{n} {h}({t} x) { return equal(floatBitsToUint(x) & uvec{n}(0x7fffffffu), uvec{n}(0x7f800000u)); }",
    scalar: Some("bool {h}(float x) { return (floatBitsToUint(x) & 0x7fffffffu) == 0x7f800000u; }"),
};

/// GLSL defines `dot` for `genType`, scalars included, and the dot product of two scalars is
/// their product; naga knows only the vector forms ("BuiltinArgumentsInvalid(\"Dot\")").
pub const SCALAR_DOT: Polyfill = Polyfill {
    pass: "scalar_dot",
    gap: "`dot` of two scalars",
    builtin: "dot",
    helper: "sdfn_dot",
    why: "naga has no dot(float, float)",
    shape: Shape::ScalarPair,
    text: "float {h}({t} a, {t} b) { return dot(a, b); }",
    scalar: Some("float {h}(float a, float b) { return a * b; }"),
};

/// Every polyfill, in the order the passes run.
pub const POLYFILLS: &[&Polyfill] = &[
    &MODF,
    &MATRIX_COMP_MULT,
    &OUTER_PRODUCT,
    &ISNAN,
    &ISINF,
    &SCALAR_DOT,
];

/// The gap pass of a polyfill.
pub const fn pass(p: &'static Polyfill) -> Pass {
    Pass {
        name: p.pass,
        family: Family::Polyfills,
        gap: p.gap,
        start: Start::Polyfill(p),
    }
}

/// One call of a builtin.
#[derive(Clone)]
pub struct Call {
    /// The function name token.
    pub name: Range<usize>,
    /// Argument types, where known.
    pub args: Vec<Option<Ty>>,
    /// The call is spelled inside a `#define` (its types may differ per expansion).
    pub in_macro: bool,
}

/// Collects the calls of some builtins in the round's walk (see [`Calls::new`]).
pub struct Calls<'a> {
    ctx: &'a Ctx<'a>,
    names: Vec<&'static str>,
    /// The calls found, by the index of their name in `names`.
    pub found: Vec<Vec<Call>>,
}

impl<'a> Calls<'a> {
    /// A collector of the calls of each builtin of `names` the text spells and does not
    /// define itself; `None` when there is none to look for.
    pub fn new(ctx: &'a Ctx<'a>, names: &[&'static str]) -> Option<Calls<'a>> {
        let names: Vec<&'static str> = names
            .iter()
            .copied()
            .filter(|n| ctx.text.contains(n) && ctx.is_builtin(n))
            .collect();
        (!names.is_empty()).then(|| Calls {
            ctx,
            found: vec![Vec::new(); names.len()],
            names,
        })
    }

    pub fn ctx(&self) -> &'a Ctx<'a> {
        self.ctx
    }

    /// The calls of `name`.
    pub fn of(&self, name: &str) -> &[Call] {
        self.names
            .iter()
            .position(|n| *n == name)
            .map_or(&[], |i| self.found[i].as_slice())
    }
}

impl Visit for Calls<'_> {
    fn expr(&mut self, e: &ast::Expr, env: &Env) {
        let ExprData::FunCall(f, args) = &e.content else {
            return;
        };
        let Some(name) = syntax::call_name(f) else {
            return;
        };
        let Some(i) = self.names.iter().position(|n| *n == name) else {
            return;
        };
        let Some(mut r) = span(f) else { return };
        if self.ctx.text.get(r.clone()) != Some(name) {
            // A call spelled in a macro body: rename it there.
            match self.ctx.ast.macro_token(self.ctx.text, &r, name) {
                Some(body) => r = body,
                None => return,
            }
        }
        self.found[i].push(Call {
            in_macro: self.ctx.ast.in_macro(&r),
            name: r,
            args: args.iter().map(|a| env.type_of(a)).collect(),
        });
    }
}

/// Renames every call to `helper` (a macro body once, however often it expands).
pub fn rename(calls: &[Call], helper: &str, edits: &mut Edits) {
    let names: BTreeSet<(usize, usize)> =
        calls.iter().map(|c| (c.name.start, c.name.end)).collect();
    for (start, end) in names {
        edits.replace(start..end, helper);
    }
}

/// `vecN` of floats, the argument shape of GLSL's float builtins.
pub fn float_size(t: &Option<Ty>) -> Option<u8> {
    match t {
        Some(Ty::Scalar(Scalar::Float)) => Some(1),
        Some(Ty::Vector(Scalar::Float, n)) => Some(*n),
        _ => None,
    }
}

pub fn float_type(n: u8) -> String {
    if n == 1 {
        "float".into()
    } else {
        format!("vec{n}")
    }
}

pub fn mat_type(cols: u8, rows: u8) -> String {
    if cols == rows {
        format!("mat{cols}")
    } else {
        format!("mat{cols}x{rows}")
    }
}

/// A polyfill's part in a round.
struct PolyfillGap<'a> {
    fill: &'static Polyfill,
    calls: Calls<'a>,
}

pub(super) fn start<'a>(fill: &'static Polyfill, ctx: &'a Ctx<'a>) -> Option<Box<dyn Gap + 'a>> {
    let calls = Calls::new(ctx, &[fill.builtin])?;
    Some(Box::new(PolyfillGap { fill, calls }))
}

impl Visit for PolyfillGap<'_> {
    fn expr(&mut self, e: &ast::Expr, env: &Env) {
        self.calls.expr(e, env);
    }
}

fn is_vector_pair(c: &Call) -> bool {
    !c.in_macro
        && c.args.len() == 2
        && c.args
            .iter()
            .all(|a| matches!(a, Some(Ty::Vector(Scalar::Float, _))))
}

fn is_scalar_pair(c: &Call) -> bool {
    !c.in_macro
        && c.args.len() == 2
        && c.args
            .iter()
            .all(|a| matches!(a, Some(Ty::Scalar(Scalar::Float | Scalar::Int))))
}

impl Gap for PolyfillGap<'_> {
    fn finish(self: Box<Self>) -> Edits {
        let fill = self.fill;
        let ctx = self.calls.ctx;
        let mut edits = Edits::new();
        let mut calls: Vec<Call> = self.calls.of(fill.builtin).to_vec();
        if fill.shape == Shape::ScalarPair {
            calls.retain(|c| !is_vector_pair(c));
            // Nothing certain to fix: a call of unknown type alone is no reason to touch the
            // text.
            if !calls.iter().any(|c| is_scalar_pair(c) || c.in_macro) {
                return edits;
            }
        }
        if calls.is_empty() {
            return edits;
        }
        let helper = ctx.fresh(fill.helper);
        let mut overloads = BTreeSet::new();
        if fill.shape == Shape::ScalarPair {
            overloads.extend(fill.shape.all());
            // Vector overloads pass the calls of unknown type on to the builtin.
            if calls.iter().any(|c| !is_scalar_pair(c)) {
                overloads.extend(Shape::Float.all());
            }
        } else {
            let mut unknown = false;
            for c in &calls {
                match fill.shape.overload(&c.args).filter(|_| !c.in_macro) {
                    Some(o) => {
                        overloads.insert(o);
                    }
                    None => unknown = true,
                }
            }
            if unknown {
                overloads.extend(fill.shape.all());
            }
        }
        let mut defs = format!("// sdf-normals: {}\n", fill.why);
        for o in overloads {
            let text = match fill.scalar {
                Some(s) if o.n == 1 => s,
                _ => fill.text,
            };
            defs.push_str(&spell(text, &helper, o));
            defs.push('\n');
        }
        edits.insert(ctx.helpers_at, defs);
        rename(&calls, &helper, &mut edits);
        edits
    }
}

#[cfg(test)]
mod tests {
    use super::super::testing::{assert_closes, assert_untouched, naga, repro, run_alone};
    use super::*;

    #[test]
    fn closes_modf() {
        let out = assert_closes(&pass(&MODF), &repro("modf"));
        assert!(
            out.contains("float part = sdfn_modf(gl_FragCoord.x * 0.1, whole)"),
            "{out}"
        );
        assert_eq!(out.matches("sdfn_modf(float x").count(), 1, "{out}");
        assert!(
            !out.contains("vec2 sdfn_modf"),
            "only the overload in use: {out}"
        );
    }

    #[test]
    fn modf_vector_overloads_and_a_user_modf() {
        let out = assert_closes(
            &pass(&MODF),
            "#version 450\nlayout(location=0) out vec4 o;\nvoid main(){ vec3 ip; vec3 f = modf(gl_FragCoord.xyz * 0.1, ip); o = vec4(f + ip, 1.0); }\n",
        );
        assert!(out.contains("vec3 sdfn_modf(vec3 x, out vec3 i)"), "{out}");
        assert_untouched(
            &pass(&MODF),
            "#version 450\nfloat modf(float a, out float b) { b = a; return a; }\nvoid main(){ float i; float f = modf(1.0, i); }\n",
        );
    }

    #[test]
    fn closes_matrix_comp_mult() {
        let out = assert_closes(&pass(&MATRIX_COMP_MULT), &repro("matrixcompmult"));
        assert!(
            out.contains("mat2 sdfn_matrixCompMult(mat2 a, mat2 b) { return mat2(a[0] * b[0], a[1] * b[1]); }"),
            "{out}"
        );
        assert!(!out.contains("mat3 sdfn"), "{out}");
    }

    #[test]
    fn closes_outer_product_for_wgsl() {
        let src = repro("outer_product");
        let err = naga(&src).unwrap_err();
        assert!(err.contains("Outer"), "{err}");
        let out = assert_closes(&pass(&OUTER_PRODUCT), &src);
        assert!(
            out.contains("mat3 sdfn_outerProduct(vec3 c, vec3 r) { return mat3(c * r.x, c * r.y, c * r.z); }"),
            "{out}"
        );
    }

    #[test]
    fn outer_product_of_other_shapes() {
        let out = run_alone(
            &pass(&OUTER_PRODUCT),
            "#version 450\nlayout(location=0) out vec4 o;\nvoid main() { mat2x3 m = outerProduct(vec3(1.0), gl_FragCoord.xy); o = vec4(m[1], 1.0); }\n",
        );
        assert!(
            out.contains(
                "mat2x3 sdfn_outerProduct(vec3 c, vec2 r) { return mat2x3(c * r.x, c * r.y); }"
            ),
            "{out}"
        );
        naga(&out).unwrap();
    }

    #[test]
    fn closes_isnan_and_isinf_for_wgsl() {
        let src = repro("nan_inf_helpers");
        let out = run_alone(&pass(&ISNAN), &src);
        let out = assert_closes(&pass(&ISINF), &out);
        assert!(
            out.contains("bool sdfn_isnan(float x) { return (floatBitsToUint(x) & 0x7fffffffu) > 0x7f800000u; }"),
            "{out}"
        );
        assert!(
            out.contains("bvec3 sdfn_isinf(vec3 x) { return equal(floatBitsToUint(x) & uvec3(0x7fffffffu), uvec3(0x7f800000u)); }"),
            "{out}"
        );
        assert!(!out.contains("sdfn_isnan(vec2"), "{out}");
    }

    #[test]
    fn closes_scalar_dot() {
        let src = repro("scalar_dot");
        assert!(naga(&src).unwrap_err().contains("Dot"));
        let out = assert_closes(&pass(&SCALAR_DOT), &src);
        assert!(out.contains("float w = sdfn_dot(a, a);"), "{out}");
        // The vector call is left to the builtin.
        assert!(
            out.contains("dot(gl_FragCoord.xy, gl_FragCoord.xy)"),
            "{out}"
        );
        assert!(!out.contains("sdfn_dot(vec2"), "{out}");
    }

    #[test]
    fn scalar_dot_in_a_macro_body_gets_every_overload() {
        let out = run_alone(
            &pass(&SCALAR_DOT),
            "#version 450\nlayout(location=0) out vec4 o;\n#define SQ(x) dot(x, x)\nvoid main() { o = vec4(SQ(gl_FragCoord.x), SQ(gl_FragCoord.xy), 0.0, 1.0); }\n",
        );
        assert!(out.contains("#define SQ(x) sdfn_dot(x, x)"), "{out}");
        assert!(
            out.contains("float sdfn_dot(vec2 a, vec2 b) { return dot(a, b); }"),
            "{out}"
        );
        naga(&out).unwrap();
    }

    #[test]
    fn vector_dots_are_untouched() {
        assert_untouched(
            &pass(&SCALAR_DOT),
            "#version 450\nlayout(location=0) out vec4 o;\nvoid main() { o = vec4(dot(gl_FragCoord.xy, vec2(1.0))); }\n",
        );
    }

    /// Each row of the table is one gap pass of the round, once.
    #[test]
    fn every_polyfill_runs_as_a_pass() {
        for p in POLYFILLS {
            let runs = super::super::PASSES
                .iter()
                .filter(|pass| matches!(pass.start, Start::Polyfill(q) if std::ptr::eq(q, *p)))
                .count();
            assert_eq!(runs, 1, "{}", p.builtin);
        }
    }

    /// The table's templates spell what the passes wrote before they were data.
    #[test]
    fn templates_spell_each_shape() {
        let o = |n, cols, rows| Overload { n, rows, cols };
        assert_eq!(
            spell(MATRIX_COMP_MULT.text, "h", o(0, 3, 3)),
            "mat3 h(mat3 a, mat3 b) { return mat3(a[0] * b[0], a[1] * b[1], a[2] * b[2]); }"
        );
        assert_eq!(
            spell(OUTER_PRODUCT.text, "h", o(0, 4, 2)),
            "mat4x2 h(vec2 c, vec4 r) { return mat4x2(c * r.x, c * r.y, c * r.z, c * r.w); }"
        );
        assert_eq!(
            spell(ISINF.text, "h", o(2, 0, 0)),
            "bvec2 h(vec2 x) { return equal(floatBitsToUint(x) & uvec2(0x7fffffffu), uvec2(0x7f800000u)); }"
        );
        assert_eq!(Shape::Outer.all().len(), 9);
    }
}
