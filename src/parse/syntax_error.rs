//! One parse by glsl-lang's own parser, with its syntax error built from tables made once.
//!
//! glsl-lang's `ParseBuilder::parse` turns the parser's error into `lang_util`'s
//! `ParseErrorKind` through `From`, which, for every error, builds a hash map of every token
//! the lexer knows (a few hundred) and of the kinds they belong to, groups the expected tokens
//! by kind, and drops the maps. Text that does not parse is the common case while someone types
//! in the editor and in the fuzzer: in the `check_fix` fuzz target those maps were 40 % of all
//! the time spent. Here the parser runs as `ParseBuilder` runs it, and the error's expected
//! tokens are grouped the same way from tables built on first use.

use std::collections::BTreeSet;
use std::ops::Range;
use std::sync::OnceLock;

use glsl_lang::ast;
use glsl_lang::lexer::{HasLexerError, LangLexer, ParseContext, ParseOptions};
use glsl_lang::parse::{DefaultLexer, HasParser, LangParser};
use lang_util::error::{ParseErrorKind, TokenExt};
use lang_util::position::LexerPosition;
use lang_util::token::Token as _;

/// The lexer's iterator, which after a parse holds the directives (`#define`s) it read.
pub type Lexed<'i> = <DefaultLexer<'i> as LangLexer<'i>>::Iter;
/// The lexer's error type.
pub type LexError<'i> = <DefaultLexer<'i> as HasLexerError>::Error;

/// A syntax error: where, in the parsed text's bytes, and what.
pub struct SyntaxError<'i> {
    pub range: Range<usize>,
    pub kind: ParseErrorKind<LexError<'i>>,
}

/// Parses `text` as a translation unit with the type names `ctx` declares, as
/// `ParseBuilder::new(text).opts(opts).context(ctx).parse()` does.
// The error is made at most once per parse and read at once; boxing it buys nothing.
#[allow(clippy::result_large_err)]
pub fn parse_unit<'i>(
    text: &'i str,
    opts: &ParseOptions,
    ctx: &ParseContext,
) -> Result<(ast::TranslationUnit, Lexed<'i>), SyntaxError<'i>> {
    // The parser gets a copy of the context, as ParseBuilder gives it: type names it declares
    // while parsing must not leak into the caller's next attempt.
    let ctx = ctx.clone_inner();
    let mut lexed = DefaultLexer::new(text, opts).run(ctx.clone());
    let parser = <ast::TranslationUnit as HasParser>::Parser::new();
    match LangParser::parse(&parser, ctx, &mut lexed) {
        Ok(unit) => Ok((unit, lexed)),
        Err(e) => {
            let (_, at) = lang_util::error::error_location(&e);
            Err(SyntaxError {
                range: usize::from(at.start())..usize::from(at.end()),
                kind: kind(e),
            })
        }
    }
}

type RawError<'i> = lalrpop_util::ParseError<LexerPosition, glsl_lang::lexer::Token, LexError<'i>>;

/// The error's kind, as lang_util's `From` makes it.
fn kind(e: RawError<'_>) -> ParseErrorKind<LexError<'_>> {
    use lalrpop_util::ParseError as P;
    match e {
        P::InvalidToken { .. } => ParseErrorKind::InvalidToken,
        P::UnrecognizedEof { expected, .. } => ParseErrorKind::UnrecognizedEof {
            expected: group_expected(&expected),
        },
        P::UnrecognizedToken { token, expected } => ParseErrorKind::UnrecognizedToken {
            token: token.1.description(),
            expected: group_expected(&expected),
        },
        P::ExtraToken { token } => ParseErrorKind::ExtraToken {
            token: token.1.description(),
        },
        P::User { error } => ParseErrorKind::LexicalError { error },
    }
}

/// The lexer's token table as sets: every parser token by index, and each token kind
/// (`"type name"`, `"keyword"`, ...) as the set of tokens that belong to it. Sets are bit sets
/// because an error can expect a few hundred tokens (every type name at a statement's start).
struct Kinds {
    /// Parser token names, sorted: a token's index is its place here.
    tokens: Vec<&'static str>,
    /// Each kind's name and its tokens.
    kinds: Vec<(&'static str, Bits)>,
    /// `within[i][j]`: kind `i`'s tokens are all in kind `j` (`i != j`).
    within: Vec<Vec<bool>>,
}

type Bits = Vec<u64>;

fn bit(bits: &mut Bits, i: usize) {
    bits[i / 64] |= 1 << (i % 64);
}

fn subset(a: &Bits, b: &Bits) -> bool {
    a.iter().zip(b).all(|(a, b)| a & !b == 0)
}

fn kinds() -> &'static Kinds {
    static KINDS: OnceLock<Kinds> = OnceLock::new();
    KINDS.get_or_init(|| {
        let all = glsl_lang::lexer::Token::all_tokens();
        let tokens: Vec<&str> = all
            .iter()
            .map(|t| t.parser_token)
            .collect::<BTreeSet<_>>()
            .into_iter()
            .collect();
        let words = tokens.len().div_ceil(64);
        let mut by_kind = std::collections::BTreeMap::<&str, Bits>::new();
        for token in all {
            let at = tokens.binary_search(&token.parser_token).expect("listed");
            for kind in token.kinds {
                bit(by_kind.entry(kind).or_insert_with(|| vec![0; words]), at);
            }
        }
        let kinds: Vec<(&str, Bits)> = by_kind.into_iter().collect();
        let within = kinds
            .iter()
            .enumerate()
            .map(|(i, (_, a))| {
                let a_in = |(j, (_, b)): (usize, &(&str, Bits))| i != j && subset(a, b);
                kinds.iter().enumerate().map(a_in).collect()
            })
            .collect();
        Kinds {
            tokens,
            kinds,
            within,
        }
    })
}

/// The expected tokens said the way a person reads them: a kind stands for its tokens when
/// every one of them is expected, a kind held in another listed kind is left out, the tokens no
/// listed kind covers follow, and the list is ordered as lang_util orders it (names of several
/// words first, alphabetically, then the rest longest first).
fn group_expected(expected: &[String]) -> Vec<String> {
    let table = kinds();
    let mut wanted = vec![0; table.tokens.len().div_ceil(64)];
    // A name the token table does not have (none today) is said as it is.
    let mut unlisted = BTreeSet::new();
    for e in expected {
        match table.tokens.binary_search(&e.as_str()) {
            Ok(at) => bit(&mut wanted, at),
            Err(_) => {
                unlisted.insert(e.as_str());
            }
        }
    }
    let whole: Vec<usize> = (0..table.kinds.len())
        .filter(|&k| subset(&table.kinds[k].1, &wanted))
        .collect();
    let mut left = wanted;
    for &k in &whole {
        for (l, b) in left.iter_mut().zip(&table.kinds[k].1) {
            *l &= !b;
        }
    }
    // A kind inside another listed kind says nothing the other does not.
    let mut said: Vec<&str> = whole
        .iter()
        .filter(|&&k| !whole.iter().any(|&other| table.within[k][other]))
        .map(|&k| table.kinds[k].0)
        .collect();
    said.extend(
        (0..table.tokens.len())
            .filter(|i| left[i / 64] & (1 << (i % 64)) != 0)
            .map(|i| table.tokens[i]),
    );
    said.extend(unlisted);
    said.sort_unstable_by(|a, b| match (a.contains(' '), b.contains(' ')) {
        (true, true) => a.cmp(b),
        (true, false) => std::cmp::Ordering::Less,
        (false, true) => std::cmp::Ordering::Greater,
        (false, false) => b.len().cmp(&a.len()).then_with(|| a.cmp(b)),
    });
    said.into_iter().map(str::to_string).collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Broken text of every error kind the parser gives, and expected lists of every shape:
    /// a statement start (many kinds), after a type (an identifier), inside an expression, at
    /// the end of the file, a lexer error.
    const BROKEN: &[&str] = &[
        "void main() { float x = ; }",
        "void main() { x = 1.0 }",
        "void main() { if (x) }",
        "float f(float a, ) { return a; }",
        "void main() {",
        "void main() { vec3 v = vec3(1.0, 2.0; }",
        "float x = 1.0 +;",
        "void main() { for (int i = 0; i < 3 i++) {} }",
        "struct S { float a } ;",
        "float f(;",
        "void main() { float float = 1.0; }",
        "void main() { return 1.0 2.0; }",
        "void main() { a.b.; }",
        "}",
        "void main() { int x = 0x; }",
        "#define A(x x\nvoid main() {}",
        "void main() { @ }",
        "layout(location = ) out vec4 c;",
        "void main() { switch (x) { case: } }",
        "Foo f; void main() {}",
        "void main() { x ? : y; }",
        "precision float;",
    ];

    fn ctx() -> ParseContext {
        ParseContext::new()
    }

    /// The grouping here is lang_util's, on every error kind: the error glsl-lang's own
    /// builder makes (with its per-error tables) and the one made here are the same, range and
    /// kind.
    #[test]
    fn the_error_is_the_one_glsl_langs_builder_makes() {
        let opts = ParseOptions::default();
        let mut kinds_seen = BTreeSet::new();
        for text in BROKEN {
            let theirs =
                glsl_lang::parse::ParseBuilder::<DefaultLexer, ast::TranslationUnit>::new(text)
                    .opts(&opts)
                    .context(&ctx())
                    .parse();
            let Err(theirs) = theirs else {
                panic!("{text:?} parses");
            };
            let Err(ours) = parse_unit(text, &opts, &ctx()) else {
                panic!("{text:?} parses here but not in glsl-lang's builder");
            };
            let at = theirs.pos();
            assert_eq!(
                ours.range,
                usize::from(at.start())..usize::from(at.end()),
                "{text:?}"
            );
            assert_eq!(
                format!("{:?}", ours.kind),
                format!("{:?}", theirs.inner()),
                "{text:?}"
            );
            kinds_seen.insert(
                format!("{:?}", ours.kind)
                    .split([' ', '{', '('])
                    .next()
                    .unwrap_or("")
                    .to_string(),
            );
        }
        // Unrecognized token, end of file and a lexer error at least.
        assert!(kinds_seen.len() >= 3, "{kinds_seen:?}");
    }

    #[test]
    fn text_that_parses_keeps_its_directives() {
        let (unit, lexed) = parse_unit(
            "#define K 2.0\nfloat f() { return K; }",
            &ParseOptions::default(),
            &ctx(),
        )
        .ok()
        .expect("parses");
        assert_eq!(unit.0.len(), 1);
        assert_eq!(lexed.into_directives().directives().len(), 1);
    }
}
