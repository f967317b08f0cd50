//! glsl-lang, wrapped for real Shadertoy code: parse the composed text, recover from type names
//! declared elsewhere, and report failures at a position in the user's bytes.

mod stack;
mod syntax_error;
pub mod ty;
pub mod visit;

use std::ops::Range;

use glsl_lang::ast;
use glsl_lang::parse::{ParseContext, ParseOptions};
use lang_util::error::ParseErrorKind;

#[cfg(feature = "native")]
pub use stack::map_on_large_stacks;
pub use stack::with_large_stack;

use crate::source::Composed;

/// Beyond this many nested brackets the input is not a hand-written shader; glsl-lang's own
/// recursion (and ours over its tree) is kept far from the stack limit.
pub const MAX_NESTING: usize = 2048;

/// Beyond this many tokens, macros expanded, a text is refused before any preprocessor expands
/// it: a text without macros that fits in [`MAX_FILE_BYTES`](crate::source::MAX_FILE_BYTES) has
/// fewer tokens than bytes, so only macros that blow a text up past anything a loadable file
/// could spell out are refused (`#define A B B`, `#define B C C`, ...: 2^30 tokens from thirty
/// lines, which glsl-lang-pp and naga's preprocessor would build whole before a parser sees it).
pub const MAX_EXPANDED_TOKENS: u64 = crate::source::MAX_FILE_BYTES as u64;

/// How many unknown type names (structs declared in a Common tab the tool was not given) the
/// parser is retried for before the error is reported as is.
const MAX_TYPE_NAME_RETRIES: usize = 32;

/// A `#define` active in the parsed text.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct MacroDef {
    pub name: String,
    /// Parameter names of a function-like macro.
    pub params: Option<Vec<String>>,
    /// The replacement text, trimmed.
    pub body: String,
    /// The whole directive line, in the composed text.
    pub range: Range<usize>,
}

/// A successfully parsed pass.
#[derive(Debug)]
pub struct ParsedUnit {
    pub composed: Composed,
    pub unit: ast::TranslationUnit,
    pub macros: Vec<MacroDef>,
    /// Type names the parser had to be told about (declared outside the given text).
    pub assumed_types: Vec<String>,
}

/// Why the text does not parse, at a range of the composed text.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct ParseFailure {
    pub range: Range<usize>,
    pub message: String,
}

impl ParsedUnit {
    pub fn text(&self) -> &str {
        self.composed.text()
    }

    /// Composed-text byte range of a node's span.
    pub fn range_of(span: Option<ast::NodeSpan>) -> Option<Range<usize>> {
        span.map(|s| usize::from(s.start().offset)..usize::from(s.end().offset))
    }

    pub fn macro_named(&self, name: &str) -> Option<&MacroDef> {
        self.macros.iter().rev().find(|m| m.name == name)
    }
}

/// Which GLSL a text is written in.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Dialect {
    /// A Shadertoy pass or Common tab: GLSL ES 3.00 as WebGL2 reads it, where `texture2D` and
    /// `sampler` are ordinary names.
    Shadertoy,
    /// A complete Vulkan GLSL shader: `texture2D`, `sampler` and the other separate image
    /// types are types (glsl-lang knows them from version 460 on; a `#version 440`/`450` line
    /// is read as 460 for the parse, which means the same for these types).
    Vulkan,
}

/// A text glsl-lang parsed: the tree (spans are offsets into the text), its macros, and the
/// type names it had to be told about.
#[derive(Debug)]
pub struct ParsedText {
    pub unit: ast::TranslationUnit,
    pub macros: Vec<MacroDef>,
    pub assumed_types: Vec<String>,
}

/// Parses a composed pass. Call on a thread from [`with_large_stack`]: the tree of a long
/// expression is as deep as the expression is long.
///
/// The pass is read as Shadertoy compiles it on desktop: a macro of
/// [`crate::glsl::shadertoy::PREDEFINED_MACROS`] the text reads without defining (`#if HW_PERFORMANCE`)
/// has Shadertoy's value, so the branch analysed is the branch the harness compiles.
pub fn parse(composed: Composed) -> Result<ParsedUnit, ParseFailure> {
    let predefined = undefined_predefined(composed.text());
    let parsed = parse_text(composed.text(), Dialect::Shadertoy, &predefined)?;
    Ok(ParsedUnit {
        composed,
        unit: parsed.unit,
        macros: parsed.macros,
        assumed_types: parsed.assumed_types,
    })
}

/// Parses any GLSL text: the one place glsl-lang is called. `predefined` are object macros the
/// text reads as if defined before its first line (the harness defines `HW_PERFORMANCE` as
/// Shadertoy does); each use is read as its value, in a copy of the text of equal length, so
/// every span is still an offset into `text`.
/// Counts the parses of texts that contain a marker, for the tests that hold the tool to
/// how often it parses (tests running beside them parse other texts).
#[cfg(test)]
pub(crate) mod counted {
    use std::sync::Mutex;

    static WATCHED: Mutex<Vec<(String, usize)>> = Mutex::new(Vec::new());

    /// From now on, count the parses of texts that contain `marker`.
    pub fn watch(marker: &str) {
        WATCHED.lock().unwrap().push((marker.to_string(), 0));
    }

    /// Parses so far of texts that contain `marker`.
    pub fn parses(marker: &str) -> usize {
        let w = WATCHED.lock().unwrap();
        w.iter().find(|(m, _)| m == marker).map_or(0, |(_, n)| *n)
    }

    pub(super) fn note(text: &str) {
        for (m, n) in WATCHED.lock().unwrap().iter_mut() {
            if text.contains(m.as_str()) {
                *n += 1;
            }
        }
    }
}

pub fn parse_text(
    text: &str,
    dialect: Dialect,
    predefined: &[(&str, i64)],
) -> Result<ParsedText, ParseFailure> {
    #[cfg(test)]
    counted::note(text);
    check_nesting(text)?;
    check_token_paste(text)?;
    check_expansion(text)?;
    let opts = ParseOptions {
        target_vulkan: dialect == Dialect::Vulkan,
        ..ParseOptions::default()
    };
    let mut read = std::borrow::Cow::Borrowed(text);
    // glsl-lang's preprocessor never returns from a directive with `##` on the last line when
    // no newline ends it (`#define CAT(a, b) a##b` as a file's last bytes), or when a line
    // continuation carries it into the end: the text is read with a newline after it, past
    // every byte of the user's (errors there are put at the text's end).
    while !read.ends_with('\n') || read.ends_with("\\\n") || read.ends_with("\\\r\n") {
        read.to_mut().push('\n');
    }
    if dialect == Dialect::Vulkan {
        vulkan_version(read.to_mut());
    }
    if !predefined.is_empty() {
        substitute_predefined(read.to_mut(), predefined);
    }
    let mut assumed_types: Vec<String> = Vec::new();
    loop {
        let ctx = ParseContext::new();
        for name in &assumed_types {
            ctx.add_type_name(ast::IdentifierData(name.as_str().into()).into());
        }
        match syntax_error::parse_unit(read.as_ref(), &opts, &ctx) {
            Ok((unit, lexer)) => {
                let macros = collect_macros(&lexer.into_directives(), text);
                return Ok(ParsedText {
                    unit,
                    macros,
                    assumed_types,
                });
            }
            Err(err) => {
                let end = text.len();
                let range = err.range.start.min(end)..err.range.end.min(end);
                if assumed_types.len() < MAX_TYPE_NAME_RETRIES {
                    if let Some(name) = unknown_type_name(&err.kind, text, &range) {
                        if !assumed_types.contains(&name) {
                            assumed_types.push(name);
                            continue;
                        }
                    }
                }
                // A word GLSL ES 3.00 reserves (`sample`): WebGL2 rejects the pass too.
                let word = text.get(range.start..).map(|rest| {
                    let n = rest
                        .bytes()
                        .take_while(|b| b.is_ascii_alphanumeric() || *b == b'_');
                    &rest[..n.count()]
                });
                if let Some(message) = word.and_then(crate::source::keyword_names::reserved_message)
                {
                    let end = range.start + word.map_or(0, str::len);
                    return Err(ParseFailure {
                        range: range.start..end,
                        message,
                    });
                }
                return Err(ParseFailure {
                    range,
                    message: describe(&err.kind),
                });
            }
        }
    }
}

/// The macros of Shadertoy's [`crate::glsl::shadertoy::PREDEFINED_MACROS`] that `text` reads (in
/// code or in a directive, not in a comment) and never `#define`s: the one decision of what is
/// predefined, which the front end's parse and the harness's `#define`s for naga both follow.
pub fn undefined_predefined(text: &str) -> Vec<(&'static str, i64)> {
    if !mentions_predefined(text) {
        return Vec::new();
    }
    undefined_predefined_in(text, &crate::source::lex::tokenize(text))
}

fn mentions_predefined(text: &str) -> bool {
    crate::glsl::shadertoy::PREDEFINED_MACROS
        .iter()
        .any(|(name, _)| text.contains(name))
}

/// [`undefined_predefined`] on `text` already tokenized (the harness's scan has the tokens).
pub fn undefined_predefined_in(
    text: &str,
    toks: &[crate::source::lex::Tok],
) -> Vec<(&'static str, i64)> {
    use crate::source::lex::{self, TokKind};
    const ALL: &[(&str, i64)] = crate::glsl::shadertoy::PREDEFINED_MACROS;
    if !mentions_predefined(text) {
        return Vec::new();
    }
    let (mut read, mut defined) = (vec![false; ALL.len()], vec![false; ALL.len()]);
    let at = |name: &str| ALL.iter().position(|(n, _)| *n == name);
    // A directive's line is one token: its names are read from a tokenization of its rest,
    // so that a comment on the line names nothing.
    let read_in = |rest: &str, read: &mut [bool]| {
        for t in lex::tokenize(rest)
            .iter()
            .filter(|t| t.kind == TokKind::Ident)
        {
            if let Some(i) = at(t.text(rest)) {
                read[i] = true;
            }
        }
    };
    for t in toks {
        match t.kind {
            TokKind::Ident => {
                if let Some(i) = at(t.text(text)) {
                    read[i] = true;
                }
            }
            TokKind::Directive => match lex::parse_define(text, t) {
                Some(d) => {
                    if let Some(i) = at(d.name) {
                        defined[i] = true;
                    }
                    read_in(&text[d.body], &mut read);
                }
                None => read_in(lex::directive(text, t).rest, &mut read),
            },
            _ => {}
        }
    }
    ALL.iter()
        .enumerate()
        .filter(|&(i, _)| read[i] && !defined[i])
        .map(|(_, &m)| m)
        .collect()
}

/// `#version 440` / `450` read as 460 (see [`Dialect::Vulkan`]), digits swapped in place.
fn vulkan_version(text: &mut String) {
    let Some(line) = crate::source::compose::version_line(text) else {
        return;
    };
    let l = &text[line.clone()];
    let Some(at) = l.find("version") else { return };
    let digits = l[at + 7..].trim_start();
    let start = line.start + (l.len() - digits.len());
    if digits.len() >= 3 && matches!(&digits[..3], "440" | "450") {
        text.replace_range(start..start + 3, "460");
    }
}

/// Each use of a predefined macro becomes its value, padded with spaces to the name's length:
/// in code (`HW_PERFORMANCE` is `1`) and in `#if`/`#elif` conditions (`defined(NAME)` and
/// `defined NAME` are `1`); `#ifdef NAME` / `#ifndef NAME` become `#if 1` / `#if 0`. The
/// caller predefines only macros the text does not define itself.
fn substitute_predefined(text: &mut String, predefined: &[(&str, i64)]) {
    use crate::source::lex::{self, TokKind};
    use std::ops::Range;
    let value_of = |name: &str| predefined.iter().find(|(n, _)| *n == name).map(|(_, v)| *v);
    let mut replace: Vec<(Range<usize>, String)> = Vec::new();
    let mut put = |range: Range<usize>, value: &str| {
        let width = range.len();
        if value.len() <= width {
            replace.push((range, format!("{value:<width$}")));
        }
    };
    let src = text.as_str();
    for t in &lex::tokenize(src) {
        match t.kind {
            TokKind::Ident => {
                if let Some(v) = value_of(t.text(src)) {
                    put(t.range(), &v.to_string());
                }
            }
            TokKind::Directive => {
                let d = lex::directive(src, t);
                let inner = lex::tokenize(d.rest);
                let at = |r: &lex::Tok| d.rest_start + r.start..d.rest_start + r.end;
                let named = |i: usize| {
                    inner
                        .get(i)
                        .filter(|n| n.kind == TokKind::Ident && value_of(n.text(d.rest)).is_some())
                };
                match d.keyword {
                    "ifdef" | "ifndef" => {
                        if let Some(name) = named(0) {
                            let kw = d.rest_start - d.keyword.len()..d.rest_start;
                            put(kw, "if");
                            put(at(name), if d.keyword == "ifdef" { "1" } else { "0" });
                        }
                    }
                    "if" | "elif" => {
                        let mut i = 0;
                        while i < inner.len() {
                            let tok = &inner[i];
                            let parens = inner.get(i + 1).is_some_and(|n| n.is(d.rest, "("));
                            let name_at = if parens { i + 2 } else { i + 1 };
                            let close = inner.get(name_at + 1).filter(|c| c.is(d.rest, ")"));
                            if tok.is(d.rest, "defined") && named(name_at).is_some() {
                                let last = if parens { close } else { named(name_at) };
                                if let Some(last) = last {
                                    put(at(tok).start..at(last).end, "1");
                                    i = if parens { name_at + 2 } else { name_at + 1 };
                                    continue;
                                }
                            } else if tok.kind == TokKind::Ident {
                                if let Some(v) = value_of(tok.text(d.rest)) {
                                    put(at(tok), &v.to_string());
                                }
                            }
                            i += 1;
                        }
                    }
                    _ => {}
                }
            }
            _ => {}
        }
    }
    replace.sort_by_key(|(r, _)| std::cmp::Reverse(r.start));
    for (r, s) in replace {
        text.replace_range(r, &s);
    }
}

/// An identifier where the grammar wanted a type name is most often a struct from a Common tab.
fn unknown_type_name<E: lang_util::error::LexicalError>(
    err: &ParseErrorKind<E>,
    text: &str,
    range: &Range<usize>,
) -> Option<String> {
    let ParseErrorKind::UnrecognizedToken { token, expected } = err else {
        return None;
    };
    if token.variant_name != "Identifier" || !expected.iter().any(|e| e.contains("type")) {
        return None;
    }
    let name = text.get(range.clone())?;
    (!name.is_empty() && name.bytes().all(|b| b.is_ascii_alphanumeric() || b == b'_'))
        .then(|| name.to_string())
}

fn describe<E: lang_util::error::LexicalError + std::fmt::Display>(
    err: &ParseErrorKind<E>,
) -> String {
    match err {
        ParseErrorKind::UnrecognizedToken { token, expected } => {
            format!("unexpected {}{}", token.formatted, expected_list(expected))
        }
        ParseErrorKind::UnrecognizedEof { expected } => {
            format!("unexpected end of file{}", expected_list(expected))
        }
        other => other.to_string(),
    }
}

/// glsl-lang lists every keyword it could accept; a person needs the first few.
fn expected_list(expected: &[String]) -> String {
    if expected.is_empty() {
        return String::new();
    }
    const SHOWN: usize = 6;
    let mut shown: Vec<&str> = expected.iter().take(SHOWN).map(String::as_str).collect();
    if expected.len() > SHOWN {
        shown.push("...");
    }
    format!(", expected {}", shown.join(", "))
}

/// A directive that glsl-lang's preprocessor never returns from: `##` followed, on the same
/// logical line, by a `"` that no other closes (`#if a ## "`). Its token pasting then recurses
/// without end (found by the check_fix fuzz target; a 271-byte input ran for minutes). No
/// GLSL has a string there, so such a line is refused before it is preprocessed.
fn check_token_paste(text: &str) -> Result<(), ParseFailure> {
    if !text.contains("##") {
        return Ok(());
    }
    use crate::source::lex::{self, TokKind};
    for t in lex::tokenize(text)
        .iter()
        .filter(|t| t.kind == TokKind::Directive)
    {
        let line = t.text(text);
        let Some(paste) = line.find("##") else {
            continue;
        };
        let after = &line[paste..];
        // Quotes in a comment are not the preprocessor's to read (and do not hang it).
        let mut quotes = Vec::new();
        let b = after.as_bytes();
        let mut i = 0;
        while i < b.len() {
            match (b[i], b.get(i + 1)) {
                (b'/', Some(b'/')) => break,
                (b'/', Some(b'*')) => {
                    i = after[i + 2..].find("*/").map_or(b.len(), |e| i + 2 + e + 2);
                    continue;
                }
                (b'"', _) => quotes.push(i),
                _ => {}
            }
            i += 1;
        }
        if quotes.len() % 2 == 0 {
            continue;
        }
        let at = t.start + paste + quotes[quotes.len() - 1];
        return Err(ParseFailure {
            range: at..at + 1,
            message: "a `\"` that nothing closes after `##` in a directive: GLSL has no strings, \
                      and glsl-lang's preprocessor does not return from this line"
                .into(),
        });
    }
    Ok(())
}

/// Rejects absurd bracket nesting before the parser sees it, with the position of the first
/// bracket past the limit.
fn check_nesting(text: &str) -> Result<(), ParseFailure> {
    let bytes = text.as_bytes();
    let mut depth = 0usize;
    let mut i = 0;
    while i < bytes.len() {
        match bytes[i] {
            b'/' if bytes.get(i + 1) == Some(&b'/') => {
                while i < bytes.len() && bytes[i] != b'\n' {
                    i += 1;
                }
            }
            b'/' if bytes.get(i + 1) == Some(&b'*') => {
                i += 2;
                while i < bytes.len() && !(bytes[i] == b'*' && bytes.get(i + 1) == Some(&b'/')) {
                    i += 1;
                }
                i += 1;
            }
            b'(' | b'[' | b'{' => {
                depth += 1;
                if depth > MAX_NESTING {
                    return Err(ParseFailure {
                        range: i..i + 1,
                        message: format!(
                            "brackets nested more than {MAX_NESTING} deep; this is not a shader the tool can analyse"
                        ),
                    });
                }
            }
            b')' | b']' | b'}' => depth = depth.saturating_sub(1),
            _ => {}
        }
        i += 1;
    }
    Ok(())
}

/// Rejects a text whose macros expand past [`MAX_EXPANDED_TOKENS`] or nest brackets past
/// [`MAX_NESTING`] ([`crate::source::expansion`] bounds both without expanding anything), at the
/// macro use that expands the most.
pub fn check_expansion(text: &str) -> Result<(), ParseFailure> {
    // Every macro is defined by a directive with this word in it; most shaders have none.
    if !text.contains("define") {
        return Ok(());
    }
    let bound = crate::source::expansion::bound(text, &crate::source::lex::tokenize(text));
    let at = bound.largest.as_ref();
    let range = at.map_or(0..0, |u| u.range.clone());
    let name = at.map_or(String::new(), |u| format!(" (`{}` here", u.name));
    let tokens = |n: u64| {
        // Saturated: past what the bound could count, or given up on (see its work limit).
        if n == u64::MAX {
            format!("more than {MAX_EXPANDED_TOKENS}")
        } else {
            n.to_string()
        }
    };
    if bound.tokens > MAX_EXPANDED_TOKENS {
        let alone = at.map_or(String::new(), |u| {
            format!("{name} alone to {} tokens)", tokens(u.tokens))
        });
        return Err(ParseFailure {
            range,
            message: format!(
                "macros expand this text to more than {MAX_EXPANDED_TOKENS} tokens{alone}; this is not a shader the tool can analyse"
            ),
        });
    }
    if bound.max_nesting > MAX_NESTING as u64 {
        let here = at.map_or(String::new(), |_| format!("{name})"));
        return Err(ParseFailure {
            range,
            message: format!(
                "macros nest brackets more than {MAX_NESTING} deep{here}; this is not a shader the tool can analyse"
            ),
        });
    }
    Ok(())
}

fn collect_macros(directives: &glsl_lang::lexer::full::Directives, text: &str) -> Vec<MacroDef> {
    use glsl_lang_pp::processor::event::DirectiveKind;
    directives
        .directives()
        .iter()
        .filter_map(|d| {
            let DirectiveKind::Define(def) = d.kind() else {
                return None;
            };
            let span = d.text_range();
            // A directive on the last line may end in the newline the parse added after the
            // text (see `parse_text`): it ends at the text's end.
            let end = usize::from(span.end().offset).min(text.len());
            let range = usize::from(span.start().offset)..end;
            let line = text.get(range.clone())?;
            let (params, body) = split_define(line, def.name());
            Some(MacroDef {
                name: def.name().to_string(),
                params,
                body,
                range,
            })
        })
        .collect()
}

/// Splits `#define NAME(a, b) body` into its parameters and body.
fn split_define(line: &str, name: &str) -> (Option<Vec<String>>, String) {
    let after_hash = line.trim_start().trim_start_matches('#').trim_start();
    let after_kw = after_hash.trim_start_matches("define").trim_start();
    let rest = after_kw.strip_prefix(name).unwrap_or(after_kw);
    let join_lines = |s: &str| {
        let joined = s.replace("\\\r\n", " ").replace("\\\n", " ");
        // A trailing comment is not part of the replacement.
        let code = match (joined.find("//"), joined.find("/*")) {
            (Some(a), Some(b)) => &joined[..a.min(b)],
            (Some(a), None) | (None, Some(a)) => &joined[..a],
            (None, None) => &joined[..],
        };
        code.trim().to_string()
    };
    if let Some(args) = rest.strip_prefix('(') {
        if let Some(close) = args.find(')') {
            let params = args[..close]
                .split(',')
                .map(|p| p.trim().to_string())
                .filter(|p| !p.is_empty())
                .collect();
            return (Some(params), join_lines(&args[close + 1..]));
        }
    }
    (None, join_lines(rest))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::source::{compose::compose, SourceFile};

    fn parse_str(src: &str) -> Result<ParsedUnit, ParseFailure> {
        let file = SourceFile::new("t.glsl", src);
        with_large_stack(move || parse(compose(&file, None)))
    }

    #[test]
    fn macros_that_expand_past_the_limit_are_refused_at_their_use() {
        let doubling = |levels: usize| {
            let mut src = String::new();
            for i in 0..levels {
                src.push_str(&format!("#define M{i} M{n} M{n}\n", n = i + 1));
            }
            src + &format!("#define M{levels} 1.0+\nfloat f() {{ return M0 1.0; }}\n")
        };
        // 2^21 copies of `1.0 +`: 4,194,304 tokens and the rest, past the limit.
        let src = doubling(21);
        let e = parse_str(&src).unwrap_err();
        let at = src.find("M0 1.0").unwrap();
        assert_eq!(e.range, at..at + 2, "{e:?}");
        assert!(
            e.message
                .starts_with("macros expand this text to more than 4194304 tokens (`M0` here alone to 4194304 tokens)"),
            "{}",
            e.message
        );
        // Half as many parse.
        assert!(parse_str(&doubling(10)).is_ok());
        // A bracket opened by a macro counts towards the nesting limit.
        let src = format!(
            "#define O (\nfloat f() {{ return {}1.0{}; }}\n",
            "O ".repeat(3000),
            ")".repeat(3000)
        );
        let e = parse_str(&src).unwrap_err();
        assert!(
            e.message
                .starts_with("macros nest brackets more than 2048 deep (`O` here)"),
            "{}",
            e.message
        );
    }

    #[test]
    fn recovers_struct_declared_elsewhere() {
        let p = parse_str("Hit f(vec3 p){ Hit h; return h; }").unwrap();
        assert_eq!(p.assumed_types, vec!["Hit".to_string()]);
    }

    #[test]
    fn collects_object_and_function_macros() {
        let p = parse_str("#define ZERO (min(iFrame,0))\n#define R(a) mat2(cos(a),sin(a),-sin(a),cos(a))\nfloat x;\n").unwrap();
        assert_eq!(p.macros[0].name, "ZERO");
        assert_eq!(p.macros[0].body, "(min(iFrame,0))");
        assert_eq!(p.macros[0].params, None);
        assert_eq!(p.macros[1].params, Some(vec!["a".to_string()]));
    }

    #[test]
    fn token_pasting_on_a_last_line_with_no_newline_parses() {
        // glsl-lang's preprocessor never returned from this (the check_fix fuzz target's
        // timeout); read with a newline after the text, it parses, macro and all.
        for text in [
            "float f() { return 1.0; }\n#define CAT(a, b) a##b",
            "float f() { return 1.0; }\n#define CAT(a, b) a## \\\n",
        ] {
            let Ok(parsed) = parse_text(text, Dialect::Shadertoy, &[]) else {
                panic!("{text:?} does not parse");
            };
            assert!(parsed.macros.iter().any(|m| m.name == "CAT"), "{text:?}");
        }
        // An error at the end of the text is put at its end, not past it.
        let text = "void f() {";
        let Err(e) = parse_text(text, Dialect::Shadertoy, &[]) else {
            panic!("{text:?} parses");
        };
        assert!(e.range.end <= text.len(), "{:?}", e.range);
    }

    #[test]
    fn an_open_quote_after_token_pasting_is_refused_at_the_quote() {
        let text = "#if a ## \"x\" \"\n#endif\nfloat f() { return 1.0; }\n";
        let Err(e) = parse_text(text, Dialect::Shadertoy, &[]) else {
            panic!("{text:?} parses");
        };
        assert_eq!(e.range, 13..14);
        assert!(e.message.contains("`##`"), "{}", e.message);
        // Closed quotes, or a quote in a comment, are left to the preprocessor.
        for text in [
            "#define C(a, b) a##b // \"\nfloat f() { return 1.0; }\n",
            "#define C(a, b) a##b /* \" */\nfloat f() { return 1.0; }\n",
        ] {
            assert!(
                parse_text(text, Dialect::Shadertoy, &[]).is_ok(),
                "{text:?}"
            );
        }
    }

    #[test]
    fn reports_position_of_syntax_error() {
        let err = parse_str("float f() { return 1.0 }").unwrap_err();
        assert_eq!(&"float f() { return 1.0 }"[err.range.clone()], "}");
        assert!(err.message.starts_with("unexpected"), "{}", err.message);
    }

    #[test]
    fn rejects_absurd_nesting_with_position() {
        let src = format!(
            "float f(){{ return {}1.0{}; }}",
            "(".repeat(3000),
            ")".repeat(3000)
        );
        let err = parse_str(&src).unwrap_err();
        assert!(err.message.contains("nested"));
        assert_eq!(err.range.start, 18 + MAX_NESTING - 1);
    }

    #[test]
    fn exponent_float_before_sign_parses() {
        parse_str("float f(float t){ return 5e-4+t; }").unwrap();
    }

    #[test]
    fn predefined_macros_choose_the_branch_and_keep_offsets() {
        let src = "#ifdef HW_PERFORMANCE\nfloat a = 1.0;\n#else\nfloat b = 1.0;\n#endif\n#if defined(HW_PERFORMANCE) && HW_PERFORMANCE > 0\nint c = HW_PERFORMANCE;\n#endif\n#ifndef HW_PERFORMANCE\nfloat d;\n#endif\n";
        let names = |p: &ParsedText| -> Vec<String> {
            p.unit
                .0
                .iter()
                .filter_map(|d| match &d.content {
                    ast::ExternalDeclarationData::Declaration(d) => match &d.content {
                        ast::DeclarationData::InitDeclaratorList(l) => {
                            l.head.name.as_ref().map(|n| n.0.to_string())
                        }
                        _ => None,
                    },
                    _ => None,
                })
                .collect()
        };
        let with = parse_text(src, Dialect::Shadertoy, &[("HW_PERFORMANCE", 1)]).unwrap();
        assert_eq!(names(&with), ["a", "c"]);
        let without = parse_text(src, Dialect::Shadertoy, &[]).unwrap();
        assert_eq!(names(&without), ["b", "d"]);
        // Spans are offsets into the text as written.
        let ast::ExternalDeclarationData::Declaration(c) = &with.unit.0[1].content else {
            panic!()
        };
        let at = ParsedUnit::range_of(c.span).unwrap();
        assert_eq!(&src[at], "int c = HW_PERFORMANCE;");
    }

    /// `check` reads the branch Shadertoy compiles, unless the pass defines the macro itself.
    #[test]
    fn a_pass_reads_hw_performance_as_shadertoy_defines_it() {
        let branch = "#if HW_PERFORMANCE == 0\nfloat mobile;\n#else\nfloat desktop;\n#endif\n";
        let name = |p: &ParsedUnit| match &p.unit.0[0].content {
            ast::ExternalDeclarationData::Declaration(d) => match &d.content {
                ast::DeclarationData::InitDeclaratorList(l) => {
                    l.head.name.as_ref().unwrap().0.to_string()
                }
                _ => panic!(),
            },
            _ => panic!(),
        };
        assert_eq!(name(&parse_str(branch).unwrap()), "desktop");
        let own = format!("#define HW_PERFORMANCE 0\n{branch}");
        assert_eq!(name(&parse_str(&own).unwrap()), "mobile");
        assert!(undefined_predefined(&own).is_empty());
        assert_eq!(undefined_predefined(branch), [("HW_PERFORMANCE", 1)]);
        // Read in code, or in a macro's body; a comment reads nothing.
        let code = "int q = HW_PERFORMANCE;";
        assert_eq!(undefined_predefined(code), [("HW_PERFORMANCE", 1)]);
        let body = "#define AA (HW_PERFORMANCE + 1)\n";
        assert_eq!(undefined_predefined(body), [("HW_PERFORMANCE", 1)]);
        let comments = "// HW_PERFORMANCE\n/* HW_PERFORMANCE */\n#if 1 // HW_PERFORMANCE\n#endif\n";
        assert!(undefined_predefined(comments).is_empty());
    }

    #[test]
    fn vulkan_dialect_knows_separate_image_types() {
        let src = "#version 450\nlayout(set=0,binding=1) uniform texture2D t;\nlayout(set=0,binding=2) uniform sampler s;\nvec4 f(vec2 p) { return texture(sampler2D(t, s), p); }\n";
        parse_text(src, Dialect::Vulkan, &[]).unwrap();
    }

    #[test]
    fn bom_parses() {
        parse_str("\u{feff}float f(float t){ return t; }").unwrap();
    }
}
