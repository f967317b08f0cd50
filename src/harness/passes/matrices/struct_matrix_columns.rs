//! `struct_matrix_columns`: a struct member of a two-row matrix type (`mat2`, `mat3x2`,
//! `mat4x2`) becomes one `vec2` member per column, with helpers for whole-matrix use.
//!
//! naga's GLSL front end lays out every `struct` as if it were in a std140 uniform block, and
//! it cannot represent std140's 16-byte column stride for a two-row matrix, so a plain local
//! struct like `struct Xf { mat2 m; vec2 t; };` is rejected ("unsupported matrix of the form
//! matCx2 ... in std140 block layout", gfx-rs/wgpu#4375), though nothing about it is in a
//! buffer. Columns as separate `vec2` members have no such trouble, and each use keeps its
//! meaning:
//!
//! - `x.m[0]` (a literal column, read or written, swizzled or not) is `x.m_c0`;
//! - any other read of `x.m` is `sdfn_get_Xf_m(x)`, which rebuilds the matrix;
//! - `x.m = e` is `sdfn_set_Xf_m(x, e)` (an `inout` helper returning the value, as the
//!   assignment does); `x.m op= e` is the same with the old value read first, only where `x` is
//!   a plain variable path (read twice);
//! - the constructor `Xf(a, b)` is `sdfn_make_Xf(a, b)`, which evaluates each argument once.
//!
//! Left alone (so naga's error stays): a struct named in a uniform or buffer block or by a
//! qualified global (`uniform`, `in`, `const`: there the layout may be an interface, and it is
//! not this pass's to change), a
//! matrix member with array brackets, a struct declared inside a function, a column picked by
//! a non-literal index that is written, `++`/`--` on a column, a member passed to a function
//! that has an `out`/`inout` parameter in that place, and any of these spelled in a macro.

use std::collections::{HashMap, HashSet};
use std::ops::Range;

use glsl_lang::ast::{self, ExprData, TypeSpecifierNonArrayData as T};

use crate::harness::passes::{walked, Ctx, Family, Gap, Pass, Start};
use crate::harness::syntax::{self, span};
use crate::harness::types::{Env, Ty, Visit};
use crate::source::edit::Edits;

pub const PASS: Pass = Pass {
    name: "struct_matrix_columns",
    family: Family::Matrices,
    gap: "two-row matrix members of a struct (naga's std140 layout of every struct)",
    start: Start::Hooks(start),
};

/// A struct this pass rewrites.
struct Target {
    /// Members in order: name, the member as a parameter (`float w[3]`), columns when it is a
    /// two-row matrix.
    members: Vec<(String, String, Option<u8>)>,
    /// Where the declaration ends (after its `;`), for the helpers.
    end: usize,
}

/// Column count of a two-row matrix type.
fn two_row_columns(t: &ast::TypeSpecifierNonArray) -> Option<u8> {
    match t.content {
        T::Mat2 | T::Mat22 => Some(2),
        T::Mat32 => Some(3),
        T::Mat42 => Some(4),
        _ => None,
    }
}

/// The structs with two-row matrix members declared at global scope, and the edits to their
/// members; `None` when one of them cannot be rewritten.
fn targets(ctx: &Ctx, edits: &mut Edits) -> Option<HashMap<String, Target>> {
    let mut out = HashMap::new();
    for d in &ctx.ast.unit.0 {
        let ast::ExternalDeclarationData::Declaration(decl) = &d.content else {
            continue;
        };
        let ast::DeclarationData::InitDeclaratorList(list) = &decl.content else {
            continue;
        };
        let T::Struct(s) = &list.head.ty.ty.ty.content else {
            continue;
        };
        if !s.fields.iter().any(|f| two_row_columns(&f.ty.ty).is_some()) {
            continue;
        }
        let name = s.name.as_ref()?.0.to_string();
        // `struct S { ... } v;` declares a variable too; with a qualifier it may be an
        // interface. Keep to the plain type declaration.
        if list.head.name.is_some() || list.head.ty.qualifier.is_some() || !list.tail.is_empty() {
            return None;
        }
        let decl_span = span(decl)?;
        if !ctx.ast.editable(&decl_span) || ctx.ast.in_macro(&decl_span) {
            return None;
        }
        let mut members = Vec::new();
        for f in &s.fields {
            // The type is the text before the first name (glsl-lang's span of the type runs
            // on over the names).
            let field = span(f)?;
            let first = span(f.identifiers.first()?)?;
            let last = span(f.identifiers.last()?)?;
            if !ctx.ast.editable(&field) || first.start < field.start {
                return None;
            }
            let ty_text = ctx.text[field.start..first.start].trim().to_string();
            let cols = two_row_columns(&f.ty.ty);
            if cols.is_some() && (f.ty.array_specifier.is_some() || f.qualifier.is_some()) {
                return None;
            }
            let mut columns = Vec::new();
            for id in &f.identifiers {
                let m = id.ident.0.to_string();
                let declarator = span(id)?;
                if let Some(c) = cols {
                    if id.array_spec.is_some() {
                        return None;
                    }
                    columns.extend((0..c).map(|i| column(&m, i)));
                }
                let param = format!("{ty_text} {}", ctx.slice(&declarator));
                members.push((m, param, cols));
            }
            if cols.is_some() {
                edits.replace(
                    field.start..last.end,
                    format!("vec2 {}", columns.join(", ")),
                );
            }
        }
        let end = decl_span.end;
        let end = if ctx.text[end..].starts_with(';') {
            end + 1
        } else {
            end
        };
        out.insert(name, Target { members, end });
    }
    Some(out)
}

fn column(member: &str, i: u8) -> String {
    format!("{member}_c{i}")
}

fn getter(s: &str, m: &str) -> String {
    format!("sdfn_get_{s}_{m}")
}

fn setter(s: &str, m: &str) -> String {
    format!("sdfn_set_{s}_{m}")
}

fn maker(s: &str) -> String {
    format!("sdfn_make_{s}")
}

/// Whether the struct is named by a block, a `uniform`/`buffer` global, or a local struct.
fn used_as_interface(ctx: &Ctx, names: &HashSet<String>) -> bool {
    ctx.ast.unit.0.iter().any(|d| match &d.content {
        ast::ExternalDeclarationData::Declaration(decl) => match &decl.content {
            ast::DeclarationData::Block(b) => b.fields.iter().any(|f| names_any(&f.ty, names)),
            ast::DeclarationData::InitDeclaratorList(list) => {
                list.head.ty.qualifier.is_some() && names_any(&list.head.ty.ty, names)
            }
            _ => false,
        },
        _ => false,
    })
}

fn names_any(t: &ast::TypeSpecifier, names: &HashSet<String>) -> bool {
    matches!(&t.ty.content, T::TypeName(n) if names.contains(n.0.as_str()))
}

/// A read-only path: variables, members and literal or variable indices, so reading it twice
/// is reading the same thing.
fn is_plain_path(e: &ast::Expr) -> bool {
    match &e.content {
        ExprData::Variable(_) => true,
        ExprData::Dot(a, _) => is_plain_path(a),
        ExprData::Bracket(a, i) => {
            is_plain_path(a)
                && matches!(
                    i.content,
                    ExprData::IntConst(_) | ExprData::UIntConst(_) | ExprData::Variable(_)
                )
        }
        _ => false,
    }
}

/// The innermost expression of an l-value chain (swizzles, members, indices stripped down to
/// the first `base.member` of a rewritten struct).
fn lvalue_root<'e>(
    e: &'e ast::Expr,
    env: &Env,
    targets: &HashMap<String, Target>,
) -> Option<&'e ast::Expr> {
    if member_of(e, env, targets).is_some() {
        return Some(e);
    }
    match &e.content {
        ExprData::Dot(a, _) | ExprData::Bracket(a, _) => lvalue_root(a, env, targets),
        _ => None,
    }
}

/// For `base.m` with `m` a two-row matrix member of a rewritten struct: struct name, member,
/// column count.
fn member_of(
    e: &ast::Expr,
    env: &Env,
    targets: &HashMap<String, Target>,
) -> Option<(String, String, u8)> {
    let ExprData::Dot(a, field) = &e.content else {
        return None;
    };
    let Some(Ty::Struct(s)) = env.type_of(a) else {
        return None;
    };
    let t = targets.get(&s)?;
    let (m, _, cols) = t.members.iter().find(|(m, _, _)| m == field.0.as_str())?;
    Some((s, m.clone(), (*cols)?))
}

/// Indices of the `out` / `inout` parameters of each user function (any overload).
fn written_params(unit: &ast::TranslationUnit) -> HashMap<String, HashSet<usize>> {
    let mut out: HashMap<String, HashSet<usize>> = HashMap::new();
    let mut note = |p: &ast::FunctionPrototype| {
        for (i, param) in p.parameters.iter().enumerate() {
            let q = match &param.content {
                ast::FunctionParameterDeclarationData::Named(q, _)
                | ast::FunctionParameterDeclarationData::Unnamed(q, _) => q,
            };
            let writes = q.iter().flat_map(|q| &q.qualifiers).any(|q| {
                matches!(
                    &q.content,
                    ast::TypeQualifierSpecData::Storage(s)
                        if matches!(s.content, ast::StorageQualifierData::Out | ast::StorageQualifierData::InOut)
                )
            });
            if writes {
                out.entry(p.name.0.to_string()).or_default().insert(i);
            }
        }
    };
    for d in &unit.0 {
        match &d.content {
            ast::ExternalDeclarationData::FunctionDefinition(f) => note(&f.prototype),
            ast::ExternalDeclarationData::Declaration(decl) => {
                if let ast::DeclarationData::FunctionPrototype(p) = &decl.content {
                    note(p)
                }
            }
            _ => {}
        }
    }
    out
}

struct Rewrite<'a> {
    ctx: &'a Ctx<'a>,
    targets: HashMap<String, Target>,
    written: HashMap<String, HashSet<usize>>,
    edits: Edits,
    /// Spans of `base.m` already rewritten by an enclosing expression.
    done: HashSet<Range<usize>>,
    used_get: HashSet<(String, String)>,
    used_set: HashSet<(String, String)>,
    used_make: HashSet<String>,
    /// A use this pass cannot keep the meaning of.
    failed: bool,
}

impl Rewrite<'_> {
    fn text(&self, e: &ast::Expr) -> Option<(Range<usize>, &str)> {
        let r = span(e)?;
        self.ctx
            .ast
            .editable(&r)
            .then(|| (r.clone(), self.ctx.slice(&r)))
    }

    /// `base.m` as the matrix value.
    fn read(&mut self, e: &ast::Expr, s: &str, m: &str) {
        let ExprData::Dot(base, _) = &e.content else {
            return;
        };
        let (Some((whole, _)), Some((base_span, _))) = (self.text(e), self.text(base)) else {
            self.failed = true;
            return;
        };
        // Around the base, so that edits inside it (a constructor) still apply.
        self.edits.insert(whole.start, format!("{}(", getter(s, m)));
        self.edits.replace(base_span.end..whole.end, ")");
        self.done.insert(whole);
        self.used_get.insert((s.to_string(), m.to_string()));
    }
}

impl Visit for Rewrite<'_> {
    fn expr(&mut self, e: &ast::Expr, env: &Env) {
        if self.failed {
            return;
        }
        let Some(whole) = span(e) else { return };
        match &e.content {
            ExprData::Assignment(lhs, op, rhs) => {
                let Some(root) = lvalue_root(lhs, env, &self.targets) else {
                    return;
                };
                let Some((s, m, _)) = member_of(root, env, &self.targets) else {
                    return;
                };
                if !std::ptr::eq(root, lhs.as_ref()) {
                    // A column (or part of one) is written: only a literal column can be.
                    if !literal_column(lhs, root) {
                        self.failed = true;
                    }
                    return;
                }
                let ExprData::Dot(base, _) = &root.content else {
                    return;
                };
                // The base is copied into the call (twice for `op=`): it must be a plain path,
                // with no edits of its own.
                let (Some(_), Some((_, base_text)), Some((rhs_span, _)), Some(lhs_span)) =
                    (self.text(e), self.text(base), self.text(rhs), span(lhs))
                else {
                    self.failed = true;
                    return;
                };
                if !is_plain_path(base) {
                    self.failed = true;
                    return;
                }
                let base_text = base_text.to_string();
                // `base.m op= rhs` -> `set(base, get(base) op (rhs))`, edits inside `rhs` kept.
                let (open, close) = match binary_of(&op.content) {
                    None => (format!("{}({base_text}, ", setter(&s, &m)), ")"),
                    Some(sym) => {
                        self.used_get.insert((s.clone(), m.clone()));
                        (
                            format!(
                                "{}({base_text}, {}({base_text}) {sym} (",
                                setter(&s, &m),
                                getter(&s, &m)
                            ),
                            "))",
                        )
                    }
                };
                self.edits.replace(whole.start..rhs_span.start, open);
                self.edits.insert(rhs_span.end, close);
                if rhs_span.end != whole.end {
                    self.failed = true;
                    return;
                }
                self.used_set.insert((s, m));
                self.done.insert(lhs_span);
            }
            // `++`/`--` on a member or a column: not rewritten.
            ExprData::Unary(op, x)
                if matches!(op.content, ast::UnaryOpData::Inc | ast::UnaryOpData::Dec)
                    && lvalue_root(x, env, &self.targets).is_some() =>
            {
                self.failed = true;
            }
            ExprData::PostInc(x) | ExprData::PostDec(x)
                if lvalue_root(x, env, &self.targets).is_some() =>
            {
                self.failed = true;
            }
            ExprData::Bracket(a, i) => {
                let Some((s, m, cols)) = member_of(a, env, &self.targets) else {
                    return;
                };
                let (Some(a_span), Some(i_span)) = (span(a), span(i)) else {
                    self.failed = true;
                    return;
                };
                let k = match i.content {
                    ExprData::IntConst(k) => i64::from(k),
                    ExprData::UIntConst(k) => i64::from(k),
                    // A computed column, read: from the rebuilt matrix (a write was refused
                    // at the assignment).
                    _ => {
                        self.read(a, &s, &m);
                        return;
                    }
                };
                if k < 0 || k >= i64::from(cols) {
                    self.failed = true;
                    return;
                }
                let ExprData::Dot(_, field) = &a.content else {
                    return;
                };
                let Some(field_span) = span(field) else {
                    self.failed = true;
                    return;
                };
                // `base.m[k]` -> `base.m_ck`: from the member name to the closing bracket.
                let r = field_span.start..whole.end;
                if !self.ctx.ast.editable(&whole)
                    || self.ctx.ast.in_macro(&whole)
                    || field_span.end > i_span.start
                    || a_span.end > whole.end
                {
                    self.failed = true;
                    return;
                }
                self.edits.replace(r, column(&m, k as u8));
                self.done.insert(a_span);
            }
            ExprData::FunCall(f, args) => {
                if let Some(name) = syntax::call_name(f) {
                    if let Some(params) = self.written.get(name) {
                        for (i, a) in args.iter().enumerate() {
                            if params.contains(&i) && lvalue_root(a, env, &self.targets).is_some() {
                                self.failed = true;
                                return;
                            }
                        }
                    }
                }
                let ctor = match &f.content {
                    ast::FunIdentifierData::TypeSpecifier(t) if t.array_specifier.is_none() => {
                        match &t.ty.content {
                            T::TypeName(n) => Some(n.0.to_string()),
                            _ => None,
                        }
                    }
                    ast::FunIdentifierData::Expr(fe) => match &fe.content {
                        ExprData::Variable(v) => Some(v.0.to_string()),
                        _ => None,
                    },
                    _ => None,
                };
                let Some(s) = ctor.filter(|s| self.targets.contains_key(s)) else {
                    return;
                };
                let Some(name_span) = span(f) else {
                    self.failed = true;
                    return;
                };
                if !self.ctx.ast.editable(&name_span) || self.ctx.slice(&name_span) != s {
                    self.failed = true;
                    return;
                }
                self.edits.replace(name_span, maker(&s));
                self.used_make.insert(s);
            }
            ExprData::Dot(..) => {
                if self.done.contains(&whole) {
                    return;
                }
                if let Some((s, m, _)) = member_of(e, env, &self.targets) {
                    self.read(e, &s, &m);
                }
            }
            _ => {}
        }
    }
}

/// Whether the chain from `lhs` down to `root` starts with a literal index (`root[1].y`).
fn literal_column(lhs: &ast::Expr, root: &ast::Expr) -> bool {
    let mut e = lhs;
    loop {
        match &e.content {
            ExprData::Bracket(a, i) if std::ptr::eq(a.as_ref(), root) => {
                return matches!(i.content, ExprData::IntConst(_) | ExprData::UIntConst(_))
            }
            ExprData::Dot(a, _) | ExprData::Bracket(a, _) => e = a,
            _ => return false,
        }
    }
}

fn binary_of(op: &ast::AssignmentOpData) -> Option<&'static str> {
    use ast::AssignmentOpData as A;
    Some(match op {
        A::Equal => return None,
        A::Mult => "*",
        A::Div => "/",
        A::Mod => "%",
        A::Add => "+",
        A::Sub => "-",
        A::LShift => "<<",
        A::RShift => ">>",
        A::And => "&",
        A::Xor => "^",
        A::Or => "|",
    })
}

fn helpers(s: &str, t: &Target, rw: &Rewrite) -> String {
    let mut out = format!(
        "\n// sdf-normals: {s}'s two-row matrices are stored as columns (naga lays out every struct as std140)\n"
    );
    if rw.used_make.contains(s) {
        let params: Vec<String> = t
            .members
            .iter()
            .map(|(_, param, _)| param.clone())
            .collect();
        let args: Vec<String> = t
            .members
            .iter()
            .flat_map(|(m, _, cols)| match cols {
                Some(c) => (0..*c).map(|i| format!("{m}[{i}]")).collect(),
                None => vec![m.clone()],
            })
            .collect();
        out.push_str(&format!(
            "{s} {}({}) {{ return {s}({}); }}\n",
            maker(s),
            params.join(", "),
            args.join(", ")
        ));
    }
    for (m, _, cols) in &t.members {
        let Some(c) = cols else { continue };
        let ty = crate::harness::passes::polyfills::mat_type(*c, 2);
        let key = (s.to_string(), m.clone());
        let cols: Vec<String> = (0..*c).map(|i| format!("v.{}", column(m, i))).collect();
        if rw.used_get.contains(&key) {
            out.push_str(&format!(
                "{ty} {}({s} v) {{ return {ty}({}); }}\n",
                getter(s, m),
                cols.join(", ")
            ));
        }
        if rw.used_set.contains(&key) {
            let stores: Vec<String> = (0..*c)
                .map(|i| format!("v.{} = x[{i}];", column(m, i)))
                .collect();
            out.push_str(&format!(
                "{ty} {}(inout {s} v, {ty} x) {{ {} return x; }}\n",
                setter(s, m),
                stores.join(" ")
            ));
        }
    }
    out
}

fn start<'a>(ctx: &'a Ctx<'a>) -> Option<Box<dyn Gap + 'a>> {
    if !["mat2", "mat3x2", "mat4x2"]
        .iter()
        .any(|m| ctx.text.contains(m))
        || !ctx.text.contains("struct")
    {
        return None;
    }
    let mut edits = Edits::new();
    let targets = targets(ctx, &mut edits)?;
    if targets.is_empty() {
        return None;
    }
    let names: HashSet<String> = targets.keys().cloned().collect();
    if used_as_interface(ctx, &names)
        || targets.keys().any(|s| {
            // The helper names must be free.
            ctx.ast
                .idents
                .iter()
                .any(|i| i.starts_with("sdfn_") && i.ends_with(s.as_str()))
        })
    {
        return None;
    }
    let rw = Rewrite {
        ctx,
        targets,
        written: written_params(&ctx.ast.unit),
        edits,
        done: HashSet::new(),
        used_get: HashSet::new(),
        used_set: HashSet::new(),
        used_make: HashSet::new(),
        failed: false,
    };
    walked(rw, |mut rw| {
        if rw.failed || !rw.edits.is_consistent() {
            return Edits::new();
        }
        let mut edits = std::mem::take(&mut rw.edits);
        let mut order: Vec<(&String, &Target)> = rw.targets.iter().collect();
        order.sort_by_key(|(_, t)| t.end);
        for (s, t) in order {
            edits.insert(t.end, helpers(s, t, &rw));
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
    fn closes_struct_mat2() {
        let src = repro("struct_matrix_columns");
        assert!(
            naga(&src).unwrap_err().contains("Std140"),
            "{:?}",
            naga(&src)
        );
        let out = assert_closes(&PASS, &src);
        assert!(out.contains("vec2 spin_c0, spin_c1;"), "{out}");
        assert!(
            out.contains("sdfn_make_Frame(mat2(c, -s, s, c), vec2(0.5))"),
            "{out}"
        );
        assert!(out.contains("sdfn_get_Frame_spin(f) * p"), "{out}");
    }

    #[test]
    fn columns_assignments_and_compound_ops() {
        let out = run_alone(
            &PASS,
            "#version 450\nlayout(location=0) out vec4 o;\nstruct S { mat3x2 m; float k; };\nvoid main() { S a = S(mat3x2(1.0), 2.0); a.m[1].y = 3.0; a.m[2] = a.m[0]; a.m = mat3x2(2.0); a.m *= mat3(1.0); int i = int(gl_FragCoord.x) % 3; o = vec4(a.m[i], a.m * vec3(1.0)); }\n",
        );
        for want in [
            "vec2 m_c0, m_c1, m_c2;",
            "a.m_c1.y = 3.0;",
            "a.m_c2 = a.m_c0;",
            "sdfn_set_S_m(a, mat3x2(2.0));",
            "sdfn_set_S_m(a, sdfn_get_S_m(a) * (mat3(1.0)));",
            "vec4(sdfn_get_S_m(a)[i], sdfn_get_S_m(a) * vec3(1.0))",
        ] {
            assert!(out.contains(want), "{want}\n{out}");
        }
        naga(&out).unwrap();
    }

    #[test]
    fn interface_structs_and_unsafe_writes_are_left_to_naga() {
        // In a uniform block the layout is an interface: naga's error stands.
        assert_untouched(
            &PASS,
            "#version 450\nlayout(location=0) out vec4 o;\nstruct S { mat2 m; };\nlayout(set=0, binding=0) uniform U { S s; };\nvoid main() { o = vec4(s.m[0], 0.0, 1.0); }\n",
        );
        // A computed column written.
        assert_untouched(
            &PASS,
            "#version 450\nlayout(location=0) out vec4 o;\nstruct S { mat2 m; };\nvoid main() { S a = S(mat2(1.0)); int i = int(gl_FragCoord.x) % 2; a.m[i] = vec2(0.0); o = vec4(a.m[0], 0.0, 1.0); }\n",
        );
        // Passed where a function writes it.
        assert_untouched(
            &PASS,
            "#version 450\nlayout(location=0) out vec4 o;\nstruct S { mat2 m; };\nvoid f(inout mat2 x) { x *= 2.0; }\nvoid main() { S a = S(mat2(1.0)); f(a.m); o = vec4(a.m[0], 0.0, 1.0); }\n",
        );
    }
}
