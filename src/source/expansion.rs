//! An upper bound on what a text's macros expand to, computed on [`lex`] tokens before any
//! preprocessor sees the text.
//!
//! Both preprocessors behind the tool (glsl-lang-pp under the front end, naga's under `emit`)
//! build the whole expansion of a macro before they hand out its first token. Thirty lines of
//! `#define A B B`, `#define B C C`, ... expand to 2^30 tokens: hours and gigabytes before any
//! parser could refuse them. A macro also hides how long a statement is and how deep its
//! brackets go from a scan of the source tokens, and the harness picks naga's stack by those
//! (a 4,000-term sum overflows naga on an ordinary thread).
//!
//! The bound is what the preprocessor could produce at most:
//! - every `#define` of a name is taken as active, and the largest one counts;
//! - an argument counts in full at each use of its own parameter, counted through the macros
//!   the body passes it to (all arguments together where the callee is not known by name:
//!   an expansion that may call any function-like macro);
//! - a macro is not expanded inside its own expansion (as the preprocessor does), and an empty
//!   one counts as one token, so blocking a name never makes the bound smaller;
//! - an expansion that ends in a function-like macro's name is taken to call it when `(`
//!   follows (rescanning); a pasted (`##`) token may be any object-like macro.
//!
//! Arithmetic saturates, so the bound of an absurd text is `u64::MAX`, never an overflow.

use std::collections::HashMap;
use std::ops::Range;

use super::lex::{self, Tok, TokKind};

/// What the text becomes once its macros are expanded, at most.
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct Expansion {
    /// Tokens in the whole text (directives not counted).
    pub tokens: u64,
    /// Tokens in the longest statement (the run between two of `;`, `{`, `}`; a statement a
    /// macro expands to counts whole).
    pub max_statement: u64,
    /// The deepest bracket nesting.
    pub max_nesting: u64,
    /// The macro use with the largest expansion: the byte range of its name in the text, the
    /// name and how many tokens it expands to.
    pub largest: Option<Use>,
}

/// One use of a macro in the text.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Use {
    pub range: Range<usize>,
    pub name: String,
    pub tokens: u64,
}

/// The bound for `src`, tokenized as `toks` ([`lex::tokenize`]).
pub fn bound(src: &str, toks: &[Tok]) -> Expansion {
    let mut m = Macros::collect(src, toks);
    let close = closes(src, toks);
    let mut out = Expansion::default();
    let (mut depth, mut statement) = (0i64, 0u64);
    let mut i = 0;
    while i < toks.len() {
        if toks[i].kind == TokKind::Directive {
            i += 1;
            continue;
        }
        let (form, next) = m.item(src, toks, i, &|j| close[j], &[], &mut Vec::new());
        let text = toks[i].text(src);
        let is_macro_use = next > i + 1 || m.defs.contains_key(text);
        if is_macro_use && out.largest.as_ref().is_none_or(|u| u.tokens < form.tokens) {
            out.largest = Some(Use {
                range: toks[i].range(),
                name: text.to_string(),
                tokens: form.tokens,
            });
        }
        out.tokens = out.tokens.saturating_add(form.tokens);
        statement = statement.saturating_add(form.tokens);
        out.max_statement = out.max_statement.max(statement);
        if matches!(text, ";" | "{" | "}") {
            statement = 0;
        }
        out.max_nesting = out
            .max_nesting
            .max(depth.saturating_add(form.peak).max(0) as u64);
        depth = depth.saturating_add(form.net).max(0);
        i = next;
    }
    out
}

/// What one stretch of tokens expands to. Within a macro body the token count is linear in
/// the size of the arguments: `tokens + per_arg * S` for arguments of `S` tokens in all.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
struct Form<'a> {
    tokens: u64,
    per_arg: u64,
    /// The deepest nesting reached, relative to the start, and the nesting at the end.
    peak: i64,
    net: i64,
    /// The expansion ends in the name of a function-like macro (`None` inside: any one).
    tail: Option<Tail<'a>>,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Tail<'a> {
    Named(&'a str),
    Any,
}

impl<'a> Form<'a> {
    fn token() -> Self {
        Form {
            tokens: 1,
            ..Form::default()
        }
    }

    fn then(self, next: Form<'a>) -> Self {
        Form {
            tokens: self.tokens.saturating_add(next.tokens),
            per_arg: self.per_arg.saturating_add(next.per_arg),
            peak: self.peak.max(self.net.saturating_add(next.peak)),
            net: self.net.saturating_add(next.net),
            tail: next.tail,
        }
    }

    /// The larger of two readings of one use, component by component.
    fn max(self, other: Form<'a>) -> Self {
        Form {
            tokens: self.tokens.max(other.tokens),
            per_arg: self.per_arg.max(other.per_arg),
            peak: self.peak.max(other.peak),
            net: self.net.max(other.net),
            tail: match (self.tail, other.tail) {
                (Some(a), Some(b)) if a != b => Some(Tail::Any),
                (a, b) => a.or(b),
            },
        }
    }

    /// [`Form::apply`] with each argument counted at the uses of its own parameter: `uses[k]`
    /// uses of parameter `k`, `args[k]` its argument. Nesting stays pooled (it only adds).
    fn apply_each(self, uses: &[u64], args: &[Form<'a>]) -> Self {
        let summed = args.iter().fold(Form::default(), |a, f| a.then(*f));
        let mut out = self.apply(summed);
        let (mut tokens, mut per_arg) = (self.tokens, 0u64);
        for (u, a) in uses.iter().zip(args) {
            tokens = tokens.saturating_add(u.saturating_mul(a.tokens));
            per_arg = per_arg.saturating_add(u.saturating_mul(a.per_arg));
        }
        out.tokens = tokens.max(1).min(out.tokens);
        out.per_arg = per_arg.min(out.per_arg);
        out
    }

    /// This body's form with `args` (their forms summed) substituted for the parameters.
    fn apply(self, args: Form<'a>) -> Self {
        let uses = self.per_arg;
        Form {
            // Empty counts as one token here too (see the module's notes).
            tokens: self
                .tokens
                .saturating_add(uses.saturating_mul(args.tokens))
                .max(1),
            per_arg: uses.saturating_mul(args.per_arg),
            peak: if uses > 0 {
                self.peak
                    .saturating_add(args.peak.max(0))
                    .saturating_add((uses as i64).saturating_mul(args.net.max(0)))
            } else {
                self.peak
            },
            net: self
                .net
                .saturating_add((uses as i64).saturating_mul(args.net)),
            tail: self.tail,
        }
    }
}

/// One `#define`, its body tokenized.
struct Def<'a> {
    params: Option<Vec<&'a str>>,
    body: &'a str,
    toks: Vec<Tok>,
}

/// Past this many token visits (a family of macros that expand each other in a cycle is
/// evaluated afresh at each use) the bound gives up and says "unbounded".
const WORK: u64 = 20_000_000;

struct Macros<'a> {
    defs: HashMap<&'a str, Vec<Def<'a>>>,
    /// Forms computed without meeting a blocked name, so valid under any stack.
    memo: HashMap<(&'a str, bool), Form<'a>>,
    /// Items visited so far (see [`WORK`]).
    work: u64,
    /// How many times a name on the expansion stack (other than the innermost) was met and
    /// left unexpanded: a form computed while this grew depends on the stack.
    blocked: u64,
    /// Uses of each parameter of a function-like macro, by name (see [`Macros::uses`]).
    uses_memo: HashMap<&'a str, Option<Vec<u64>>>,
    /// Parameters whose uses another pass counts: each expands to nothing here.
    silent: Vec<&'a str>,
}

fn closes(src: &str, toks: &[Tok]) -> Vec<Option<usize>> {
    let mut out = vec![None; toks.len()];
    let mut open: Vec<(usize, &str)> = Vec::new();
    for (i, t) in toks.iter().enumerate() {
        if t.kind != TokKind::Punct {
            continue;
        }
        match t.text(src) {
            s @ ("(" | "[" | "{") => open.push((i, s)),
            s @ (")" | "]" | "}") => {
                let want = match s {
                    ")" => "(",
                    "]" => "[",
                    _ => "{",
                };
                if let Some(at) = open.iter().rposition(|&(_, o)| o == want) {
                    out[open[at].0] = Some(i);
                    open.truncate(at);
                }
            }
            _ => {}
        }
    }
    out
}

impl<'a> Macros<'a> {
    fn collect(src: &'a str, toks: &[Tok]) -> Self {
        let mut defs: HashMap<&'a str, Vec<Def<'a>>> = HashMap::new();
        for t in toks.iter().filter(|t| t.kind == TokKind::Directive) {
            if let Some(d) = lex::parse_define(src, t) {
                let body = &src[d.body];
                defs.entry(d.name).or_default().push(Def {
                    params: d.params,
                    body,
                    toks: lex::tokenize(body),
                });
            }
        }
        Macros {
            defs,
            memo: HashMap::new(),
            work: 0,
            blocked: 0,
            uses_memo: HashMap::new(),
            silent: Vec::new(),
        }
    }

    /// The form of a use of `name`: as an object-like macro (`call == false`) or as a call of
    /// a function-like one (before its arguments are substituted).
    fn form(&mut self, name: &'a str, call: bool, stack: &mut Vec<&'a str>) -> Option<Form<'a>> {
        if let Some(&f) = self.memo.get(&(name, call)) {
            return Some(f);
        }
        let n = self.defs.get(name)?.len();
        let mut out: Option<Form<'a>> = None;
        // Another macro's body: the parameters silenced for the caller's count are not its own.
        let silent = std::mem::take(&mut self.silent);
        stack.push(name);
        let mut blocked = false;
        for k in 0..n {
            let def = &self.defs[name][k];
            if def.params.is_some() != call {
                continue;
            }
            let (body, toks, params) = (def.body, def.toks.clone(), def.params.clone());
            let params = params.unwrap_or_default();
            let (form, hit) = self.seq(body, &toks, &params, stack);
            blocked |= hit;
            // A body that reads its arguments is counted when applied to them (`apply`).
            let form = Form {
                tokens: if form.per_arg == 0 {
                    form.tokens.max(1)
                } else {
                    form.tokens
                },
                ..form
            };
            out = Some(out.map_or(form, |o| o.max(form)));
        }
        stack.pop();
        self.silent = silent;
        if let (Some(f), false) = (out, blocked) {
            self.memo.insert((name, call), f);
        }
        out
    }

    /// The form of a whole body (or argument); also whether a blocked name was met (other
    /// than the macro being expanded itself).
    fn seq(
        &mut self,
        src: &'a str,
        toks: &[Tok],
        params: &[&'a str],
        stack: &mut Vec<&'a str>,
    ) -> (Form<'a>, bool) {
        let mut out = Form::default();
        let mut i = 0;
        let depth = stack.len();
        let before = self.blocked;
        while i < toks.len() {
            let close = |j: usize| lex::matching_close(src, toks, j);
            let (f, next) = self.item(src, toks, i, &close, params, stack);
            out = out.then(f);
            i = next;
        }
        debug_assert_eq!(stack.len(), depth);
        (out, self.blocked != before)
    }

    /// The form of the item at `i` (a token, a macro use, a call with its arguments) and the
    /// index after it.
    fn item(
        &mut self,
        src: &'a str,
        toks: &[Tok],
        i: usize,
        close: &dyn Fn(usize) -> Option<usize>,
        params: &[&'a str],
        stack: &mut Vec<&'a str>,
    ) -> (Form<'a>, usize) {
        self.work += 1;
        if self.work > WORK {
            return (unbounded(), toks.len());
        }
        let t = &toks[i];
        let text = t.text(src);
        match t.kind {
            TokKind::Directive => return (Form::default(), i + 1),
            TokKind::Punct => {
                let mut f = Form::token();
                match text {
                    "(" | "[" | "{" => (f.peak, f.net) = (1, 1),
                    ")" | "]" | "}" => f.net = -1,
                    "##" | "#" if !params.is_empty() || text == "##" => {
                        // A pasted name may be any object-like macro.
                        f = f.max(self.largest_object(stack));
                        f.tail = Some(Tail::Any);
                    }
                    _ => {}
                }
                return (f, i + 1);
            }
            TokKind::Number => return (Form::token(), i + 1),
            TokKind::Ident => {}
        }
        if self.silent.contains(&text) && !params.contains(&text) {
            return (Form::default(), i + 1);
        }
        if params.contains(&text) {
            // The argument's own tail is unknown here: it may name any function-like macro.
            return (
                Form {
                    per_arg: 1,
                    tail: Some(Tail::Any),
                    ..Form::default()
                },
                i + 1,
            );
        }
        if !self.defs.contains_key(text) {
            return (Form::token(), i + 1);
        }
        let name: &'a str = text;
        if stack.contains(&name) {
            if stack.last() != Some(&name) {
                self.blocked += 1;
            }
            return (Form::token(), i + 1);
        }
        let object = self.form(name, false, stack);
        let mut out = object.unwrap_or_else(Form::token);
        let mut next = i + 1;
        // A call: the name of a function-like macro (or an expansion ending in one) and `(`.
        let callee = match (self.is_function(name), object.and_then(|o| o.tail)) {
            (true, _) => Some(Tail::Named(name)),
            (false, tail) => tail,
        };
        if let Some(callee) = callee {
            if let Some(c) = toks
                .get(i + 1)
                .filter(|t| t.is(src, "("))
                .and_then(|_| close(i + 1))
            {
                // The arguments, split at the commas between them (on the written tokens, as
                // the preprocessor splits them before it expands them).
                let mut args = vec![Form::default()];
                let (mut j, mut depth) = (i + 2, 0i32);
                while j < c {
                    let t = toks[j].text(src);
                    if toks[j].kind == TokKind::Punct && depth == 0 && t == "," {
                        args.push(Form::default());
                        j += 1;
                        continue;
                    }
                    if toks[j].kind == TokKind::Punct {
                        match t {
                            "(" => depth += 1,
                            ")" => depth -= 1,
                            _ => {}
                        }
                    }
                    let (f, n) = self.item(src, toks, j, close, params, stack);
                    let last = args.last_mut().expect("one argument at least");
                    *last = last.then(f);
                    j = n.max(j + 1);
                }
                let body = match callee {
                    Tail::Named(f) if !stack.contains(&f) => self
                        .form(f, true, stack)
                        .map(|b| (b, self.uses(f, args.len(), stack))),
                    Tail::Named(_) => None,
                    Tail::Any => Some((self.largest_function(stack), None)),
                };
                if let Some((body, uses)) = body {
                    let call = match uses {
                        Some(uses) => body.apply_each(&uses, &args),
                        None => {
                            let summed = args.iter().fold(Form::default(), |a, f| a.then(*f));
                            body.apply(summed)
                        }
                    };
                    // The object reading's tokens come first, then the call's.
                    out = if object.is_some() {
                        out.then(call)
                    } else {
                        call
                    };
                    next = c + 1;
                }
            }
        }
        (out, next)
    }

    /// How many times each parameter of the function-like macro `name` is used in its
    /// expansion, counted through the macros its body passes it to, when every `#define` of
    /// `name` takes `arity` parameters (the largest count over them); `None` otherwise.
    fn uses(&mut self, name: &'a str, arity: usize, stack: &mut Vec<&'a str>) -> Option<Vec<u64>> {
        let counts = match self.uses_memo.get(name) {
            Some(u) => u.clone(),
            None => {
                let before = self.blocked;
                let u = self.count_uses(name, stack);
                // A count made while a blocked name was met depends on the stack: not kept.
                if self.blocked == before {
                    self.uses_memo.insert(name, u.clone());
                }
                u
            }
        };
        counts.filter(|u| u.len() == arity)
    }

    /// [`Macros::uses`] for every arity: one count per parameter, the largest over the
    /// `#define`s of `name`, which must all take as many (a macro without parameters is called
    /// with one empty argument, used no times); `None` where they differ.
    fn count_uses(&mut self, name: &'a str, stack: &mut Vec<&'a str>) -> Option<Vec<u64>> {
        let defs: Vec<(Vec<&'a str>, &'a str, Vec<Tok>)> = self
            .defs
            .get(name)?
            .iter()
            .filter_map(|d| Some((d.params.clone()?, d.body, d.toks.clone())))
            .collect();
        let mut out: Option<Vec<u64>> = None;
        stack.push(name);
        for (params, body, toks) in &defs {
            let mut counts = Vec::with_capacity(params.len().max(1));
            for (k, p) in params.iter().enumerate() {
                let others = params
                    .iter()
                    .enumerate()
                    .filter(|&(q, _)| q != k)
                    .map(|(_, n)| *n)
                    .collect();
                let saved = std::mem::replace(&mut self.silent, others);
                let (form, _) = self.seq(body, toks, std::slice::from_ref(p), stack);
                self.silent = saved;
                counts.push(form.per_arg);
            }
            if params.is_empty() {
                counts.push(0);
            }
            out = match out {
                None => Some(counts),
                Some(o) if o.len() == counts.len() => {
                    Some(o.iter().zip(&counts).map(|(a, b)| (*a).max(*b)).collect())
                }
                Some(_) => {
                    stack.pop();
                    return None;
                }
            };
        }
        stack.pop();
        out
    }

    fn is_function(&self, name: &str) -> bool {
        self.defs
            .get(name)
            .is_some_and(|d| d.iter().any(|d| d.params.is_some()))
    }

    fn names(&self, call: bool) -> Vec<&'a str> {
        let mut v: Vec<&'a str> = self
            .defs
            .iter()
            .filter(|(_, d)| d.iter().any(|d| d.params.is_some() == call))
            .map(|(n, _)| *n)
            .collect();
        v.sort_unstable();
        v
    }

    fn largest_object(&mut self, stack: &mut Vec<&'a str>) -> Form<'a> {
        self.largest(false, stack)
    }

    fn largest_function(&mut self, stack: &mut Vec<&'a str>) -> Form<'a> {
        self.largest(true, stack)
    }

    fn largest(&mut self, call: bool, stack: &mut Vec<&'a str>) -> Form<'a> {
        let mut out = Form::token();
        for n in self.names(call) {
            if stack.contains(&n) {
                continue;
            }
            if let Some(f) = self.form(n, call, stack) {
                out = out.max(f);
            }
        }
        out
    }
}

fn unbounded<'a>() -> Form<'a> {
    Form {
        tokens: u64::MAX,
        per_arg: u64::MAX,
        peak: i64::MAX,
        net: 0,
        tail: None,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn of(src: &str) -> Expansion {
        bound(src, &lex::tokenize(src))
    }

    #[test]
    fn a_text_without_macros_counts_its_tokens() {
        let e = of("float f(vec3 p) { return (p.x + 1.0); }");
        assert_eq!(e.tokens, 17);
        assert_eq!(e.max_statement, 9);
        assert_eq!(e.max_nesting, 2);
        assert_eq!(e.largest, None);
    }

    #[test]
    fn object_macros_count_their_expansion() {
        let e = of("#define PI 3.14159\n#define TAU (2.0*PI)\nfloat x = TAU + PI;");
        // float x = ( 2.0 * 3.14159 ) + 3.14159 ;
        assert_eq!(e.tokens, 11);
        assert_eq!(e.max_nesting, 1);
        let u = e.largest.unwrap();
        assert_eq!((u.name.as_str(), u.tokens), ("TAU", 5));
    }

    #[test]
    fn doubling_macros_grow_exponentially_and_saturate() {
        let mut src = String::new();
        for i in 0..70 {
            src.push_str(&format!("#define M{i} M{n} M{n}\n", n = i + 1));
        }
        src.push_str("#define M70 x\nfloat y = M0;\n");
        let e = of(&src);
        assert_eq!(e.largest.unwrap().name, "M0");
        assert_eq!(e.tokens, u64::MAX);
        let mut small = String::new();
        for i in 0..10 {
            small.push_str(&format!("#define M{i} M{n} M{n}\n", n = i + 1));
        }
        small.push_str("#define M10 x\nfloat y = M0;\n");
        assert_eq!(of(&small).max_statement, 1024 + 4);
    }

    #[test]
    fn function_macros_multiply_their_arguments() {
        // D(x) doubles; D(D(D(1))) is 8 ones.
        let e = of("#define D(x) x x\nfloat y = D(D(D(1)));");
        assert_eq!(e.tokens, 4 + 8);
        // rot's argument (3 tokens) appears four times among 19 tokens of its own.
        let e = of("#define rot(a) mat2(cos(a),sin(a),-sin(a),cos(a))\nmat2 m = rot(t+1.0);");
        assert_eq!(e.largest.unwrap().tokens, 19 + 4 * 3);
    }

    #[test]
    fn each_argument_counts_at_the_uses_of_its_own_parameter() {
        // `S(r, inner)` uses `r` four times and `inner` once: nesting S eight deep adds up,
        // where counting every argument at every use multiplied by five per level.
        let mut src = String::from("#define S(r, inner) { r r r r inner }\nvoid f() { ");
        for _ in 0..8 {
            src.push_str("S(q, ");
        }
        src.push_str("end");
        src.push_str(&")".repeat(8));
        src.push_str(" }");
        let e = of(&src);
        // Each level: the braces, four `q` and what is inside.
        assert_eq!(e.largest.unwrap().tokens, 8 * 6 + 1);
        // A parameter passed on to a doubling macro is counted through it: `1 + 2 1 + 2 3`,
        // and one more for `D(a)` before its argument, which counts as a token at least (see
        // the module's notes).
        let e = of("#define D(x) x x\n#define P(a, b) D(a) b\nfloat y = P(1 + 2, 3);");
        assert_eq!(e.largest.unwrap().tokens, 2 * 3 + 1 + 1);
    }

    #[test]
    fn a_macro_is_not_expanded_inside_itself() {
        let e = of("#define x x + x\n#define a b\n#define b a\nfloat y = x; float z = a;");
        assert!(e.tokens < 20, "{e:?}");
        // A cycle of doubling macros stays small: each is blocked inside the others.
        let e = of("#define A B B\n#define B A A\nfloat y = A;");
        assert_eq!(e.largest.unwrap().tokens, 4);
    }

    #[test]
    fn rescanning_into_a_call_is_counted() {
        let e = of("#define D(x) x x\n#define G D\nfloat y = G(G(G(G(1))));");
        assert!(e.tokens >= 16, "{e:?}");
    }

    #[test]
    fn brackets_opened_by_macros_count_as_nesting() {
        let src = format!(
            "#define O (\n#define C )\nfloat y = {}1.0{};",
            "O ".repeat(500),
            " C".repeat(500)
        );
        assert_eq!(of(&src).max_nesting, 500);
    }
}
