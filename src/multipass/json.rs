//! A JSON reader that keeps where every value sits in the text, so `fix` can rewrite one
//! string in a Shadertoy export and leave every other byte as it was.
//!
//! serde_json keeps no spans, and re-serialising a document would reorder nothing but still
//! reformat it (indentation, spacing, the escapes the exporter chose). This reader is strict
//! JSON (RFC 8259) with a nesting bound, and errors carry the byte where they were found.

use std::ops::Range;

/// Deeper documents are refused: a Shadertoy export is four levels deep, and the bound keeps
/// a hostile `[[[[...` from overflowing the stack.
const MAX_DEPTH: usize = 64;

/// A value and the bytes it spans.
#[derive(Debug, Clone, PartialEq)]
pub struct Value {
    pub span: Range<usize>,
    pub kind: Kind,
}

#[derive(Debug, Clone, PartialEq)]
pub enum Kind {
    Null,
    Bool(bool),
    /// The number as written.
    Number(String),
    /// The decoded string; `span` covers the quotes.
    String(String),
    Array(Vec<Value>),
    /// Members in the order written.
    Object(Vec<(String, Value)>),
}

impl Value {
    /// The member `key` of an object (the first, when it repeats).
    pub fn get(&self, key: &str) -> Option<&Value> {
        match &self.kind {
            Kind::Object(members) => members.iter().find(|(k, _)| k == key).map(|(_, v)| v),
            _ => None,
        }
    }

    pub fn as_str(&self) -> Option<&str> {
        match &self.kind {
            Kind::String(s) => Some(s),
            _ => None,
        }
    }

    pub fn as_array(&self) -> Option<&[Value]> {
        match &self.kind {
            Kind::Array(items) => Some(items),
            _ => None,
        }
    }

    /// A string as it is, a number as written (Shadertoy's ids and channels come as either).
    pub fn as_scalar(&self) -> Option<&str> {
        match &self.kind {
            Kind::String(s) | Kind::Number(s) => Some(s),
            _ => None,
        }
    }
}

/// Malformed JSON: what was expected and the byte offset where it was not found.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Error {
    pub offset: usize,
    pub message: String,
}

/// Parses a whole document (a UTF-8 byte-order mark before it is allowed).
pub fn parse(text: &str) -> Result<Value, Error> {
    let start = if text.starts_with('\u{feff}') { 3 } else { 0 };
    let mut p = Parser {
        text: text.as_bytes(),
        src: text,
        pos: start,
    };
    p.skip_ws();
    let v = p.value(0)?;
    p.skip_ws();
    if p.pos < p.text.len() {
        return Err(p.error("unexpected text after the JSON value"));
    }
    Ok(v)
}

struct Parser<'a> {
    text: &'a [u8],
    src: &'a str,
    pos: usize,
}

impl Parser<'_> {
    fn error(&self, message: &str) -> Error {
        Error {
            offset: self.pos,
            message: message.into(),
        }
    }

    fn skip_ws(&mut self) {
        while self
            .text
            .get(self.pos)
            .is_some_and(|b| matches!(b, b' ' | b'\t' | b'\n' | b'\r'))
        {
            self.pos += 1;
        }
    }

    fn value(&mut self, depth: usize) -> Result<Value, Error> {
        if depth > MAX_DEPTH {
            return Err(self.error("JSON nested too deeply"));
        }
        let start = self.pos;
        let kind = match self.text.get(self.pos) {
            None => return Err(self.error("unexpected end of JSON, expected a value")),
            Some(b'{') => self.object(depth)?,
            Some(b'[') => self.array(depth)?,
            Some(b'"') => Kind::String(self.string()?),
            Some(b't') => self.word("true", Kind::Bool(true))?,
            Some(b'f') => self.word("false", Kind::Bool(false))?,
            Some(b'n') => self.word("null", Kind::Null)?,
            Some(b'-' | b'0'..=b'9') => self.number()?,
            Some(_) => return Err(self.error("expected a JSON value")),
        };
        Ok(Value {
            span: start..self.pos,
            kind,
        })
    }

    fn word(&mut self, word: &str, kind: Kind) -> Result<Kind, Error> {
        if self.text[self.pos..].starts_with(word.as_bytes()) {
            self.pos += word.len();
            Ok(kind)
        } else {
            Err(self.error("expected a JSON value"))
        }
    }

    fn number(&mut self) -> Result<Kind, Error> {
        let start = self.pos;
        let digits = |p: &mut Self| {
            let s = p.pos;
            while p.text.get(p.pos).is_some_and(u8::is_ascii_digit) {
                p.pos += 1;
            }
            p.pos > s
        };
        if self.text[self.pos] == b'-' {
            self.pos += 1;
        }
        if self.text.get(self.pos) == Some(&b'0') {
            self.pos += 1;
        } else if !digits(self) {
            return Err(self.error("expected a digit"));
        }
        if self.text.get(self.pos) == Some(&b'.') {
            self.pos += 1;
            if !digits(self) {
                return Err(self.error("expected a digit after `.`"));
            }
        }
        if matches!(self.text.get(self.pos), Some(b'e' | b'E')) {
            self.pos += 1;
            if matches!(self.text.get(self.pos), Some(b'+' | b'-')) {
                self.pos += 1;
            }
            if !digits(self) {
                return Err(self.error("expected a digit in the exponent"));
            }
        }
        Ok(Kind::Number(self.src[start..self.pos].to_string()))
    }

    fn array(&mut self, depth: usize) -> Result<Kind, Error> {
        self.pos += 1;
        let mut items = Vec::new();
        self.skip_ws();
        if self.text.get(self.pos) == Some(&b']') {
            self.pos += 1;
            return Ok(Kind::Array(items));
        }
        loop {
            self.skip_ws();
            items.push(self.value(depth + 1)?);
            self.skip_ws();
            match self.text.get(self.pos) {
                Some(b',') => self.pos += 1,
                Some(b']') => {
                    self.pos += 1;
                    return Ok(Kind::Array(items));
                }
                _ => return Err(self.error("expected `,` or `]`")),
            }
        }
    }

    fn object(&mut self, depth: usize) -> Result<Kind, Error> {
        self.pos += 1;
        let mut members = Vec::new();
        self.skip_ws();
        if self.text.get(self.pos) == Some(&b'}') {
            self.pos += 1;
            return Ok(Kind::Object(members));
        }
        loop {
            self.skip_ws();
            if self.text.get(self.pos) != Some(&b'"') {
                return Err(self.error("expected a string key"));
            }
            let key = self.string()?;
            self.skip_ws();
            if self.text.get(self.pos) != Some(&b':') {
                return Err(self.error("expected `:`"));
            }
            self.pos += 1;
            self.skip_ws();
            members.push((key, self.value(depth + 1)?));
            self.skip_ws();
            match self.text.get(self.pos) {
                Some(b',') => self.pos += 1,
                Some(b'}') => {
                    self.pos += 1;
                    return Ok(Kind::Object(members));
                }
                _ => return Err(self.error("expected `,` or `}`")),
            }
        }
    }

    /// A string starting at its opening quote; leaves `pos` after the closing one.
    fn string(&mut self) -> Result<String, Error> {
        let (s, end) = decode(self.src, self.pos, None).map_err(|offset| {
            let mut e = self.error("");
            e.offset = offset.0;
            e.message = offset.1.into();
            e
        })?;
        self.pos = end;
        Ok(s)
    }
}

/// Decodes the JSON string whose opening quote is at `start`: the text and the offset after
/// its closing quote. With `map`, pushes for each byte of the decoded text the offset of the
/// escape or character it came from (and one more entry, the closing quote's offset), so a
/// change to the decoded text can be put back at the right bytes.
fn decode(
    src: &str,
    start: usize,
    mut map: Option<&mut Vec<usize>>,
) -> Result<(String, usize), (usize, &'static str)> {
    let bytes = src.as_bytes();
    let mut out = String::new();
    let mut i = start + 1;
    let mut push = |out: &mut String, c: char, from: usize| {
        if let Some(m) = map.as_deref_mut() {
            m.extend(std::iter::repeat_n(from, c.len_utf8()));
        }
        out.push(c);
    };
    loop {
        let Some(&b) = bytes.get(i) else {
            return Err((i, "unterminated string"));
        };
        match b {
            b'"' => {
                if let Some(m) = map.as_deref_mut() {
                    m.push(i);
                }
                return Ok((out, i + 1));
            }
            b'\\' => {
                let from = i;
                let c = match bytes.get(i + 1) {
                    Some(b'"') => '"',
                    Some(b'\\') => '\\',
                    Some(b'/') => '/',
                    Some(b'b') => '\u{8}',
                    Some(b'f') => '\u{c}',
                    Some(b'n') => '\n',
                    Some(b'r') => '\r',
                    Some(b't') => '\t',
                    Some(b'u') => {
                        let hi = hex4(bytes, i + 2).ok_or((i, "bad \\u escape"))?;
                        i += 6;
                        let c = if (0xD800..0xDC00).contains(&hi) {
                            let lo = (bytes.get(i) == Some(&b'\\')
                                && bytes.get(i + 1) == Some(&b'u'))
                            .then(|| hex4(bytes, i + 2))
                            .flatten()
                            .filter(|lo| (0xDC00..0xE000).contains(lo))
                            .ok_or((from, "unpaired surrogate in \\u escape"))?;
                            i += 6;
                            char::from_u32(0x10000 + ((hi - 0xD800) << 10) + (lo - 0xDC00))
                        } else {
                            char::from_u32(hi)
                        };
                        push(
                            &mut out,
                            c.ok_or((from, "unpaired surrogate in \\u escape"))?,
                            from,
                        );
                        continue;
                    }
                    _ => return Err((i, "bad escape in string")),
                };
                push(&mut out, c, from);
                i += 2;
            }
            0..=0x1f => return Err((i, "control character in string (it must be escaped)")),
            _ => {
                // `src` is a str: the character starting here is whole.
                let c = src[i..].chars().next().expect("in bounds");
                push(&mut out, c, i);
                i += c.len_utf8();
            }
        }
    }
}

fn hex4(bytes: &[u8], at: usize) -> Option<u32> {
    let s = std::str::from_utf8(bytes.get(at..at + 4)?).ok()?;
    u32::from_str_radix(s, 16)
        .ok()
        .filter(|_| s.bytes().all(|b| b.is_ascii_hexdigit()))
}

/// How a file writes what JSON lets it write either way, read from the file itself so a
/// rewrite matches the exporter (PHP's `json_encode`, as Shadertoy's API, writes `\/` and
/// `\uXXXX`; Python's `json.dumps` writes `/` and, by default, `\uXXXX`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Style {
    pub escape_slash: bool,
    pub escape_non_ascii: bool,
}

impl Style {
    pub fn of(text: &str) -> Style {
        Style {
            escape_slash: text.contains("\\/"),
            // Raw non-ASCII anywhere means the exporter writes it raw.
            escape_non_ascii: text.is_ascii() && text.contains("\\u"),
        }
    }
}

/// `s` as the inside of a JSON string in `style`.
pub fn encode(s: &str, style: Style) -> String {
    let mut out = String::with_capacity(s.len() + s.len() / 8);
    for c in s.chars() {
        match c {
            '"' => out.push_str("\\\""),
            '\\' => out.push_str("\\\\"),
            '\n' => out.push_str("\\n"),
            '\r' => out.push_str("\\r"),
            '\t' => out.push_str("\\t"),
            '/' if style.escape_slash => out.push_str("\\/"),
            c if (c as u32) < 0x20 => out.push_str(&format!("\\u{:04x}", c as u32)),
            c if !c.is_ascii() && style.escape_non_ascii => {
                let mut units = [0u16; 2];
                for u in c.encode_utf16(&mut units) {
                    out.push_str(&format!("\\u{u:04x}"));
                }
            }
            c => out.push(c),
        }
    }
    out
}

/// `text` with the JSON string at `span` (quotes included), which decodes to `old`, changed to
/// decode to `new`: only the bytes between the first and the last character that differ are
/// re-encoded (in the file's [`Style`]); the escapes around them stay as written.
pub fn replace_string(text: &str, span: Range<usize>, new: &str) -> String {
    let mut map = Vec::new();
    let (old, _) = decode(text, span.start, Some(&mut map)).expect("span is a string");
    let prefix = common_prefix(&old, new);
    let suffix = common_suffix(&old[prefix..], &new[prefix..]);
    let (raw_start, raw_end) = (map[prefix], map[old.len() - suffix]);
    let mut out = String::with_capacity(text.len() + new.len().saturating_sub(old.len()) * 2);
    out.push_str(&text[..raw_start]);
    out.push_str(&encode(&new[prefix..new.len() - suffix], Style::of(text)));
    out.push_str(&text[raw_end..]);
    out
}

/// Bytes `a` and `b` share at the start, ending on a character boundary of both.
fn common_prefix(a: &str, b: &str) -> usize {
    let mut n = a.bytes().zip(b.bytes()).take_while(|(x, y)| x == y).count();
    while !a.is_char_boundary(n) || !b.is_char_boundary(n) {
        n -= 1;
    }
    n
}

fn common_suffix(a: &str, b: &str) -> usize {
    let mut n = a
        .bytes()
        .rev()
        .zip(b.bytes().rev())
        .take_while(|(x, y)| x == y)
        .count();
    while !a.is_char_boundary(a.len() - n) || !b.is_char_boundary(b.len() - n) {
        n -= 1;
    }
    n
}

/// The 1-based line and column (in characters) of byte `offset` of `text`.
pub fn line_col(text: &str, offset: usize) -> (usize, usize) {
    let offset = offset.min(text.len());
    let before = &text[..offset];
    let line = before.matches('\n').count() + 1;
    let col = before.rsplit('\n').next().map_or(0, |l| l.chars().count()) + 1;
    (line, col)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parses_with_spans_and_member_order() {
        let text = r#" {"b": [1, -2.5e3, true, null], "a": "x\ny"} "#;
        let v = parse(text).unwrap();
        assert_eq!(v.span, 1..text.len() - 1);
        let Kind::Object(m) = &v.kind else { panic!() };
        assert_eq!(m[0].0, "b");
        assert_eq!(m[1].0, "a");
        let a = v.get("a").unwrap();
        assert_eq!(a.as_str(), Some("x\ny"));
        assert_eq!(&text[a.span.clone()], r#""x\ny""#);
        assert_eq!(
            v.get("b").unwrap().as_array().unwrap()[1].as_scalar(),
            Some("-2.5e3")
        );
    }

    #[test]
    fn errors_name_the_byte() {
        for (text, offset, message) in [
            ("{\"a\": 1,}", 8, "expected a string key"),
            ("{\"a\" 1}", 5, "expected `:`"),
            ("[1 2]", 3, "expected `,` or `]`"),
            ("\"abc", 4, "unterminated string"),
            (
                "\"a\u{1}\"",
                2,
                "control character in string (it must be escaped)",
            ),
            ("[01]", 2, "expected `,` or `]`"),
            ("\"\\ud800\"", 1, "unpaired surrogate in \\u escape"),
            ("{} x", 3, "unexpected text after the JSON value"),
        ] {
            let e = parse(text).unwrap_err();
            assert_eq!((e.offset, e.message.as_str()), (offset, message), "{text}");
        }
        let deep = "[".repeat(10_000);
        assert_eq!(parse(&deep).unwrap_err().message, "JSON nested too deeply");
    }

    #[test]
    fn decodes_escapes_and_surrogate_pairs() {
        let v = parse(r#""a\/b\t\"\\\u00e9\ud83d\ude00""#).unwrap();
        assert_eq!(v.as_str(), Some("a/b\t\"\\é😀"));
    }

    #[test]
    fn replacing_keeps_the_escapes_around_the_change() {
        // `\/` and `\u00e9` outside the change stay as written; the change is encoded as the
        // file writes (it uses `\/`, so the new `/` is `\/` too).
        let text = r#"{"code": "// caf\u00e9\nfloat a = 1.0;\n", "k": 1}"#;
        let v = parse(text).unwrap();
        let span = v.get("code").unwrap().span.clone();
        let out = replace_string(text, span, "// café\nfloat a = 2.0/3.0;\n");
        assert_eq!(
            out,
            r#"{"code": "// caf\u00e9\nfloat a = 2.0/3.0;\n", "k": 1}"#
        );
        let text = r#"{"code": "a\/b x"}"#;
        let span = parse(text).unwrap().get("code").unwrap().span.clone();
        assert_eq!(
            replace_string(text, span, "a/b \"y/z\"\n"),
            r#"{"code": "a\/b \"y\/z\"\n"}"#
        );
    }

    #[test]
    fn line_and_column_count_characters() {
        assert_eq!(line_col("ab\ncé d", 7), (2, 4));
        assert_eq!(line_col("x", 0), (1, 1));
    }
}
