//! The `int_literal` repair: an int literal without `u` from 2^31 to 2^32 - 1 (`0xCAFEF00D`,
//! `3000000001`, common in integer hashes) is respelled as the negative int of the same bit
//! pattern (`(-889262067)`).
//!
//! GLSL ES 3.00 (section 4.1.3) reads such a literal as its 32-bit two's-complement pattern, and
//! WebGL2 accepts it; glsl-lang's lexer rejects every int literal above `i32::MAX` ("invalid int
//! literal"). The respelling has the value GLSL gives the literal, in parentheses so that a
//! unary operator or a `.` after it binds as before, and maps onto the user's literal as a whole.

use super::lex::{self, TokKind};
use super::token_edit::TokenEdit;

/// The repair's edits.
pub fn edits(src: &str) -> Vec<TokenEdit> {
    // Every such literal has at least ten digits (or eight hex digits).
    if !src
        .as_bytes()
        .windows(8)
        .any(|w| w.iter().all(u8::is_ascii_hexdigit))
    {
        return Vec::new();
    }
    let mut out = Vec::new();
    let toks = lex::tokenize(src);
    // Numbers in code, and in macro bodies (`#define W0 0x3504f333`, expanded into code).
    let mut numbers: Vec<std::ops::Range<usize>> = Vec::new();
    for t in &toks {
        match t.kind {
            TokKind::Number => numbers.push(t.range()),
            TokKind::Directive => {
                let d = lex::directive(src, t);
                if d.keyword == "define" {
                    numbers.extend(
                        lex::tokenize(d.rest)
                            .iter()
                            .filter(|n| n.kind == TokKind::Number)
                            .map(|n| d.rest_start + n.start..d.rest_start + n.end),
                    );
                }
            }
            _ => {}
        }
    }
    numbers.sort_by_key(|r| r.start);
    for range in numbers {
        if let Some(v) = wrapped(&src[range.clone()]) {
            // `-2147483648` would be the negation of a literal out of range again.
            let text = if v == i32::MIN {
                "(-2147483647-1)".to_string()
            } else {
                format!("({v})")
            };
            out.push(TokenEdit {
                range,
                text,
                fresh_name: false,
            });
        }
    }
    out
}

/// The value GLSL gives an int literal (no `u`) that glsl-lang cannot read: one above
/// `i32::MAX` that fits in 32 bits.
fn wrapped(text: &str) -> Option<i32> {
    let (digits, radix) = match text.strip_prefix("0x").or_else(|| text.strip_prefix("0X")) {
        Some(hex) => (hex, 16),
        None if text.len() > 1 && text.starts_with('0') => (&text[1..], 8),
        None => (text, 10),
    };
    if digits.is_empty() || !digits.chars().all(|c| c.is_digit(radix)) {
        // A float, a suffix (`u`), or not a number GLSL knows.
        return None;
    }
    let v = u64::from_str_radix(digits, radix).ok()?;
    (v > i32::MAX as u64 && v <= u32::MAX as u64).then_some(v as u32 as i32)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn literals_above_i32_max_keep_their_bit_pattern() {
        assert_eq!(wrapped("0xCAFEF00D"), Some(0xCAFEF00Du32 as i32));
        assert_eq!(wrapped("3000000001"), Some(3000000001u32 as i32));
        assert_eq!(wrapped("0x80000000"), Some(i32::MIN));
        assert_eq!(wrapped("037777777777"), Some(-1));
        // Readable as they are, or not an int: left alone.
        for t in [
            "0x7FFFFFFF",
            "2147483647",
            "0xCAFEF00Du",
            "3000000001.0",
            "1e10",
            "0x100000000",
        ] {
            assert_eq!(wrapped(t), None, "{t}");
        }
        let e = edits("#define W0 0x8df6f819\nint h = W0;");
        assert_eq!(e.len(), 1);
        assert_eq!(e[0].text, format!("({})", 0x8df6f819u32 as i32));
        let src = "int h = x * 0x80000000 + 0xCAFEF00D; float f = 3000000001.5;";
        let e = edits(src);
        assert_eq!(e.len(), 2);
        assert_eq!(e[0].text, "(-2147483647-1)");
        assert_eq!(&src[e[1].range.clone()], "0xCAFEF00D");
        assert_eq!(e[1].text, "(-889262067)");
    }
}
