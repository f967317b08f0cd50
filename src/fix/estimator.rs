//! The estimator forms as GLSL in the user's terms: their name, parameters, step and `ZERO`
//! macro around the statements of the one table of forms ([`crate::rewrite::forms`]), for
//! `fix --estimator` (which puts a form in place of the user's function body) and `measure`
//! (which prints the recommended form and builds its probes from the same statements).
//!
//! Each form is written the way the reference document and real shaders write it, since the
//! form (not just the math) decides the rounding and what the compiler inlines.

use crate::analysis::Estimator;
use crate::rewrite::forms::LOCALS;
pub use crate::rewrite::forms::{body, distance_per_step, gradient_gain, Body};

/// How the user's version would choose its offset.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum EpsilonChoice {
    Fixed(f64),
    /// `k * t`, with `t` the ray distance passed in.
    Adaptive(f64),
}

/// The step `h` a generated form is written with.
#[derive(Debug, Clone, PartialEq)]
pub enum Step {
    /// One of the epsilons `measure` sweeps.
    Choice(EpsilonChoice),
    /// A GLSL expression over the function's parameters (the user's own epsilon, kept), and
    /// whether it is a constant (`const float h = ...`).
    Expr { text: String, constant: bool },
}

impl From<EpsilonChoice> for Step {
    fn from(c: EpsilonChoice) -> Step {
        Step::Choice(c)
    }
}

/// How the user's normal function is declared, so that printed code drops in where it is: its
/// name and parameters as written, whether it normalizes (or leaves that to its callers), and
/// the runtime-zero macro the file already has.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct PasteTarget {
    pub name: String,
    /// Parameter declarations as written (`in vec3 pos`, `float t`).
    pub declarations: Vec<String>,
    pub position: String,
    /// The parameter carrying the ray distance, if any.
    pub ray_distance: Option<String>,
    /// The function normalizes its result (else its callers do).
    pub normalizes: bool,
    /// The `min(iFrame,0)` macro to start a loop at, and whether it must be defined.
    pub zero: String,
    pub define_zero: bool,
    /// Why the printed code cannot take the place of the user's normal function, which it
    /// then does not name: the function computes the point it samples around (`vec3 p = r.o
    /// + t*r.d` from a struct), and the code samples around a parameter. `None` where it can.
    pub cannot_replace: Option<String>,
}

impl Default for PasteTarget {
    /// A new `calcNormal(in vec3 p)` in a file without a `ZERO` macro.
    fn default() -> PasteTarget {
        PasteTarget {
            name: "calcNormal".into(),
            declarations: vec!["in vec3 p".into()],
            position: "p".into(),
            ray_distance: None,
            normalizes: true,
            zero: "ZERO".into(),
            define_zero: true,
            cannot_replace: None,
        }
    }
}

/// The last word of a parameter declaration: its name (`in vec3 pos` -> `pos`).
fn declared_name(d: &str) -> Option<&str> {
    d.split('[').next()?.split_whitespace().last()
}

/// The estimator as the user would paste it in place of their function: their name and
/// parameters (a `float t` is added when an adaptive epsilon needs a ray distance they do not
/// pass), normalized where theirs is, with the `ZERO` macro a loop needs unless the file has one.
pub fn user_function(
    e: Estimator,
    sdf: &dyn Fn(&str) -> String,
    eps: impl Into<Step>,
    target: &PasteTarget,
) -> String {
    let eps = eps.into();
    let mut target = target.clone();
    if matches!(eps, Step::Choice(EpsilonChoice::Adaptive(_))) && target.ray_distance.is_none() {
        target.declarations.push("float t".into());
        target.ray_distance = Some("t".into());
    }
    let mut out = String::new();
    if e == Estimator::TetrahedronLoop && target.define_zero {
        out.push_str(&format!(
            "#define {} {} // a runtime 0: keeps map() from being inlined 4 times\n",
            target.zero,
            crate::glsl::zero::BODY
        ));
    }
    if e == Estimator::CentralEdge {
        out.push_str(&format!(
            "float edge; // set by {}: the Laplacian edge measure\n",
            target.name
        ));
    }
    out.push_str(&format!(
        "vec3 {}({})\n",
        target.name,
        target.declarations.join(", ")
    ));
    out.push_str(&user_body(e, sdf, &eps, &target));
    out
}

/// The body (`{` to `}`, with a final newline) of [`user_function`]: what `fix --estimator`
/// puts in place of the user's body, under their own declaration. An adaptive
/// [`EpsilonChoice`] reads `target.ray_distance` (`t` when there is none).
pub fn user_body(
    e: Estimator,
    sdf: &dyn Fn(&str) -> String,
    eps: &Step,
    target: &PasteTarget,
) -> String {
    user_body_as(e, sdf, eps, target, false)
}

/// [`user_body`]; with `unit_gradient`, a function that does not normalize returns the
/// gradient itself (its sum divided by [`gradient_gain`]), as one written `.../(2.0*eps)`
/// does, so callers that step along it keep their distances.
pub fn user_body_as(
    e: Estimator,
    sdf: &dyn Fn(&str) -> String,
    eps: &Step,
    target: &PasteTarget,
    unit_gradient: bool,
) -> String {
    let params: Vec<&str> = target
        .declarations
        .iter()
        .filter_map(|d| declared_name(d))
        .collect();
    // Names the body must not hide: the parameters and whatever the SDF call names (its
    // callee, an extra argument, a global the step reads).
    let probe = sdf("p");
    let mut used: Vec<&str> = crate::source::identifiers(&probe).collect();
    used.extend(params.iter().copied());
    if let Step::Expr { text, .. } = eps {
        used.extend(crate::source::identifiers(text));
    }
    let taken = |n: &str| used.contains(&n);
    let h = ["h", "eps", "sn_h"]
        .into_iter()
        .find(|n| !taken(n))
        .unwrap_or("sn_h");
    let v = if LOCALS.iter().any(|l| taken(l)) {
        "sn_"
    } else {
        ""
    };
    let t = target.ray_distance.as_deref().unwrap_or("t");
    let b = body(e, sdf, &target.position, h, &target.zero, v);
    let mut out = String::from("{\n");
    match eps {
        Step::Choice(EpsilonChoice::Fixed(x)) => {
            out.push_str(&format!("    const float {h} = {};\n", glsl_float(*x)));
        }
        Step::Choice(EpsilonChoice::Adaptive(k)) => {
            out.push_str(&format!("    float {h} = {} * {t};\n", glsl_float(*k)));
        }
        Step::Expr {
            text,
            constant: true,
        } => out.push_str(&format!("    const float {h} = {text};\n")),
        Step::Expr {
            text,
            constant: false,
        } => out.push_str(&format!("    float {h} = {text};\n")),
    }
    for line in b.lines("    ", "    ") {
        out.push_str(&line);
        out.push('\n');
    }
    if let Some(edge) = &b.edge {
        out.push_str(&format!("    edge = {edge};\n"));
    }
    let normal = if target.normalizes {
        b.normal.clone()
    } else {
        // The callers normalize; a second normalize would be SN302.
        b.normal
            .strip_prefix("normalize(")
            .and_then(|n| n.strip_suffix(')'))
            .unwrap_or(&b.normal)
            .to_string()
    };
    if unit_gradient && !target.normalizes {
        out.push_str(&format!(
            "    return {} / {};\n}}\n",
            if is_primary(&normal) {
                normal.clone()
            } else {
                format!("({normal})")
            },
            match gradient_gain(e, h) {
                g if g.contains(' ') => format!("({g})"),
                g => g,
            }
        ));
    } else {
        out.push_str(&format!("    return {normal};\n}}\n"));
    }
    out
}

/// The step `h` a generated form needs for its samples to lie `distance` away, as the author
/// would write it. The tetrahedron forms offset by `0.5773 * (±1, ±1, ±1) * h`, which is
/// 0.99991 h away: the user's `0.5773 * 0.0005` is `h = 0.0005`, not the 4.99956e-4 of its
/// distance (a printed `const float h = 4.99956e-4;` is the distance in the wrong terms). A
/// quotient within 1e-4 of a three-digit number is that number.
pub fn code_step(e: Estimator, distance: f64) -> f64 {
    let h = distance / distance_per_step(e);
    if !(h.is_finite() && h > 0.0) {
        return h;
    }
    let scale = 10f64.powi(2 - h.log10().floor() as i32);
    let round = (h * scale).round() / scale;
    if (round - h).abs() <= 1e-4 * h {
        round
    } else {
        h
    }
}

/// A name, or one call whose parentheses close at the end (`vec3(a - b, ...)`): an operand
/// that needs no parentheses of its own.
fn is_primary(expr: &str) -> bool {
    if expr.chars().all(|c| c.is_ascii_alphanumeric() || c == '_') {
        return true;
    }
    let Some(open) = expr.find('(') else {
        return false;
    };
    if !expr[..open]
        .chars()
        .all(|c| c.is_ascii_alphanumeric() || c == '_')
    {
        return false;
    }
    let mut depth = 0;
    for (i, c) in expr.char_indices().skip(open) {
        match c {
            '(' => depth += 1,
            ')' => {
                depth -= 1;
                if depth == 0 {
                    return i == expr.len() - 1;
                }
            }
            _ => {}
        }
    }
    false
}

/// A float literal GLSL reads back as the same f32 (the one writer, [`crate::glsl::float`]).
pub use crate::glsl::float::literal as glsl_float;

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn locals_never_hide_a_name_the_sdf_call_or_the_parameters_use() {
        // `map(p, n)` passes a global `n`, and a parameter is called `e`: the body's own
        // `n` and `e` would hide them, so its locals get the prefix.
        let target = PasteTarget {
            declarations: vec!["vec3 p".into(), "float e".into()],
            ..PasteTarget::default()
        };
        let sdf = |q: &str| format!("map({q}, n)");
        let body = user_body(
            Estimator::Forward,
            &sdf,
            &Step::Choice(EpsilonChoice::Fixed(1e-3)),
            &target,
        );
        assert!(body.contains("vec3 sn_n = "), "{body}");
        assert!(body.contains("map(p, n)"), "{body}");
        // Nothing taken: the plain names.
        let plain = user_body(
            Estimator::Forward,
            &|q| format!("map({q})"),
            &Step::Choice(EpsilonChoice::Fixed(1e-3)),
            &PasteTarget::default(),
        );
        assert!(plain.contains("vec3 n = "), "{plain}");
    }

    #[test]
    fn a_kept_step_is_written_as_given() {
        let sdf = |q: &str| format!("map({q})");
        let body = user_body(
            Estimator::Central,
            &sdf,
            &Step::Expr {
                text: "0.0005*t".into(),
                constant: false,
            },
            &PasteTarget::default(),
        );
        assert!(body.starts_with("{\n    float h = 0.0005*t;\n"), "{body}");
    }
}
