//! An index over one parsed pass: its functions, structs, globals and call sites, so the
//! interpreter can resolve names without walking the tree again.

use std::collections::{HashMap, HashSet};
use std::ops::Range;

use glsl_lang::ast::{self, TypeSpecifierNonArrayData as T};

use super::value::{Scalar, Ty};
use crate::parse::visit::{walk_expr, Visitor};
use crate::parse::ParsedUnit;

/// How a parameter passes its value.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ParamMode {
    In,
    Out,
    InOut,
}

#[derive(Debug, Clone)]
pub struct Param {
    pub name: String,
    pub ty: Ty,
    pub mode: ParamMode,
}

/// One function definition (prototypes without bodies are recorded for their types).
#[derive(Debug)]
pub struct Function<'a> {
    pub name: String,
    pub ret: Ty,
    pub params: Vec<Param>,
    pub def: Option<&'a ast::FunctionDefinition>,
    /// The whole definition, in the composed text.
    pub range: Range<usize>,
    pub name_range: Range<usize>,
}

/// Where a global's value comes from.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum GlobalKind {
    Const,
    Uniform,
    /// A plain global: it has its initialiser's value unless some function assigns it.
    Variable,
}

#[derive(Debug)]
pub struct Global<'a> {
    pub ty: Ty,
    pub kind: GlobalKind,
    pub init: Option<&'a ast::Expr>,
}

/// A call of a user function somewhere in the pass.
#[derive(Debug, Clone)]
pub struct CallSite<'a> {
    pub caller: String,
    pub range: Range<usize>,
    pub args: Vec<&'a ast::Expr>,
    /// The call is the direct argument of `normalize(...)`.
    pub normalized_by_caller: bool,
}

/// The index.
#[derive(Debug)]
pub struct Program<'a> {
    pub unit: &'a ParsedUnit,
    pub functions: Vec<Function<'a>>,
    pub structs: HashMap<String, Vec<(String, Ty)>>,
    pub globals: HashMap<String, Global<'a>>,
    /// Globals some function assigns: their initialiser is not their value everywhere.
    pub assigned_globals: HashSet<String>,
    pub calls: HashMap<String, Vec<CallSite<'a>>>,
}

/// Shadertoy's implicit inputs, typed as the harness declares them
/// ([`crate::glsl::shadertoy::input_type`]); a channel's kind is not known here, so it is
/// read as Shadertoy's default, a 2D texture.
pub fn shadertoy_uniform_type(name: &str) -> Option<Ty> {
    crate::glsl::shadertoy::input_type(name, |_| None)
}

pub fn range_of<T: lang_util::NodeContent>(node: &ast::Node<T>) -> Range<usize> {
    ParsedUnit::range_of(node.span).unwrap_or(0..0)
}

impl<'a> Program<'a> {
    /// The function named `name` defined or declared at `range` (a normal function's
    /// `name` and `range` find its definition).
    pub fn function_at(&self, name: &str, range: &Range<usize>) -> Option<&Function<'a>> {
        self.functions
            .iter()
            .find(|f| f.name == name && f.range == *range)
    }

    pub fn new(unit: &'a ParsedUnit) -> Program<'a> {
        let mut p = Program {
            unit,
            functions: Vec::new(),
            structs: HashMap::new(),
            globals: HashMap::new(),
            assigned_globals: HashSet::new(),
            calls: HashMap::new(),
        };
        for decl in &unit.unit.0 {
            match &decl.content {
                ast::ExternalDeclarationData::FunctionDefinition(def) => {
                    let f = p.function_entry(&def.prototype, Some(def), range_of(def));
                    p.functions.push(f);
                }
                ast::ExternalDeclarationData::Declaration(d) => p.declaration(d),
                ast::ExternalDeclarationData::Preprocessor(_) => {}
            }
        }
        for f in &p.functions {
            if let Some(def) = f.def {
                let mut walker = CallWalker {
                    caller: &f.name,
                    calls: &mut p.calls,
                    assigned: &mut p.assigned_globals,
                    in_normalize: false,
                };
                for s in &def.statement.statement_list {
                    walker.visit_statement(s);
                }
            }
        }
        let locals_only: Vec<String> = p
            .assigned_globals
            .iter()
            .filter(|n| !p.globals.contains_key(*n))
            .cloned()
            .collect();
        for n in locals_only {
            p.assigned_globals.remove(&n);
        }
        p
    }

    fn function_entry(
        &mut self,
        proto: &'a ast::FunctionPrototype,
        def: Option<&'a ast::FunctionDefinition>,
        range: Range<usize>,
    ) -> Function<'a> {
        let params = proto
            .parameters
            .iter()
            .map(|param| {
                let (qual, name, ty) = match &param.content {
                    ast::FunctionParameterDeclarationData::Named(q, d) => {
                        let mut ty = self.ty_of(&d.ty);
                        if let Some(a) = &d.ident.array_spec {
                            ty = self.with_array(ty, a);
                        }
                        (q.as_ref(), d.ident.ident.0.to_string(), ty)
                    }
                    ast::FunctionParameterDeclarationData::Unnamed(q, t) => {
                        (q.as_ref(), String::new(), self.ty_of(t))
                    }
                };
                let mode = qual
                    .map(|q| {
                        q.qualifiers
                            .iter()
                            .fold(ParamMode::In, |m, s| match &s.content {
                                ast::TypeQualifierSpecData::Storage(st) => match &st.content {
                                    ast::StorageQualifierData::Out => ParamMode::Out,
                                    ast::StorageQualifierData::InOut => ParamMode::InOut,
                                    _ => m,
                                },
                                _ => m,
                            })
                    })
                    .unwrap_or(ParamMode::In);
                Param { name, ty, mode }
            })
            .collect();
        Function {
            name: proto.name.0.to_string(),
            ret: self.ty_of(&proto.ty.ty),
            params,
            def,
            range,
            name_range: range_of(&proto.name),
        }
    }

    fn declaration(&mut self, d: &'a ast::Declaration) {
        match &d.content {
            ast::DeclarationData::FunctionPrototype(proto) => {
                let f = self.function_entry(proto, None, range_of(d));
                self.functions.push(f);
            }
            ast::DeclarationData::InitDeclaratorList(list) => {
                let head = &list.head;
                let kind = global_kind(head.ty.qualifier.as_ref());
                let base = self.ty_of(&head.ty.ty);
                if let Some(name) = &head.name {
                    let ty = match &head.array_specifier {
                        Some(a) => self.with_array(base.clone(), a),
                        None => base.clone(),
                    };
                    self.globals.insert(
                        name.0.to_string(),
                        Global {
                            ty,
                            kind,
                            init: simple_init(head.initializer.as_ref()),
                        },
                    );
                }
                for tail in &list.tail {
                    let ty = match &tail.ident.array_spec {
                        Some(a) => self.with_array(base.clone(), a),
                        None => base.clone(),
                    };
                    self.globals.insert(
                        tail.ident.ident.0.to_string(),
                        Global {
                            ty,
                            kind,
                            init: simple_init(tail.initializer.as_ref()),
                        },
                    );
                }
            }
            ast::DeclarationData::Block(block) => {
                for field in &block.fields {
                    let ty = self.ty_of(&field.ty);
                    for id in &field.identifiers {
                        self.globals.insert(
                            id.ident.0.to_string(),
                            Global {
                                ty: ty.clone(),
                                kind: GlobalKind::Uniform,
                                init: None,
                            },
                        );
                    }
                }
            }
            _ => {}
        }
    }

    /// The interpreter's type for a type specifier, registering struct declarations on the way.
    pub fn ty_of(&mut self, spec: &ast::TypeSpecifier) -> Ty {
        let base = match &spec.ty.content {
            T::Struct(s) => {
                let fields = s
                    .fields
                    .iter()
                    .flat_map(|f| {
                        let ty = self.ty_of(&f.ty);
                        f.identifiers
                            .iter()
                            .map(move |id| (id.ident.0.to_string(), ty.clone()))
                            .collect::<Vec<_>>()
                    })
                    .collect();
                let name = s.name.as_ref().map(|n| n.0.to_string()).unwrap_or_default();
                self.structs.insert(name.clone(), fields);
                Ty::Struct(name)
            }
            other => base_ty(other),
        };
        match &spec.array_specifier {
            Some(a) => self.with_array(base, a),
            None => base,
        }
    }

    fn with_array(&self, base: Ty, spec: &ast::ArraySpecifier) -> Ty {
        spec.dimensions.iter().rev().fold(base, |ty, dim| {
            let size = match &dim.content {
                ast::ArraySpecifierDimensionData::Unsized => None,
                ast::ArraySpecifierDimensionData::ExplicitlySized(e) => match &e.content {
                    ast::ExprData::IntConst(n) => Some(*n as usize),
                    ast::ExprData::UIntConst(n) => Some(*n as usize),
                    _ => None,
                },
            };
            Ty::Array(Box::new(ty), size)
        })
    }

    /// A type specifier's type without registering anything (for local declarations).
    pub fn local_ty(&self, spec: &ast::TypeSpecifier) -> Ty {
        let base = match &spec.ty.content {
            T::Struct(s) => {
                Ty::Struct(s.name.as_ref().map(|n| n.0.to_string()).unwrap_or_default())
            }
            other => base_ty(other),
        };
        match &spec.array_specifier {
            Some(a) => self.with_array(base, a),
            None => base,
        }
    }

    /// Definitions named `name` (several for overloads).
    pub fn functions_named<'s>(
        &'s self,
        name: &'s str,
    ) -> impl Iterator<Item = &'s Function<'a>> + 's {
        self.functions.iter().filter(move |f| f.name == name)
    }

    /// The overload of `name` taking `arity` arguments, preferring one with a body.
    pub fn function<'s>(&'s self, name: &'s str, arity: usize) -> Option<&'s Function<'a>> {
        let mut found = None;
        for f in self.functions_named(name) {
            if f.params.len() == arity {
                if f.def.is_some() {
                    return Some(f);
                }
                found = Some(f);
            }
        }
        found
    }

    pub fn is_user_function(&self, name: &str) -> bool {
        self.functions.iter().any(|f| f.name == name)
    }

    pub fn text(&self, range: Range<usize>) -> &'a str {
        self.unit.text().get(range).unwrap_or("")
    }
}

fn simple_init(init: Option<&ast::Initializer>) -> Option<&ast::Expr> {
    match &init?.content {
        ast::InitializerData::Simple(e) => Some(e),
        ast::InitializerData::List(_) => None,
    }
}

fn global_kind(q: Option<&ast::TypeQualifier>) -> GlobalKind {
    let Some(q) = q else {
        return GlobalKind::Variable;
    };
    for s in &q.qualifiers {
        if let ast::TypeQualifierSpecData::Storage(st) = &s.content {
            match &st.content {
                ast::StorageQualifierData::Const => return GlobalKind::Const,
                ast::StorageQualifierData::Uniform
                | ast::StorageQualifierData::In
                | ast::StorageQualifierData::Buffer => return GlobalKind::Uniform,
                _ => {}
            }
        }
    }
    GlobalKind::Variable
}

fn base_ty(t: &T) -> Ty {
    let ty = crate::parse::ty::from_non_array(&ast::Node::new(t.clone(), None));
    match ty {
        // The interpreter computes in `float`: GLSL ES (Shadertoy's dialect) has no doubles.
        Some(ty @ (Ty::Scalar(Scalar::Double) | Ty::Vector(Scalar::Double, _))) => {
            ty.with_scalar(Scalar::Float)
        }
        Some(ty) => ty,
        None => Ty::Other(format!("{t:?}")),
    }
}

/// The scalar kind and size a constructor name builds (`vec3` -> (Float, 3)).
pub fn constructor_shape(t: &T) -> Option<(Scalar, usize)> {
    base_ty(t).components()
}

/// Records every user call (with whether `normalize` wraps it) and every assigned name.
struct CallWalker<'w, 'a> {
    caller: &'w str,
    calls: &'w mut HashMap<String, Vec<CallSite<'a>>>,
    assigned: &'w mut HashSet<String>,
    /// The expression about to be visited is the argument of a one-argument `normalize`.
    in_normalize: bool,
}

impl<'a> Visitor<'a> for CallWalker<'_, 'a> {
    fn visit_expr(&mut self, e: &'a ast::Expr) {
        use ast::ExprData as E;
        let in_normalize = std::mem::take(&mut self.in_normalize);
        match &e.content {
            E::FunCall(id, args) => {
                let name = match &id.content {
                    ast::FunIdentifierData::Expr(x) => match &x.content {
                        E::Variable(v) => Some(v.0.as_str()),
                        _ => None,
                    },
                    ast::FunIdentifierData::TypeSpecifier(_) => None,
                };
                if let Some(name) = name {
                    self.calls
                        .entry(name.to_string())
                        .or_default()
                        .push(CallSite {
                            caller: self.caller.to_string(),
                            range: range_of(e),
                            args: args.iter().collect(),
                            normalized_by_caller: in_normalize,
                        });
                }
                self.visit_callee(id);
                let is_normalize = name == Some("normalize") && args.len() == 1;
                for a in args {
                    self.in_normalize = is_normalize;
                    self.visit_expr(a);
                }
                return;
            }
            E::Assignment(lhs, _, _) => self.assigned_through(lhs),
            E::Unary(op, x)
                if matches!(op.content, ast::UnaryOpData::Inc | ast::UnaryOpData::Dec) =>
            {
                self.assigned_through(x)
            }
            E::PostInc(x) | E::PostDec(x) => self.assigned_through(x),
            _ => {}
        }
        walk_expr(self, e);
    }
}

impl CallWalker<'_, '_> {
    fn assigned_through(&mut self, lvalue: &ast::Expr) {
        if let Some(base) = base_variable(lvalue) {
            self.assigned.insert(base.to_string());
        }
    }
}

/// The variable an lvalue expression writes (`n` in `n.x`, `a[i].y`).
pub fn base_variable(e: &ast::Expr) -> Option<&str> {
    match &e.content {
        ast::ExprData::Variable(v) => Some(v.0.as_str()),
        ast::ExprData::Dot(x, _) | ast::ExprData::Bracket(x, _) => base_variable(x),
        _ => None,
    }
}
