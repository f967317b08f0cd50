//! The one traversal of glsl-lang's tree: a [`Visitor`] whose `visit_*` methods default to the
//! matching `walk_*` function, which visits every child of every statement, declaration and
//! expression kind (switch bodies and case labels, `while` conditions, `for` initialisers, the
//! array sizes of declarations, initializer lists), with scope and declaration hooks.
//!
//! A pass overrides the `visit_*` methods for the nodes it cares about and calls the `walk_*`
//! function to go on below them (or does not, to prune). This keeps the answer to "what is
//! inside a statement" in one place: the walkers each pass once wrote by hand disagreed on it,
//! and each disagreement was a construct some pass did not see.
//!
//! Scopes follow GLSL: a function's parameters and the top level of its body share one scope
//! ([`Scope::Function`]); every other compound statement opens a [`Scope::Block`]; a `for`
//! opens a [`Scope::Loop`] around its initialiser, condition, step and body, a `while` one
//! around its condition (which may declare) and body; a `switch` body is a [`Scope::Switch`].
//! A name is [`Visitor::declare`]d after its initializer was visited, as GLSL's scope of a
//! declared name begins after its initializer.

use glsl_lang::ast::{self, ExprData as E, StatementData as S};

/// A scope the walk enters and leaves.
#[derive(Debug, Clone, Copy)]
pub enum Scope<'a> {
    Function(&'a ast::FunctionDefinition),
    Block,
    Loop,
    Switch,
}

/// Where a declared name lives.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum DeclKind {
    Global,
    Parameter,
    Local,
}

/// A name declared in the current scope.
#[derive(Debug, Clone, Copy)]
pub struct Declared<'a> {
    pub name: &'a ast::Identifier,
    pub ty: &'a ast::TypeSpecifier,
    /// Array dimensions written after the name (`float a[4]`), not in the type (`float[4] a`).
    pub array: Option<&'a ast::ArraySpecifier>,
    pub qualifier: Option<&'a ast::TypeQualifier>,
    pub kind: DeclKind,
}

/// A traversal of glsl-lang's tree; every method defaults to visiting all children.
pub trait Visitor<'a> {
    fn visit_external(&mut self, d: &'a ast::ExternalDeclaration) {
        walk_external(self, d)
    }
    fn visit_function(&mut self, f: &'a ast::FunctionDefinition) {
        walk_function(self, f)
    }
    fn visit_declaration(&mut self, d: &'a ast::Declaration, kind: DeclKind) {
        walk_declaration(self, d, kind)
    }
    fn visit_statement(&mut self, s: &'a ast::Statement) {
        walk_statement(self, s)
    }
    fn visit_expr(&mut self, e: &'a ast::Expr) {
        walk_expr(self, e)
    }
    /// The function part of a call: a type (constructor, possibly with array sizes) or an
    /// expression. A plain name (`map` in `map(p)`) is a function name, not a value read,
    /// so the default visits neither it nor anything but array sizes and method receivers
    /// (`a` in `a.length()`).
    fn visit_callee(&mut self, f: &'a ast::FunIdentifier) {
        walk_callee(self, f)
    }
    fn visit_initializer(&mut self, i: &'a ast::Initializer) {
        walk_initializer(self, i)
    }
    fn visit_type(&mut self, t: &'a ast::TypeSpecifier) {
        walk_type(self, t)
    }
    /// A name comes into scope (after its initializer was visited).
    fn declare(&mut self, _d: Declared<'a>) {}
    fn enter_scope(&mut self, _s: Scope<'a>) {}
    fn leave_scope(&mut self, _s: Scope<'a>) {}
}

pub fn walk_unit<'a, V: Visitor<'a> + ?Sized>(v: &mut V, unit: &'a ast::TranslationUnit) {
    for d in &unit.0 {
        v.visit_external(d);
    }
}

pub fn walk_external<'a, V: Visitor<'a> + ?Sized>(v: &mut V, d: &'a ast::ExternalDeclaration) {
    match &d.content {
        ast::ExternalDeclarationData::Declaration(decl) => {
            v.visit_declaration(decl, DeclKind::Global)
        }
        ast::ExternalDeclarationData::FunctionDefinition(f) => v.visit_function(f),
        ast::ExternalDeclarationData::Preprocessor(_) => {}
    }
}

pub fn walk_function<'a, V: Visitor<'a> + ?Sized>(v: &mut V, f: &'a ast::FunctionDefinition) {
    v.visit_type(&f.prototype.ty.ty);
    v.enter_scope(Scope::Function(f));
    walk_parameters(v, &f.prototype);
    // The body's top level shares the parameters' scope (GLSL forbids redeclaring one there).
    for s in &f.statement.statement_list {
        v.visit_statement(s);
    }
    v.leave_scope(Scope::Function(f));
}

pub fn walk_parameters<'a, V: Visitor<'a> + ?Sized>(v: &mut V, p: &'a ast::FunctionPrototype) {
    for param in &p.parameters {
        match &param.content {
            ast::FunctionParameterDeclarationData::Named(q, d) => {
                v.visit_type(&d.ty);
                walk_array(v, d.ident.array_spec.as_ref());
                v.declare(Declared {
                    name: &d.ident.ident,
                    ty: &d.ty,
                    array: d.ident.array_spec.as_ref(),
                    qualifier: q.as_ref(),
                    kind: DeclKind::Parameter,
                });
            }
            ast::FunctionParameterDeclarationData::Unnamed(_, t) => v.visit_type(t),
        }
    }
}

pub fn walk_declaration<'a, V: Visitor<'a> + ?Sized>(
    v: &mut V,
    d: &'a ast::Declaration,
    kind: DeclKind,
) {
    match &d.content {
        ast::DeclarationData::InitDeclaratorList(list) => {
            let head = &list.head;
            let ty = &head.ty.ty;
            v.visit_type(ty);
            walk_array(v, head.array_specifier.as_ref());
            if let Some(i) = &head.initializer {
                v.visit_initializer(i);
            }
            if let Some(name) = &head.name {
                v.declare(Declared {
                    name,
                    ty,
                    array: head.array_specifier.as_ref(),
                    qualifier: head.ty.qualifier.as_ref(),
                    kind,
                });
            }
            for t in &list.tail {
                walk_array(v, t.ident.array_spec.as_ref());
                if let Some(i) = &t.initializer {
                    v.visit_initializer(i);
                }
                v.declare(Declared {
                    name: &t.ident.ident,
                    ty,
                    array: t.ident.array_spec.as_ref(),
                    qualifier: head.ty.qualifier.as_ref(),
                    kind,
                });
            }
        }
        ast::DeclarationData::FunctionPrototype(p) => {
            v.visit_type(&p.ty.ty);
            for param in &p.parameters {
                match &param.content {
                    ast::FunctionParameterDeclarationData::Named(_, d) => {
                        v.visit_type(&d.ty);
                        walk_array(v, d.ident.array_spec.as_ref());
                    }
                    ast::FunctionParameterDeclarationData::Unnamed(_, t) => v.visit_type(t),
                }
            }
        }
        ast::DeclarationData::Block(b) => {
            for field in &b.fields {
                walk_field(v, field);
            }
            if let Some(id) = &b.identifier {
                walk_array(v, id.array_spec.as_ref());
            }
        }
        ast::DeclarationData::Precision(_, t) => v.visit_type(t),
        ast::DeclarationData::Invariant(_) | ast::DeclarationData::TypeOnly(_) => {}
    }
}

fn walk_field<'a, V: Visitor<'a> + ?Sized>(v: &mut V, field: &'a ast::StructFieldSpecifier) {
    v.visit_type(&field.ty);
    for id in &field.identifiers {
        walk_array(v, id.array_spec.as_ref());
    }
}

/// The size expressions of array dimensions.
pub fn walk_array<'a, V: Visitor<'a> + ?Sized>(v: &mut V, a: Option<&'a ast::ArraySpecifier>) {
    for dim in a.iter().flat_map(|a| a.dimensions.iter()) {
        if let ast::ArraySpecifierDimensionData::ExplicitlySized(e) = &dim.content {
            v.visit_expr(e);
        }
    }
}

/// A type's array sizes and, for a struct defined in place, its fields' types and sizes.
pub fn walk_type<'a, V: Visitor<'a> + ?Sized>(v: &mut V, t: &'a ast::TypeSpecifier) {
    if let ast::TypeSpecifierNonArrayData::Struct(s) = &t.ty.content {
        for field in &s.fields {
            walk_field(v, field);
        }
    }
    walk_array(v, t.array_specifier.as_ref());
}

pub fn walk_initializer<'a, V: Visitor<'a> + ?Sized>(v: &mut V, i: &'a ast::Initializer) {
    match &i.content {
        ast::InitializerData::Simple(e) => v.visit_expr(e),
        ast::InitializerData::List(list) => list.iter().for_each(|i| v.visit_initializer(i)),
    }
}

fn walk_condition<'a, V: Visitor<'a> + ?Sized>(v: &mut V, c: &'a ast::Condition) {
    match &c.content {
        ast::ConditionData::Expr(e) => v.visit_expr(e),
        ast::ConditionData::Assignment(ty, name, init) => {
            v.visit_type(&ty.ty);
            v.visit_initializer(init);
            v.declare(Declared {
                name,
                ty: &ty.ty,
                array: None,
                qualifier: ty.qualifier.as_ref(),
                kind: DeclKind::Local,
            });
        }
    }
}

/// Visits the statements of a compound statement in a [`Scope::Block`].
pub fn walk_compound<'a, V: Visitor<'a> + ?Sized>(v: &mut V, c: &'a ast::CompoundStatement) {
    v.enter_scope(Scope::Block);
    for s in &c.statement_list {
        v.visit_statement(s);
    }
    v.leave_scope(Scope::Block);
}

pub fn walk_statement<'a, V: Visitor<'a> + ?Sized>(v: &mut V, s: &'a ast::Statement) {
    match &s.content {
        S::Compound(c) => walk_compound(v, c),
        S::Declaration(d) => v.visit_declaration(d, DeclKind::Local),
        S::Expression(e) => {
            if let Some(e) = &e.0 {
                v.visit_expr(e);
            }
        }
        S::Selection(sel) => {
            v.visit_expr(&sel.cond);
            match &sel.rest.content {
                ast::SelectionRestStatementData::Statement(a) => v.visit_statement(a),
                ast::SelectionRestStatementData::Else(a, b) => {
                    v.visit_statement(a);
                    v.visit_statement(b);
                }
            }
        }
        S::Switch(sw) => {
            v.visit_expr(&sw.head);
            v.enter_scope(Scope::Switch);
            for s in &sw.body {
                v.visit_statement(s);
            }
            v.leave_scope(Scope::Switch);
        }
        S::CaseLabel(l) => {
            if let ast::CaseLabelData::Case(e) = &l.content {
                v.visit_expr(e);
            }
        }
        S::Iteration(it) => {
            v.enter_scope(Scope::Loop);
            match &it.content {
                ast::IterationStatementData::While(c, body) => {
                    walk_condition(v, c);
                    v.visit_statement(body);
                }
                ast::IterationStatementData::DoWhile(body, e) => {
                    v.visit_statement(body);
                    v.visit_expr(e);
                }
                ast::IterationStatementData::For(init, rest, body) => {
                    match &init.content {
                        ast::ForInitStatementData::Expression(Some(e)) => v.visit_expr(e),
                        ast::ForInitStatementData::Expression(None) => {}
                        ast::ForInitStatementData::Declaration(d) => {
                            v.visit_declaration(d, DeclKind::Local)
                        }
                    }
                    if let Some(c) = &rest.condition {
                        walk_condition(v, c);
                    }
                    if let Some(e) = &rest.post_expr {
                        v.visit_expr(e);
                    }
                    v.visit_statement(body);
                }
            }
            v.leave_scope(Scope::Loop);
        }
        S::Jump(j) => {
            if let ast::JumpStatementData::Return(Some(e)) = &j.content {
                v.visit_expr(e);
            }
        }
    }
}

pub fn walk_callee<'a, V: Visitor<'a> + ?Sized>(v: &mut V, f: &'a ast::FunIdentifier) {
    match &f.content {
        ast::FunIdentifierData::TypeSpecifier(t) => v.visit_type(t),
        ast::FunIdentifierData::Expr(e) => match &e.content {
            E::Variable(_) => {}
            _ => v.visit_expr(e),
        },
    }
}

/// Sub-expressions in source order (the left operand, condition and callee first).
pub fn walk_expr<'a, V: Visitor<'a> + ?Sized>(v: &mut V, e: &'a ast::Expr) {
    match &e.content {
        E::Unary(_, x) | E::PostInc(x) | E::PostDec(x) | E::Dot(x, _) => v.visit_expr(x),
        E::Binary(_, a, b) | E::Bracket(a, b) | E::Comma(a, b) | E::Assignment(a, _, b) => {
            v.visit_expr(a);
            v.visit_expr(b);
        }
        E::Ternary(a, b, c) => {
            v.visit_expr(a);
            v.visit_expr(b);
            v.visit_expr(c);
        }
        E::FunCall(callee, args) => {
            v.visit_callee(callee);
            for a in args {
                v.visit_expr(a);
            }
        }
        E::Variable(_)
        | E::IntConst(_)
        | E::UIntConst(_)
        | E::BoolConst(_)
        | E::FloatConst(_)
        | E::DoubleConst(_) => {}
    }
}

/// The direct sub-expressions of `e`, in source order (what [`walk_expr`] visits).
pub fn children(e: &ast::Expr) -> Vec<&ast::Expr> {
    struct Children<'a>(Vec<&'a ast::Expr>);
    impl<'a> Visitor<'a> for Children<'a> {
        fn visit_expr(&mut self, e: &'a ast::Expr) {
            self.0.push(e);
        }
    }
    let mut c = Children(Vec::new());
    walk_expr(&mut c, e);
    c.0
}

/// A visitor that calls a closure on every expression, parents before children.
struct EachExpr<F>(F);

impl<'a, F: FnMut(&'a ast::Expr)> Visitor<'a> for EachExpr<F> {
    fn visit_expr(&mut self, e: &'a ast::Expr) {
        (self.0)(e);
        walk_expr(self, e);
    }
}

/// Calls `f` on `e` and every expression below it, parents before children.
pub fn each_expr<'a>(e: &'a ast::Expr, f: impl FnMut(&'a ast::Expr)) {
    EachExpr(f).visit_expr(e);
}

/// Calls `f` on every expression of `s` and the statements below it.
pub fn each_expr_in_statement<'a>(s: &'a ast::Statement, f: impl FnMut(&'a ast::Expr)) {
    EachExpr(f).visit_statement(s);
}

/// A visitor that calls a closure on every statement, parents before children.
struct EachStatement<F>(F);

impl<'a, F: FnMut(&'a ast::Statement)> Visitor<'a> for EachStatement<F> {
    fn visit_statement(&mut self, s: &'a ast::Statement) {
        (self.0)(s);
        walk_statement(self, s);
    }
    // Statements hold no statements inside expressions.
    fn visit_expr(&mut self, _e: &'a ast::Expr) {}
}

/// Calls `f` on every statement of `list` and the statements nested in them (switch bodies
/// included), parents before children.
pub fn each_statement<'a>(list: &'a [ast::Statement], f: impl FnMut(&'a ast::Statement)) {
    let mut v = EachStatement(f);
    for s in list {
        v.visit_statement(s);
    }
}

#[cfg(test)]
mod tests;
