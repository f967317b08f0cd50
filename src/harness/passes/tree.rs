//! Small traversals of glsl-lang's tree shared by the passes that need no types, as visitors
//! (see [`crate::parse::visit`]).

use glsl_lang::ast::{self, StatementData as S};

use crate::parse::visit::{walk_callee, walk_expr, walk_statement, DeclKind, Visitor};

/// Whether `pred` holds for `e` or any expression inside it (a called name included).
pub fn expr_any(e: &ast::Expr, pred: &mut dyn FnMut(&ast::Expr) -> bool) -> bool {
    let mut v = Any { pred, found: false };
    v.visit_expr(e);
    v.found
}

/// Whether `pred` holds for any expression of the declaration (initializers, array sizes).
pub fn declaration_any(d: &ast::Declaration, pred: &mut dyn FnMut(&ast::Expr) -> bool) -> bool {
    let mut v = Any { pred, found: false };
    v.visit_declaration(d, DeclKind::Local);
    v.found
}

/// Whether `pred` holds for any expression in the statement (nested statements included).
pub fn statement_any(s: &ast::Statement, pred: &mut dyn FnMut(&ast::Expr) -> bool) -> bool {
    let mut v = Any { pred, found: false };
    v.visit_statement(s);
    v.found
}

/// Stops at the first expression `pred` holds for.
struct Any<'p> {
    pred: &'p mut dyn FnMut(&ast::Expr) -> bool,
    found: bool,
}

impl<'a> Visitor<'a> for Any<'_> {
    fn visit_statement(&mut self, s: &'a ast::Statement) {
        if !self.found {
            walk_statement(self, s);
        }
    }

    fn visit_expr(&mut self, e: &'a ast::Expr) {
        if self.found {
            return;
        }
        if (self.pred)(e) {
            self.found = true;
            return;
        }
        walk_expr(self, e);
    }

    /// The passes ask about called names too (`pred` sees the callee expression).
    fn visit_callee(&mut self, f: &'a ast::FunIdentifier) {
        match &f.content {
            ast::FunIdentifierData::Expr(e) => self.visit_expr(e),
            ast::FunIdentifierData::TypeSpecifier(_) => walk_callee(self, f),
        }
    }
}

/// Calls `f` on every statement list in `s` and below: compound bodies (`false`) and switch
/// bodies (`true`).
pub fn for_each_list(s: &ast::Statement, f: &mut dyn FnMut(&[ast::Statement], bool)) {
    struct Lists<'f>(&'f mut dyn FnMut(&[ast::Statement], bool));
    impl<'a> Visitor<'a> for Lists<'_> {
        fn visit_statement(&mut self, s: &'a ast::Statement) {
            match &s.content {
                S::Compound(c) => (self.0)(&c.statement_list, false),
                S::Switch(sw) => (self.0)(&sw.body, true),
                _ => {}
            }
            walk_statement(self, s);
        }
        fn visit_expr(&mut self, _e: &'a ast::Expr) {}
    }
    Lists(f).visit_statement(s);
}

/// Calls `f` on every `switch` in the unit's functions, outer ones before those nested in them.
pub fn for_each_switch(unit: &ast::TranslationUnit, f: &mut dyn FnMut(&ast::SwitchStatement)) {
    struct Switches<'f>(&'f mut dyn FnMut(&ast::SwitchStatement));
    impl<'a> Visitor<'a> for Switches<'_> {
        fn visit_statement(&mut self, s: &'a ast::Statement) {
            if let S::Switch(sw) = &s.content {
                (self.0)(sw);
            }
            walk_statement(self, s);
        }
        fn visit_expr(&mut self, _e: &'a ast::Expr) {}
        fn visit_declaration(&mut self, _d: &'a ast::Declaration, _kind: DeclKind) {}
    }
    let mut v = Switches(f);
    for func in functions(unit) {
        v.visit_function(func);
    }
}

/// The function definitions of the unit.
pub fn functions(unit: &ast::TranslationUnit) -> impl Iterator<Item = &ast::FunctionDefinition> {
    unit.0.iter().filter_map(|d| match &d.content {
        ast::ExternalDeclarationData::FunctionDefinition(f) => Some(f),
        _ => None,
    })
}

/// Whether naga's front end treats the statement as ending its statement list: a jump, or a
/// `{ }` block that directly contains one (naga does not look into `if` branches or loops).
pub fn naga_terminates(s: &ast::Statement) -> bool {
    match &s.content {
        S::Jump(_) => true,
        S::Compound(c) => c.statement_list.iter().any(naga_terminates),
        _ => false,
    }
}
