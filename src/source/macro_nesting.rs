//! The `macro_nesting` repair: a macro used inside the argument of a macro whose expansion
//! needs it again (`S(1.0 - S(u.x))`; `min2(min4(a, b, c, d), ...)` with `min4` made of
//! `min2`; `saw(t + time)` with `time` made of `saw`) is read from a copy of the macros under
//! other names, one set of copies per depth of such nesting.
//!
//! The C preprocessor, and GLSL's, expands a macro's arguments before substituting them, so an
//! inner use expands like any other. glsl-lang's preprocessor substitutes the argument as
//! written and expands it on the rescan, where the macro being expanded (and every macro its
//! body expands into) is switched off: the inner use stays a call of a function nothing defines
//! (a false SN902 on 274 public shaders). A copy under another name is not switched off, and
//! expands to the same text. So every macro gets, per depth `d` it is needed at, a copy
//! `NAME_nd` whose body reads the depth-`d` copies of the macros it uses; a use inside the
//! arguments of `k` enclosing macro calls whose expansions share a macro with it reads the
//! depth `base + k` copy. A copy nothing needed is not made, and a use renamed that did not
//! need it still expands to the same text. Each renamed use maps onto the user's name, and
//! quotes give it back in the user's spelling.

use std::collections::{BTreeSet, HashMap, HashSet};

use super::lex::{self, Tok, TokKind};
use super::token_edit::TokenEdit;

/// Deeper nesting than this is not a hand-written shader; the repair gives up.
const MAX_DEPTH: usize = 16;

/// A macro defined once.
struct Macro<'a> {
    /// `(a, b)` for a function-like macro, empty for an object-like one.
    params: String,
    function_like: bool,
    /// The body as written, and where it starts in the text.
    body: &'a str,
    body_start: usize,
    /// End of its `#define` line (before the line end): where its copies go.
    end: usize,
}

struct Macros<'a> {
    /// Every definition of each macro, in order: one set of copies follows each, so that the
    /// copies of whichever definition is active (`#if` / `#else`, or after an `#undef`) are.
    defs: HashMap<&'a str, Vec<Macro<'a>>>,
    /// Every macro each one's expansion can reach, itself included.
    closure: HashMap<&'a str, HashSet<&'a str>>,
}

impl<'a> Macros<'a> {
    fn read(src: &'a str, toks: &[Tok]) -> Macros<'a> {
        let mut defs: HashMap<&str, Vec<Macro<'_>>> = HashMap::new();
        for t in toks.iter().filter(|t| t.kind == TokKind::Directive) {
            let Some(def) = lex::parse_define(src, t) else {
                continue;
            };
            defs.entry(def.name).or_default().push(Macro {
                params: def
                    .params
                    .as_ref()
                    .map(|p| format!("({})", p.join(", ")))
                    .unwrap_or_default(),
                function_like: def.params.is_some(),
                body: &src[def.body.clone()],
                body_start: def.body.start,
                end: t.end,
            });
        }
        // A name defined both as a function and as an object is two macros a token scan
        // cannot tell apart.
        defs.retain(|_, ds| ds.iter().all(|d| d.function_like == ds[0].function_like));
        let uses: HashMap<&str, HashSet<&str>> = defs
            .iter()
            .map(|(&name, ds)| {
                let used = ds
                    .iter()
                    .flat_map(|m| {
                        lex::tokenize(m.body)
                            .into_iter()
                            .filter(|t| t.kind == TokKind::Ident)
                            .map(|t| t.text(m.body))
                            .collect::<Vec<_>>()
                    })
                    .filter_map(|n| defs.get_key_value(n).map(|(k, _)| *k))
                    .collect();
                (name, used)
            })
            .collect();
        let mut closure = HashMap::new();
        for &name in defs.keys() {
            let mut seen: HashSet<&str> = HashSet::new();
            let mut todo = vec![name];
            while let Some(n) = todo.pop() {
                if seen.insert(n) {
                    todo.extend(uses.get(n).into_iter().flatten().copied());
                }
            }
            closure.insert(name, seen);
        }
        Macros { defs, closure }
    }

    fn function_like(&self, name: &str) -> bool {
        self.defs.get(name).is_some_and(|d| d[0].function_like)
    }

    /// Whether a use of `inner` in an argument of a call of `outer` can need a macro that the
    /// rescan of `outer`'s expansion has switched off: a function-like macro `outer` expands
    /// into (the ones an argument can end up inside) that `inner`'s expansion reaches.
    fn shares(&self, outer: &str, inner: &str) -> bool {
        match (self.closure.get(outer), self.closure.get(inner)) {
            (Some(x), Some(y)) => x.iter().any(|m| self.function_like(m) && y.contains(m)),
            _ => false,
        }
    }
}

/// The uses of macros in `toks` (of `text`, offsets shifted by `base_offset`) that read from
/// depth `base_depth` or deeper, each with its depth; `None` beyond [`MAX_DEPTH`].
fn depths(
    text: &str,
    toks: &[Tok],
    base_offset: usize,
    base_depth: usize,
    macros: &Macros<'_>,
) -> Option<Vec<(std::ops::Range<usize>, String, usize)>> {
    let mut out = Vec::new();
    // Open calls: (macro, index of the closing parenthesis).
    let mut open: Vec<(&str, usize)> = Vec::new();
    for (i, t) in toks.iter().enumerate() {
        open.retain(|(_, close)| *close > i);
        if t.kind != TokKind::Ident {
            continue;
        }
        let name = t.text(text);
        if !macros.defs.contains_key(name) {
            continue;
        }
        let function_like = macros.function_like(name);
        let call = toks.get(i + 1).is_some_and(|n| n.is(text, "("));
        if function_like && !call {
            continue;
        }
        let depth = base_depth + open.iter().filter(|(e, _)| macros.shares(e, name)).count();
        if depth > MAX_DEPTH {
            return None;
        }
        if depth > 0 {
            out.push((
                base_offset + t.start..base_offset + t.end,
                name.to_string(),
                depth,
            ));
        }
        if function_like {
            if let Some(close) = lex::matching_close(text, toks, i + 1) {
                let name = macros.defs.get_key_value(name).map(|(k, _)| *k)?;
                open.push((name, close));
            }
        }
    }
    Some(out)
}

/// The repair's edits.
pub fn edits(src: &str) -> Vec<TokenEdit> {
    if !src.contains("define") {
        return Vec::new();
    }
    let toks = lex::tokenize(src);
    let macros = Macros::read(src, &toks);
    if macros.defs.is_empty() {
        return Vec::new();
    }
    // Uses in the code and in the bodies of the macros as defined (depth 0).
    let mut uses = match depths(src, &toks, 0, 0, &macros) {
        Some(u) => u,
        None => return Vec::new(),
    };
    for m in macros.defs.values().flatten() {
        match depths(m.body, &lex::tokenize(m.body), m.body_start, 0, &macros) {
            Some(u) => uses.extend(u),
            None => return Vec::new(),
        }
    }
    if uses.is_empty() {
        return Vec::new();
    }
    let idents: HashSet<&str> = toks
        .iter()
        .filter(|t| t.kind == TokKind::Ident)
        .map(|t| t.text(src))
        .collect();
    let mut names: HashMap<(String, usize), String> = HashMap::new();
    let mut name_of = |m: &str, depth: usize| -> String {
        names
            .entry((m.to_string(), depth))
            .or_insert_with(|| {
                let mut fresh = format!("{m}_n{depth}");
                let mut k = 1;
                while idents.contains(fresh.as_str()) {
                    k += 1;
                    fresh = format!("{m}_n{depth}_{k}");
                }
                fresh
            })
            .clone()
    };
    let mut out: Vec<TokenEdit> = uses
        .iter()
        .map(|(range, m, depth)| TokenEdit {
            range: range.clone(),
            text: name_of(m, *depth),
            fresh_name: true,
        })
        .collect();
    // The copies each depth needs, and the copies their bodies need in turn.
    let mut needed: BTreeSet<(String, usize)> =
        uses.iter().map(|(_, m, d)| (m.clone(), *d)).collect();
    let mut made: BTreeSet<(String, usize)> = BTreeSet::new();
    // Per definition (by the end of its line), the copies that follow it.
    let mut copies: HashMap<usize, String> = HashMap::new();
    while let Some(next) = needed.iter().find(|n| !made.contains(*n)).cloned() {
        made.insert(next.clone());
        let (name, depth) = next;
        let Some(defs) = macros.defs.get(name.as_str()) else {
            continue;
        };
        let copy = name_of(&name, depth);
        for m in defs {
            // The body at this depth: every macro it uses read from this depth's copies (or
            // a deeper one where it nests).
            let body_toks = lex::tokenize(m.body);
            let mut inner: Vec<(std::ops::Range<usize>, String, usize)> =
                match depths(m.body, &body_toks, 0, depth, &macros) {
                    Some(u) => u,
                    None => return Vec::new(),
                };
            inner.sort_by_key(|(r, _, _)| std::cmp::Reverse(r.start));
            let mut body = m.body.to_string();
            for (r, n, d) in &inner {
                body.replace_range(r.clone(), &name_of(n, *d));
                needed.insert((n.clone(), *d));
            }
            let text = copies.entry(m.end).or_default();
            // A macro defined more than once gets its copies redefined with it.
            if defs.len() > 1 {
                text.push_str(&format!("\n#undef {copy}"));
            }
            text.push_str(&format!(
                "\n#define {copy}{} {}",
                m.params,
                body.replace("\\\r\n", " ").replace("\\\n", " ").trim()
            ));
        }
    }
    for (at, text) in copies {
        out.push(TokenEdit {
            range: at..at,
            text,
            fresh_name: false,
        });
    }
    out.sort_by_key(|e| (e.range.start, !e.range.is_empty()));
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    fn applied(src: &str) -> String {
        crate::source::token_edit::applied(src, &edits(src))
    }

    #[test]
    fn nested_calls_use_a_copy_per_depth() {
        assert_eq!(
            applied("#define S(x) sign(x)\nfloat f(float u) { return S(1.0 - S(u)); }"),
            "#define S(x) sign(x)\n#define S_n1(x) sign(x)\nfloat f(float u) { return S(1.0 - S_n1(u)); }"
        );
        assert_eq!(
            applied("#define S(x) (x)\nfloat a = S(S(S(1.0)) + S(2.0));"),
            "#define S(x) (x)\n#define S_n1(x) (x)\n#define S_n2(x) (x)\nfloat a = S(S_n1(S_n2(1.0)) + S_n1(2.0));"
        );
    }

    #[test]
    fn nesting_through_other_macros_uses_copies_of_them_too() {
        // `min4` is made of `min2`, and sits in `min2`'s argument inside `min8`.
        let src = "#define min2(a,b) min(a,b)\n#define min4(a,b,c,d) min2(min2(a,b),min2(c,d))\nfloat x = min4(1.,2.,3.,4.);";
        let out = applied(src);
        assert!(
            out.contains("#define min4(a,b,c,d) min2(min2_n1(a,b),min2_n1(c,d))"),
            "{out}"
        );
        assert!(out.contains("#define min2_n1(a, b) min(a,b)"), "{out}");
        // An object-like macro whose expansion uses the macro it is an argument of.
        let src = "#define saw(x) abs(x)\n#define time (saw(1.0) + iTime)\nfloat y = saw(time);";
        let out = applied(src);
        assert!(out.ends_with("float y = saw(time_n1);"), "{out}");
        assert!(
            out.contains("#define time_n1 (saw_n1(1.0) + iTime)"),
            "{out}"
        );
        assert!(out.contains("#define saw_n1(x) abs(x)"), "{out}");
    }

    #[test]
    fn a_macro_defined_in_each_branch_gets_its_copies_in_each() {
        let src = "#if 1\n#define M(a, b) max(a, b)\n#else\n#define M(a, b) min(a, b)\n#endif\nfloat a = M(M(1.0, 2.0), 3.0);";
        let out = applied(src);
        assert!(
            out.contains(
                "#define M(a, b) max(a, b)\n#undef M_n1\n#define M_n1(a, b) max(a, b)\n#else"
            ),
            "{out}"
        );
        assert!(
            out.contains(
                "#define M(a, b) min(a, b)\n#undef M_n1\n#define M_n1(a, b) min(a, b)\n#endif"
            ),
            "{out}"
        );
        assert!(out.ends_with("float a = M(M_n1(1.0, 2.0), 3.0);"), "{out}");
    }

    #[test]
    fn calls_side_by_side_are_left() {
        assert!(edits("#define S(x) (x)\nfloat a = S(1.0) + S(2.0);").is_empty());
    }
}
