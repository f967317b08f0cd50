//! Source-to-source passes closing naga's GLSL gaps, one file each.
//!
//! Each pass looks for exactly the construct naga mishandles and rewrites only that, in a way
//! that keeps what the shader computes. Passes see the code (the pass, then the harness's
//! `main()`) as the front end parsed it ([`crate::parse::parse_text`], the one glsl-lang parse),
//! with what the harness declares before it ([`Frame`]: the uniforms, `iChannelN` as a
//! sampler), and return [`Edits`] against the code; all passes of a round are applied together into the next
//! [`crate::source::compose::MappedText`], so every byte still maps to the user's file, and the
//! harness then wraps the result. A pass whose edits would overlap another's waits for the
//! next round (a fresh parse, of the passes' own output).
//!
//! They run only when naga rejects the harness (see [`super`]); [`PASSES`] lists them in order.
//! Four passes are not text passes: [`keyword_idents`] and [`channel_params`] run on tokens
//! before parsing (glsl-lang has the same trouble as naga with those constructs);
//! [`STRUCT_SHADOW`] is the front end's repair of the same name
//! ([`crate::source::Repair::StructShadow`]), made when the harness composes the pass for
//! these passes; and [`switch_case_terminators`] rewrites naga's IR, always, after the front
//! end.

pub mod bool_vector_ctor;
pub mod channel_params;
pub mod component_out_args;
pub mod compute_implicit_lod;
pub mod const_builtin_init;
pub mod const_math_domain;
pub mod const_params;
pub mod for_condition_parens;
pub mod function_order;
pub mod implicit_return;
pub mod int_vector_mod;
pub mod keyword_idents;
pub mod local_const_array_size;
pub mod loose_uniforms;
pub mod mat2_from_vec4;
pub mod math_helpers;
pub mod matrix_column_store;
pub mod matrix_comp_mult;
pub mod modf_helper;
pub mod nan_inf_helpers;
pub mod outer_product;
pub mod param_precision;
pub mod prototype_param_names;
pub mod sampler_params;
pub mod scalar_dot;
pub mod split_array_declarators;
pub mod struct_matrix_columns;
pub mod switch_case_terminators;
pub mod switch_empty_tail;
pub mod switch_fallthrough;
pub mod tree;
pub mod uint_negate;
pub mod unreachable_calls;
pub mod unsized_array_sizes;

#[cfg(test)]
pub(crate) mod testing;

use std::cell::RefCell;
use std::collections::{HashMap, HashSet};

use super::lex::{self, TokKind};
use super::syntax::{self, Ast, SyntaxError};
use super::types::Ty;
use super::{channel_kinds, Built, KindSource, Mode, Plan};
use crate::glsl::shadertoy::ChannelKind;
use crate::parse::Dialect;
use crate::source::compose::MappedText;
use crate::source::edit::Edits;
use crate::source::Repair;

/// The name the front end's struct_shadow repair is reported under among the gap passes:
/// naga reads a local named like a struct as the type ("Expected LeftParen, found Comma") just
/// as glsl-lang does.
pub const STRUCT_SHADOW: &str = Repair::StructShadow.name();

/// A text pass.
pub struct Pass {
    pub name: &'static str,
    /// The naga gap it closes, in a few words.
    pub gap: &'static str,
    pub run: fn(&Ctx) -> Edits,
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
}

impl<'a> Ctx<'a> {
    pub fn new(text: &'a str, ast: &'a Ast) -> Ctx<'a> {
        Ctx {
            text,
            ast,
            user_functions: syntax::user_functions(&ast.unit),
            helpers_at: helpers_offset(text),
            taken: RefCell::new(HashSet::new()),
        }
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
    modf_helper::PASS,
    matrix_comp_mult::PASS,
    outer_product::PASS,
    nan_inf_helpers::PASS,
    mat2_from_vec4::PASS,
    bool_vector_ctor::PASS,
    uint_negate::PASS,
    int_vector_mod::PASS,
    scalar_dot::PASS,
    local_const_array_size::PASS,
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
        for pass in PASSES {
            let edits = (pass.run)(&ctx);
            if edits.is_empty() {
                continue;
            }
            if !edits.is_consistent() || all.conflicts(&edits) {
                deferred = true;
                continue;
            }
            all.extend(edits);
            if !applied.contains(&pass.name) {
                applied.push(pass.name);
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
            let outcome = Outcome { changed };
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
    if switch_case_terminators::apply(module) {
        out.push(switch_case_terminators::NAME);
    }
    out
}
