//! The anti-inlining `ZERO` idiom: `min(iFrame, 0)` is 0 on every frame, but the compiler
//! cannot know it, so a loop started there keeps one copy of its body instead of being
//! unrolled. The one place that decides what is such a zero: the analysis's interpreter folds
//! `min` through [`min_folds`], and the loop starts and macro bodies that check, fix and the
//! harness read as text are evaluated by [`evaluate`] on their tokens, with the same rule.

use super::shadertoy::Uniform;

/// The body the tool defines `ZERO` with, in every shader it writes (fixes, generated
/// estimator forms, measure's probes).
pub const BODY: &str = "(min(iFrame,0))";

/// One operand of `min`, as far as the idiom cares.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Operand {
    /// A value the compiler cannot see that is never negative (a positive multiple of
    /// `iFrame`, `iTime`: [`Uniform::is_non_negative`]).
    NonNegativeInput,
    /// A constant.
    Constant(f64),
    Other,
}

/// `min(a, b)` (either order) where one is never negative at run time and the other a
/// constant at most 0: the value is that constant on every frame. `None` when the rule does
/// not apply.
pub fn min_folds(a: Operand, b: Operand) -> Option<f64> {
    match (a, b) {
        (Operand::NonNegativeInput, Operand::Constant(c))
        | (Operand::Constant(c), Operand::NonNegativeInput)
            if c <= 0.0 =>
        {
            Some(c)
        }
        _ => None,
    }
}

/// Whether a name read in a pass is a Shadertoy input that is never negative.
pub fn is_non_negative_input(name: &str) -> bool {
    Uniform::from_name(name).is_some_and(|u| u.is_non_negative())
}

/// What an integer expression is, read from its tokens.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Value {
    /// Its value on every frame, when that is known.
    pub value: Option<f64>,
    /// The compiler sees the value too (a literal, arithmetic on literals).
    pub constant: bool,
}

impl Value {
    /// 0 on every frame, and the compiler cannot tell: the idiom itself.
    pub fn is_runtime_zero(self) -> bool {
        self.value == Some(0.0) && !self.constant
    }

    /// A constant the compiler sees (`0`, `int(0)`, `0u`): a loop started there is unrolled.
    pub fn is_constant(self) -> bool {
        self.constant && self.value.is_some()
    }
}

/// Evaluates the expression spelled by `tokens` (the texts of a macro body's or a loop
/// start's tokens, comments dropped): literals, a never-negative input, `min`, the casts
/// `int`, `uint` and `float`, parentheses, unary `-` and `+` or `-` between terms. Anything
/// else, or text that is no whole expression, is unknown.
pub fn evaluate(tokens: &[&str]) -> Value {
    let mut p = Parser {
        toks: tokens,
        at: 0,
    };
    match p.sum() {
        Some(v) if p.at == tokens.len() => v.value(),
        _ => UNKNOWN,
    }
}

/// [`evaluate`] for an integer expression such as a loop counter's start: `None` where a
/// number is no integer literal (`1.0`) or a value is made a float (`float(0)`), so a float
/// loop's start is never taken for the integer constant a loop can start at instead.
pub fn evaluate_integer(tokens: &[&str]) -> Option<Value> {
    let float_literal = |t: &&str| {
        t.starts_with(|c: char| c.is_ascii_digit() || c == '.')
            && !t.starts_with("0x")
            && !t.starts_with("0X")
            && t.contains(['.', 'e', 'E', 'f', 'F'])
    };
    if tokens.iter().any(float_literal) || tokens.contains(&"float") {
        return None;
    }
    Some(evaluate(tokens))
}

const UNKNOWN: Value = Value {
    value: None,
    constant: false,
};

/// A value while parsing: [`Value`], or a never-negative input `min` may fold.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Term {
    Known(Value),
    NonNegative,
}

impl Term {
    fn value(self) -> Value {
        match self {
            Term::Known(v) => v,
            Term::NonNegative => UNKNOWN,
        }
    }

    fn operand(self) -> Operand {
        match self {
            Term::NonNegative => Operand::NonNegativeInput,
            Term::Known(Value {
                value: Some(c),
                constant: true,
            }) => Operand::Constant(c),
            Term::Known(_) => Operand::Other,
        }
    }
}

struct Parser<'t, 's> {
    toks: &'t [&'s str],
    at: usize,
}

impl<'s> Parser<'_, 's> {
    fn peek(&self) -> Option<&'s str> {
        self.toks.get(self.at).copied()
    }

    fn eat(&mut self, t: &str) -> bool {
        let hit = self.peek() == Some(t);
        self.at += usize::from(hit);
        hit
    }

    fn sum(&mut self) -> Option<Term> {
        let mut acc = self.unary()?;
        loop {
            let sign = if self.eat("+") {
                1.0
            } else if self.eat("-") {
                -1.0
            } else {
                return Some(acc);
            };
            let (a, b) = (acc.value(), self.unary()?.value());
            acc = Term::Known(Value {
                value: a.value.zip(b.value).map(|(x, y)| x + sign * y),
                constant: a.constant && b.constant,
            });
        }
    }

    fn unary(&mut self) -> Option<Term> {
        if self.eat("-") {
            let v = self.unary()?.value();
            return Some(Term::Known(Value {
                value: v.value.map(|x| -x),
                ..v
            }));
        }
        if self.eat("+") {
            return self.unary();
        }
        self.primary()
    }

    fn primary(&mut self) -> Option<Term> {
        let tok = self.peek()?;
        self.at += 1;
        if tok == "(" {
            let v = self.sum()?;
            return self.eat(")").then_some(v);
        }
        if let Some(n) = number(tok) {
            return Some(Term::Known(Value {
                value: Some(n),
                constant: true,
            }));
        }
        if !tok.starts_with(|c: char| c.is_ascii_alphabetic() || c == '_') {
            return None;
        }
        if !self.eat("(") {
            return Some(if is_non_negative_input(tok) {
                Term::NonNegative
            } else {
                Term::Known(UNKNOWN)
            });
        }
        let mut args = vec![self.sum()?];
        while self.eat(",") {
            args.push(self.sum()?);
        }
        if !self.eat(")") {
            return None;
        }
        Some(match (tok, args.as_slice()) {
            // A cast keeps what is known: `int(iTime)` is never negative either.
            ("int" | "uint" | "float", [v]) => match v {
                Term::Known(Value {
                    value: Some(x),
                    constant,
                }) if tok != "float" => Term::Known(Value {
                    value: Some(x.trunc()),
                    constant: *constant,
                }),
                other => *other,
            },
            ("min", [a, b]) => match min_folds(a.operand(), b.operand()) {
                Some(c) => Term::Known(Value {
                    value: Some(c),
                    constant: false,
                }),
                None => match (a.value(), b.value()) {
                    (
                        Value {
                            value: Some(x),
                            constant: true,
                        },
                        Value {
                            value: Some(y),
                            constant: true,
                        },
                    ) => Term::Known(Value {
                        value: Some(x.min(y)),
                        constant: true,
                    }),
                    _ => Term::Known(UNKNOWN),
                },
            },
            _ => Term::Known(UNKNOWN),
        })
    }
}

/// A number literal (`0`, `4u`, `0x1F`, `0.0`, `1e-3f`).
fn number(tok: &str) -> Option<f64> {
    if !tok.starts_with(|c: char| c.is_ascii_digit() || c == '.') {
        return None;
    }
    let int = tok.trim_end_matches(['u', 'U']);
    if let Some(hex) = int.strip_prefix("0x").or_else(|| int.strip_prefix("0X")) {
        return i64::from_str_radix(hex, 16).ok().map(|v| v as f64);
    }
    if let Ok(v) = int.parse::<u64>() {
        return Some(v as f64);
    }
    let float = tok
        .trim_end_matches(['f', 'F'])
        .trim_end_matches("lf")
        .trim_end_matches("LF");
    float.parse::<f64>().ok()
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Tokens split at punctuation (enough for these expressions).
    fn eval(text: &str) -> Value {
        let spaced: String = text
            .chars()
            .flat_map(|c| {
                if "(),+-*".contains(c) {
                    vec![' ', c, ' ']
                } else {
                    vec![c]
                }
            })
            .collect();
        let texts: Vec<&str> = spaced.split_whitespace().collect();
        evaluate(&texts)
    }

    #[test]
    fn the_idiom_in_every_spelling() {
        for zero in [
            BODY,
            "min(iFrame,0)",
            "min(0, iFrame)",
            "( min( iFrame , 0 ) )",
            "min(int(iTime), 0)",
            "int(min(iTime, 0.0))",
            "min(iFrame, 0) + 0",
        ] {
            assert!(eval(zero).is_runtime_zero(), "{zero}");
        }
        for not in [
            "0",
            "min(iFrame, 1)",
            "min(iFrame, -1)",
            "min(iMouse.x, 0)",
            "min(iFrame, 0) * 2",
            "max(iFrame, 0)",
            "min(iFrame, 0",
            "iFrame",
        ] {
            assert!(!eval(not).is_runtime_zero(), "{not}");
        }
        assert_eq!(eval("min(iFrame, -1)").value, Some(-1.0));
    }

    #[test]
    fn constants_are_what_the_compiler_sees() {
        for c in [
            "0",
            "(0)",
            "int(0)",
            "0u",
            "uint(0)",
            "1",
            "min(0, 1)",
            "0x0",
        ] {
            assert!(eval(c).is_constant(), "{c}");
        }
        for not in [BODY, "iFrame", "N", "0.5 * x"] {
            assert!(!eval(not).is_constant(), "{not}");
        }
    }

    #[test]
    fn integer_constants_are_integers() {
        let int = |text: &str| {
            let spaced = text.replace('(', " ( ").replace(')', " ) ");
            let toks: Vec<&str> = spaced.split_whitespace().collect();
            evaluate_integer(&toks).is_some_and(|v| v.is_constant())
        };
        assert!(int("0") && int("4u") && int("int ( 0 )") && int("0x1F"));
        assert!(!int("1.0") && !int("0.") && !int("1e3") && !int("float ( 0 )"));
    }

    #[test]
    fn min_folds_either_order() {
        use Operand::*;
        assert_eq!(min_folds(NonNegativeInput, Constant(0.0)), Some(0.0));
        assert_eq!(min_folds(Constant(-2.0), NonNegativeInput), Some(-2.0));
        assert_eq!(min_folds(NonNegativeInput, Constant(1.0)), None);
        assert_eq!(min_folds(Other, Constant(0.0)), None);
    }
}
