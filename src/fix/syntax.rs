//! Small syntax queries the rewrite needs: names an expression reads, names a statement
//! declares or writes, and the factors of a product.

use std::collections::BTreeSet;

use glsl_lang::ast::{self, ExprData as E};

/// Every identifier an expression reads or calls.
pub fn expr_idents(e: &ast::Expr, out: &mut BTreeSet<String>) {
    match &e.content {
        E::Variable(v) => {
            out.insert(v.0.to_string());
        }
        E::Unary(_, x) | E::PostInc(x) | E::PostDec(x) | E::Dot(x, _) => expr_idents(x, out),
        E::Binary(_, a, b) | E::Bracket(a, b) | E::Comma(a, b) | E::Assignment(a, _, b) => {
            expr_idents(a, out);
            expr_idents(b, out);
        }
        E::Ternary(a, b, c) => {
            expr_idents(a, out);
            expr_idents(b, out);
            expr_idents(c, out);
        }
        E::FunCall(id, args) => {
            match &id.content {
                ast::FunIdentifierData::Expr(x) => expr_idents(x, out),
                ast::FunIdentifierData::TypeSpecifier(t) => {
                    if let ast::TypeSpecifierNonArrayData::TypeName(n) = &t.ty.content {
                        out.insert(n.0.to_string());
                    }
                }
            }
            for a in args {
                expr_idents(a, out);
            }
        }
        E::IntConst(_)
        | E::UIntConst(_)
        | E::BoolConst(_)
        | E::FloatConst(_)
        | E::DoubleConst(_) => {}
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

pub fn statement_names(s: &ast::Statement) -> StatementNames {
    let mut n = StatementNames::default();
    collect_statement(s, &mut n);
    n
}

fn collect_statement(s: &ast::Statement, n: &mut StatementNames) {
    use ast::StatementData as S;
    match &s.content {
        S::Declaration(d) => {
            if let ast::DeclarationData::InitDeclaratorList(list) = &d.content {
                if let Some(name) = &list.head.name {
                    n.declares.insert(name.0.to_string());
                }
                if let Some(ast::InitializerData::Simple(e)) =
                    list.head.initializer.as_ref().map(|i| &i.content)
                {
                    collect_expr(e, n);
                }
                for t in &list.tail {
                    n.declares.insert(t.ident.ident.0.to_string());
                    if let Some(ast::InitializerData::Simple(e)) =
                        t.initializer.as_ref().map(|i| &i.content)
                    {
                        collect_expr(e, n);
                    }
                }
            }
        }
        S::Expression(e) => {
            if let Some(e) = &e.0 {
                collect_expr(e, n);
            }
        }
        S::Jump(j) => {
            if let ast::JumpStatementData::Return(Some(e)) = &j.content {
                collect_expr(e, n);
            }
        }
        S::Compound(c) => {
            for s in &c.statement_list {
                collect_statement(s, n);
            }
        }
        S::Selection(sel) => {
            collect_expr(&sel.cond, n);
            match &sel.rest.content {
                ast::SelectionRestStatementData::Statement(a) => collect_statement(a, n),
                ast::SelectionRestStatementData::Else(a, b) => {
                    collect_statement(a, n);
                    collect_statement(b, n);
                }
            }
        }
        S::Iteration(it) => match &it.content {
            ast::IterationStatementData::For(init, rest, body) => {
                match &init.content {
                    ast::ForInitStatementData::Expression(Some(e)) => collect_expr(e, n),
                    ast::ForInitStatementData::Declaration(d) => {
                        collect_statement(&ast::StatementData::Declaration((**d).clone()).into(), n)
                    }
                    ast::ForInitStatementData::Expression(None) => {}
                }
                if let Some(ast::ConditionData::Expr(e)) =
                    rest.condition.as_ref().map(|c| &c.content)
                {
                    collect_expr(e, n);
                }
                if let Some(e) = &rest.post_expr {
                    collect_expr(e, n);
                }
                collect_statement(body, n);
            }
            ast::IterationStatementData::While(c, body) => {
                if let ast::ConditionData::Expr(e) = &c.content {
                    collect_expr(e, n);
                }
                collect_statement(body, n);
            }
            ast::IterationStatementData::DoWhile(body, e) => {
                collect_statement(body, n);
                collect_expr(e, n);
            }
        },
        S::Switch(sw) => {
            collect_expr(&sw.head, n);
            for s in &sw.body {
                collect_statement(s, n);
            }
        }
        S::CaseLabel(_) => {}
    }
}

fn collect_expr(e: &ast::Expr, n: &mut StatementNames) {
    match &e.content {
        E::Assignment(lhs, _, rhs) => {
            if let Some(base) = crate::analysis::program::base_variable(lhs) {
                n.writes.insert(base.to_string());
            }
            collect_expr(lhs, n);
            collect_expr(rhs, n);
        }
        E::PostInc(x) | E::PostDec(x) => {
            if let Some(base) = crate::analysis::program::base_variable(x) {
                n.writes.insert(base.to_string());
            }
            collect_expr(x, n);
        }
        E::Unary(op, x) => {
            if matches!(op.content, ast::UnaryOpData::Inc | ast::UnaryOpData::Dec) {
                if let Some(base) = crate::analysis::program::base_variable(x) {
                    n.writes.insert(base.to_string());
                }
            }
            collect_expr(x, n);
        }
        E::FunCall(id, args) => {
            if let Some(name) = id.as_ident() {
                n.calls.insert(name.0.to_string());
            }
            let mut ids = BTreeSet::new();
            expr_idents(e, &mut ids);
            n.reads.extend(ids);
            for a in args {
                collect_expr(a, n);
            }
        }
        _ => {
            let mut ids = BTreeSet::new();
            expr_idents(e, &mut ids);
            n.reads.extend(ids);
        }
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
