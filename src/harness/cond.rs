//! Which tokens the preprocessor keeps: `#if 0` blocks, `#ifdef HW_PERFORMANCE` and the like.
//!
//! Only used to decide which inputs a scene reads, so it errs on the side of "active": a
//! condition it cannot evaluate (a function-like macro in `#if`, an odd expression) keeps every
//! branch, which at worst declares a uniform the scene never reads.

use std::collections::HashMap;

use super::lex::{self, Tok, TokKind};

/// Macros the harness itself defines before the user's code.
pub const PREDEFINED: &[(&str, i64)] = crate::glsl::shadertoy::PREDEFINED_MACROS;

#[derive(Debug, Clone, Copy)]
struct Frame {
    /// Whether the enclosing region is active.
    parent: bool,
    /// Whether some branch of this `#if` chain was taken for sure.
    taken: bool,
    /// Whether the chain's condition could not be evaluated (all branches then stay active).
    unknown: bool,
    /// Whether the current branch is active.
    active: bool,
}

/// One flag per token: `true` when the preprocessor may keep it. Directive tokens carry the
/// activity of the region they sit in.
pub fn active_mask(src: &str, toks: &[Tok], predefined: &[(&str, i64)]) -> Vec<bool> {
    let mut macros: HashMap<String, Option<String>> = predefined
        .iter()
        .map(|(n, v)| (n.to_string(), Some(v.to_string())))
        .collect();
    let mut stack: Vec<Frame> = Vec::new();
    let mut active = true;
    let mut mask = Vec::with_capacity(toks.len());
    for tok in toks {
        if tok.kind != TokKind::Directive {
            mask.push(active);
            continue;
        }
        let d = lex::directive(src, tok);
        match d.keyword {
            "if" | "ifdef" | "ifndef" => {
                mask.push(active);
                let value = if !active {
                    Some(false)
                } else if d.keyword == "if" {
                    eval(d.rest, &macros).map(|v| v != 0)
                } else {
                    let name = d.rest.trim();
                    let defined = macros.contains_key(name);
                    Some(defined == (d.keyword == "ifdef"))
                };
                let frame = Frame {
                    parent: active,
                    taken: value == Some(true),
                    unknown: value.is_none(),
                    active: active && value != Some(false),
                };
                active = frame.active;
                stack.push(frame);
            }
            "elif" | "else" => {
                let Some(frame) = stack.last_mut() else {
                    mask.push(active);
                    continue;
                };
                let value = if d.keyword == "else" {
                    Some(true)
                } else {
                    eval(d.rest, &macros).map(|v| v != 0)
                };
                frame.active = if !frame.parent {
                    false
                } else if frame.unknown {
                    true
                } else if frame.taken {
                    false
                } else {
                    value != Some(false)
                };
                frame.unknown |= value.is_none();
                frame.taken |= value == Some(true);
                active = frame.active;
                mask.push(frame.parent);
            }
            "endif" => {
                if let Some(frame) = stack.pop() {
                    active = frame.parent;
                }
                mask.push(active);
            }
            "define" if active => {
                mask.push(active);
                if let Some(def) = lex::parse_define(src, tok) {
                    let body = def
                        .params
                        .is_none()
                        .then(|| src[def.body].trim().to_string());
                    macros.insert(def.name.to_string(), body);
                }
            }
            "undef" if active => {
                mask.push(active);
                macros.remove(d.rest.trim());
            }
            _ => mask.push(active),
        }
    }
    mask
}

/// Evaluates a `#if` expression; `None` when it uses something this evaluator does not model.
fn eval(expr: &str, macros: &HashMap<String, Option<String>>) -> Option<i64> {
    let toks = lex::tokenize(expr);
    let mut p = Parser {
        src: expr,
        toks: &toks,
        pos: 0,
        macros,
        depth: 0,
    };
    let v = p.ternary()?;
    (p.pos == toks.len()).then_some(v)
}

struct Parser<'a> {
    src: &'a str,
    toks: &'a [Tok],
    pos: usize,
    macros: &'a HashMap<String, Option<String>>,
    /// Macro expansion depth, bounded against self-referencing definitions.
    depth: usize,
}

impl Parser<'_> {
    fn peek(&self) -> Option<&str> {
        self.toks.get(self.pos).map(|t| t.text(self.src))
    }

    fn eat(&mut self, s: &str) -> bool {
        if self.peek() == Some(s) {
            self.pos += 1;
            true
        } else {
            false
        }
    }

    fn ternary(&mut self) -> Option<i64> {
        let c = self.binary(0)?;
        if self.eat("?") {
            let a = self.ternary()?;
            if !self.eat(":") {
                return None;
            }
            let b = self.ternary()?;
            return Some(if c != 0 { a } else { b });
        }
        Some(c)
    }

    fn binary(&mut self, min_prec: u8) -> Option<i64> {
        let mut lhs = self.unary()?;
        while let Some((op, prec)) = self.peek().and_then(|op| Some((op, precedence(op)?))) {
            if prec < min_prec {
                break;
            }
            let op = op.to_string();
            self.pos += 1;
            let rhs = self.binary(prec + 1)?;
            lhs = apply(&op, lhs, rhs)?;
        }
        Some(lhs)
    }

    fn unary(&mut self) -> Option<i64> {
        let tok = *self.toks.get(self.pos)?;
        let text = tok.text(self.src);
        self.pos += 1;
        match text {
            "!" => Some((self.unary()? == 0) as i64),
            "-" => Some(self.unary()?.wrapping_neg()),
            "+" => self.unary(),
            "~" => Some(!self.unary()?),
            "(" => {
                let v = self.ternary()?;
                self.eat(")").then_some(v)
            }
            "defined" => {
                let paren = self.eat("(");
                let name = self.peek()?.to_string();
                self.pos += 1;
                if paren && !self.eat(")") {
                    return None;
                }
                Some(self.macros.contains_key(&name) as i64)
            }
            _ if tok.kind == TokKind::Number => parse_int(text),
            _ if tok.kind == TokKind::Ident => match self.macros.get(text) {
                // The preprocessor reads an unknown name in `#if` as 0.
                None => Some(0),
                Some(None) => None,
                Some(Some(body)) => {
                    if self.depth > 16 {
                        return None;
                    }
                    let toks = lex::tokenize(body);
                    let mut inner = Parser {
                        src: body,
                        toks: &toks,
                        pos: 0,
                        macros: self.macros,
                        depth: self.depth + 1,
                    };
                    let v = inner.ternary()?;
                    (inner.pos == toks.len()).then_some(v)
                }
            },
            _ => None,
        }
    }
}

fn precedence(op: &str) -> Option<u8> {
    Some(match op {
        "||" => 1,
        "&&" => 2,
        "|" => 3,
        "^" => 4,
        "&" => 5,
        "==" | "!=" => 6,
        "<" | ">" | "<=" | ">=" => 7,
        "<<" | ">>" => 8,
        "+" | "-" => 9,
        "*" | "/" | "%" => 10,
        _ => return None,
    })
}

fn apply(op: &str, a: i64, b: i64) -> Option<i64> {
    Some(match op {
        "||" => (a != 0 || b != 0) as i64,
        "&&" => (a != 0 && b != 0) as i64,
        "|" => a | b,
        "^" => a ^ b,
        "&" => a & b,
        "==" => (a == b) as i64,
        "!=" => (a != b) as i64,
        "<" => (a < b) as i64,
        ">" => (a > b) as i64,
        "<=" => (a <= b) as i64,
        ">=" => (a >= b) as i64,
        "<<" => a.checked_shl(u32::try_from(b).ok()?)?,
        ">>" => a.checked_shr(u32::try_from(b).ok()?)?,
        "+" => a.wrapping_add(b),
        "-" => a.wrapping_sub(b),
        "*" => a.wrapping_mul(b),
        "/" => a.checked_div(b)?,
        "%" => a.checked_rem(b)?,
        _ => return None,
    })
}

fn parse_int(text: &str) -> Option<i64> {
    let t = text.trim_end_matches(['u', 'U']);
    if let Some(hex) = t.strip_prefix("0x").or_else(|| t.strip_prefix("0X")) {
        return i64::from_str_radix(hex, 16).ok();
    }
    if t.len() > 1 && t.starts_with('0') {
        return i64::from_str_radix(&t[1..], 8).ok();
    }
    t.parse().ok()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn active_idents(src: &str) -> Vec<&str> {
        let toks = lex::tokenize(src);
        let mask = active_mask(src, &toks, PREDEFINED);
        toks.iter()
            .zip(mask)
            .filter(|(t, m)| *m && t.kind == TokKind::Ident)
            .map(|(t, _)| t.text(src))
            .collect()
    }

    #[test]
    fn if_zero_and_else() {
        let src = "#if 0\na\n#else\nb\n#endif\nc";
        assert_eq!(active_idents(src), vec!["b", "c"]);
    }

    #[test]
    fn ifdef_and_defined_with_macros() {
        let src = "#define AA 2\n#if AA > 1 && defined(HW_PERFORMANCE)\na\n#elif 1\nb\n#endif\n#ifndef HW_PERFORMANCE\nc\n#endif\n#ifdef NOPE\nd\n#endif";
        assert_eq!(active_idents(src), vec!["a"]);
    }

    #[test]
    fn unknown_conditions_keep_all_branches() {
        let src = "#define F(x) x\n#if F(1)\na\n#else\nb\n#endif";
        assert_eq!(active_idents(src), vec!["a", "b"]);
    }

    #[test]
    fn nested_inactive_stays_inactive() {
        let src = "#if 0\n#if 1\na\n#else\nb\n#endif\n#endif\nc";
        assert_eq!(active_idents(src), vec!["c"]);
    }
}
