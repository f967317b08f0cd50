use glsl_lang::ast::{self, ExprData as E};
use glsl_lang::parse::DefaultParse;

use super::*;

fn unit(src: &str) -> ast::TranslationUnit {
    ast::TranslationUnit::parse(src).expect("test shader parses")
}

/// Every name read as a variable, in visiting order.
#[derive(Default)]
struct Reads(Vec<String>);

impl<'a> Visitor<'a> for Reads {
    fn visit_expr(&mut self, e: &'a ast::Expr) {
        if let E::Variable(v) = &e.content {
            self.0.push(v.0.to_string());
        }
        walk_expr(self, e);
    }
}

const CORNERS: &str = "
const int N = 2;
float g[N + 1];
float f(float x, int k) { return x; }
void main() {
    float acc = 0.0;
    switch (int(acc)) {
        case 1: acc += f(inSwitch, 1); break;
        default: break;
    }
    while (bool go = f(inWhile, 2) > 0.0) { acc += 1.0; }
    for (int i = int(f(inForInit, 3)); i < int(inForCond); i += int(inForStep)) {}
    do { acc -= 1.0; } while (acc > inDoCond);
    float arr[int(inArraySize)] = float[](inList, 1.0);
    if (inIf > 0.0) acc = inThen; else acc = inElse;
    vec3 v = inMethod.xyz;
    int n = inLength.length();
}
";

#[test]
fn every_construct_is_visited() {
    let u = unit(CORNERS);
    let mut v = Reads::default();
    walk_unit(&mut v, &u);
    for name in [
        "N",
        "inSwitch",
        "inWhile",
        "inForInit",
        "inForCond",
        "inForStep",
        "inDoCond",
        "inArraySize",
        "inList",
        "inIf",
        "inThen",
        "inElse",
        "inMethod",
        "inLength",
    ] {
        assert!(
            v.0.iter().any(|r| r == name),
            "{name} not visited: {:?}",
            v.0
        );
    }
    // Function names are called, not read.
    assert!(!v.0.iter().any(|r| r == "f"), "{:?}", v.0);
}

/// Declarations and scopes as an indented trace.
#[derive(Default)]
struct Trace {
    depth: usize,
    lines: Vec<String>,
}

impl<'a> Visitor<'a> for Trace {
    fn declare(&mut self, d: Declared<'a>) {
        let kind = match d.kind {
            DeclKind::Global => "global",
            DeclKind::Parameter => "param",
            DeclKind::Local => "local",
        };
        self.lines
            .push(format!("{}{kind} {}", "  ".repeat(self.depth), d.name.0));
    }
    fn enter_scope(&mut self, s: Scope<'a>) {
        let name = match s {
            Scope::Function(f) => format!("fn {}", f.prototype.name.0),
            Scope::Block => "block".into(),
            Scope::Loop => "loop".into(),
            Scope::Switch => "switch".into(),
        };
        self.lines
            .push(format!("{}{name} {{", "  ".repeat(self.depth)));
        self.depth += 1;
    }
    fn leave_scope(&mut self, _s: Scope<'a>) {
        self.depth -= 1;
        self.lines.push(format!("{}}}", "  ".repeat(self.depth)));
    }
}

#[test]
fn scopes_and_declarations_follow_glsl() {
    let u = unit(
        "float a = 1.0, b[2];
float f(float x, out vec3 n) {
    float y = x;
    for (int i = 0; i < 2; i++) { float z = y; }
    while (bool c = y > 0.0) { y -= 1.0; }
    switch (int(y)) { case 0: float s = 1.0; break; }
    { float inner = 0.0; }
    return y;
}",
    );
    let mut t = Trace::default();
    walk_unit(&mut t, &u);
    let expected = "global a
global b
fn f {
  param x
  param n
  local y
  loop {
    local i
    block {
      local z
    }
  }
  loop {
    local c
    block {
    }
  }
  switch {
    local s
  }
  block {
    local inner
  }
}";
    assert_eq!(t.lines.join("\n"), expected);
}

#[test]
fn a_name_is_declared_after_its_initializer() {
    // `float x = x;` reads the outer `x`: the visit of the initializer comes first.
    struct Order(Vec<String>);
    impl<'a> Visitor<'a> for Order {
        fn visit_expr(&mut self, e: &'a ast::Expr) {
            if let E::Variable(v) = &e.content {
                self.0.push(format!("read {}", v.0));
            }
            walk_expr(self, e);
        }
        fn declare(&mut self, d: Declared<'a>) {
            self.0.push(format!("declare {}", d.name.0));
        }
    }
    let u = unit("void main() { float x = x; }");
    let mut o = Order(Vec::new());
    walk_unit(&mut o, &u);
    assert_eq!(o.0, ["read x", "declare x"]);
}

#[test]
fn each_statement_enters_switch_bodies() {
    let u = unit("void main() { int k = 0; switch (k) { case 0: { k = 2; } break; } }");
    let ast::ExternalDeclarationData::FunctionDefinition(f) = &u.0[0].content else {
        panic!("a function");
    };
    let mut assignments = 0;
    each_statement(&f.statement.statement_list, |s| {
        if let ast::StatementData::Expression(e) = &s.content {
            if matches!(e.0.as_ref().map(|e| &e.content), Some(E::Assignment(..))) {
                assignments += 1;
            }
        }
    });
    assert_eq!(assignments, 1);
}
