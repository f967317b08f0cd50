//! The `struct_shadow` repair: a variable or parameter named like a struct, `struct d {..};`
//! then `vec2 d = ...`, is renamed within its scope.
//!
//! GLSL lets a local name hide a struct type; glsl-lang's parser and naga's keep reading the
//! name as the type ("unexpected type name", "Expected LeftParen, found Comma"), so this works
//! on tokens, before any parse. Inside the scope of the declaration every use of the name means
//! the variable, so renaming all of them to a fresh name keeps every reference pointing where it
//! did. The front end ([`super::compose`]) records each renamed identifier so that positions
//! map back to the user's spelling. The harness's gap passes start from that composed text, so
//! naga, which has the same trouble, gets the same renames (reported as the `struct_shadow`
//! pass).

use std::collections::{HashMap, HashSet};
use std::ops::Range;

use super::lex::{self, Tok, TokKind};

/// One identifier to rename: its byte range in the scanned text and the name it gets.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Rename {
    pub range: Range<usize>,
    pub fresh: String,
}

/// Whether `src` can need the repair at all (a cheap test before tokenizing).
pub fn may_apply(src: &str) -> bool {
    src.contains("struct")
}

/// The repair as the front end makes it ([`super::compose`]): every rename, each a fresh name
/// that quotes give back in the user's spelling.
pub fn edits(src: &str) -> Vec<super::token_edit::TokenEdit> {
    if !may_apply(src) {
        return Vec::new();
    }
    renames(src)
        .into_iter()
        .map(|r| super::token_edit::TokenEdit {
            range: r.range,
            text: r.fresh,
            fresh_name: true,
        })
        .collect()
}

/// Token index just past the scope of a declaration at `decl`: the end of the enclosing
/// block, or of the function body for a parameter, or of a `for` statement for its header.
pub fn scope_end(src: &str, toks: &[Tok], decl: usize, is_param: bool) -> Option<usize> {
    if is_param {
        // Parameters: the `{ ... }` after the closing `)` of the list.
        let mut depth = 0i32;
        let mut k = decl;
        while k < toks.len() {
            match toks[k].text(src) {
                "(" => depth += 1,
                ")" if depth == 0 => break,
                ")" => depth -= 1,
                _ => {}
            }
            k += 1;
        }
        let open = k + 1;
        if !toks.get(open)?.is(src, "{") {
            return None;
        }
        return lex::matching_close(src, toks, open).map(|c| c + 1);
    }
    let mut depth = 0i32;
    for (k, t) in toks.iter().enumerate().skip(decl) {
        match t.text(src) {
            "{" => depth += 1,
            "}" if depth == 0 => return Some(k),
            "}" => depth -= 1,
            _ => {}
        }
    }
    Some(toks.len())
}

/// Whether the declaration at token `i` is inside parentheses, i.e. a parameter or a `for`
/// header; `Some(true)` for a parameter.
fn in_parens(src: &str, toks: &[Tok], i: usize) -> Option<(bool, usize)> {
    let mut depth = 0i32;
    for k in (0..i).rev() {
        match toks[k].text(src) {
            ")" => depth += 1,
            "(" if depth == 0 => {
                let before = k.checked_sub(1).map(|b| toks[b].text(src));
                return Some((before != Some("for"), k));
            }
            "(" => depth -= 1,
            ";" | "{" | "}" if depth == 0 => return None,
            _ => {}
        }
    }
    None
}

pub fn renames<'a>(src: &'a str) -> Vec<Rename> {
    let toks = lex::tokenize(src);
    let structs: HashSet<&str> = toks
        .windows(3)
        .filter(|w| w[0].is(src, "struct") && w[1].kind == TokKind::Ident && w[2].is(src, "{"))
        .map(|w| w[1].text(src))
        .collect();
    let mut out = Vec::new();
    if structs.is_empty() {
        return out;
    }
    let idents: HashSet<&str> = toks
        .iter()
        .filter(|t| t.kind == TokKind::Ident)
        .map(|t| t.text(src))
        .collect();
    // Scopes renamed so far, per name. Those of one name each start at a declaration outside
    // all earlier ones, so they are disjoint and in order: a later declaration of the name lies
    // in one only if it lies in the last. (Another name's scope says nothing: `camera camera`
    // and `ray ray` in one function are two renames.)
    let mut renamed: HashMap<&str, Range<usize>> = HashMap::new();
    // One fresh name per struct name: the scopes are disjoint, so every hiding of `d` can be
    // `d_v` (choosing a new one per scope made a file of many such scopes quadratic).
    let mut fresh_for: HashMap<&str, String> = HashMap::new();
    let mut taken: HashSet<String> = HashSet::new();
    let mut braces: Option<Vec<Option<usize>>> = None;
    // Struct members named like a struct (`material material;` in `struct hit`), and globals.
    let mut members: HashSet<&str> = HashSet::new();
    let mut globals: Vec<usize> = Vec::new();
    for i in 1..toks.len() {
        let name = toks[i].text(src);
        if toks[i].kind != TokKind::Ident || !structs.contains(name) {
            continue;
        }
        let prev = toks[i - 1].text(src);
        let next = toks.get(i + 1).map(|t| t.text(src));
        let is_decl = (crate::glsl::ty::is_value_type_name(prev) || structs.contains(prev))
            && matches!(next, Some("=" | ";" | "," | "[" | ")"));
        if !is_decl
            || renamed
                .get(name)
                .is_some_and(|r| r.contains(&toks[i].start))
        {
            continue;
        }
        let (scope_from, scope_to) = match in_parens(src, &toks, i) {
            Some((true, _)) => (i, scope_end(src, &toks, i, true)),
            Some((false, open)) => {
                // A `for` header: the header and the loop body.
                let close = lex::matching_close(src, &toks, open);
                let end = close.and_then(|c| match toks.get(c + 1) {
                    Some(t) if t.is(src, "{") => {
                        lex::matching_close(src, &toks, c + 1).map(|e| e + 1)
                    }
                    Some(_) => toks[c + 1..]
                        .iter()
                        .position(|t| t.is(src, ";"))
                        .map(|p| c + 2 + p),
                    None => None,
                });
                (i, end)
            }
            // A struct member or a global: see below.
            None if !in_code_block(
                src,
                &toks,
                braces.get_or_insert_with(|| enclosing_braces(src, &toks)),
                i,
            ) =>
            {
                let braces = braces.as_deref().unwrap_or_default();
                if braces[i].is_some() {
                    members.insert(name);
                } else {
                    globals.push(i);
                }
                continue;
            }
            None => (i, scope_end(src, &toks, i, false)),
        };
        let Some(scope_to) = scope_to else { continue };
        let fresh = fresh_name(name, &mut fresh_for, &idents, &mut taken);
        for k in scope_from..scope_to {
            let t = &toks[k];
            let member = k > 0 && toks[k - 1].is(src, ".");
            if t.kind == TokKind::Ident && t.text(src) == name && !member {
                out.push(Rename {
                    range: t.range(),
                    fresh: fresh.clone(),
                });
            }
        }
        renamed.insert(
            name,
            toks[scope_from].start..toks.get(scope_to).map_or(src.len(), |t| t.start),
        );
    }
    let mut fresh = |name: &'a str| fresh_name(name, &mut fresh_for, &idents, &mut taken);
    // A member named like a struct is read only after a `.`: every such member, of any struct,
    // gets the same fresh name, its declarations and every `.name` with it. (The fresh name
    // serves a local of that name too: members and locals do not meet.)
    for (k, t) in toks.iter().enumerate() {
        let name = t.text(src);
        if t.kind != TokKind::Ident || !members.contains(name) {
            continue;
        }
        let after_dot = k > 0 && toks[k - 1].is(src, ".");
        let declared = braces
            .as_ref()
            .is_some_and(|b| b[k].is_some() && !in_code_block(src, &toks, b, k))
            && k > 0
            && !toks[k - 1].is(src, "struct")
            && matches!(toks.get(k + 1).map(|n| n.text(src)), Some(";" | "," | "["));
        if after_dot || declared {
            out.push(Rename {
                range: t.range(),
                fresh: fresh(name),
            });
        }
    }
    // A global named like a struct (`material material;`): from the end of its declarator on
    // (its initializer still calls the constructor), the name is the variable wherever it is
    // not a type (a type is followed by a name) or a member.
    let mut done: HashSet<usize> = out.iter().map(|r| r.range.start).collect();
    for &g in &globals {
        let name = toks[g].text(src);
        if done.contains(&toks[g].start) {
            continue;
        }
        let f = fresh(name);
        if done.insert(toks[g].start) {
            out.push(Rename {
                range: toks[g].range(),
                fresh: f.clone(),
            });
        }
        let mut depth = 0i32;
        let mut end = g + 1;
        while end < toks.len() {
            match toks[end].text(src) {
                "(" | "[" | "{" => depth += 1,
                ")" | "]" | "}" => depth -= 1,
                ";" | "," if depth == 0 => break,
                _ => {}
            }
            end += 1;
        }
        for k in end..toks.len() {
            let t = &toks[k];
            let follows_name = toks.get(k + 1).is_some_and(|n| n.kind == TokKind::Ident);
            if t.kind == TokKind::Ident
                && t.text(src) == name
                && !toks[k - 1].is(src, ".")
                && !toks[k - 1].is(src, "struct")
                && !follows_name
                && done.insert(t.start)
            {
                out.push(Rename {
                    range: t.range(),
                    fresh: f.clone(),
                });
            }
        }
    }
    out.sort_by_key(|r| r.range.start);
    // A token two of the rules above rename (a local's scope that reaches a member
    // declaration, in a struct body that holds braces only broken code has) is renamed once:
    // every rename of one name takes the same fresh name, and the edits must not overlap.
    out.dedup_by(|a, b| a.range == b.range);
    out
}

/// For each token, the index of the innermost `{` still open before it (one pass, so that
/// asking for many declarations stays linear).
/// The one fresh name for struct name `name` (`name_v`, `name_v2`, ...): chosen on first
/// asking, a name the text (`idents`) does not use and no other struct name took.
fn fresh_name<'a>(
    name: &'a str,
    fresh_for: &mut HashMap<&'a str, String>,
    idents: &HashSet<&str>,
    taken: &mut HashSet<String>,
) -> String {
    fresh_for
        .entry(name)
        .or_insert_with(|| {
            let mut fresh = format!("{name}_v");
            let mut n = 1;
            while idents.contains(fresh.as_str()) || taken.contains(&fresh) {
                n += 1;
                fresh = format!("{name}_v{n}");
            }
            taken.insert(fresh.clone());
            fresh
        })
        .clone()
}

fn enclosing_braces(src: &str, toks: &[Tok]) -> Vec<Option<usize>> {
    let mut open: Vec<usize> = Vec::new();
    let mut out = Vec::with_capacity(toks.len());
    for (k, t) in toks.iter().enumerate() {
        out.push(open.last().copied());
        match t.text(src) {
            "{" => open.push(k),
            "}" => {
                open.pop();
            }
            _ => {}
        }
    }
    out
}

/// Whether token `i` is inside a function body (not at global scope, not in a struct or
/// block member list, whose `{` follows a name).
fn in_code_block(src: &str, toks: &[Tok], braces: &[Option<usize>], i: usize) -> bool {
    match braces[i] {
        None | Some(0) => false,
        Some(k) => {
            let b = &toks[k - 1];
            b.kind != TokKind::Ident || matches!(b.text(src), "else" | "do")
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn renamed(src: &str) -> Vec<(&str, String)> {
        renames(src)
            .into_iter()
            .map(|r| (&src[r.range], r.fresh))
            .collect()
    }

    #[test]
    fn renames_a_parameter_within_its_function() {
        let src = "struct light { vec3 pos; };\nvec3 f(vec3 p, light light) { return light.pos - p; }\nlight g() { light l; return l; }";
        let r = renames(src);
        assert_eq!(r.len(), 2, "{r:?}");
        assert!(r
            .iter()
            .all(|r| &src[r.range.clone()] == "light" && r.fresh == "light_v"));
        // The type in the parameter list and the uses outside `f` stay.
        assert_eq!(r[0].range.start, src.find("light light").unwrap() + 6);
        assert!(r[1].range.start < src.find("light g").unwrap());
    }

    #[test]
    fn a_token_two_rules_rename_is_renamed_once() {
        // Found by the check_fix fuzz target: braces inside a struct body made `d` both a
        // local in scope and a member, and the two renames of one token overlapped.
        let src = "struct d{{float d;t{d;}}float d;";
        let r = renames(src);
        assert!(!r.is_empty());
        assert!(
            r.windows(2).all(|w| w[0].range.end <= w[1].range.start),
            "{r:?}"
        );
    }

    #[test]
    fn fresh_names_avoid_every_identifier_of_the_text() {
        let src =
            "struct d { float v; };\nfloat d_v;\nfloat f() { float d = 1.0; return d + d_v; }";
        assert_eq!(
            renamed(src),
            [("d", "d_v2".to_string()), ("d", "d_v2".to_string())]
        );
    }

    #[test]
    fn members_and_globals_named_like_a_struct_are_renamed_where_read() {
        // A member: its declaration and every `.d`, of whatever struct.
        assert_eq!(
            renamed("struct d { float v; }; struct S { float d; }; float f(S s) { return s.d; }"),
            [("d", "d_v".to_string()), ("d", "d_v".to_string())]
        );
        let src = "struct material { vec3 a; };\nstruct hit { float t; material material; };\nvec3 f(hit h) { return h.material.a; }";
        let r = renames(src);
        assert_eq!(r.len(), 2, "{r:?}");
        assert_eq!(r[0].range.start, src.find("material;").unwrap());
        assert_eq!(r[1].range.start, src.find("material.a").unwrap());
        // A global: the declaration and the later reads, not the type where it declares.
        let src = "struct light { vec3 c; };\nlight light = light(vec3(1.0));\nvec3 f() { light l = light; return light.c + l.c; }";
        let at: Vec<usize> = renames(src).iter().map(|r| r.range.start).collect();
        assert_eq!(
            at,
            [
                src.find("light = ").unwrap(),
                src.find("light; return").unwrap(),
                src.find("light.c").unwrap()
            ]
        );
        assert!(renames("float f() { float d = 1.0; return d; }").is_empty());
    }

    #[test]
    fn many_scopes_share_one_fresh_name_and_stay_fast() {
        // 20,000 functions each hiding `struct d`: one fresh name for all, in linear time (a
        // fresh name per scope, each searched from `d_v` up, took minutes here).
        let mut src = String::from("struct d { float v; };\n");
        for i in 0..20_000 {
            src.push_str(&format!(
                "void f{i}() {{ float d = 1.0; {{ d += 1.0; }} }}\n"
            ));
        }
        let started = std::time::Instant::now();
        let r = renames(&src);
        assert_eq!(r.len(), 40_000);
        assert!(r.iter().all(|r| r.fresh == "d_v"));
        assert!(started.elapsed().as_secs() < 10, "{:?}", started.elapsed());
    }

    #[test]
    fn two_names_hidden_in_one_function_are_both_renamed() {
        let src = "struct ray { vec3 o; };\nstruct camera { vec3 o; };\nray f(camera camera) { ray ray; ray.o = camera.o; return ray; }";
        let r = renamed(src);
        assert_eq!(r.iter().filter(|(n, _)| *n == "camera").count(), 2, "{r:?}");
        assert_eq!(r.iter().filter(|(n, _)| *n == "ray").count(), 3, "{r:?}");
    }

    #[test]
    fn for_headers_scope_to_the_loop() {
        let src = "struct i { int k; };\nvoid f() { for (int i = 0; i < 3; i++) { g(i); } i x; }";
        let r = renamed(src);
        assert_eq!(r.len(), 4, "{r:?}");
        assert!(src[src.find('}').unwrap()..].contains(" i x;"));
    }
}
