//! `sampler_params`: a function taking a `sampler2D` (or `samplerCube`, `sampler3D`) takes the
//! texture and the sampler separately, and its calls pass them.
//!
//! naga's GLSL front end has no combined sampler types outside a constructor, so
//! `vec4 tri(sampler2D sam, vec3 p)` does not parse ("Expected RightParen, found
//! Identifier(\"sampler2D\")"). The parameter becomes `texture2D sam_tex, sampler sam_smp`,
//! every use of `sam` in the body becomes `sampler2D(sam_tex, sam_smp)`, and each call passes the
//! pair its argument stands for (the harness declares `iChannel0` as
//! `sampler2D(iChannel0_tex, iChannel0_smp)`, so a pass's `iChannel0` argument becomes
//! `iChannel0_tex, iChannel0_smp`). The function samples the same texture with the same
//! sampler as before.

use std::collections::HashMap;
use std::ops::Range;

use glsl_lang::ast::{self, ExprData, TypeSpecifierNonArrayData as T};

use crate::harness::lex;
use crate::harness::passes::{tree, Ctx, Family, Pass, Start};
use crate::harness::syntax::{self, span};
use crate::harness::types::Ty;
use crate::source::edit::Edits;

pub const PASS: Pass = Pass {
    name: "sampler_params",
    family: Family::Parameters,
    gap: "`sampler2D` / `samplerCube` function parameters",
    start: Start::Top(run),
};

/// (texture type, combined type) of a sampler parameter type.
fn split_types(t: &T) -> Option<(&'static str, &'static str)> {
    Some(match t {
        T::Sampler2D => ("texture2D", "sampler2D"),
        T::SamplerCube => ("textureCube", "samplerCube"),
        T::Sampler3D => ("texture3D", "sampler3D"),
        _ => None?,
    })
}

struct SplitParam {
    tex: String,
    smp: String,
    combined: &'static str,
}

fn param_type(p: &ast::FunctionParameterDeclaration) -> &ast::TypeSpecifier {
    match &p.content {
        ast::FunctionParameterDeclarationData::Named(_, d) => &d.ty,
        ast::FunctionParameterDeclarationData::Unnamed(_, t) => t,
    }
}

fn prototypes(
    unit: &ast::TranslationUnit,
) -> Vec<(&ast::FunctionPrototype, Option<&ast::FunctionDefinition>)> {
    unit.0
        .iter()
        .filter_map(|d| match &d.content {
            ast::ExternalDeclarationData::FunctionDefinition(f) => Some((&f.prototype, Some(f))),
            ast::ExternalDeclarationData::Declaration(decl) => match &decl.content {
                ast::DeclarationData::FunctionPrototype(p) => Some((p, None)),
                _ => None,
            },
            ast::ExternalDeclarationData::Preprocessor(_) => None,
        })
        .collect()
}

/// Byte ranges of the arguments of the call expression at `call` in the text.
fn argument_ranges(text: &str, call: &Range<usize>) -> Option<Vec<Range<usize>>> {
    let src = &text[call.clone()];
    let toks = lex::tokenize(src);
    let open = toks.iter().position(|t| t.is(src, "("))?;
    let close = lex::matching_close(src, &toks, open)?;
    if close != toks.len() - 1 {
        return None;
    }
    Some(
        lex::split_args(src, &toks, open, close)
            .into_iter()
            .map(|r| call.start + toks[r.start].start..call.start + toks[r.end - 1].end)
            .collect(),
    )
}

fn run(ctx: &Ctx) -> Edits {
    let mut edits = Edits::new();
    let protos = prototypes(&ctx.ast.unit);
    // Sampler positions per (name, arity), the same for every overload that has any.
    let mut positions: HashMap<(String, usize), Vec<usize>> = HashMap::new();
    let mut ambiguous = Vec::new();
    for (p, _) in &protos {
        let pos: Vec<usize> = p
            .parameters
            .iter()
            .enumerate()
            .filter(|(_, q)| split_types(&param_type(q).ty.content).is_some())
            .map(|(i, _)| i)
            .collect();
        let key = (p.name.0.to_string(), p.parameters.len());
        match positions.get(&key) {
            Some(existing) if *existing != pos => ambiguous.push(key),
            Some(_) => {}
            None if pos.is_empty() => {}
            None => {
                positions.insert(key, pos);
            }
        }
    }
    for key in ambiguous {
        positions.remove(&key);
    }
    positions.retain(|_, v| !v.is_empty());
    if positions.is_empty() {
        return edits;
    }

    for (proto, def) in &protos {
        let key = (proto.name.0.to_string(), proto.parameters.len());
        if !positions.contains_key(&key) {
            continue;
        }
        let mut split: HashMap<String, SplitParam> = HashMap::new();
        // Parameter names are local to the function: only the text's own names are in the way.
        let mut taken = std::collections::HashSet::new();
        for (i, p) in proto.parameters.iter().enumerate() {
            let Some((tex_ty, combined)) = split_types(&param_type(p).ty.content) else {
                continue;
            };
            let Some(r) = span(p).filter(|r| ctx.ast.editable(r)) else {
                return Edits::new();
            };
            let name = match &p.content {
                ast::FunctionParameterDeclarationData::Named(_, d) => d.ident.ident.0.to_string(),
                ast::FunctionParameterDeclarationData::Unnamed(..) => format!("sdfn_sampler{i}"),
            };
            let tex = ctx.ast.fresh_name(&format!("{name}_tex"), &mut taken);
            let smp = ctx.ast.fresh_name(&format!("{name}_smp"), &mut taken);
            edits.replace(r, format!("{tex_ty} {tex}, sampler {smp}"));
            split.insert(name, SplitParam { tex, smp, combined });
        }
        if let Some(def) = def {
            rewrite_body(ctx, def, &split, &positions, &mut edits);
        }
    }
    // Calls outside the rewritten functions' own bodies.
    let none = HashMap::new();
    for f in tree::functions(&ctx.ast.unit) {
        let key = (f.prototype.name.0.to_string(), f.prototype.parameters.len());
        if positions.contains_key(&key) {
            continue;
        }
        rewrite_body(ctx, f, &none, &positions, &mut edits);
    }
    edits
}

/// Rewrites the calls in `f` and, for a function whose sampler parameters were split, the uses
/// of those parameters.
fn rewrite_body(
    ctx: &Ctx,
    f: &ast::FunctionDefinition,
    split: &HashMap<String, SplitParam>,
    positions: &HashMap<(String, usize), Vec<usize>>,
    edits: &mut Edits,
) {
    let mut arg_ranges: Vec<Range<usize>> = Vec::new();
    let mut uses: Vec<(Range<usize>, &SplitParam)> = Vec::new();
    let mut call_edits: Vec<(Range<usize>, String)> = Vec::new();
    for s in &f.statement.statement_list {
        tree::statement_any(s, &mut |e| {
            match &e.content {
                ExprData::FunCall(fi, args) => {
                    let Some(name) = syntax::call_name(fi) else {
                        return false;
                    };
                    let Some(pos) = positions.get(&(name.to_string(), args.len())) else {
                        return false;
                    };
                    let Some(call) = span(e).filter(|r| ctx.ast.editable(r)) else {
                        return false;
                    };
                    let Some(ranges) = argument_ranges(ctx.text, &call) else {
                        return false;
                    };
                    if ranges.len() != args.len() {
                        return false;
                    }
                    for &k in pos {
                        if let Some(pair) = pair_of(ctx, &args[k], split) {
                            arg_ranges.push(ranges[k].clone());
                            call_edits.push((ranges[k].clone(), pair));
                        }
                    }
                }
                ExprData::Variable(v) => {
                    if let (Some(p), Some(r)) = (split.get(v.0.as_str()), span(e)) {
                        uses.push((r, p));
                    }
                }
                _ => {}
            }
            false
        });
    }
    for (r, pair) in call_edits {
        edits.replace(r, pair);
    }
    for (r, p) in uses {
        if arg_ranges
            .iter()
            .any(|a| a.start <= r.start && r.end <= a.end)
        {
            continue;
        }
        if ctx.ast.editable(&r) && !ctx.ast.in_macro(&r) {
            edits.replace(r, format!("{}({}, {})", p.combined, p.tex, p.smp));
        }
    }
}

/// The `texture, sampler` pair an argument of sampler type stands for.
fn pair_of(ctx: &Ctx, arg: &ast::Expr, split: &HashMap<String, SplitParam>) -> Option<String> {
    match &arg.content {
        ExprData::Variable(v) => {
            if let Some(p) = split.get(v.0.as_str()) {
                return Some(format!("{}, {}", p.tex, p.smp));
            }
            // A channel the harness declares: `iChannelN` is its texture and sampler.
            let ch = crate::harness::inputs::channel_index(v.0.as_str())?;
            matches!(ctx.ast.around(v.0.as_str()), Some(Ty::Sampler(_))).then(|| {
                let (tex, smp) = crate::harness::template::channel_names(ch);
                format!("{tex}, {smp}")
            })
        }
        ExprData::FunCall(f, parts) => {
            let t = syntax::constructor_type(f)?;
            split_types(&t.ty.content)?;
            let [tex, smp] = parts.as_slice() else {
                return None;
            };
            // Usually `iChannelN`, whose expansion carries the invocation's span: take the
            // names from the tree, not the text.
            let text_of = |e: &ast::Expr| match &e.content {
                ExprData::Variable(v) => Some(v.0.to_string()),
                _ => span(e)
                    .filter(|r| ctx.ast.editable(r))
                    .map(|r| ctx.slice(&r).to_string()),
            };
            Some(format!("{}, {}", text_of(tex)?, text_of(smp)?))
        }
        _ => None,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::harness::passes::testing::{assert_closes, assert_untouched, repro};

    #[test]
    fn closes_sampler2d_param() {
        let out = assert_closes(&PASS, &repro("sampler2d_param"));
        assert!(
            out.contains("vec4 blur2(texture2D s_tex, sampler s_smp, vec2 uv) { return 0.5 * (texture(sampler2D(s_tex, s_smp), uv)"),
            "{out}"
        );
        assert!(
            out.contains("fragColor = blur2(iChannel1_tex, iChannel_smp, gl_FragCoord"),
            "{out}"
        );
    }

    #[test]
    fn cube_params_prototypes_and_forwarding() {
        let src = "#version 450
layout(set=0, binding=1) uniform textureCube iChannel1_tex;
layout(set=0, binding=2) uniform sampler iChannel1_smp;
#define iChannel1 samplerCube(iChannel1_tex, iChannel1_smp)
layout(location=0) out vec4 o;
vec3 sky(samplerCube s, vec3 d);
vec3 sky(samplerCube s, vec3 d) { return textureLod(s, d, 0.0).rgb; }
vec3 shade(in samplerCube env, vec3 d) { return sky(env, d) * 0.5; }
void main() { o = vec4(shade(iChannel1, normalize(gl_FragCoord.xyz)), 1.0); }
";
        let out = assert_closes(&PASS, src);
        assert!(
            out.contains("vec3 sky(textureCube s_tex, sampler s_smp, vec3 d);"),
            "{out}"
        );
        assert!(
            out.contains("return sky(env_tex, env_smp, d) * 0.5;"),
            "{out}"
        );
        assert!(
            out.contains("shade(iChannel1_tex, iChannel1_smp, normalize"),
            "{out}"
        );
    }

    #[test]
    fn leaves_texture_calls_alone() {
        assert_untouched(
            &PASS,
            "#version 450\nlayout(set=0, binding=1) uniform texture2D t;\nlayout(set=0, binding=2) uniform sampler s;\nvec4 f(vec2 p) { return texture(sampler2D(t, s), p); }\nvoid main() { vec4 x = f(vec2(0.5)); }\n",
        );
    }
}
