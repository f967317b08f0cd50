//! `struct_equality`: `a == b` and `a != b` on structs become calls of a helper that compares
//! the members, `sdfn_equal_Hit(a, b)` and `!sdfn_equal_Hit(a, b)`.
//!
//! GLSL defines `==` on structs as true when every member is equal (arrays element by element,
//! matrices column by column, nested structs member by member); naga's IR has no struct
//! comparison ("Can't resolve type: IncompatibleOperands"). The helper is that definition
//! written out: each operand is evaluated once (it is an argument), and the members are
//! compared with the comparisons naga has. It goes right after the struct's declaration, so it
//! sees the type and every struct a member uses (declared before it).

use std::collections::{BTreeMap, HashSet};
use std::ops::Range;

use glsl_lang::ast::{self, ExprData};

use crate::harness::passes::{walked, Ctx, Family, Gap, Pass, Start};
use crate::harness::syntax::span;
use crate::harness::types::{Env, Ty, Visit};
use crate::source::edit::Edits;

pub const PASS: Pass = Pass {
    name: "struct_equality",
    family: Family::Operators,
    gap: "`==` / `!=` on structs",
    start: Start::Hooks(start),
};

/// The members of each struct a comparison needs, by name.
type Layouts = BTreeMap<String, Vec<(String, Ty)>>;

/// Collects the struct comparisons of the text and the member lists of every struct they reach.
struct Find<'a> {
    ctx: &'a Ctx<'a>,
    /// Comparison: operator token, whole expression, struct name, negated.
    hits: Vec<(Range<usize>, Range<usize>, String, bool)>,
    layouts: Layouts,
    /// A member the helper cannot compare (an unsized array, a type the checker does not
    /// know) stops that struct's comparisons.
    broken: HashSet<String>,
}

impl Find<'_> {
    /// Records `name` and every struct its members reach; `false` when one cannot be compared.
    fn note(&mut self, name: &str, env: &Env) -> bool {
        if self.layouts.contains_key(name) {
            return true;
        }
        if self.broken.contains(name) {
            return false;
        }
        let Some(fields) = env.struct_fields(name) else {
            self.broken.insert(name.to_string());
            return false;
        };
        let fields = fields.to_vec();
        self.layouts.insert(name.to_string(), fields.clone());
        let ok = fields.iter().all(|(_, t)| self.comparable(t, env));
        if !ok {
            self.layouts.remove(name);
            self.broken.insert(name.to_string());
        }
        ok
    }

    fn comparable(&mut self, t: &Ty, env: &Env) -> bool {
        match t {
            Ty::Scalar(_) | Ty::Vector(..) | Ty::Matrix(..) => true,
            Ty::Array(elem, Some(_)) => self.comparable(elem, env),
            Ty::Struct(s) => self.note(s, env),
            _ => false,
        }
    }
}

impl Visit for Find<'_> {
    fn expr(&mut self, e: &ast::Expr, env: &Env) {
        let ExprData::Binary(op, a, b) = &e.content else {
            return;
        };
        let negated = match op.content {
            ast::BinaryOpData::Equal => false,
            ast::BinaryOpData::NonEqual => true,
            _ => return,
        };
        let (Some(Ty::Struct(s)), Some(Ty::Struct(t))) = (env.type_of(a), env.type_of(b)) else {
            return;
        };
        if s != t {
            return;
        }
        let (Some(op_r), Some(whole)) = (span(op), span(e)) else {
            return;
        };
        let ast = &self.ctx.ast;
        if !ast.editable(&whole)
            || !ast.editable(&op_r)
            || !matches!(self.ctx.slice(&op_r), "==" | "!=")
            || self.hits.iter().any(|h| h.1 == whole)
            || !self.note(&s, env)
        {
            return;
        }
        self.hits.push((op_r, whole, s, negated));
    }
}

/// Statements setting `r` to `r && (x == y)` for values `x`, `y` of type `t`; `depth` numbers
/// the loop counters of nested arrays.
fn compare(x: &str, y: &str, t: &Ty, helpers: &BTreeMap<String, String>, depth: usize) -> String {
    match t {
        Ty::Matrix(cols, _) => (0..*cols)
            .map(|c| format!("r = r && {x}[{c}] == {y}[{c}]; "))
            .collect(),
        Ty::Array(elem, Some(n)) => {
            let i = format!("i{depth}");
            format!(
                "for (int {i} = 0; {i} < {n}; {i}++) {{ {}}} ",
                compare(
                    &format!("{x}[{i}]"),
                    &format!("{y}[{i}]"),
                    elem,
                    helpers,
                    depth + 1
                )
            )
        }
        Ty::Struct(s) => format!("r = r && {}({x}, {y}); ", helpers[s]),
        _ => format!("r = r && {x} == {y}; "),
    }
}

/// Where the helper for struct `name` goes: after the `;` of the top-level declaration that
/// defines it.
fn after_declaration(ctx: &Ctx, name: &str) -> Option<usize> {
    ctx.ast.unit.0.iter().find_map(|d| {
        let ast::ExternalDeclarationData::Declaration(decl) = &d.content else {
            return None;
        };
        let ty = match &decl.content {
            ast::DeclarationData::InitDeclaratorList(list) => &list.head.ty.ty,
            _ => return None,
        };
        let ast::TypeSpecifierNonArrayData::Struct(s) = &ty.ty.content else {
            return None;
        };
        if s.name.as_ref().map(|n| n.0.as_str()) != Some(name) {
            return None;
        }
        let r = span(d)?;
        if !ctx.ast.editable(&r) {
            return None;
        }
        let rest = &ctx.text[r.end..];
        let semi = rest.trim_start().strip_prefix(';').map(|_| {
            let skipped = rest.len() - rest.trim_start().len();
            r.end + skipped + 1
        });
        Some(semi.unwrap_or(r.end))
    })
}

fn start<'a>(ctx: &'a Ctx<'a>) -> Option<Box<dyn Gap + 'a>> {
    if !ctx.text.contains("==") && !ctx.text.contains("!=") {
        return None;
    }
    let v = Find {
        ctx,
        hits: Vec::new(),
        layouts: BTreeMap::new(),
        broken: HashSet::new(),
    };
    walked(v, |v| {
        let mut edits = Edits::new();
        if v.hits.is_empty() {
            return edits;
        }
        let mut places = BTreeMap::new();
        for name in v.layouts.keys() {
            match after_declaration(v.ctx, name) {
                Some(at) => {
                    places.insert(name.clone(), at);
                }
                // A struct declared where a helper cannot follow it (in a function, a macro).
                None => return edits,
            }
        }
        let helpers: BTreeMap<String, String> = v
            .layouts
            .keys()
            .map(|n| (n.clone(), v.ctx.fresh(&format!("sdfn_equal_{n}"))))
            .collect();
        for (name, fields) in &v.layouts {
            let body: String = fields
                .iter()
                .map(|(m, t)| compare(&format!("a.{m}"), &format!("b.{m}"), t, &helpers, 0))
                .collect();
            edits.insert(
            places[name],
            format!(
                "\n// sdf-normals: naga has no == on structs\nbool {h}({name} a, {name} b) {{ bool r = true; {body}return r; }}\n",
                h = helpers[name]
            ),
        );
        }
        for (op, whole, name, negated) in v.hits {
            let not = if negated { "!" } else { "" };
            edits.insert(whole.start, format!("{not}{}(", helpers[&name]));
            edits.replace(op, ",");
            edits.insert(whole.end, ")");
        }
        edits
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::harness::passes::testing::{assert_closes, assert_untouched, repro};

    #[test]
    fn closes_struct_equality() {
        let out = assert_closes(&PASS, &repro("struct_equality"));
        assert!(
            out.contains("bool sdfn_equal_Hit(Hit a, Hit b) { bool r = true; r = r && a.t == b.t; r = r && a.n == b.n; r = r && sdfn_equal_Tag(a.tag, b.tag); for (int i0 = 0; i0 < 2; i0++) { r = r && a.w[i0] == b.w[i0]; } r = r && a.m[0] == b.m[0]; r = r && a.m[1] == b.m[1]; r = r && a.m[2] == b.m[2]; return r; }"),
            "{out}"
        );
        assert!(out.contains("bool sdfn_equal_Tag(Tag a, Tag b)"), "{out}");
        assert!(
            out.find("bool sdfn_equal_Tag(").unwrap() < out.find("struct Hit").unwrap(),
            "{out}"
        );
        assert!(out.contains("sdfn_equal_Hit(h , MISS) ?"), "{out}");
        assert!(out.contains("!sdfn_equal_Hit(h , h2)"), "{out}");
    }

    #[test]
    fn other_comparisons_are_untouched() {
        assert_untouched(
            &PASS,
            "#version 450\nstruct S { float a; };\nvoid main() { S s = S(1.0); bool b = s.a == 1.0 && vec2(1.0) != vec2(s.a); }\n",
        );
    }
}
