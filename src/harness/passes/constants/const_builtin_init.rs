//! `const_builtin_init`: a global (`const` or not) whose initializer naga cannot evaluate at
//! compile time (a builtin it has no constant evaluator for, `mix`, `smoothstep`,
//! `intBitsToFloat`, ...; a ternary) becomes a global assigned once at the start of `main()`.
//!
//! naga evaluates global `const` initializers itself and gives up on these builtins ("Not
//! implemented as constant expression: Mix built-in function"). The initializer is moved,
//! unchanged, into an assignment at the top of `main()`, before any code that could read the
//! name runs, so every read sees the value GLSL's constant would have had (the GPU computes it
//! instead of the compiler). Globals initialized from such a name follow it, in declaration
//! order. A call of a user function counts too: naga accepts it in a global initializer but
//! never stores the result. So does a builtin naga refuses to fold out of its domain
//! (`acos(-3.0)`), which [`crate::harness::passes::const_math_domain`] then replaces in `main()`. Not done when the name sizes an array (that needs a true constant), or when `main()`
//! comes before the declaration.

use std::collections::HashSet;
use std::ops::Range;

use glsl_lang::ast::{self, ExprData};

use crate::harness::lex;
use crate::harness::passes::tree::{self, expr_any};
use crate::harness::passes::{Ctx, Family, Pass, Start};
use crate::harness::syntax::{self, span};
use crate::source::edit::{Edit, Edits, Piece};

pub const PASS: Pass = Pass {
    name: "const_builtin_init",
    family: Family::Constants,
    gap: "builtins and ternaries in global initializers",
    start: Start::Top(run),
};

/// Builtins naga 30's constant evaluator does not implement (from its `MathFunction` list and
/// its handling of bit casts and relational functions).
const NOT_CONSTANT: [&str; 30] = [
    "mix",
    "smoothstep",
    "reflect",
    "refract",
    "faceforward",
    "determinant",
    "inverse",
    "transpose",
    "outerProduct",
    "matrixCompMult",
    "ldexp",
    "frexp",
    "modf",
    "intBitsToFloat",
    "uintBitsToFloat",
    "floatBitsToInt",
    "floatBitsToUint",
    "packHalf2x16",
    "unpackHalf2x16",
    "packUnorm2x16",
    "packSnorm2x16",
    "unpackUnorm2x16",
    "unpackSnorm2x16",
    "packUnorm4x8",
    "packSnorm4x8",
    "unpackUnorm4x8",
    "unpackSnorm4x8",
    "bitfieldExtract",
    "bitfieldInsert",
    "fma",
];

struct Declarator<'a> {
    name: &'a str,
    /// End of the name and its array brackets.
    name_end: usize,
    init: Option<&'a ast::Initializer>,
}

fn declarators(list: &ast::InitDeclaratorList) -> Vec<Declarator<'_>> {
    let mut out = Vec::new();
    if let Some(name) = &list.head.name {
        let end = list
            .head
            .array_specifier
            .as_ref()
            .and_then(span)
            .or_else(|| span(name))
            .map_or(0, |r| r.end);
        out.push(Declarator {
            name: name.0.as_str(),
            name_end: end,
            init: list.head.initializer.as_ref(),
        });
    }
    for t in &list.tail {
        let end = t
            .ident
            .array_spec
            .as_ref()
            .and_then(span)
            .or_else(|| span(&t.ident.ident))
            .map_or(0, |r| r.end);
        out.push(Declarator {
            name: t.ident.ident.0.as_str(),
            name_end: end,
            init: t.initializer.as_ref(),
        });
    }
    out
}

fn storage(
    list: &ast::InitDeclaratorList,
) -> Vec<(ast::StorageQualifierData, Option<Range<usize>>)> {
    list.head
        .ty
        .qualifier
        .iter()
        .flat_map(|q| &q.qualifiers)
        .filter_map(|q| match &q.content {
            ast::TypeQualifierSpecData::Storage(s) => Some((s.content.clone(), span(q))),
            _ => None,
        })
        .collect()
}

fn init_any(init: &ast::Initializer, pred: &mut dyn FnMut(&ast::Expr) -> bool) -> bool {
    match &init.content {
        ast::InitializerData::Simple(e) => expr_any(e, pred),
        ast::InitializerData::List(l) => l.iter().any(|i| init_any(i, pred)),
    }
}

fn run(ctx: &Ctx) -> Edits {
    let mut edits = Edits::new();
    let Some(main) = tree::functions(&ctx.ast.unit).find(|f| f.prototype.name.0 == "main") else {
        return edits;
    };
    let (Some(main_span), Some(body)) = (span(main), span(&main.statement)) else {
        return edits;
    };
    if ctx.text.get(body.start..body.start + 1) != Some("{") || !ctx.ast.editable(&body) {
        return edits;
    }
    let mut demoted: HashSet<String> = HashSet::new();
    let mut assignments: Vec<(String, Range<usize>)> = Vec::new();
    for d in &ctx.ast.unit.0 {
        let ast::ExternalDeclarationData::Declaration(decl) = &d.content else {
            continue;
        };
        let ast::DeclarationData::InitDeclaratorList(list) = &decl.content else {
            continue;
        };
        let quals = storage(list);
        let is_const = quals
            .iter()
            .any(|(q, _)| *q == ast::StorageQualifierData::Const);
        // Only plain globals hold values this pass can move (not uniforms, inputs, buffers).
        if quals
            .iter()
            .any(|(q, _)| *q != ast::StorageQualifierData::Const)
        {
            continue;
        }
        let decls = declarators(list);
        let mut needs = |init: &ast::Initializer| {
            init_any(init, &mut |e| match &e.content {
                // A user function is never a constant; naga takes the call but drops the
                // store into the global (it reads as zero).
                ExprData::FunCall(f, _) => {
                    syntax::call_name(f).is_some_and(|n| {
                        (NOT_CONSTANT.contains(&n) && ctx.is_builtin(n))
                            || ctx.user_functions.contains(n)
                    }) || crate::harness::passes::const_math_domain::is_out_of_domain(ctx, e)
                }
                ExprData::Variable(v) => demoted.contains(v.0.as_str()),
                // naga's constant evaluator loses the selected value ("Handle 0 of
                // LocalVariable is either not present").
                ExprData::Ternary(..) => true,
                _ => false,
            })
        };
        let moving: Vec<bool> = decls
            .iter()
            .map(|dcl| dcl.init.is_some_and(&mut needs))
            .collect();
        if !moving.iter().any(|m| *m) {
            continue;
        }
        let Some(decl_span) = span(decl) else {
            return Edits::new();
        };
        if decl_span.start > main_span.start
            || !ctx.ast.editable(&decl_span)
            || ctx.ast.in_macro(&decl_span)
        {
            return Edits::new();
        }
        if is_const {
            let Some(r) = quals.iter().find_map(|(_, r)| r.clone()) else {
                return Edits::new();
            };
            let end = if ctx.text[r.end..].starts_with(' ') {
                r.end + 1
            } else {
                r.end
            };
            edits.delete(r.start..end);
        }
        for (dcl, mv) in decls.iter().zip(moving) {
            if !mv {
                continue;
            }
            let Some(init) = dcl.init.and_then(span) else {
                return Edits::new();
            };
            demoted.insert(dcl.name.to_string());
            edits.delete(dcl.name_end..init.end);
            assignments.push((dcl.name.to_string(), init));
        }
    }
    if assignments.is_empty() || sizes_an_array(ctx.text, &demoted) {
        return Edits::new();
    }
    let mut pieces = vec![Piece::Text(
        "\n    // sdf-normals: constants naga cannot evaluate, computed once here".into(),
    )];
    for (name, init) in assignments {
        pieces.push(Piece::Text(format!("\n    {name} = ")));
        pieces.push(Piece::Copy(init));
        pieces.push(Piece::Text(";".into()));
    }
    edits.push(Edit {
        range: body.start + 1..body.start + 1,
        pieces,
    });
    edits
}

/// Whether one of `names` appears between array brackets (`float a[N]`).
fn sizes_an_array(text: &str, names: &HashSet<String>) -> bool {
    let toks = lex::tokenize(text);
    let mut depth = 0usize;
    toks.iter().any(|t| {
        match t.text(text) {
            "[" => depth += 1,
            "]" => depth = depth.saturating_sub(1),
            s => return depth > 0 && names.contains(s),
        }
        false
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::harness::passes::testing::{assert_closes, assert_untouched, repro};

    #[test]
    fn closes_const_mix() {
        let out = assert_closes(&PASS, &repro("constmix"));
        assert!(out.contains("\nvec3 TINT;\n"), "{out}");
        assert!(
            out.contains("    TINT = mix(vec3(0.2, 0.3, 0.4), vec3(1.0), 0.25);"),
            "{out}"
        );
    }

    #[test]
    fn closes_const_intbits() {
        let out = assert_closes(&PASS, &repro("const_intbits"));
        assert!(out.contains("BIG = uintBitsToFloat(0x7f000000u);"), "{out}");
    }

    #[test]
    fn closes_ternary_initializers() {
        let out = assert_closes(&PASS, &repro("global_init_runtime"));
        assert!(out.contains("\nfloat STEPS;\n"), "{out}");
        assert!(
            out.contains("STEPS = 64.0 * (QUALITY > 0.5 ? 2.0 : 1.0);"),
            "{out}"
        );
        // In-domain literals fold in naga: left alone.
        assert!(out.contains("const float QUALITY = 1.0;"), "{out}");
        assert!(!out.contains("QUALITY = 1.0;\n    "), "{out}");
    }

    #[test]
    fn dependents_follow_in_order() {
        let out = assert_closes(
            &PASS,
            "#version 450\nlayout(location=0) out vec4 o;\nconst vec3 A = mix(vec3(0.1), vec3(0.9), 0.25), B = vec3(1.0);\nconst vec3 C = A * 2.0;\nvec3 g = C + B;\nvoid main(){ o = vec4(g, 1.0); }\n",
        );
        let a = out.find("A = mix").unwrap();
        let c = out.find("C = A * 2.0;").unwrap();
        let g = out.find("g = C + B;").unwrap();
        assert!(a < c && c < g, "{out}");
        assert!(out.contains("vec3 A, B = vec3(1.0);"), "{out}");
    }

    #[test]
    fn leaves_constants_naga_folds() {
        assert_untouched(
            &PASS,
            "#version 450\nconst vec3 L = normalize(vec3(1.0, 2.0, 3.0));\nconst float K = sqrt(2.0) * clamp(3.0, 0.0, 1.0);\nvoid main(){ }\n",
        );
    }
}
