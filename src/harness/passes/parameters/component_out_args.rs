//! `component_out_args`: a vector component, struct field or array element of a local passed
//! to an `out` / `inout` parameter, `fold(q.y, 0.25)`, goes through a helper that copies it.
//!
//! GLSL passes `out` / `inout` arguments by copy-in/copy-out. naga passes a pointer instead,
//! and a pointer to one component of a local makes its SPIR-V back end panic ("Expression \[N\]
//! is not cached!") and its WGSL invalid (WGSL cannot take the address of a vector component).
//! The helper takes the whole local (`inout vec2 b`), copies the component into a temporary,
//! calls the function with it and copies it back: GLSL's copy-in/copy-out, spelled out. Index
//! expressions (`a[i].y`) become `int` parameters, so each is still evaluated once, at the call.
//!
//! The same helper carries a swizzle of a matrix column (`spin(frame[2].yz, a)`), which naga's
//! front end cannot take as an l-value ("Can't lookup field on this type"): the helper copies
//! the column, writes the swizzle into the copy and stores the column back.
//!
//! naga accepts the first kind of shader, so the harness asks [`crate::naga_front::needs_gap_passes`] to
//! send them here.

use std::collections::HashMap;

use glsl_lang::ast::{self, ExprData};

use crate::harness::passes::const_params::prototypes;
use crate::harness::passes::{walked, Ctx, Family, Gap, Pass, Start};
use crate::harness::syntax::{self, span};
use crate::harness::types::{self, Env, Scalar, Ty, Visit};
use crate::source::edit::Edits;

pub const PASS: Pass = Pass {
    name: "component_out_args",
    family: Family::Parameters,
    gap: "a component of a local passed to an `out`/`inout` parameter (naga panics)",
    start: Start::Hooks(start),
};

#[derive(Clone, Copy, PartialEq, Eq)]
enum Dir {
    In,
    Out,
    InOut,
}

struct Param {
    dir: Dir,
    ty: Option<Ty>,
}

struct Proto {
    params: Vec<Param>,
    ret: Option<Ty>,
}

fn type_text(t: &Ty) -> Option<String> {
    match t {
        Ty::Struct(n) if n != "?" => Some(n.clone()),
        Ty::Void => Some("void".into()),
        other => other.glsl(),
    }
}

/// A type as a declaration spells it: the type, and the array brackets after the name.
fn decl_text(t: &Ty) -> Option<(String, String)> {
    match t {
        Ty::Array(elem, Some(n)) => {
            let (base, dims) = decl_text(elem)?;
            Some((base, format!("[{n}]{dims}")))
        }
        Ty::Array(_, None) => None,
        other => Some((type_text(other)?, String::new())),
    }
}

fn signatures(unit: &ast::TranslationUnit) -> HashMap<String, Vec<Proto>> {
    let mut out: HashMap<String, Vec<Proto>> = HashMap::new();
    for p in prototypes(unit) {
        let params: Vec<Param> = p
            .parameters
            .iter()
            .map(|param| {
                let (q, ty, arrayed) = match &param.content {
                    ast::FunctionParameterDeclarationData::Named(q, d) => {
                        (q, &d.ty, d.ident.array_spec.is_some())
                    }
                    ast::FunctionParameterDeclarationData::Unnamed(q, t) => (q, t, false),
                };
                let mut dir = Dir::In;
                for s in q.iter().flat_map(|q| &q.qualifiers) {
                    if let ast::TypeQualifierSpecData::Storage(st) = &s.content {
                        match st.content {
                            ast::StorageQualifierData::Out => dir = Dir::Out,
                            ast::StorageQualifierData::InOut => dir = Dir::InOut,
                            _ => {}
                        }
                    }
                }
                let ty = (!arrayed && ty.array_specifier.is_none())
                    .then(|| types::from_non_array(&ty.ty))
                    .flatten();
                Param { dir, ty }
            })
            .collect();
        let ret = types::from_non_array(&p.ty.ty.ty).filter(|_| p.ty.ty.array_specifier.is_none());
        let list = out.entry(p.name.0.to_string()).or_default();
        // A prototype and its definition: one entry.
        let key: Vec<_> = params.iter().map(|q: &Param| q.ty.clone()).collect();
        if !list
            .iter()
            .any(|o| o.params.iter().map(|q| q.ty.clone()).collect::<Vec<_>>() == key)
        {
            list.push(Proto { params, ret });
        }
    }
    out
}

/// One step from a local to the component passed.
enum Step<'e> {
    Field(String),
    Index(&'e ast::Expr),
}

/// A component passed to an `out` / `inout` parameter: the variable at its root and the steps
/// down to it.
struct Path<'e> {
    root: String,
    steps: Vec<Step<'e>>,
    /// The last step is a swizzle of a matrix column (`m[2].yz`), which naga's front end cannot
    /// take as an l-value at all, whatever the root.
    column_swizzle: bool,
}

/// `e` as a component path naga mishandles: a component of a local (naga passes a pointer to
/// it), or a swizzle of a matrix column (naga rejects it).
fn component_path<'e>(e: &'e ast::Expr, env: &Env) -> Option<Path<'e>> {
    let mut steps = Vec::new();
    let mut cur = e;
    let mut column_swizzle = false;
    loop {
        match &cur.content {
            ExprData::Dot(base, field) => {
                let name = field.0.as_str();
                if let Some(Ty::Vector(..)) = env.type_of(base) {
                    let of_column = matches!(&base.content, ExprData::Bracket(m, _)
                        if matches!(env.type_of(m), Some(Ty::Matrix(..))));
                    if of_column && steps.is_empty() && types::is_swizzle(name) {
                        column_swizzle = true;
                    } else if name.len() != 1 || !types::is_swizzle(name) {
                        // A multi-component swizzle naga copies itself; inside a path it is no
                        // l-value step this helper can spell.
                        return None;
                    }
                }
                steps.push(Step::Field(name.to_string()));
                cur = base;
            }
            ExprData::Bracket(base, idx) => {
                steps.push(Step::Index(idx));
                cur = base;
            }
            ExprData::Variable(v) => {
                let root = v.0.as_str();
                if steps.is_empty() || !(column_swizzle || env.is_local(root)) {
                    return None;
                }
                steps.reverse();
                return Some(Path {
                    root: root.to_string(),
                    steps,
                    column_swizzle,
                });
            }
            _ => return None,
        }
    }
}

/// The matrix type under `m[i].sw`.
fn column_type(env: &Env, e: &ast::Expr) -> Option<Ty> {
    let ExprData::Dot(col, _) = &e.content else {
        return None;
    };
    let ExprData::Bracket(m, _) = &col.content else {
        return None;
    };
    env.type_of(m)
}

fn start<'a>(ctx: &'a Ctx<'a>) -> Option<Box<dyn Gap + 'a>> {
    struct Find<'a> {
        ctx: &'a Ctx<'a>,
        sigs: HashMap<String, Vec<Proto>>,
        function_start: usize,
        edits: Edits,
        /// Helper definitions by their text, with their names, per insertion point.
        helpers: Vec<(usize, String, String)>,
        seen: Vec<std::ops::Range<usize>>,
    }
    impl Visit for Find<'_> {
        fn function(&mut self, f: &ast::FunctionDefinition, _env: &Env) {
            self.function_start = span(f).map_or(0, |r| r.start);
        }
        fn expr(&mut self, e: &ast::Expr, env: &Env) {
            let ExprData::FunCall(f, args) = &e.content else {
                return;
            };
            let Some(name) = syntax::call_name(f) else {
                return;
            };
            let Some(sigs) = self.sigs.get(name) else {
                return;
            };
            let arg_tys: Vec<Option<Ty>> = args.iter().map(|a| env.type_of(a)).collect();
            let cands: Vec<&Proto> = sigs
                .iter()
                .filter(|s| s.params.len() == args.len())
                .collect();
            let proto = match cands.as_slice() {
                [one] => *one,
                many => {
                    let exact: Vec<&&Proto> = many
                        .iter()
                        .filter(|s| {
                            s.params
                                .iter()
                                .zip(&arg_tys)
                                .all(|(p, a)| p.ty.is_some() && p.ty == *a)
                        })
                        .collect();
                    match exact.as_slice() {
                        [one] => **one,
                        _ => return,
                    }
                }
            };
            let paths: Vec<Option<Path>> = args
                .iter()
                .zip(&proto.params)
                .map(|(a, p)| match p.dir {
                    Dir::In => None,
                    Dir::Out | Dir::InOut => component_path(a, env),
                })
                .collect();
            if paths.iter().all(Option::is_none) {
                return;
            }
            let Some(call) = span(e) else { return };
            if !self.ctx.ast.editable(&call) || self.seen.contains(&call) {
                return;
            }
            let Some(ret) = proto.ret.as_ref().and_then(type_text) else {
                return;
            };
            let mut params = Vec::new();
            let mut new_args = Vec::new();
            let mut before = Vec::new();
            let mut inner_args = Vec::new();
            let mut after = Vec::new();
            let mut roots: Vec<(String, String)> = Vec::new();
            for (j, ((a, p), path)) in args.iter().zip(&proto.params).zip(&paths).enumerate() {
                let Some(ar) = span(a).filter(|r| self.ctx.ast.editable(r)) else {
                    return;
                };
                match path {
                    None => {
                        let Some(t) = p.ty.as_ref().and_then(type_text) else {
                            return;
                        };
                        let q = match p.dir {
                            Dir::In => "in",
                            Dir::Out => "out",
                            Dir::InOut => "inout",
                        };
                        params.push(format!("{q} {t} a{j}"));
                        inner_args.push(format!("a{j}"));
                        new_args.push(self.ctx.slice(&ar).to_string());
                    }
                    Some(Path {
                        root,
                        steps,
                        column_swizzle,
                    }) => {
                        let Some((root_t, dims)) = env.variable(root).as_ref().and_then(decl_text)
                        else {
                            return;
                        };
                        let Some(comp_t) = arg_tys[j].as_ref().and_then(type_text) else {
                            return;
                        };
                        // Two components of one local (`f(v.x, v.y)`) share one parameter:
                        // two whole copies would each write the other's component back stale.
                        let b = match roots.iter().find(|(r, _)| r == root) {
                            Some((_, b)) => b.clone(),
                            None => {
                                let b = format!("b{j}");
                                params.push(format!("inout {root_t} {b}{dims}"));
                                new_args.push(root.clone());
                                roots.push((root.clone(), b.clone()));
                                b
                            }
                        };
                        let mut lvalue = b;
                        // The column a final matrix-column swizzle is taken from.
                        let mut column = String::new();
                        for (m, s) in steps.iter().enumerate() {
                            if *column_swizzle && m + 1 == steps.len() {
                                column = lvalue.clone();
                            }
                            match s {
                                Step::Field(f) => lvalue.push_str(&format!(".{f}")),
                                Step::Index(idx) => {
                                    let Some(ir) = span(*idx).filter(|r| self.ctx.ast.editable(r))
                                    else {
                                        return;
                                    };
                                    let it = match env.type_of(idx) {
                                        Some(Ty::Scalar(Scalar::Uint)) => "uint",
                                        _ => "int",
                                    };
                                    params.push(format!("{it} k{j}_{m}"));
                                    new_args.push(self.ctx.slice(&ir).to_string());
                                    lvalue.push_str(&format!("[k{j}_{m}]"));
                                }
                            }
                        }
                        before.push(format!("{comp_t} t{j} = {lvalue};"));
                        inner_args.push(format!("t{j}"));
                        if *column_swizzle {
                            let (Some(Step::Field(sw)), Some(Ty::Matrix(_, rows))) =
                                (steps.last(), column_type(env, a))
                            else {
                                return;
                            };
                            after.push(format!(
                                "vec{rows} c{j} = {column}; c{j}.{sw} = t{j}; {column} = c{j};"
                            ));
                        } else {
                            after.push(format!("{lvalue} = t{j};"));
                        }
                    }
                }
            }
            let inner = format!("{name}({})", inner_args.join(", "));
            let body = if ret == "void" {
                format!("{} {inner}; {} ", before.join(" "), after.join(" "))
            } else {
                format!(
                    "{} {ret} r = {inner}; {} return r; ",
                    before.join(" "),
                    after.join(" ")
                )
            };
            let sig_and_body = format!("({}) {{ {body}}}", params.join(", "));
            let at = self.function_start;
            let helper = match self
                .helpers
                .iter()
                .find(|(p, _, text)| *p == at && text.ends_with(&sig_and_body))
            {
                Some((_, n, _)) => n.clone(),
                None => {
                    let n = self.ctx.fresh(&format!("sdfn_{name}_out"));
                    self.helpers
                        .push((at, n.clone(), format!("{ret} {n}{sig_and_body}")));
                    n
                }
            };
            self.seen.push(call.clone());
            self.edits
                .replace(call, format!("{helper}({})", new_args.join(", ")));
        }
    }
    let mut sigs = signatures(&ctx.ast.unit);
    // Only functions with an `out` / `inout` parameter matter. `mainImage` has one, but only the
    // harness's `main()` calls it, with a whole local: without any other such function there is
    // nothing to find, and the typed walk is skipped.
    sigs.retain(|name, protos| {
        name != "mainImage"
            && protos
                .iter()
                .any(|p| p.params.iter().any(|q| q.dir != Dir::In))
    });
    if sigs.is_empty() {
        return None;
    }
    let v = Find {
        ctx,
        sigs,
        function_start: 0,
        edits: Edits::new(),
        helpers: Vec::new(),
        seen: Vec::new(),
    };
    walked(v, |mut v| {
        let mut by_place: Vec<(usize, String)> = Vec::new();
        for (at, _, text) in v.helpers {
            match by_place.iter_mut().find(|(p, _)| *p == at) {
            Some((_, s)) => {
                s.push_str(&text);
                s.push('\n');
            }
            None => by_place.push((
                at,
                format!("// sdf-normals: naga cannot pass a component of a local to out/inout\n{text}\n"),
            )),
        }
        }
        for (at, text) in by_place {
            v.edits.insert(at, text);
        }
        v.edits
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::harness::passes::testing::{assert_untouched, naga, repro, run_alone};

    #[test]
    fn closes_component_out_arguments() {
        let src = repro("component_out_args");
        // naga compiles this, then its SPIR-V writer panics.
        let panic = crate::naga_front::guard::catch(|| naga(&src));
        assert!(panic.is_err(), "naga no longer panics: {panic:?}");
        let out = run_alone(&PASS, &src);
        crate::naga_front::guard::catch(|| naga(&out))
            .unwrap_or_else(|p| panic!("still panics: {p}\n{out}"))
            .unwrap_or_else(|e| panic!("{e}\n{out}"));
        assert!(out.contains("float n = sdfn_fold_out(q, 0.25);"), "{out}");
        assert!(
            out.contains("float sdfn_fold_out(inout vec2 b0, in float a1) { float t0 = b0.y; float r = fold(t0, a1); b0.y = t0; return r; }"),
            "{out}"
        );
        assert!(out.contains("sdfn_bump_out(s)"), "{out}");
        assert!(out.contains("sdfn_bump_out2(a, i + 1)"), "{out}");
        assert!(out.contains("b0[k0_0] = t0;"), "{out}");
    }

    #[test]
    fn closes_matrix_column_swizzle_arguments() {
        let src = repro("matrix_column_store")
            .replace("m[2].yz = vec2(gl_FragCoord.x);\n    m[1].x += 0.5;\n", "");
        assert!(naga(&src).unwrap_err().contains("Can't lookup field"));
        let out = run_alone(&PASS, &src);
        naga(&out).unwrap_or_else(|e| panic!("{e}\n{out}"));
        assert!(
            out.contains("sdfn_spin_out(frame, 2, gl_FragCoord.y);"),
            "{out}"
        );
        assert!(
            out.contains("vec2 t0 = b0[k0_0].yz; spin(t0, a1); vec3 c0 = b0[k0_0]; c0.yz = t0; b0[k0_0] = c0;"),
            "{out}"
        );
    }

    #[test]
    fn two_components_of_one_local_share_its_copy() {
        let src = "#version 450\nlayout(location=0) out vec4 o;\nvoid swap(inout float a, inout float b) { float t = a; a = b; b = t; }\nvoid main() { vec2 v = gl_FragCoord.xy; swap(v.x, v.y); o = vec4(v, 0.0, 1.0); }\n";
        let out = run_alone(&PASS, src);
        crate::naga_front::guard::catch(|| naga(&out))
            .unwrap_or_else(|p| panic!("still panics: {p}\n{out}"))
            .unwrap_or_else(|e| panic!("{e}\n{out}"));
        assert!(out.contains("sdfn_swap_out(v);"), "{out}");
        assert!(
            out.contains("void sdfn_swap_out(inout vec2 b0) { float t0 = b0.x; float t1 = b0.y; swap(t0, t1); b0.x = t0; b0.y = t1; }"),
            "{out}"
        );
    }

    #[test]
    fn whole_locals_globals_and_in_parameters_are_untouched() {
        assert_untouched(
            &PASS,
            "#version 450\nlayout(location=0) out vec4 o;\nvec4 g;\nvoid inc(inout float x) { x += 1.0; }\nfloat sq(float x) { return x * x; }\nvoid main() { float a = 1.0; vec2 v = vec2(2.0); inc(a); inc(g.y); o = vec4(sq(v.x), a, g.y, 1.0); }\n",
        );
    }
}
