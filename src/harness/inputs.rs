//! What a pass reads and declares, found on tokens: the Shadertoy uniforms and channels it
//! references, how each channel is sampled, uniforms it re-declared itself, its entry point.

use std::collections::{BTreeMap, BTreeSet, HashMap};
use std::ops::Range;

use serde::Serialize;

use super::cond;
use super::lex::{self, Tok, TokKind};
use crate::glsl::builtins::{self, Coordinate, Returns};
use crate::glsl::shadertoy::{ChannelKind, Uniform};
use crate::glsl::swizzle;

/// Shadertoy has four channels, `iChannel0` to `iChannel3`.
pub use crate::glsl::shadertoy::{channel_index, CHANNEL_COUNT as CHANNELS};

/// How a channel's kind was decided, strongest first.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum KindSource {
    /// `--channel N=kind`.
    Override,
    /// The pass declared `uniform samplerCube iChannelN;` itself.
    Declared,
    /// From how the pass samples it (`texture(iChannelN, vec3)` is a cubemap).
    Inferred,
    /// Nothing said otherwise: a 2D texture, Shadertoy's most common input.
    Default,
}

/// One channel the pass reads.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
pub struct ChannelUse {
    pub index: u8,
    #[serde(serialize_with = "kind_str")]
    pub kind: ChannelKind,
    pub source: KindSource,
}

fn kind_str<S: serde::Serializer>(k: &ChannelKind, s: S) -> Result<S::Ok, S::Error> {
    s.serialize_str(k.as_str())
}

/// The inputs a pass references, as the report shows them.
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct SceneInputs {
    pub uniforms: BTreeSet<Uniform>,
    pub channels: Vec<ChannelUse>,
}

/// Everything the lexical scan finds in the composed text.
#[derive(Debug, Clone, Default)]
pub struct Scan {
    pub uniforms: BTreeSet<Uniform>,
    /// Deprecated names of uniforms the pass reads and does not define itself
    /// (`iGlobalTime`): the harness `#define`s them.
    pub aliases: BTreeSet<&'static str>,
    /// Channels referenced, with the kind their sampling suggests (if any) and the kind a user
    /// declaration gave them (if any).
    pub channels: BTreeMap<u8, ChannelEvidence>,
    /// Ranges of `uniform ... iTime;`-style declarations of Shadertoy inputs (the harness
    /// declares them, and naga rejects loose uniforms).
    pub redeclared: Vec<Range<usize>>,
    pub defines_main_image: bool,
    pub defines_main: bool,
    /// `layout(local_size_x = ...) in;`: a compute shader.
    pub has_local_size: bool,
    /// The macros Shadertoy predefines that the text reads and does not define
    /// ([`crate::parse::undefined_predefined`]): the harness `#define`s them for naga, and the
    /// gap passes parse with them, as the front end does for every other command.
    pub predefined: Vec<(&'static str, i64)>,
    /// A global's initializer calls a function the text defines (`float k = f();`, legal in
    /// Vulkan GLSL): naga accepts it but never stores the value, so the gap passes must move
    /// it into `main()` even though naga raised no error.
    pub global_init_calls_user_function: bool,
    /// The most tokens in one statement and the deepest bracket nesting: how deep the
    /// recursion of a parser over this text can go.
    pub max_statement_tokens: usize,
    pub max_nesting: usize,
    /// Tokens in the whole text, macros expanded (at most: [`crate::source::expansion`]).
    pub expanded_tokens: u64,
}

/// Beyond these, naga's recursive parser and lowering, or glsl-lang's tree and the passes'
/// walks over it, may need more stack than an ordinary thread has (measured: a 4,000-term sum
/// or 1,000 nested brackets overflow naga in 2 MiB), so the text is compiled on a thread with
/// a large stack. Below them everything fits in a 2 MiB test thread (see the harness tests).
const SHALLOW_STATEMENT_TOKENS: usize = 1024;
const SHALLOW_NESTING: usize = 96;

/// Past these, the text is no hand-written shader and even a large stack may not hold naga's
/// recursion (it needs about half a kilobyte per level): such a file is refused.
pub const MAX_STATEMENT_TOKENS: usize = 250_000;
pub use crate::parse::{MAX_EXPANDED_TOKENS, MAX_NESTING};

impl Scan {
    /// Whether the text is too deep to compile at all.
    pub fn is_too_deep(&self) -> bool {
        self.max_statement_tokens > MAX_STATEMENT_TOKENS
            || self.max_nesting > MAX_NESTING
            || self.expanded_tokens > MAX_EXPANDED_TOKENS
    }

    /// Whether naga can safely compile this text on the caller's thread.
    pub fn is_shallow(&self) -> bool {
        self.max_statement_tokens <= SHALLOW_STATEMENT_TOKENS && self.max_nesting <= SHALLOW_NESTING
    }
}

#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct ChannelEvidence {
    pub declared: Option<ChannelKind>,
    pub sampled: Option<ChannelKind>,
}

/// Scans the composed text (Common tab then the pass).
pub fn scan(src: &str) -> Scan {
    let toks = lex::tokenize(src);
    let mask = cond::active_mask(src, &toks, cond::PREDEFINED);
    let mut out = Scan::default();

    let redeclared = find_redeclarations(src, &toks, &mask);
    let in_redeclaration = |t: &Tok| {
        redeclared
            .iter()
            .any(|(r, _)| r.start <= t.start && t.end <= r.end)
    };
    for (r, declared) in &redeclared {
        out.redeclared.push(r.clone());
        for &(i, k) in declared {
            out.channels.entry(i).or_default().declared = Some(k);
        }
    }

    let mut defined_aliases: BTreeSet<&'static str> = BTreeSet::new();
    let note_ident = |name: &str, out: &mut Scan| {
        if let Some(u) = Uniform::from_name(name) {
            out.uniforms.insert(u);
            if let Some(&(alias, _)) = crate::glsl::shadertoy::ALIASES
                .iter()
                .find(|(a, _)| *a == name)
            {
                out.aliases.insert(alias);
            }
        } else if let Some(i) = channel_index(name) {
            out.channels.entry(i).or_default();
        }
    };

    // Collected the first time a texture call on a channel needs a declared size: most passes
    // sample no channel, and the walk over every token costs more than the rest of the scan.
    let decls = std::cell::OnceCell::new();
    let mut depth = 0i32;
    let (mut nesting, mut statement) = (0usize, 0usize);
    for t in &toks {
        statement += 1;
        if t.kind == TokKind::Punct {
            match t.text(src) {
                "(" | "[" => nesting += 1,
                ")" | "]" => nesting = nesting.saturating_sub(1),
                "{" => (nesting, statement) = (nesting + 1, 0),
                "}" => (nesting, statement) = (nesting.saturating_sub(1), 0),
                ";" => statement = 0,
                _ => {}
            }
        }
        out.max_nesting = out.max_nesting.max(nesting);
        out.max_statement_tokens = out.max_statement_tokens.max(statement);
    }
    out.expanded_tokens = toks.len() as u64;
    // Macros hide how long a statement is and how deep it nests from the scan above, and naga's
    // preprocessor builds a macro's whole expansion: the bound counts what they expand to.
    if src.contains("define") {
        let bound = crate::source::expansion::bound(src, &toks);
        let at_most = |n: u64| usize::try_from(n).unwrap_or(usize::MAX);
        out.max_nesting = out.max_nesting.max(at_most(bound.max_nesting));
        out.max_statement_tokens = out.max_statement_tokens.max(at_most(bound.max_statement));
        out.expanded_tokens = bound.tokens;
    }
    for (i, t) in toks.iter().enumerate() {
        if !mask[i] {
            continue;
        }
        match t.kind {
            TokKind::Directive => {
                if let Some(def) = lex::parse_define(src, t) {
                    // A port that spells the alias itself (`#define iGlobalTime iTime`).
                    if let Some(&(alias, _)) = crate::glsl::shadertoy::ALIASES
                        .iter()
                        .find(|(a, _)| *a == def.name)
                    {
                        defined_aliases.insert(alias);
                    }
                    // The code-golf form: `#define mainImage(c, u) c = ...` is the entry point,
                    // and the harness's `mainImage(fragColor, fragCoord)` call expands it.
                    if def.name == "mainImage" && def.params.as_ref().is_some_and(|p| p.len() == 2)
                    {
                        out.defines_main_image = true;
                    }
                    let body = &src[def.body.clone()];
                    for bt in lex::tokenize(body) {
                        if bt.kind == TokKind::Ident {
                            note_ident(bt.text(body), &mut out);
                        }
                    }
                } else if lex::directive(src, t).keyword != "define" {
                    // `#ifdef HW_PERFORMANCE` reads the macro too.
                    let d = lex::directive(src, t);
                    for bt in lex::tokenize(d.rest) {
                        if bt.kind == TokKind::Ident {
                            note_ident(bt.text(d.rest), &mut out);
                        }
                    }
                }
            }
            TokKind::Ident => {
                if in_redeclaration(t) {
                    continue;
                }
                let name = t.text(src);
                note_ident(name, &mut out);
                let next = toks.get(i + 1).map(|n| n.text(src));
                let prev = i.checked_sub(1).map(|p| toks[p].text(src));
                if depth == 0 && next == Some("(") && prev == Some("void") {
                    match name {
                        "mainImage" => out.defines_main_image = true,
                        "main" => out.defines_main = true,
                        _ => {}
                    }
                }
                if name == "local_size_x" {
                    out.has_local_size = true;
                }
                if let Some((ch, kind)) = sampled_channel(src, &toks, i, &decls) {
                    let e = out.channels.entry(ch).or_default();
                    // A cubemap or volume use is the telling one: 2D is the default anyway.
                    if e.sampled.is_none() || kind != ChannelKind::Texture2D {
                        e.sampled = Some(kind);
                    }
                }
            }
            TokKind::Punct => match t.text(src) {
                "{" => depth += 1,
                "}" => depth -= 1,
                _ => {}
            },
            TokKind::Number => {}
        }
    }
    out.predefined = crate::parse::undefined_predefined_in(src, &toks);
    out.aliases.retain(|a| !defined_aliases.contains(a));
    out.global_init_calls_user_function = global_init_calls_user_function(src, &toks, &mask);
    out
}

/// Resolves the final kind of every referenced channel.
pub fn resolve_channels(
    scan: &Scan,
    overrides: &[(u8, ChannelKind)],
    inferred: &HashMap<u8, ChannelKind>,
) -> Vec<ChannelUse> {
    scan.channels
        .iter()
        .map(|(&index, ev)| {
            let (kind, source) = if let Some(&(_, k)) = overrides.iter().find(|(i, _)| *i == index)
            {
                (k, KindSource::Override)
            } else if let Some(k) = ev.declared {
                (k, KindSource::Declared)
            } else if let Some(&k) = inferred.get(&index) {
                (k, KindSource::Inferred)
            } else if let Some(k) = ev.sampled {
                (k, KindSource::Inferred)
            } else {
                (ChannelKind::Texture2D, KindSource::Default)
            };
            ChannelUse {
                index,
                kind,
                source,
            }
        })
        .collect()
}

/// `uniform` declarations whose every name is a Shadertoy input, with the channel kinds their
/// sampler types give.
#[allow(clippy::type_complexity)]
fn find_redeclarations(
    src: &str,
    toks: &[Tok],
    mask: &[bool],
) -> Vec<(Range<usize>, Vec<(u8, ChannelKind)>)> {
    let mut out = Vec::new();
    let mut depth = 0i32;
    for (i, t) in toks.iter().enumerate() {
        match t.text(src) {
            "{" => depth += 1,
            "}" => depth -= 1,
            _ => {}
        }
        if depth != 0 || !mask[i] || t.kind != TokKind::Ident || t.text(src) != "uniform" {
            continue;
        }
        let Some(semi) = toks[i..].iter().position(|t| t.is(src, ";")).map(|p| p + i) else {
            continue;
        };
        let body = &toks[i + 1..semi];
        if body.iter().any(|t| t.is(src, "{")) {
            continue;
        }
        let mut j = 0;
        while j < body.len() && matches!(body[j].text(src), "highp" | "mediump" | "lowp") {
            j += 1;
        }
        let Some(ty) = body.get(j) else { continue };
        let names: Vec<&str> = body[j + 1..]
            .iter()
            .filter(|t| t.kind == TokKind::Ident)
            .map(|t| t.text(src))
            .collect();
        let all_ours = !names.is_empty()
            && names
                .iter()
                .all(|n| Uniform::from_name(n).is_some() || channel_index(n).is_some());
        if !all_ours {
            continue;
        }
        let kind = match ty.text(src) {
            "samplerCube" => Some(ChannelKind::Cube),
            "sampler3D" => Some(ChannelKind::Texture3D),
            "sampler2D" => Some(ChannelKind::Texture2D),
            _ => None,
        };
        let channels = names
            .iter()
            .filter_map(|n| Some((channel_index(n)?, kind?)))
            .collect();
        let mut start = t.start;
        // Include a `layout(...)` qualifier in front.
        if i >= 2 && toks[i - 1].is(src, ")") {
            if let Some(open) = (0..i - 1).rev().find(|&k| {
                toks[k].is(src, "(")
                    && lex::matching_close(src, toks, k) == Some(i - 1)
                    && k >= 1
                    && toks[k - 1].is(src, "layout")
            }) {
                start = toks[open - 1].start;
            }
        }
        out.push((start..toks[semi].end, channels));
    }
    out
}

/// Whether a declaration at file scope initializes from a call of a function the text defines
/// (see [`Scan::global_init_calls_user_function`]). Tokens only: a function is a name that,
/// at file scope, is followed by `(` in a statement that ends in `{`.
fn global_init_calls_user_function(src: &str, toks: &[Tok], mask: &[bool]) -> bool {
    // File-scope statements as token index ranges, each with how it ends.
    let mut statements: Vec<(usize, usize, &str)> = Vec::new();
    let (mut depth, mut start) = (0i32, 0usize);
    for (i, t) in toks.iter().enumerate() {
        if !mask[i] || t.kind == TokKind::Directive {
            continue;
        }
        match t.text(src) {
            "{" if depth == 0 => {
                statements.push((start, i, "{"));
                depth += 1;
            }
            "(" | "[" | "{" => depth += 1,
            ")" | "]" => depth -= 1,
            "}" => {
                depth -= 1;
                if depth == 0 {
                    start = i + 1;
                }
            }
            ";" if depth == 0 => {
                statements.push((start, i, ";"));
                start = i + 1;
            }
            _ => {}
        }
    }
    let live = |k: usize| mask[k] && toks[k].kind != TokKind::Directive;
    let called = |a: usize, b: usize| {
        (a..b).filter(|&k| live(k)).filter_map(move |k| {
            let next = (k + 1..b).find(|&n| live(n))?;
            (toks[k].kind == TokKind::Ident && toks[next].text(src) == "(").then_some(k)
        })
    };
    let functions: std::collections::HashSet<&str> = statements
        .iter()
        .filter(|(_, _, end)| *end == "{")
        .filter_map(|&(a, b, _)| called(a, b).next().map(|k| toks[k].text(src)))
        .collect();
    statements
        .iter()
        .filter(|(_, _, end)| *end == ";")
        .any(|&(a, b, _)| {
            let Some(eq) = (a..b).find(|&k| live(k) && toks[k].text(src) == "=") else {
                return false;
            };
            called(eq, b).any(|k| functions.contains(toks[k].text(src)))
        })
}

/// `type name` declarations of scalars and vectors, by name, in text order, so a use can look up
/// the nearest preceding one.
struct Declarations {
    by_name: HashMap<String, Vec<(usize, u8)>>,
}

impl Declarations {
    fn collect(src: &str, toks: &[Tok]) -> Declarations {
        let mut by_name: HashMap<String, Vec<(usize, u8)>> = HashMap::new();
        for (i, t) in toks.iter().enumerate() {
            if t.kind != TokKind::Ident {
                continue;
            }
            let Some(dims) = type_dims(t.text(src)) else {
                continue;
            };
            let Some(name) = toks.get(i + 1) else {
                continue;
            };
            if name.kind != TokKind::Ident || type_dims(name.text(src)).is_some() {
                continue;
            }
            by_name
                .entry(name.text(src).to_string())
                .or_default()
                .push((i + 1, dims));
            // `vec3 a = ..., b;`: later declarators of the same statement.
            let mut depth = 0i32;
            let mut k = i + 2;
            while k < toks.len() {
                match toks[k].text(src) {
                    "(" | "[" | "{" => depth += 1,
                    ")" | "]" | "}" if depth == 0 => break,
                    ")" | "]" | "}" => depth -= 1,
                    ";" if depth == 0 => break,
                    "," if depth == 0 => {
                        if let Some(n) = toks.get(k + 1) {
                            if n.kind == TokKind::Ident && type_dims(n.text(src)).is_none() {
                                by_name
                                    .entry(n.text(src).to_string())
                                    .or_default()
                                    .push((k + 1, dims));
                            } else {
                                break;
                            }
                        }
                    }
                    _ => {}
                }
                k += 1;
            }
        }
        Declarations { by_name }
    }

    fn dims_at(&self, name: &str, use_at: usize) -> Option<u8> {
        self.by_name
            .get(name)?
            .iter()
            .rev()
            .find(|(at, _)| *at < use_at)
            .map(|(_, d)| *d)
    }
}

/// Components of a scalar or vector type name (`vec3` is 3).
fn type_dims(name: &str) -> Option<u8> {
    crate::glsl::ty::named(name)?.size()
}

/// If token `i` starts `texture(iChannelN, coord ...)`, the channel and the kind the coordinate
/// suggests.
fn sampled_channel(
    src: &str,
    toks: &[Tok],
    i: usize,
    decls: &std::cell::OnceCell<Declarations>,
) -> Option<(u8, ChannelKind)> {
    if !toks.get(i + 1)?.is(src, "(") {
        return None;
    }
    let coordinate = builtins::coordinate(toks[i].text(src))?;
    let close = lex::matching_close(src, toks, i + 1)?;
    let args = lex::split_args(src, toks, i + 1, close);
    let first = args.first()?;
    if first.len() != 1 {
        return None;
    }
    let ch = channel_index(toks[first.start].text(src))?;
    let decls = decls.get_or_init(|| Declarations::collect(src, toks));
    let dims = guess_dims(src, toks, args.get(1)?.clone(), decls)?;
    let kind = match (coordinate, dims) {
        (Coordinate::Texel, 3) => ChannelKind::Texture3D,
        (Coordinate::Texel, _) => ChannelKind::Texture2D,
        (Coordinate::Sampled, 3) => ChannelKind::Cube,
        (Coordinate::Sampled, 2) => ChannelKind::Texture2D,
        _ => return None,
    };
    Some((ch, kind))
}

/// The vector size of an expression, guessed from its tokens. `None` when unsure.
fn guess_dims(src: &str, toks: &[Tok], r: Range<usize>, decls: &Declarations) -> Option<u8> {
    let mut terms = Vec::new();
    let mut depth = 0i32;
    let mut start = r.start;
    for k in r.clone() {
        match toks[k].text(src) {
            "(" | "[" => depth += 1,
            ")" | "]" => depth -= 1,
            "+" | "-" | "*" | "/" if depth == 0 && k > start => {
                terms.push(start..k);
                start = k + 1;
            }
            "?" | ":" | "," if depth == 0 => return None,
            _ => {}
        }
    }
    terms.push(start..r.end);
    let dims: Vec<Option<u8>> = terms
        .into_iter()
        .map(|t| guess_term(src, toks, t, decls))
        .collect();
    let max = dims.iter().flatten().copied().max()?;
    (max > 1 || dims.iter().all(Option::is_some)).then_some(max)
}

fn guess_term(src: &str, toks: &[Tok], mut r: Range<usize>, decls: &Declarations) -> Option<u8> {
    while r.start < r.end && matches!(toks[r.start].text(src), "-" | "+" | "!") {
        r.start += 1;
    }
    if r.is_empty() {
        return None;
    }
    // A trailing swizzle decides: `p.xz`, `n.xyz`.
    if r.len() >= 3 && toks[r.end - 2].is(src, ".") {
        let sw = toks[r.end - 1].text(src);
        return swizzle::is_swizzle(sw).then_some(sw.len() as u8);
    }
    let first = toks[r.start];
    if r.len() == 1 {
        return match first.kind {
            TokKind::Number => Some(1),
            TokKind::Ident => decls.dims_at(first.text(src), r.start),
            _ => None,
        };
    }
    if first.is(src, "(") && lex::matching_close(src, toks, r.start) == Some(r.end - 1) {
        return guess_dims(src, toks, r.start + 1..r.end - 1, decls);
    }
    if first.kind == TokKind::Ident && toks[r.start + 1].is(src, "(") {
        let close = lex::matching_close(src, toks, r.start + 1)?;
        if close != r.end - 1 {
            return None;
        }
        let name = first.text(src);
        if let Some(d) = type_dims(name) {
            return Some(d);
        }
        if let Some(Returns::Fixed(_, n)) = builtins::get(name).map(|b| b.returns) {
            return Some(n);
        }
        if builtins::is_componentwise(name) {
            let args = lex::split_args(src, toks, r.start + 1, close);
            return args
                .into_iter()
                .filter_map(|a| guess_dims(src, toks, a, decls))
                .max();
        }
    }
    None
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn finds_uniforms_channels_and_entry() {
        let s = scan(
            "// iMouse in a comment\n#if 0\nfloat x = iDate.x;\n#endif\n#define T (iTime*0.5)\nvoid mainImage(out vec4 c, in vec2 f) { c = texture(iChannel1, f/iResolution.xy) * T; }",
        );
        assert_eq!(
            s.uniforms.iter().copied().collect::<Vec<_>>(),
            vec![Uniform::Resolution, Uniform::Time]
        );
        assert_eq!(s.channels.keys().copied().collect::<Vec<_>>(), vec![1]);
        assert_eq!(s.channels[&1].sampled, Some(ChannelKind::Texture2D));
        assert!(s.defines_main_image && !s.defines_main);
    }

    #[test]
    fn infers_cubemap_from_vec3_coordinates() {
        let s = scan(
            "vec3 sky(vec3 rd) { return texture(iChannel0, rd).rgb + textureLod(iChannel2, reflect(rd, vec3(0,1,0)), 2.0).rgb + texture(iChannel3, rd.xy).rgb; }",
        );
        assert_eq!(s.channels[&0].sampled, Some(ChannelKind::Cube));
        assert_eq!(s.channels[&2].sampled, Some(ChannelKind::Cube));
        assert_eq!(s.channels[&3].sampled, Some(ChannelKind::Texture2D));
    }

    #[test]
    fn sees_a_global_initialised_by_a_user_function() {
        let yes = "float f(float x) { return x; }\nfloat K = 2.0 * f(1.0);\nvoid main() {}\n";
        assert!(scan(yes).global_init_calls_user_function);
        for no in [
            // Builtins and constructors, a prototype, a struct, a macro, a local.
            "const float K = sin(1.0);\nvec3 c = vec3(1.0);\nfloat f(float x);\nvoid main() {}\n",
            "struct S { float a; };\nS s = S(1.0);\nvoid main() {}\n",
            "float f() { return 1.0; }\n#define K f()\nvoid main() { float k = f(); }\n",
        ] {
            assert!(!scan(no).global_init_calls_user_function, "{no}");
        }
    }

    #[test]
    fn finds_redeclared_uniforms() {
        let src = "uniform vec3 iResolution;\nlayout(binding=3) uniform samplerCube iChannel0;\nuniform float myOwn;\nfloat f() { return iResolution.x; }";
        let s = scan(src);
        assert_eq!(s.redeclared.len(), 2);
        assert_eq!(&src[s.redeclared[0].clone()], "uniform vec3 iResolution;");
        assert_eq!(
            &src[s.redeclared[1].clone()],
            "layout(binding=3) uniform samplerCube iChannel0;"
        );
        assert_eq!(s.channels[&0].declared, Some(ChannelKind::Cube));
        assert!(s.uniforms.contains(&Uniform::Resolution));
    }

    #[test]
    fn measures_statement_length_and_nesting() {
        let s = scan("float f() { return ((1.0)); }");
        assert_eq!(s.max_nesting, 3);
        assert!(s.is_shallow());
        let long = format!("float x = {};", vec!["a"; 3000].join("+"));
        assert!(!scan(&long).is_shallow());
    }

    #[test]
    fn hw_performance_needed_only_when_not_defined() {
        let hw = [("HW_PERFORMANCE", 1)];
        assert_eq!(
            scan("#if HW_PERFORMANCE==0\n#define AA 1\n#endif").predefined,
            hw
        );
        assert!(scan("#define HW_PERFORMANCE 0\n#if HW_PERFORMANCE\n#endif")
            .predefined
            .is_empty());
        assert!(scan("float x;").predefined.is_empty());
    }

    #[test]
    fn overrides_beat_declarations_and_inference() {
        let s = scan("vec4 f(vec3 d){ return texture(iChannel0, d) + texture(iChannel1, d.xy); }");
        let ch = resolve_channels(&s, &[(1, ChannelKind::Texture3D)], &HashMap::new());
        assert_eq!(ch[0].kind, ChannelKind::Cube);
        assert_eq!(ch[0].source, KindSource::Inferred);
        assert_eq!(ch[1].kind, ChannelKind::Texture3D);
        assert_eq!(ch[1].source, KindSource::Override);
    }
}
