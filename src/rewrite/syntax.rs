//! Small syntax queries the rewrite needs: names an expression reads, names a statement
//! declares or writes, and the factors of a product.

use std::collections::BTreeSet;

use glsl_lang::ast::{self, ExprData as E};

use crate::parse::visit::{walk_callee, walk_expr, Declared, Visitor};

/// Every identifier an expression reads or calls.
pub fn expr_idents(e: &ast::Expr, out: &mut BTreeSet<String>) {
    Idents(out).visit_expr(e);
}

/// Collects every name read, called or used as a constructor type.
struct Idents<'o>(&'o mut BTreeSet<String>);

impl<'a> Visitor<'a> for Idents<'_> {
    fn visit_expr(&mut self, e: &'a ast::Expr) {
        if let E::Variable(v) = &e.content {
            self.0.insert(v.0.to_string());
        }
        walk_expr(self, e);
    }

    fn visit_callee(&mut self, f: &'a ast::FunIdentifier) {
        match &f.content {
            ast::FunIdentifierData::Expr(x) => {
                if let E::Variable(v) = &x.content {
                    self.0.insert(v.0.to_string());
                }
            }
            ast::FunIdentifierData::TypeSpecifier(t) => {
                if let ast::TypeSpecifierNonArrayData::TypeName(n) = &t.ty.content {
                    self.0.insert(n.0.to_string());
                }
            }
        }
        walk_callee(self, f);
    }
}

/// Names a top-level statement declares, writes, and reads.
#[derive(Debug, Default, Clone)]
pub struct StatementNames {
    pub declares: BTreeSet<String>,
    pub writes: BTreeSet<String>,
    pub reads: BTreeSet<String>,
    /// Calls anything at all (used to keep statements with possible side effects in place).
    pub calls: BTreeSet<String>,
}

/// What `s` and every statement and expression inside it declare, write, read and call.
pub fn statement_names(s: &ast::Statement) -> StatementNames {
    let mut n = StatementNames::default();
    n.visit_statement(s);
    n
}

impl<'a> Visitor<'a> for StatementNames {
    fn declare(&mut self, d: Declared<'a>) {
        self.declares.insert(d.name.0.to_string());
    }

    fn visit_expr(&mut self, e: &'a ast::Expr) {
        let written = match &e.content {
            E::Assignment(lhs, _, _) => Some(lhs),
            E::PostInc(x) | E::PostDec(x) => Some(x),
            E::Unary(op, x)
                if matches!(op.content, ast::UnaryOpData::Inc | ast::UnaryOpData::Dec) =>
            {
                Some(x)
            }
            _ => None,
        };
        if let Some(base) = written.and_then(|x| crate::analysis::program::base_variable(x)) {
            self.writes.insert(base.to_string());
        }
        match &e.content {
            E::Variable(v) => {
                self.reads.insert(v.0.to_string());
            }
            E::FunCall(id, _) => {
                if let Some(name) = id.as_ident() {
                    self.calls.insert(name.0.to_string());
                }
            }
            _ => {}
        }
        walk_expr(self, e);
    }

    /// A called name or constructor type counts as read (the rewrite must not move a
    /// statement above the declaration of what it calls).
    fn visit_callee(&mut self, f: &'a ast::FunIdentifier) {
        Idents(&mut self.reads).visit_callee(f);
    }
}

/// The factors of a product `a * b * c` (left to right); a non-product is its only factor.
pub fn product_factors(e: &ast::Expr) -> Vec<&ast::Expr> {
    match &e.content {
        E::Binary(op, a, b) if matches!(op.content, ast::BinaryOpData::Mult) => {
            let mut v = product_factors(a);
            v.extend(product_factors(b));
            v
        }
        _ => vec![e],
    }
}

/// `true` for expressions that need no parentheses as a factor of a product.
pub fn is_primary(e: &ast::Expr) -> bool {
    !matches!(
        &e.content,
        E::Binary(..) | E::Ternary(..) | E::Assignment(..) | E::Comma(..) | E::Unary(..)
    ) || matches!(&e.content, E::Binary(op, ..) if matches!(op.content, ast::BinaryOpData::Mult))
}

/// The terms of a sum, and whether it is a left-leaning chain (`((a + b) + c) + d`), the order
/// a loop accumulates in.
pub fn sum_terms(e: &ast::Expr) -> (Vec<&ast::Expr>, bool) {
    match &e.content {
        E::Binary(op, a, b) if matches!(op.content, ast::BinaryOpData::Add) => {
            let (mut terms, left) = sum_terms(a);
            let right_is_sum = matches!(&b.content, E::Binary(op2, ..) if matches!(op2.content, ast::BinaryOpData::Add));
            let (bt, _) = sum_terms(b);
            terms.extend(bt);
            (terms, left && !right_is_sum)
        }
        _ => (vec![e], true),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn body(src: &str) -> Vec<ast::Statement> {
        let unit = crate::parse::parse_text(src, crate::parse::Dialect::Shadertoy, &[])
            .expect("parses")
            .unit;
        let ast::ExternalDeclarationData::FunctionDefinition(f) = &unit.0[0].content else {
            panic!("a function");
        };
        f.statement.statement_list.clone()
    }

    #[test]
    fn names_inside_switch_while_condition_for_init_and_operands() {
        let b = body(
            "void main() {
                switch (k) { case 0: a = f(x); break; }
                while ((b = g(y)) > 0.0) {}
                for (c = h(z); c < 1.0;) {}
                float d = 1.0 + m(w), e[2] = float[](n(v), 0.0);
            }",
        );
        let all: Vec<StatementNames> = b.iter().map(statement_names).collect();
        let set = |v: &[&str]| v.iter().map(|s| s.to_string()).collect::<BTreeSet<_>>();
        assert_eq!(all[0].writes, set(&["a"]));
        assert_eq!(all[0].calls, set(&["f"]));
        assert!(all[0].reads.is_superset(&set(&["k", "x"])));
        assert_eq!(all[1].writes, set(&["b"]));
        assert_eq!(all[1].calls, set(&["g"]));
        assert_eq!(all[2].writes, set(&["c"]));
        assert_eq!(all[2].calls, set(&["h"]));
        // A call inside an operand and one in an initializer list count as calls.
        assert_eq!(all[3].declares, set(&["d", "e"]));
        assert_eq!(all[3].calls, set(&["m", "n"]));
        assert!(all[3].reads.is_superset(&set(&["w", "v"])));
    }
}
