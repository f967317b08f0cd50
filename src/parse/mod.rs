//! glsl-lang, wrapped for real Shadertoy code: parse the composed text, recover from type names
//! declared elsewhere, and report failures at a position in the user's bytes.

mod stack;
pub mod ty;
pub mod visit;

use std::ops::Range;

use glsl_lang::ast;
use glsl_lang::parse::{DefaultParse, ParseContext, ParseOptions};
use lang_util::error::ParseErrorKind;

pub use stack::{map_on_large_stacks, with_large_stack};

use crate::source::Composed;

/// Beyond this many nested brackets the input is not a hand-written shader; glsl-lang's own
/// recursion (and ours over its tree) is kept far from the stack limit.
pub const MAX_NESTING: usize = 2048;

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

/// Parses a composed pass. Call on a thread from [`with_large_stack`]: the tree of a long
/// expression is as deep as the expression is long.
pub fn parse(composed: Composed) -> Result<ParsedUnit, ParseFailure> {
    check_nesting(composed.text())?;
    let opts = ParseOptions {
        default_version: 460,
        ..ParseOptions::default()
    };
    let mut assumed_types: Vec<String> = Vec::new();
    loop {
        let ctx = ParseContext::new();
        for name in &assumed_types {
            ctx.add_type_name(ast::IdentifierData(name.as_str().into()).into());
        }
        match ast::TranslationUnit::parse_with_context(composed.text(), &ctx) {
            Ok((unit, _ctx, lexer)) => {
                let macros = collect_macros(&lexer.into_directives(), composed.text());
                return Ok(ParsedUnit {
                    composed,
                    unit,
                    macros,
                    assumed_types,
                });
            }
            Err(err) => {
                let range = usize::from(err.pos().start())..usize::from(err.pos().end());
                if assumed_types.len() < MAX_TYPE_NAME_RETRIES {
                    if let Some(name) = unknown_type_name(err.inner(), composed.text(), &range) {
                        if !assumed_types.contains(&name) {
                            assumed_types.push(name);
                            continue;
                        }
                    }
                }
                let _ = opts;
                return Err(ParseFailure {
                    range,
                    message: describe(err.inner()),
                });
            }
        }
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
            let range = usize::from(span.start().offset)..usize::from(span.end().offset);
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
    fn bom_parses() {
        parse_str("\u{feff}float f(float t){ return t; }").unwrap();
    }
}
