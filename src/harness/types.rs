//! GLSL types of expressions, as far as the gap passes need them.
//!
//! A few of naga's gaps depend on types (`vec4(bool)`, `mat2(vec4)`, `-uint`), and channel kinds
//! depend on the type of a texture coordinate. This is a small, conservative checker over
//! glsl-lang's tree: a walk that keeps scopes, struct definitions and function signatures, and
//! answers "what type is this expression" with `None` whenever it is not sure. Passes act only on
//! a definite answer.

use std::collections::HashMap;

use glsl_lang::ast::{self, ExprData, TypeSpecifierNonArrayData as T};

use super::syntax::Ast;
use crate::glsl::builtins;
use crate::parse::visit::{self, DeclKind, Declared, Scope, Visitor};

pub use crate::parse::ty::{from_non_array, Dim, Scalar, Ty};

fn array_of(base: Ty, spec: Option<&ast::ArraySpecifier>, env: &Env) -> Ty {
    let Some(spec) = spec else { return base };
    spec.dimensions.iter().rev().fold(base, |ty, d| {
        let size = match &d.content {
            ast::ArraySpecifierDimensionData::Unsized => None,
            ast::ArraySpecifierDimensionData::ExplicitlySized(e) => env.const_int(e),
        };
        Ty::Array(Box::new(ty), size)
    })
}

/// A type specifier with its own brackets (`vec2[3]`), then a declarator's (`name[2]`).
pub fn from_specifier(
    t: &ast::TypeSpecifier,
    declarator: Option<&ast::ArraySpecifier>,
    env: &Env,
) -> Option<Ty> {
    let base = array_of(from_non_array(&t.ty)?, t.array_specifier.as_ref(), env);
    Some(array_of(base, declarator, env))
}

/// A user function's signature.
#[derive(Debug, Clone)]
pub struct Signature {
    pub params: Vec<Option<Ty>>,
    pub ret: Option<Ty>,
}

/// What is in scope at a point of the walk.
#[derive(Debug, Default)]
pub struct Env {
    scopes: Vec<HashMap<String, Ty>>,
    structs: HashMap<String, Vec<(String, Ty)>>,
    /// Structs with a member whose type the checker does not know (left out of `structs`).
    incomplete: std::collections::HashSet<String>,
    functions: HashMap<String, Vec<Signature>>,
    /// Integer constants (`const int N = 3;`), for array sizes.
    int_consts: HashMap<String, i64>,
    /// The function being walked.
    pub function: Option<String>,
}

impl Env {
    fn new() -> Env {
        Env {
            scopes: vec![HashMap::new()],
            ..Env::default()
        }
    }

    pub fn variable(&self, name: &str) -> Option<Ty> {
        for s in self.scopes.iter().rev() {
            if let Some(t) = s.get(name) {
                return Some(t.clone());
            }
        }
        builtins::variable(name)
    }

    pub fn is_local(&self, name: &str) -> bool {
        self.scopes[1..].iter().any(|s| s.contains_key(name))
    }

    /// Every member of struct `name`, typed, in order; `None` when one member's type is not
    /// known (or the struct is not).
    pub fn struct_fields(&self, name: &str) -> Option<&[(String, Ty)]> {
        if self.incomplete.contains(name) {
            return None;
        }
        self.structs.get(name).map(Vec::as_slice)
    }

    pub fn functions(&self, name: &str) -> &[Signature] {
        self.functions.get(name).map_or(&[], Vec::as_slice)
    }

    fn declare(&mut self, name: &str, ty: Option<Ty>) {
        let scope = self.scopes.last_mut().expect("global scope");
        match ty {
            Some(t) => {
                scope.insert(name.to_string(), t);
            }
            // Unknown types still shadow outer names.
            None => {
                scope.remove(name);
                scope.insert(name.to_string(), Ty::Struct(String::from("?")));
            }
        }
    }

    fn const_int(&self, e: &ast::Expr) -> Option<usize> {
        let v = match &e.content {
            ExprData::IntConst(i) => *i as i64,
            ExprData::UIntConst(u) => *u as i64,
            ExprData::Variable(v) => *self.int_consts.get(v.0.as_str())?,
            _ => return None,
        };
        usize::try_from(v).ok()
    }

    /// The type of an expression, or `None` when unsure.
    pub fn type_of(&self, e: &ast::Expr) -> Option<Ty> {
        match &e.content {
            ExprData::Variable(v) => {
                let t = self.variable(v.0.as_str())?;
                (t != Ty::Struct("?".into())).then_some(t)
            }
            ExprData::IntConst(_) => Some(Ty::Scalar(Scalar::Int)),
            ExprData::UIntConst(_) => Some(Ty::Scalar(Scalar::Uint)),
            ExprData::BoolConst(_) => Some(Ty::Scalar(Scalar::Bool)),
            ExprData::FloatConst(_) => Some(Ty::Scalar(Scalar::Float)),
            ExprData::DoubleConst(_) => Some(Ty::Scalar(Scalar::Double)),
            ExprData::Unary(op, x) => match op.content {
                ast::UnaryOpData::Not => Some(Ty::Scalar(Scalar::Bool)),
                _ => self.type_of(x),
            },
            ExprData::Binary(op, a, b) => self.binary(&op.content, a, b),
            ExprData::Ternary(_, a, b) => self.type_of(a).or_else(|| self.type_of(b)),
            ExprData::Assignment(a, _, _) => self.type_of(a),
            ExprData::Bracket(a, _) => match self.type_of(a)? {
                Ty::Vector(s, _) => Some(Ty::Scalar(s)),
                Ty::Matrix(_, r) => Some(Ty::Vector(Scalar::Float, r)),
                Ty::Array(t, _) => Some(*t),
                _ => None,
            },
            ExprData::FunCall(f, args) => self.call(f, args),
            ExprData::Dot(a, field) => {
                let name = field.0.as_str();
                match self.type_of(a)? {
                    Ty::Struct(s) => self
                        .structs
                        .get(&s)?
                        .iter()
                        .find(|(n, _)| n == name)
                        .map(|(_, t)| t.clone()),
                    t @ (Ty::Scalar(_) | Ty::Vector(..)) if is_swizzle(name) => {
                        let s = t.scalar()?;
                        Some(match name.len() {
                            1 => Ty::Scalar(s),
                            n => Ty::Vector(s, n as u8),
                        })
                    }
                    _ => None,
                }
            }
            ExprData::PostInc(a) | ExprData::PostDec(a) => self.type_of(a),
            ExprData::Comma(_, b) => self.type_of(b),
        }
    }

    fn binary(&self, op: &ast::BinaryOpData, a: &ast::Expr, b: &ast::Expr) -> Option<Ty> {
        use ast::BinaryOpData as B;
        match op {
            B::Or | B::Xor | B::And | B::Equal | B::NonEqual | B::Lt | B::Gt | B::Lte | B::Gte => {
                return Some(Ty::Scalar(Scalar::Bool))
            }
            _ => {}
        }
        let (ta, tb) = (self.type_of(a)?, self.type_of(b)?);
        if matches!(op, B::LShift | B::RShift) {
            return Some(ta);
        }
        let wider = |x: Scalar, y: Scalar| x.max(y);
        Some(match (&ta, &tb) {
            (Ty::Matrix(_, r1), Ty::Matrix(c2, _)) if *op == B::Mult => Ty::Matrix(*c2, *r1),
            (Ty::Matrix(_, r), Ty::Vector(..)) if *op == B::Mult => Ty::Vector(Scalar::Float, *r),
            (Ty::Vector(..), Ty::Matrix(c, _)) if *op == B::Mult => Ty::Vector(Scalar::Float, *c),
            (Ty::Matrix(..), _) => ta.clone(),
            (_, Ty::Matrix(..)) => tb.clone(),
            (Ty::Vector(s1, _), Ty::Scalar(s2)) => ta.with_scalar(wider(*s1, *s2)),
            (Ty::Scalar(s1), Ty::Vector(s2, _)) => tb.with_scalar(wider(*s1, *s2)),
            (Ty::Vector(s1, _), Ty::Vector(s2, _)) => ta.with_scalar(wider(*s1, *s2)),
            (Ty::Scalar(s1), Ty::Scalar(s2)) => Ty::Scalar(wider(*s1, *s2)),
            _ => return None,
        })
    }

    fn call(&self, f: &ast::FunIdentifier, args: &[ast::Expr]) -> Option<Ty> {
        match &f.content {
            ast::FunIdentifierData::TypeSpecifier(t) => {
                let base = from_non_array(&t.ty)?;
                match &t.array_specifier {
                    None => Some(base),
                    Some(spec) => Some(match spec.dimensions.first().map(|d| &d.content) {
                        Some(ast::ArraySpecifierDimensionData::ExplicitlySized(e)) => {
                            Ty::Array(Box::new(base), self.const_int(e))
                        }
                        _ => Ty::Array(Box::new(base), Some(args.len())),
                    }),
                }
            }
            ast::FunIdentifierData::Expr(e) => {
                if let ExprData::Dot(_, m) = &e.content {
                    return (m.0 == "length").then_some(Ty::Scalar(Scalar::Int));
                }
                let name = match &e.content {
                    ExprData::Variable(v) => v.0.as_str(),
                    _ => return None,
                };
                if self.variable(name).is_some() && self.is_local(name) {
                    return None;
                }
                if let Some(sigs) = self.functions.get(name) {
                    return self.resolve_user(sigs, args);
                }
                let arg_tys: Vec<Option<Ty>> = args.iter().map(|a| self.type_of(a)).collect();
                builtins::result_type(name, &arg_tys)
            }
        }
    }

    fn resolve_user(&self, sigs: &[Signature], args: &[ast::Expr]) -> Option<Ty> {
        let cands: Vec<&Signature> = sigs
            .iter()
            .filter(|s| s.params.len() == args.len())
            .collect();
        let rets = |c: &[&Signature]| -> Option<Ty> {
            let first = c.first()?.ret.clone();
            c.iter().all(|s| s.ret == first).then_some(first).flatten()
        };
        if let Some(t) = rets(&cands) {
            return Some(t);
        }
        let arg_tys: Vec<Option<Ty>> = args.iter().map(|a| self.type_of(a)).collect();
        let exact: Vec<&Signature> = cands
            .into_iter()
            .filter(|s| {
                s.params
                    .iter()
                    .zip(&arg_tys)
                    .all(|(p, a)| p.is_some() && p == a)
            })
            .collect();
        rets(&exact)
    }
}

pub use crate::glsl::swizzle::is_swizzle;

/// Callbacks of a [`walk`]. Each sees the environment at its node.
pub trait Visit {
    /// Every expression, outermost first.
    fn expr(&mut self, _e: &ast::Expr, _env: &Env) {}
    /// A function definition, before its body (parameters are in scope).
    fn function(&mut self, _f: &ast::FunctionDefinition, _env: &Env) {}
    /// Every statement, before what it holds (a declaration's names are not in scope yet).
    fn statement(&mut self, _s: &ast::Statement, _env: &Env) {}
    /// Every declaration, global or local, before its initializers and names.
    fn declaration(&mut self, _d: &ast::Declaration, _kind: DeclKind, _env: &Env) {}
    /// A parameter, or a name a condition declares (`while (bool b = ...)`), as it comes into
    /// scope.
    fn declare(&mut self, _d: &Declared<'_>, _env: &Env) {}
    /// Every top-level item, in order, before what it holds.
    fn external(&mut self, _d: &ast::ExternalDeclaration, _env: &Env) {}
}

/// Walks the whole unit in order, keeping scopes, and calls `v` on the way. What the harness
/// declares around the text ([`Ast::around`]) is in the outermost scope.
pub fn walk(ast: &Ast, v: &mut impl Visit) {
    let mut env = Env::new();
    for (name, ty) in &ast.around {
        env.declare(name, Some(ty.clone()));
    }
    let mut typed = Typed { env, v };
    visit::walk_unit(&mut typed, &ast.unit);
}

/// The generic traversal (see [`crate::parse::visit`]) keeping the environment: scopes,
/// declared types, signatures and structs.
struct Typed<'v, V> {
    env: Env,
    v: &'v mut V,
}

impl<'a, V: Visit> Visitor<'a> for Typed<'_, V> {
    fn visit_external(&mut self, d: &'a ast::ExternalDeclaration) {
        self.v.external(d, &self.env);
        visit::walk_external(self, d);
    }

    fn visit_statement(&mut self, s: &'a ast::Statement) {
        self.v.statement(s, &self.env);
        visit::walk_statement(self, s);
    }

    fn visit_function(&mut self, f: &'a ast::FunctionDefinition) {
        signature(&f.prototype, &mut self.env);
        self.env.scopes.push(HashMap::new());
        self.env.function = Some(f.prototype.name.0.to_string());
        visit::walk_parameters(self, &f.prototype);
        self.v.function(f, &self.env);
        for s in &f.statement.statement_list {
            self.visit_statement(s);
        }
        self.env.function = None;
        self.env.scopes.pop();
    }

    fn visit_declaration(&mut self, d: &'a ast::Declaration, kind: DeclKind) {
        self.v.declaration(d, kind, &self.env);
        declaration(d, self);
    }

    fn visit_expr(&mut self, e: &'a ast::Expr) {
        self.v.expr(e, &self.env);
        visit::walk_expr(self, e);
    }

    /// Parameters and names declared by a condition (`while (bool b = ...)`); declarations
    /// are typed in [`declaration`].
    fn declare(&mut self, d: Declared<'a>) {
        self.v.declare(&d, &self.env);
        let t = from_specifier(d.ty, d.array, &self.env);
        self.env.declare(d.name.0.as_str(), t);
    }

    fn enter_scope(&mut self, _s: Scope<'a>) {
        self.env.scopes.push(HashMap::new());
    }

    fn leave_scope(&mut self, _s: Scope<'a>) {
        self.env.scopes.pop();
    }
}

fn signature(p: &ast::FunctionPrototype, env: &mut Env) {
    let params = p
        .parameters
        .iter()
        .map(|param| match &param.content {
            ast::FunctionParameterDeclarationData::Named(_, d) => {
                from_specifier(&d.ty, d.ident.array_spec.as_ref(), env)
            }
            ast::FunctionParameterDeclarationData::Unnamed(_, t) => from_specifier(t, None, env),
        })
        .collect();
    let ret = from_specifier(&p.ty.ty, None, env);
    let sigs = env.functions.entry(p.name.0.to_string()).or_default();
    // A prototype and its definition are one function.
    let sig = Signature { params, ret };
    if !sigs.iter().any(|s| s.params == sig.params) {
        sigs.push(sig);
    }
}

fn note_struct(t: &ast::TypeSpecifier, env: &mut Env) {
    if let T::Struct(s) = &t.ty.content {
        let Some(name) = &s.name else { return };
        let mut fields = Vec::new();
        for f in &s.fields {
            note_struct(&f.ty, env);
            for id in &f.identifiers {
                match from_specifier(&f.ty, id.array_spec.as_ref(), env) {
                    Some(ty) => fields.push((id.ident.0.to_string(), ty)),
                    None => {
                        env.incomplete.insert(name.0.to_string());
                    }
                }
            }
        }
        env.structs.insert(name.0.to_string(), fields);
    }
}

fn declaration<V: Visit>(decl: &ast::Declaration, typed: &mut Typed<'_, V>) {
    match &decl.content {
        ast::DeclarationData::FunctionPrototype(p) => signature(p, &mut typed.env),
        ast::DeclarationData::InitDeclaratorList(list) => {
            let head = &list.head;
            note_struct(&head.ty.ty, &mut typed.env);
            let is_const = head.ty.qualifier.as_ref().is_some_and(|q| {
                q.qualifiers.iter().any(|s| {
                    matches!(&s.content, ast::TypeQualifierSpecData::Storage(st)
                        if st.content == ast::StorageQualifierData::Const)
                })
            });
            let declare_one = |name: &ast::Identifier,
                               spec: Option<&ast::ArraySpecifier>,
                               init: Option<&ast::Initializer>,
                               typed: &mut Typed<'_, V>| {
                if let Some(init) = init {
                    typed.visit_initializer(init);
                }
                let env = &mut typed.env;
                let mut t = from_specifier(&head.ty.ty, spec, env);
                // `float a[] = float[](...)`: the initializer gives the size.
                if let (Some(Ty::Array(_, None)), Some(ast::InitializerData::Simple(e))) =
                    (&t, init.map(|i| &i.content))
                {
                    t = env.type_of(e).or(t);
                }
                if is_const {
                    if let Some(ast::InitializerData::Simple(e)) = init.map(|i| &i.content) {
                        if let ExprData::IntConst(i) = e.content {
                            env.int_consts.insert(name.0.to_string(), i as i64);
                        }
                    }
                }
                env.declare(name.0.as_str(), t);
            };
            if let Some(name) = &head.name {
                declare_one(
                    name,
                    head.array_specifier.as_ref(),
                    head.initializer.as_ref(),
                    typed,
                );
            }
            for tail in &list.tail {
                declare_one(
                    &tail.ident.ident,
                    tail.ident.array_spec.as_ref(),
                    tail.initializer.as_ref(),
                    typed,
                );
            }
        }
        ast::DeclarationData::Block(b) => {
            let env = &mut typed.env;
            let mut fields = Vec::new();
            for f in &b.fields {
                for id in &f.identifiers {
                    let t = from_specifier(&f.ty, id.array_spec.as_ref(), env);
                    if let Some(t) = &t {
                        fields.push((id.ident.0.to_string(), t.clone()));
                    }
                    if b.identifier.is_none() {
                        env.declare(id.ident.0.as_str(), t);
                    }
                }
            }
            if let Some(inst) = &b.identifier {
                env.structs.insert(b.name.0.to_string(), fields);
                let t = array_of(
                    Ty::Struct(b.name.0.to_string()),
                    inst.array_spec.as_ref(),
                    env,
                );
                env.declare(inst.ident.0.as_str(), Some(t));
            }
        }
        ast::DeclarationData::Precision(..)
        | ast::DeclarationData::Invariant(_)
        | ast::DeclarationData::TypeOnly(_) => {}
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::harness::syntax;

    /// Types of every `probe(x)` argument, in order.
    fn probes(src: &str) -> Vec<Option<Ty>> {
        struct P(Vec<Option<Ty>>);
        impl Visit for P {
            fn expr(&mut self, e: &ast::Expr, env: &Env) {
                if let ExprData::FunCall(f, args) = &e.content {
                    if syntax::call_name(f) == Some("probe") {
                        self.0.push(env.type_of(&args[0]));
                    }
                }
            }
        }
        let ast = syntax::Ast::parse(src, crate::parse::Dialect::Vulkan, &[]).unwrap();
        let mut p = P(Vec::new());
        walk(&ast, &mut p);
        p.0
    }

    #[test]
    fn infers_common_expressions() {
        let t = probes(
            "struct Hit { float d; vec2 uv; };
             Hit scene(vec3 p) { Hit h; return h; }
             float f(float x) { return x; }
             vec2 f(vec2 x) { return x; }
             void main() {
                 vec3 p = vec3(1.0); float a = 1.0, b = 2.0; uint u = 3u; mat3 m;
                 probe(p.xz * 2.0);
                 probe(a < b && a > 1.0);
                 probe(scene(p).uv);
                 probe(m * p);
                 probe(-u);
                 probe(cos(a + vec4(0, 11, 33, 0)));
                 probe(f(p.xy));
                 probe(mix(a, b, step(0.5, p)));
                 probe(unknown(p));
                 { float p = 1.0; probe(p); }
                 probe(vec2[](vec2(1.0), vec2(2.0))[0]);
             }",
        );
        use Scalar::*;
        assert_eq!(
            t,
            vec![
                Some(Ty::Vector(Float, 2)),
                Some(Ty::Scalar(Bool)),
                Some(Ty::Vector(Float, 2)),
                Some(Ty::Vector(Float, 3)),
                Some(Ty::Scalar(Uint)),
                Some(Ty::Vector(Float, 4)),
                Some(Ty::Vector(Float, 2)),
                Some(Ty::Vector(Float, 3)),
                None,
                Some(Ty::Scalar(Float)),
                Some(Ty::Vector(Float, 2)),
            ]
        );
    }

    #[test]
    fn block_members_and_channel_macros_are_typed() {
        let t = probes(
            "layout(set=0, binding=0, std140) uniform U { vec3 iResolution; float iTime; };
             layout(set=0, binding=1) uniform textureCube t; layout(set=0, binding=2) uniform sampler s;
             #define iChannel0 samplerCube(t, s)
             void main() { probe(iResolution.xy); probe(iChannel0); probe(iTime); }",
        );
        assert_eq!(
            t,
            vec![
                Some(Ty::Vector(Scalar::Float, 2)),
                Some(Ty::Sampler(Dim::Cube)),
                Some(Ty::Scalar(Scalar::Float))
            ]
        );
    }
}
