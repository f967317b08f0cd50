//! `const_math_domain`: a math builtin called on constants outside its domain (`acos(-3.0)`,
//! `sqrt(-1.0)`, `log(0.0)`) becomes the value glslang folds it to.
//!
//! GLSL leaves these results undefined; glslang folds them at compile time with the C library
//! (in double precision, stored as float), so `acos(-3.0)` is a NaN and `log(0.0)` is `-inf`
//! in the SPIR-V it writes. naga's constant evaluator refuses them instead ("acos built-in
//! function argument is out of valid range"), in a global initializer and in a function body
//! alike. The call is replaced by glslang's value: a literal when it is finite, else the bit
//! pattern read back by a small helper, `sdfn_float_bits(0x7FC00000u)`. The helper takes the
//! bits as a parameter so that no compiler folds it (naga has no float literal for a NaN, and
//! Tint rejects a constant NaN or infinity). A call in a global initializer is first moved into
//! an assignment at the start of `main()` by [`crate::harness::passes::const_builtin_init`] (naga would take
//! the helper call there but never store its result), and replaced there a round later.
//!
//! Only scalar calls whose arguments are literals (with an optional sign) are touched; any
//! other argument is not something naga folds.

use glsl_lang::ast::{self, ExprData};

use crate::harness::passes::{walked, Ctx, Family, Gap, Pass, Start};
use crate::harness::syntax::{self, span};
use crate::harness::types::{Env, Visit};
use crate::source::edit::Edits;

pub const PASS: Pass = Pass {
    name: "const_math_domain",
    family: Family::Constants,
    gap: "math builtins on constants outside their domain",
    start: Start::Hooks(start),
};

/// The builtins naga's evaluator rejects out of domain, with their arity.
const CHECKED: [(&str, usize); 8] = [
    ("acos", 1),
    ("asin", 1),
    ("acosh", 1),
    ("atanh", 1),
    ("log", 1),
    ("log2", 1),
    ("sqrt", 1),
    ("pow", 2),
];

/// Whether `name(` appears with a literal (or a signed one) right after the parenthesis.
fn called_on_literal(text: &str, name: &str) -> bool {
    text.match_indices(name).any(|(at, _)| {
        let rest = text[at + name.len()..].trim_start();
        let Some(args) = rest.strip_prefix('(') else {
            return false;
        };
        let args = args.trim_start();
        let args = args.strip_prefix(['-', '+']).unwrap_or(args).trim_start();
        args.starts_with(|c: char| c.is_ascii_digit() || c == '.')
    })
}

/// The value of a literal argument, sign included.
fn literal(e: &ast::Expr) -> Option<f64> {
    match &e.content {
        ExprData::FloatConst(f) => Some(f64::from(*f)),
        ExprData::DoubleConst(d) => Some(*d),
        ExprData::IntConst(i) => Some(f64::from(*i)),
        ExprData::UIntConst(u) => Some(f64::from(*u)),
        ExprData::Unary(op, x) => match op.content {
            ast::UnaryOpData::Minus => literal(x).map(|v| -v),
            ast::UnaryOpData::Add => literal(x),
            _ => None,
        },
        _ => None,
    }
}

/// glslang's folded value when naga's evaluator would reject the call, else `None`.
fn folded(name: &str, args: &[f64]) -> Option<f64> {
    let x = args[0];
    let (rejected, value) = match name {
        "acos" => (x.abs() > 1.0, x.acos()),
        "asin" => (x.abs() > 1.0, x.asin()),
        "acosh" => (x < 1.0, x.acosh()),
        "atanh" => (x.abs() >= 1.0, x.atanh()),
        "log" => (x <= 0.0, x.ln()),
        "log2" => (x <= 0.0, x.log2()),
        "sqrt" => (x < 0.0, x.sqrt()),
        "pow" => {
            let y = args[1];
            let v = x.powf(y);
            // naga's rules for `pow`, including a result that overflows `f32`.
            let odd = x < 0.0
                || (x == 1.0 && y.is_infinite())
                || (x.is_infinite() && y == 0.0)
                || (x == 0.0 && y == 0.0)
                || !(v as f32).is_finite();
            (odd, v)
        }
        _ => return None,
    };
    rejected.then_some(value)
}

/// glslang's value for `e` when it is a call naga refuses to fold.
fn fold_call(ctx: &Ctx, e: &ast::Expr) -> Option<f64> {
    let ExprData::FunCall(f, args) = &e.content else {
        return None;
    };
    let name = syntax::call_name(f)?;
    let &(_, arity) = CHECKED.iter().find(|(n, _)| *n == name)?;
    if args.len() != arity || !ctx.is_builtin(name) {
        return None;
    }
    let values = args.iter().map(literal).collect::<Option<Vec<f64>>>()?;
    folded(name, &values)
}

/// Whether `e` is a call this pass replaces: naga rejects it as a constant.
pub fn is_out_of_domain(ctx: &Ctx, e: &ast::Expr) -> bool {
    fold_call(ctx, e).is_some()
}

/// GLSL text for a folded value: a literal, or the helper call for what no literal spells.
fn spelled(v: f64, helper: &str) -> String {
    let f = v as f32;
    if f.is_nan() {
        format!("{helper}(0x7FC00000u)")
    } else if f == f32::INFINITY {
        format!("{helper}(0x7F800000u)")
    } else if f == f32::NEG_INFINITY {
        format!("{helper}(0xFF800000u)")
    } else {
        let s = format!("{f:?}");
        let s = if s.contains(['.', 'e']) {
            s
        } else {
            format!("{s}.0")
        };
        if f < 0.0 {
            format!("({s})")
        } else {
            s
        }
    }
}

fn start<'a>(ctx: &'a Ctx<'a>) -> Option<Box<dyn Gap + 'a>> {
    // The typed walk is for texts that spell one of the builtins on a literal.
    if !CHECKED.iter().any(|(n, _)| called_on_literal(ctx.text, n)) {
        return None;
    }
    struct Find<'a> {
        ctx: &'a Ctx<'a>,
        /// Call span and folded value.
        found: Vec<(std::ops::Range<usize>, f64)>,
    }
    impl Visit for Find<'_> {
        fn expr(&mut self, e: &ast::Expr, env: &Env) {
            // A global initializer is moved into `main()` first (by `const_builtin_init`,
            // which copies the original text).
            if env.function.is_none() {
                return;
            }
            let Some(v) = fold_call(self.ctx, e) else {
                return;
            };
            let Some(r) = span(e) else { return };
            if self.ctx.ast.editable(&r) && !self.found.iter().any(|(s, _)| *s == r) {
                self.found.push((r, v));
            }
        }
    }
    let v = Find {
        ctx,
        found: Vec::new(),
    };
    walked(v, |v| {
        let mut edits = Edits::new();
        if v.found.is_empty() {
            return edits;
        }
        let helper = v.ctx.fresh("sdfn_float_bits");
        let mut needs_helper = false;
        for (r, value) in v.found {
            let text = spelled(value, &helper);
            needs_helper |= text.starts_with(&helper);
            edits.replace(r, text);
        }
        if needs_helper {
            edits.insert(
            v.ctx.helpers_at,
            format!(
                "// sdf-normals: glslang folds an out-of-domain builtin to a NaN or an infinity, which naga\n// cannot spell as a constant; the bits come in as a parameter so nothing folds them again\nfloat {helper}(uint bits) {{ return uintBitsToFloat(bits); }}\n"
            ),
        );
        }
        edits
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::harness::passes::testing::{
        assert_closes, assert_untouched, naga, repro, run_alone,
    };

    #[test]
    fn closes_acos_out_of_domain() {
        let src = repro("const_math_domain");
        assert!(naga(&src).unwrap_err().contains("out of valid range"));
        // The global initializer waits for `const_builtin_init` to move it into `main()`.
        assert_untouched(&PASS, &src);
        let moved = src
            .replace("float FAR = acos(-2.0);", "float FAR;")
            .replace("void main() {\n", "void main() {\n    FAR = acos(-2.0);\n");
        let out = assert_closes(&PASS, &moved);
        assert!(out.contains("FAR = sdfn_float_bits(0x7FC00000u);"), "{out}");
        assert!(
            out.contains("float sdfn_float_bits(uint bits) { return uintBitsToFloat(bits); }"),
            "{out}"
        );
    }

    #[test]
    fn finite_folds_are_literals_and_infinities_use_the_bits() {
        let out = run_alone(
            &PASS,
            "#version 450\nlayout(location=0) out vec4 o;\nvoid main() { o = vec4(pow(-2.0, 2.0), log(0.0), sqrt(-4), 1.0); }\n",
        );
        assert!(
            out.contains(
                "vec4(4.0, sdfn_float_bits(0xFF800000u), sdfn_float_bits(0x7FC00000u), 1.0)"
            ),
            "{out}"
        );
        naga(&out).unwrap();
    }

    #[test]
    fn in_domain_and_runtime_arguments_are_untouched() {
        assert_untouched(
            &PASS,
            "#version 450\nlayout(location=0) out vec4 o;\nvoid main() { float x = gl_FragCoord.x; o = vec4(acos(0.5), acos(-x), sqrt(2.0), pow(x, 2.0)); }\n",
        );
    }
}
