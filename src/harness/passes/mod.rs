//! Source-to-source passes closing naga's GLSL gaps, one file each, grouped by [`Family`] in
//! folders: [`switch`], [`arrays`], [`parameters`], [`matrices`], [`constants`],
//! [`polyfills`], [`functions`], [`operators`], [`names`].
//!
//! Each pass looks for exactly the construct naga mishandles and rewrites only that, in a way
//! that keeps what the shader computes. Passes see the code (the pass, then the harness's
//! `main()`) as the front end parsed it ([`crate::parse::parse_text`], the one glsl-lang parse),
//! with what the harness declares before it ([`Frame`]: the uniforms, `iChannelN` as a
//! sampler), and return [`Edits`] against the code; all passes of a round are applied together
//! into the next [`crate::source::compose::MappedText`], so every byte still maps to the user's
//! file, and the harness then wraps the result. A pass whose edits would overlap another's
//! waits for the next round (a fresh parse, of the passes' own output).
//!
//! A round walks the tree once ([`run_round`]), as ruff's checker does: each pass that applies
//! (its [`Start`] takes a cheap look at the text first) joins the walk with the hooks it needs
//! ([`Gap`]: expressions, statements, declarations, functions, top-level items, each with its
//! typed environment), and gives its edits when the walk is over. A pass that keeps nothing but
//! its edits gives its hooks as plain functions ([`Start::Each`]), so the traversal code is
//! written once for all of them. A pass that reads only the top-level items joins without hooks
//! ([`Start::Top`]). A polyfill, a builtin replaced by a helper, is not code at all but a row of
//! [`polyfills::POLYFILLS`]: the builtin, the shape of the overloads its calls need, and the
//! helper's text.
//!
//! They run only when naga rejects the harness (see [`super`]); [`PASSES`] lists them in order.
//! Six passes are not text passes: [`keyword_idents`] and [`channel_params`] run on tokens
//! before parsing (glsl-lang has the same trouble as naga with those constructs);
//! [`STRUCT_SHADOW`] is the front end's repair of the same name
//! ([`crate::source::Repair::StructShadow`]), made when the harness composes the pass for
//! these passes; and [`switch_case_terminators`], [`prototype_returns`] and
//! [`const_smoothstep_edges`] rewrite naga's IR, always, after the front end ([`apply_ir`]).

pub mod arrays;
pub mod constants;
pub mod functions;
pub mod matrices;
pub mod names;
pub mod operators;
pub mod parameters;
pub mod polyfills;
pub mod switch;
pub mod tree;

// Each pass by its own name too, whatever its family.
pub use arrays::{
    local_const_array_size, split_array_declarators, struct_array_members, unsized_array_sizes,
};
pub use constants::{const_builtin_init, const_math_domain, const_smoothstep_edges};
pub use functions::{function_order, implicit_return, prototype_returns, unreachable_calls};
pub use matrices::{mat2_from_vec4, matrix_column_store, struct_matrix_columns};
pub use names::{channel_params, keyword_idents, loose_uniforms};
pub use operators::{
    bool_vector_ctor, for_condition_parens, int_vector_mod, struct_equality, uint_negate,
};
pub use parameters::{
    component_out_args, const_params, param_precision, prototype_param_names, sampler_params,
};
pub use polyfills::compute_implicit_lod;
pub use switch::{switch_case_terminators, switch_empty_tail, switch_fallthrough};

#[cfg(test)]
pub(crate) mod testing;

use std::cell::RefCell;
use std::collections::{HashMap, HashSet};

use super::lex::{self, TokKind};
use super::syntax::{self, Ast, SyntaxError};
use super::types::{self, Env, Ty, Visit};
use super::{channel_kinds, Built, KindSource, Mode, Plan};
use crate::diagnostic::FileSpan;
use crate::glsl::shadertoy::ChannelKind;
use crate::naga_front::errors;
use crate::parse::visit::DeclKind;
use crate::parse::Dialect;
use crate::source::compose::MappedText;
use crate::source::edit::Edits;
use crate::source::Repair;

/// The name the front end's struct_shadow repair is reported under among the gap passes:
/// naga reads a local named like a struct as the type ("Expected LeftParen, found Comma") just
/// as glsl-lang does.
pub const STRUCT_SHADOW: &str = Repair::StructShadow.name();

/// The kind of construct a pass closes a gap in; the passes of one family share a folder.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Family {
    /// `switch` statements naga cannot read or write.
    Switch,
    /// Array sizes, declarators and whole-array copies.
    Arrays,
    /// Parameter qualifiers, names and opaque parameter types.
    Parameters,
    /// Matrix constructors, members and column stores.
    Matrices,
    /// Constant initializers and what naga folds.
    Constants,
    /// Builtins naga lacks, replaced by helpers ([`polyfills::POLYFILLS`]).
    Polyfills,
    /// Function order, returns and unreachable code.
    Functions,
    /// Constructors and operators naga reads otherwise than GLSL.
    Operators,
    /// Names and declarations GLSL 4.x or naga read otherwise than WebGL2.
    Names,
}

/// A gap pass: what it closes, and how it takes part in a round.
pub struct Pass {
    pub name: &'static str,
    pub family: Family,
    /// The naga gap it closes, in a few words.
    pub gap: &'static str,
    pub start: Start,
}

/// How a pass joins a round's one walk.
pub enum Start {
    /// Its own hooks; `None` when a cheap look at the text (a word it needs is absent, or the
    /// top-level items show nothing to do) says it has nothing to do.
    Hooks(for<'a> fn(&'a Ctx<'a>) -> Option<Box<dyn Gap + 'a>>),
    /// Hooks that keep nothing but the pass's edits ([`Each`]), as plain functions.
    Each(Each),
    /// No hooks: the pass reads the top-level items (prototypes, globals, a function's last
    /// statements) and gives its edits at once.
    Top(fn(&Ctx) -> Edits),
    /// A builtin replaced by a helper: a row of [`polyfills::POLYFILLS`].
    Polyfill(&'static polyfills::Polyfill),
}

/// A pass's part in a round: the round's one walk of the tree ([`types::walk`]) calls the
/// hooks of every pass that joined ([`types::Visit`]: expressions, statements, declarations,
/// functions, top-level items, each with its environment), and `finish` then gives the pass's
/// edits. A pass that needs no walk (it reads the top level, or tokens) does its work in
/// `finish` and says so with [`Gap::walks`].
pub trait Gap: Visit {
    fn finish(self: Box<Self>) -> Edits;

    /// Whether the walk should call this pass's hooks at all.
    fn walks(&self) -> bool {
        true
    }
}

/// Starts `pass` on the round's text.
fn start<'a>(pass: &Pass, ctx: &'a Ctx<'a>) -> Option<Box<dyn Gap + 'a>> {
    match pass.start {
        Start::Hooks(f) => f(ctx),
        Start::Each(each) => each.start(ctx),
        Start::Top(run) => Some(Box::new(Top { ctx, run })),
        Start::Polyfill(p) => polyfills::start(p, ctx),
    }
}

/// A pass's visitor, which collects during the walk, and what turns what it found into edits.
pub struct Walked<V> {
    v: V,
    finish: fn(V) -> Edits,
}

/// `v` as a [`Gap`]: it takes the walk's hooks, and `finish(v)` gives the edits.
pub fn walked<'a, V: Visit + 'a>(v: V, finish: fn(V) -> Edits) -> Option<Box<dyn Gap + 'a>> {
    Some(Box::new(Walked { v, finish }))
}

impl<V: Visit> Visit for Walked<V> {
    fn expr(&mut self, e: &glsl_lang::ast::Expr, env: &Env) {
        self.v.expr(e, env);
    }
    fn function(&mut self, f: &glsl_lang::ast::FunctionDefinition, env: &Env) {
        self.v.function(f, env);
    }
    fn statement(&mut self, s: &glsl_lang::ast::Statement, env: &Env) {
        self.v.statement(s, env);
    }
    fn declaration(&mut self, d: &glsl_lang::ast::Declaration, kind: DeclKind, env: &Env) {
        self.v.declaration(d, kind, env);
    }
    fn declare(&mut self, d: &crate::parse::visit::Declared<'_>, env: &Env) {
        self.v.declare(d, env);
    }
    fn external(&mut self, d: &glsl_lang::ast::ExternalDeclaration, env: &Env) {
        self.v.external(d, env);
    }
}

impl<V: Visit> Gap for Walked<V> {
    fn finish(self: Box<Self>) -> Edits {
        (self.finish)(self.v)
    }
}

/// The hooks of a pass whose only state is its edits: each a plain function of what the walk
/// reached and the pass's [`Found`], `None` where the pass has no use for the hook. One
/// traversal serves them all, so a pass says what it looks at, not how to visit.
#[derive(Clone, Copy)]
pub struct Each {
    /// The pass starts only on a text holding one of these words (a cheap look before the
    /// walk); none: on every text.
    words: &'static [&'static str],
    expr: Option<fn(&mut Found, &glsl_lang::ast::Expr, &Env)>,
    statement: Option<fn(&mut Found, &glsl_lang::ast::Statement)>,
    declaration: Option<fn(&mut Found, &glsl_lang::ast::Declaration, DeclKind)>,
    function: Option<fn(&mut Found, &glsl_lang::ast::FunctionDefinition)>,
}

impl Each {
    /// A pass that starts on a text holding one of `words` (any text, for none), with no hooks
    /// yet: the methods below add them.
    pub const fn on(words: &'static [&'static str]) -> Each {
        Each {
            words,
            expr: None,
            statement: None,
            declaration: None,
            function: None,
        }
    }

    pub const fn expr(self, f: fn(&mut Found, &glsl_lang::ast::Expr, &Env)) -> Each {
        Each {
            expr: Some(f),
            ..self
        }
    }

    pub const fn statement(self, f: fn(&mut Found, &glsl_lang::ast::Statement)) -> Each {
        Each {
            statement: Some(f),
            ..self
        }
    }

    pub const fn declaration(
        self,
        f: fn(&mut Found, &glsl_lang::ast::Declaration, DeclKind),
    ) -> Each {
        Each {
            declaration: Some(f),
            ..self
        }
    }

    pub const fn function(self, f: fn(&mut Found, &glsl_lang::ast::FunctionDefinition)) -> Each {
        Each {
            function: Some(f),
            ..self
        }
    }

    fn start<'a>(self, ctx: &'a Ctx<'a>) -> Option<Box<dyn Gap + 'a>> {
        if !self.words.is_empty() && !self.words.iter().any(|w| ctx.text.contains(w)) {
            return None;
        }
        let found = Found {
            ctx,
            edits: Edits::new(),
            seen: Vec::new(),
        };
        walked(EachGap { each: self, found }, |g| g.found.edits)
    }
}

/// What a pass of [`Each`] holds during the walk: the round's text and its edits so far.
pub struct Found<'a> {
    pub ctx: &'a Ctx<'a>,
    pub edits: Edits,
    /// The spans it has claimed: the walk reaches a macro body's text once per expansion,
    /// and one edit of it is all the text can take.
    seen: Vec<std::ops::Range<usize>>,
}

impl Found<'_> {
    /// Whether the pass may edit `r`: it is editable and the pass has not claimed it before
    /// (from now on it has).
    pub fn claim(&mut self, r: &std::ops::Range<usize>) -> bool {
        if !self.ctx.ast.editable(r) || self.seen.contains(r) {
            return false;
        }
        self.seen.push(r.clone());
        true
    }
}

/// An [`Each`] in the walk.
struct EachGap<'a> {
    each: Each,
    found: Found<'a>,
}

impl Visit for EachGap<'_> {
    fn expr(&mut self, e: &glsl_lang::ast::Expr, env: &Env) {
        if let Some(f) = self.each.expr {
            f(&mut self.found, e, env);
        }
    }
    fn function(&mut self, d: &glsl_lang::ast::FunctionDefinition, _env: &Env) {
        if let Some(f) = self.each.function {
            f(&mut self.found, d);
        }
    }
    fn statement(&mut self, s: &glsl_lang::ast::Statement, _env: &Env) {
        if let Some(f) = self.each.statement {
            f(&mut self.found, s);
        }
    }
    fn declaration(&mut self, d: &glsl_lang::ast::Declaration, kind: DeclKind, _env: &Env) {
        if let Some(f) = self.each.declaration {
            f(&mut self.found, d, kind);
        }
    }
}

/// A pass that needs no walk, as a [`Gap`].
struct Top<'a> {
    ctx: &'a Ctx<'a>,
    run: fn(&Ctx) -> Edits,
}

impl Visit for Top<'_> {}

impl Gap for Top<'_> {
    fn finish(self: Box<Self>) -> Edits {
        (self.run)(self.ctx)
    }

    fn walks(&self) -> bool {
        false
    }
}

/// The one walk of a round: each hook goes to the passes that walk.
struct Round<'g, 'a> {
    gaps: &'g mut [Option<Box<dyn Gap + 'a>>],
}

impl Round<'_, '_> {
    fn each(&mut self, mut f: impl FnMut(&mut dyn Gap)) {
        for g in self.gaps.iter_mut().flatten() {
            if g.walks() {
                f(g.as_mut());
            }
        }
    }
}

impl Visit for Round<'_, '_> {
    fn expr(&mut self, e: &glsl_lang::ast::Expr, env: &Env) {
        self.each(|g| g.expr(e, env));
    }
    fn function(&mut self, f: &glsl_lang::ast::FunctionDefinition, env: &Env) {
        self.each(|g| g.function(f, env));
    }
    fn statement(&mut self, s: &glsl_lang::ast::Statement, env: &Env) {
        self.each(|g| g.statement(s, env));
    }
    fn declaration(&mut self, d: &glsl_lang::ast::Declaration, kind: DeclKind, env: &Env) {
        self.each(|g| g.declaration(d, kind, env));
    }
    fn declare(&mut self, d: &crate::parse::visit::Declared<'_>, env: &Env) {
        self.each(|g| g.declare(d, env));
    }
    fn external(&mut self, d: &glsl_lang::ast::ExternalDeclaration, env: &Env) {
        self.each(|g| g.external(d, env));
    }
}

/// Every pass of `passes` on one text: each starts, one walk of the tree calls the hooks of
/// those that joined, and each gives its edits (`None` for a pass that did not join).
pub fn run_round(passes: &[&Pass], ctx: &Ctx) -> Vec<Option<Edits>> {
    let mut gaps: Vec<Option<Box<dyn Gap + '_>>> = passes.iter().map(|p| start(p, ctx)).collect();
    if gaps.iter().flatten().any(|g| g.walks()) {
        types::walk(ctx.ast, &mut Round { gaps: &mut gaps });
    }
    gaps.into_iter().map(|g| g.map(|g| g.finish())).collect()
}

/// What a pass sees.
pub struct Ctx<'a> {
    pub text: &'a str,
    pub ast: &'a Ast,
    /// Names of the functions the text defines or declares (a call to any other name is a
    /// builtin or a constructor).
    pub user_functions: HashSet<String>,
    /// Where helper functions go: after the `#version` / `#extension` lines, before anything a
    /// user macro could change.
    pub helpers_at: usize,
    taken: RefCell<HashSet<String>>,
    declined: RefCell<Vec<(&'static str, std::ops::Range<usize>, String)>>,
}

impl<'a> Ctx<'a> {
    pub fn new(text: &'a str, ast: &'a Ast) -> Ctx<'a> {
        Ctx {
            text,
            ast,
            user_functions: syntax::user_functions(&ast.unit),
            helpers_at: helpers_offset(text),
            taken: RefCell::new(HashSet::new()),
            declined: RefCell::new(Vec::new()),
        }
    }

    /// Records that pass `pass` found its construct at `at` and left it, and why (`message`,
    /// in the user's terms). Shown with naga's error when naga still rejects the text.
    pub fn decline(&self, pass: &'static str, at: std::ops::Range<usize>, message: String) {
        self.declined.borrow_mut().push((pass, at, message));
    }

    /// A name the text does not use yet (see [`Ast::fresh_name`]).
    pub fn fresh(&self, base: &str) -> String {
        self.ast.fresh_name(base, &mut self.taken.borrow_mut())
    }

    /// Whether `name` is GLSL's builtin (the text defines no function of that name).
    pub fn is_builtin(&self, name: &str) -> bool {
        !self.user_functions.contains(name)
    }

    pub fn slice(&self, r: &std::ops::Range<usize>) -> &'a str {
        &self.text[r.clone()]
    }
}

/// End of the line of the last leading `#version` / `#extension` / `#pragma` directive.
fn helpers_offset(text: &str) -> usize {
    let mut at = 0;
    for t in lex::tokenize(text) {
        if t.kind != TokKind::Directive {
            break;
        }
        match lex::directive(text, &t).keyword {
            "version" | "extension" | "pragma" | "line" => {
                at = text[t.end..]
                    .find('\n')
                    .map_or(text.len(), |i| t.end + i + 1);
            }
            _ => break,
        }
    }
    at
}

/// The text passes, in the order they run.
pub const PASSES: &[Pass] = &[
    const_params::PASS,
    param_precision::PASS,
    prototype_param_names::PASS,
    loose_uniforms::PASS,
    sampler_params::PASS,
    split_array_declarators::PASS,
    unsized_array_sizes::PASS,
    switch_empty_tail::PASS,
    switch_fallthrough::PASS,
    unreachable_calls::PASS,
    implicit_return::PASS,
    const_builtin_init::PASS,
    const_math_domain::PASS,
    polyfills::pass(&polyfills::MODF),
    polyfills::pass(&polyfills::MATRIX_COMP_MULT),
    polyfills::pass(&polyfills::OUTER_PRODUCT),
    polyfills::pass(&polyfills::ISNAN),
    polyfills::pass(&polyfills::ISINF),
    mat2_from_vec4::PASS,
    bool_vector_ctor::PASS,
    uint_negate::PASS,
    int_vector_mod::PASS,
    polyfills::pass(&polyfills::SCALAR_DOT),
    local_const_array_size::PASS,
    struct_equality::PASS,
    struct_array_members::PASS,
    struct_matrix_columns::PASS,
    matrix_column_store::PASS,
    component_out_args::PASS,
    for_condition_parens::PASS,
    function_order::PASS,
    compute_implicit_lod::PASS,
];

/// More rounds than any real shader needs; each round after the first is a parse.
const MAX_ROUNDS: usize = 6;

/// How the text the passes edit is read: its dialect, the macros the harness predefines for
/// it, and what the harness declares and spells around it.
#[derive(Debug, Clone)]
pub struct Frame {
    pub dialect: Dialect,
    pub predefined: Vec<(&'static str, i64)>,
    /// The variables the harness declares around the text, typed.
    pub around: Vec<(String, Ty)>,
    /// Every identifier the generated header spells, which fresh names must avoid too.
    pub names: HashSet<String>,
}

impl Frame {
    /// A text read on its own (a whole Vulkan shader, or a test's text).
    pub fn alone(dialect: Dialect) -> Frame {
        Frame {
            dialect,
            predefined: Vec::new(),
            around: Vec::new(),
            names: HashSet::new(),
        }
    }

    /// The front end's parse of `text`, seen in this frame.
    pub fn parse(&self, text: &str) -> Result<Ast, SyntaxError> {
        let mut ast = Ast::parse(text, self.dialect, &self.predefined)?;
        ast.surround(self.around.clone(), self.names.iter().cloned());
        Ok(ast)
    }
}

/// What running the passes did.
#[derive(Debug, Default)]
pub struct Outcome {
    pub changed: bool,
    /// What passes found and left, and why.
    pub declined: Vec<Declined>,
}

/// A construct a pass found and left as it is (see [`Ctx::decline`]).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Declined {
    pub pass: &'static str,
    /// Where, in the user's (or the Common) file; `None` in generated code.
    pub span: Option<FileSpan>,
    pub message: String,
}

/// Runs the text passes on `text` (seen in `frame`) until none has anything left to do;
/// `ast` is its parse when the caller has one. `applied` gets the names of those that changed
/// something.
pub fn run_text_passes(
    text: &mut MappedText,
    mut ast: Option<Ast>,
    frame: &Frame,
    applied: &mut Vec<&'static str>,
) -> Outcome {
    let mut outcome = Outcome::default();
    for _ in 0..MAX_ROUNDS {
        let parsed = match ast.take() {
            Some(a) => a,
            None => match frame.parse(text.text()) {
                Ok(a) => a,
                // glsl-lang cannot read what naga rejected: the earlier rounds' edits stand,
                // and naga's own error is what the user sees.
                Err(_) => break,
            },
        };
        let ctx = Ctx::new(text.text(), &parsed);
        let mut all = Edits::new();
        let mut deferred = false;
        let passes: Vec<&Pass> = PASSES.iter().collect();
        for (pass, edits) in passes.iter().zip(run_round(&passes, &ctx)) {
            let Some(edits) = edits.filter(|e| !e.is_empty()) else {
                continue;
            };
            if !edits.is_consistent() || all.conflicts(&edits) {
                deferred = true;
                continue;
            }
            all.extend(edits);
            if !applied.contains(&pass.name) {
                applied.push(pass.name);
            }
        }
        // Identical redefinitions of a macro whose body changed change alike.
        let mirrored = parsed.mirror_in_redefinitions(text.text(), &all);
        if !mirrored.is_empty() && !all.conflicts(&mirrored) {
            all.extend(mirrored);
        }
        for (pass, at, message) in ctx.declined.take() {
            let d = Declined {
                pass,
                span: errors::map_range(text, at),
                message,
            };
            if !outcome.declined.contains(&d) {
                outcome.declined.push(d);
            }
        }
        if all.is_empty() {
            break;
        }
        *text = all.apply(text);
        outcome.changed = true;
        if !deferred {
            break;
        }
    }
    outcome
}

/// The token-level passes before glsl-lang parses: `keyword_idents` and `channel_params` (the
/// repairs glsl-lang's lexer needs were made when the pass was composed).
fn lexical(text: &mut MappedText, applied: &mut Vec<&'static str>) -> bool {
    let mut changed = false;
    for (name, run) in [
        (
            keyword_idents::NAME,
            keyword_idents::run as fn(&str) -> Edits,
        ),
        (channel_params::NAME, channel_params::run),
    ] {
        let edits = run(text.text());
        if edits.is_empty() {
            continue;
        }
        *text = edits.apply(text);
        if !applied.contains(&name) {
            applied.push(name);
        }
        changed = true;
    }
    changed
}

/// The passes' work on one pass: the code they edit and what they settled about its harness.
pub(super) struct Gaps {
    /// The code after the harness's declarations (the pass and the harness's `main()`, or the
    /// whole Vulkan shader), edited by the passes.
    pub code: MappedText,
    pub frame: Frame,
    /// Channel kinds the types tell.
    pub kinds: HashMap<u8, ChannelKind>,
}

/// The slow path of [`super::build`]: run the passes on the code, settling channel kinds from
/// types first, and wrap the result into `built`.
pub(super) fn close_gaps(
    plan: &Plan,
    mut code: MappedText,
    built: &mut Built,
    applied: &mut Vec<&'static str>,
) -> (Outcome, Gaps) {
    let mut changed = lexical(&mut code, applied);
    if plan.composed.repairs().contains(&Repair::StructShadow) && !applied.contains(&STRUCT_SHADOW)
    {
        applied.push(STRUCT_SHADOW);
    }
    let mut frame = plan.frame(built);
    let mut kinds = HashMap::new();
    let mut ast = match frame.parse(code.text()) {
        Ok(a) => a,
        // Only the lexical passes could run; naga's error on their output is the user's.
        Err(_) => {
            *built = plan.build(&code, &kinds);
            let outcome = Outcome {
                changed,
                ..Outcome::default()
            };
            return (outcome, Gaps { code, frame, kinds });
        }
    };
    let open = built
        .inputs
        .channels
        .iter()
        .any(|c| matches!(c.source, KindSource::Inferred | KindSource::Default));
    if plan.mode == Mode::Shadertoy && open {
        kinds = channel_kinds::infer(&ast);
        let rebuilt = plan.build(&code, &kinds);
        if rebuilt.layout.channels == built.layout.channels {
            // Same text; only the report learns how the kinds were decided.
            built.inputs = rebuilt.inputs;
        } else {
            // Other declarations around the same code: its tree stands, typed anew.
            *built = rebuilt;
            frame = plan.frame(built);
            ast.surround(frame.around.clone(), frame.names.iter().cloned());
            changed = true;
        }
    }
    let mut outcome = run_text_passes(&mut code, Some(ast), &frame, applied);
    outcome.changed |= changed;
    *built = plan.build(&code, &kinds);
    (outcome, Gaps { code, frame, kinds })
}

/// The IR passes, on a module fresh from the front end. Returns the names of those that
/// changed it.
pub fn apply_ir(module: &mut naga::Module) -> Vec<&'static str> {
    let mut out = Vec::new();
    for (name, apply) in [
        (
            switch_case_terminators::NAME,
            switch_case_terminators::apply as fn(&mut naga::Module) -> bool,
        ),
        (prototype_returns::NAME, prototype_returns::apply),
        (const_smoothstep_edges::NAME, const_smoothstep_edges::apply),
    ] {
        if apply(module) {
            out.push(name);
        }
    }
    out
}
