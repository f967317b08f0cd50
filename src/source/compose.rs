//! Texts built from pieces of the user's files plus generated code, with a map from every byte
//! back to where it came from.
//!
//! The text glsl-lang parses is not the user's file: a Common tab is prepended, a BOM is blanked,
//! a space is inserted where glsl-lang's lexer would misread a float, a local named like a struct
//! is renamed ([`struct_shadow`]): each a named [`Repair`], made by [`compose`] alone. The
//! harness composes with the same function (verbatim first, for naga) and adds its own code.
//! Each of those is a [`MappedText`], and any offset in it resolves to a [`Location`] in the
//! user's own bytes; a renamed identifier maps, as a whole, onto the name the user wrote.

use std::ops::Range;

pub use super::token_edit::TokenEdit;
use super::{int_literals, keyword_names, macro_alias, macro_nesting, struct_shadow, SourceFile};

/// Which file a byte came from.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Origin {
    /// The shader file the user asked about.
    User,
    /// The Shadertoy Common tab (`--common`).
    Common,
    /// Text the tool wrote (harness declarations, inserted separators).
    Generated,
}

/// A byte in one of the original files (or in generated text, by its offset there).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Location {
    pub origin: Origin,
    pub offset: usize,
}

#[derive(Debug, Clone, Copy)]
struct Segment {
    out_start: usize,
    len: usize,
    origin: Origin,
    src_start: usize,
    /// Bytes of the original this segment stands for: `len`, except for a renamed identifier
    /// (`light_v` written for the user's `light`).
    src_len: usize,
    renamed: bool,
}

/// Text plus the origin of every byte.
#[derive(Debug, Clone, Default)]
pub struct MappedText {
    text: String,
    segments: Vec<Segment>,
    /// Each name a front-end repair made up, with the name it stands for: `(fresh, original)`.
    respellings: Vec<(String, String)>,
    /// The repairs [`compose`] made to this text, each once, in the order first made.
    repairs: Vec<Repair>,
}

/// A repair the front end makes so that glsl-lang reads what GLSL compilers accept. None moves
/// a token the user wrote out of its place in the byte map: each either blanks bytes, inserts
/// generated ones, or respells an identifier as a whole ([`MappedText::renamed`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Repair {
    /// A UTF-8 BOM (an invalid token at 1:1) becomes three spaces.
    Bom,
    /// A `#version` line after another file (the Common tab) is blanked: it must come first.
    LateVersion,
    /// A float with an exponent directly followed by `+`/`-` (`5e-4+t`), which glsl-lang 0.8's
    /// lexer reads as one invalid number, gets a space after it.
    ExponentSign,
    /// The extra stars of a block comment's closing run (`/* x **/`, `/***/`), which glsl-lang
    /// 0.8 does not take as the end of the comment, become spaces.
    CommentStarRun,
    /// A local or parameter named like a struct is renamed within its scope, a struct member
    /// or global so named everywhere it is read (see [`struct_shadow`]); naga needs it as much
    /// as glsl-lang.
    StructShadow,
    /// `buffer`, `shared` or `precise` used as a name, which WebGL2's GLSL ES 3.00 allows and
    /// glsl-lang reads as a qualifier, is renamed (see [`keyword_names`]).
    KeywordName,
    /// An int literal from 2^31 to 2^32 - 1 without `u` (`0xCAFEF00D`), which GLSL ES 3.00
    /// reads as its 32-bit pattern and glsl-lang rejects, is respelled as that negative int
    /// (see [`int_literals`]).
    IntLiteral,
    /// A function-like macro called inside its own argument (`S(1.0 - S(x))`), which
    /// glsl-lang's preprocessor leaves unexpanded, gets one copy per nesting depth (see
    /// [`macro_nesting`]).
    MacroNesting,
    /// An object-like macro naming a function-like one (`#define SQR SQ`), which glsl-lang's
    /// preprocessor cannot expand with the `(...)` that follows, becomes function-like itself
    /// (see [`macro_alias`]).
    MacroAlias,
}

impl Repair {
    /// The repair's stable name (the harness reports `struct_shadow` among its gap passes).
    pub const fn name(self) -> &'static str {
        match self {
            Repair::Bom => "bom",
            Repair::LateVersion => "late_version",
            Repair::ExponentSign => "exponent_sign",
            Repair::CommentStarRun => "comment_star_run",
            Repair::StructShadow => "struct_shadow",
            Repair::KeywordName => "keyword_name",
            Repair::IntLiteral => "int_literal",
            Repair::MacroNesting => "macro_nesting",
            Repair::MacroAlias => "macro_alias",
        }
    }
}

/// The text glsl-lang parses for one user file.
pub type Composed = MappedText;

impl MappedText {
    pub fn text(&self) -> &str {
        &self.text
    }

    /// The repairs [`compose`] made to this text (empty for texts built otherwise).
    pub fn repairs(&self) -> &[Repair] {
        &self.repairs
    }

    fn record(&mut self, repair: Repair) {
        if !self.repairs.contains(&repair) {
            self.repairs.push(repair);
        }
    }

    /// Where the byte at `offset` came from. Offsets in inserted text resolve to the next
    /// original byte, so a span never points into something the user cannot see.
    pub fn location(&self, offset: usize) -> Location {
        self.resolve(offset, false)
    }

    /// Like [`location`](Self::location) for an exclusive end offset: resolves to the end of the
    /// preceding byte, so a span ending at a piece boundary stays in its own file.
    pub fn end_location(&self, offset: usize) -> Location {
        self.resolve(offset, true)
    }

    fn resolve(&self, offset: usize, is_end: bool) -> Location {
        let idx = if is_end {
            self.segments.partition_point(|s| s.out_start < offset)
        } else {
            self.segments.partition_point(|s| s.out_start <= offset)
        };
        if idx == 0 {
            return Location {
                origin: Origin::Generated,
                offset,
            };
        }
        let seg = self.segments[idx - 1];
        let within = offset - seg.out_start;
        // Inside a renamed identifier an offset maps into the user's name, its end to the end
        // of that name.
        let mapped = if within >= seg.len {
            seg.src_len
        } else {
            within.min(seg.src_len)
        };
        Location {
            origin: seg.origin,
            offset: seg.src_start + mapped,
        }
    }

    /// The byte range in the user's file for a range of this text, when both ends are there.
    pub fn user_range(&self, range: Range<usize>) -> Option<Range<usize>> {
        let start = self.location(range.start);
        let end = self.end_location(range.end);
        (start.origin == Origin::User && end.origin == Origin::User && start.offset <= end.offset)
            .then_some(start.offset..end.offset)
    }

    /// Offset in this text of a byte of the user's file, when that byte was copied here.
    pub fn find_user_offset(&self, user_offset: usize) -> Option<usize> {
        self.segments
            .iter()
            .find(|s| {
                s.origin == Origin::User
                    && s.src_start <= user_offset
                    && user_offset < s.src_start + s.src_len.max(1)
            })
            .map(|s| s.out_start + (user_offset - s.src_start).min(s.len))
    }

    /// `text` (a quote of this text: an expression, a name) with every name a front-end repair
    /// made up spelled as the user wrote it. The made-up names occur nowhere in the user's
    /// files, so each one in a quote stands for the original name.
    pub fn user_spelling<'s>(&self, text: &'s str) -> std::borrow::Cow<'s, str> {
        if self.respellings.is_empty() {
            return text.into();
        }
        let mut out = String::new();
        let mut copied = 0;
        for tok in super::lex::tokenize(text) {
            if tok.kind != super::lex::TokKind::Ident {
                continue;
            }
            let name = tok.text(text);
            if let Some((_, original)) = self.respellings.iter().find(|(f, _)| f == name) {
                out.push_str(&text[copied..tok.start]);
                out.push_str(original);
                copied = tok.end;
            }
        }
        if copied == 0 {
            return text.into();
        }
        out.push_str(&text[copied..]);
        out.into()
    }

    /// The identifiers a repair renamed: their range in this text, the file they came from and
    /// the range of the name as written there.
    pub fn renamed(&self) -> impl Iterator<Item = (Range<usize>, Origin, Range<usize>)> + '_ {
        self.segments.iter().filter(|s| s.renamed).map(|s| {
            (
                s.out_start..s.out_start + s.len,
                s.origin,
                s.src_start..s.src_start + s.src_len,
            )
        })
    }
}

/// Builds a [`MappedText`] piece by piece.
#[derive(Debug, Default)]
pub struct TextBuilder {
    out: MappedText,
}

impl TextBuilder {
    pub fn new() -> TextBuilder {
        TextBuilder::default()
    }

    pub fn len(&self) -> usize {
        self.out.text.len()
    }

    pub fn is_empty(&self) -> bool {
        self.out.text.is_empty()
    }

    /// Appends `text`, which is the original file's bytes starting at `src_start`.
    pub fn push_source(&mut self, text: &str, origin: Origin, src_start: usize) {
        if text.is_empty() {
            return;
        }
        self.push_segment(origin, src_start, text.len());
        self.out.text.push_str(text);
    }

    /// Appends `text`, a repair's new spelling of the original bytes `src` (an identifier
    /// renamed): every offset in it maps into `src`, its end to the end of `src`.
    pub fn push_renamed(&mut self, text: &str, origin: Origin, src: Range<usize>) {
        if text.is_empty() {
            return;
        }
        self.out.segments.push(Segment {
            out_start: self.out.text.len(),
            len: text.len(),
            origin,
            src_start: src.start,
            src_len: src.len(),
            renamed: true,
        });
        self.out.text.push_str(text);
    }

    /// Appends text the tool wrote.
    pub fn push_generated(&mut self, text: &str) {
        if text.is_empty() {
            return;
        }
        let at = self.out.text.len();
        self.push_segment(Origin::Generated, at, text.len());
        self.out.text.push_str(text);
    }

    /// Appends a range of an earlier mapped text, keeping its origins.
    pub fn push_mapped(&mut self, prev: &MappedText, range: Range<usize>) {
        if range.is_empty() {
            return;
        }
        let first = prev
            .segments
            .partition_point(|s| s.out_start <= range.start)
            .saturating_sub(1);
        for seg in &prev.segments[first..] {
            if seg.out_start >= range.end {
                break;
            }
            let lo = range.start.max(seg.out_start);
            let hi = range.end.min(seg.out_start + seg.len);
            if lo >= hi {
                continue;
            }
            let src_start = seg.src_start + (lo - seg.out_start);
            if seg.origin == Origin::Generated {
                self.push_generated(&prev.text[lo..hi]);
            } else if seg.renamed {
                let map = |at: usize| {
                    if at >= seg.out_start + seg.len {
                        seg.src_len
                    } else {
                        (at - seg.out_start).min(seg.src_len)
                    }
                };
                let src = seg.src_start + map(lo)..seg.src_start + map(hi);
                self.push_renamed(&prev.text[lo..hi], seg.origin, src);
            } else {
                self.push_segment(seg.origin, src_start, hi - lo);
                self.out.text.push_str(&prev.text[lo..hi]);
            }
        }
    }

    fn push_segment(&mut self, origin: Origin, src_start: usize, len: usize) {
        let out_start = self.out.text.len();
        if let Some(last) = self.out.segments.last_mut() {
            if !last.renamed
                && last.origin == origin
                && last.out_start + last.len == out_start
                && last.src_start + last.len == src_start
            {
                last.len += len;
                return;
            }
        }
        self.out.segments.push(Segment {
            out_start,
            len,
            origin,
            src_start,
            src_len: len,
            renamed: false,
        });
    }

    pub fn finish(self) -> MappedText {
        self.out
    }
}

/// How to compose.
#[derive(Debug, Clone, Copy, Default)]
pub struct ComposeOptions {
    /// Only the repairs every GLSL compiler needs (a BOM, a late `#version`): the rest of the
    /// text byte for byte as the user wrote it, for naga, which reads `5e-4+t` and `**/`
    /// correctly. The harness compiles this first, so that a pass naga accepts as written is
    /// compiled as written.
    pub verbatim: bool,
}

/// The text glsl-lang parses: the Common tab (if any) then the user's file, each with the
/// lexer workarounds applied, then the token repairs over both (a struct declared in the Common
/// tab can be shadowed in the user's file).
pub fn compose(user: &SourceFile, common: Option<&SourceFile>) -> Composed {
    compose_with(user, common, ComposeOptions::default())
}

/// [`compose`] with options: every [`Repair`] the front end makes is made here, and recorded
/// in the result ([`MappedText::repairs`]).
pub fn compose_with(
    user: &SourceFile,
    common: Option<&SourceFile>,
    opts: ComposeOptions,
) -> Composed {
    let mut b = TextBuilder::new();
    let mut repairs = Vec::new();
    if let Some(common) = common {
        push_lexer_safe(
            &mut b,
            common.text(),
            Origin::Common,
            true,
            opts,
            &mut repairs,
        );
        b.push_generated("\n");
    }
    push_lexer_safe(
        &mut b,
        user.text(),
        Origin::User,
        common.is_some(),
        opts,
        &mut repairs,
    );
    let mut text = b.finish();
    for r in repairs {
        text.record(r);
    }
    if opts.verbatim {
        return text;
    }
    // The token repairs, each over the text the one before it made: a macro is made readable
    // before the names in its expansion are looked at.
    let text = apply(text, Repair::MacroAlias, macro_alias::edits);
    let text = apply(text, Repair::MacroNesting, macro_nesting::edits);
    let text = apply(text, Repair::IntLiteral, int_literals::edits);
    let text = apply(text, Repair::KeywordName, keyword_names::edits);
    apply(text, Repair::StructShadow, struct_shadow::edits)
}

/// Makes `repair`'s edits of `text` (sorted, disjoint) and records it. A replaced token maps,
/// as a whole, onto the bytes it replaces ([`TextBuilder::push_renamed`]); inserted text is
/// generated, so no byte the user wrote moves out of its place in the map.
fn apply(text: MappedText, repair: Repair, edits: fn(&str) -> Vec<TokenEdit>) -> MappedText {
    let edits = edits(text.text());
    if edits.is_empty() {
        return text;
    }
    let mut b = TextBuilder::new();
    let mut respellings = text.respellings.clone();
    let mut copied = 0;
    for e in edits {
        debug_assert!(e.range.start >= copied, "token edits overlap");
        b.push_mapped(&text, copied..e.range.start);
        if e.range.is_empty() {
            b.push_generated(&e.text);
            copied = e.range.start;
            continue;
        }
        if e.fresh_name && !respellings.iter().any(|(f, _)| *f == e.text) {
            respellings.push((e.text.clone(), text.text()[e.range.clone()].to_string()));
        }
        let (start, end) = (text.location(e.range.start), text.end_location(e.range.end));
        if start.origin == end.origin && start.origin != Origin::Generated {
            b.push_renamed(&e.text, start.origin, start.offset..end.offset);
        } else {
            b.push_generated(&e.text);
        }
        copied = e.range.end;
    }
    b.push_mapped(&text, copied..text.text().len());
    let mut out = b.finish();
    out.respellings = respellings;
    out.repairs = text.repairs;
    out.record(repair);
    out
}

/// Copies one file, making the character-level [`Repair`]s without moving any token (the
/// lexer ones only when `opts` is not verbatim): [`Repair::Bom`], [`Repair::LateVersion`]
/// (when another file precedes this one), [`Repair::ExponentSign`], [`Repair::CommentStarRun`].
fn push_lexer_safe(
    b: &mut TextBuilder,
    text: &str,
    origin: Origin,
    blank_version: bool,
    opts: ComposeOptions,
    repairs: &mut Vec<Repair>,
) {
    let bytes = text.as_bytes();
    let mut copied = 0;
    let mut i = 0;
    if text.starts_with('\u{feff}') {
        b.push_generated("   ");
        repairs.push(Repair::Bom);
        copied = 3;
        i = 3;
    }
    if blank_version {
        if let Some(range) = version_line(text) {
            b.push_source(&text[copied..range.start], origin, copied);
            b.push_generated(&" ".repeat(range.len()));
            repairs.push(Repair::LateVersion);
            copied = range.end;
            i = i.max(range.end);
        }
    }
    if opts.verbatim {
        b.push_source(&text[copied..], origin, copied);
        return;
    }
    while i < bytes.len() {
        let c = bytes[i];
        if c == b'/' && bytes.get(i + 1) == Some(&b'/') {
            while i < bytes.len() && bytes[i] != b'\n' {
                i += 1;
            }
            continue;
        }
        if c == b'/' && bytes.get(i + 1) == Some(&b'*') {
            let body = i + 2;
            i = body;
            while i < bytes.len() && !(bytes[i] == b'*' && bytes.get(i + 1) == Some(&b'/')) {
                i += 1;
            }
            // glsl-lang 0.8's comment rule does not end a comment on `**/` (a closing run of an
            // even number of stars, `/***/` included) and reads on to the next `*/` or fails.
            // Blanking the run's other stars leaves one `*/` and no token moves.
            let mut run = i;
            while run > body && bytes[run - 1] == b'*' {
                run -= 1;
            }
            if run < i && i < bytes.len() {
                b.push_source(&text[copied..run], origin, copied);
                b.push_generated(&" ".repeat(i - run));
                repairs.push(Repair::CommentStarRun);
                copied = i;
            }
            i += 2;
            continue;
        }
        let starts_number = (c.is_ascii_digit()
            || (c == b'.' && bytes.get(i + 1).is_some_and(u8::is_ascii_digit)))
            && (i == 0 || !is_ident_byte(bytes[i - 1]));
        if !starts_number {
            i += 1;
            continue;
        }
        let end = exponent_number_end(bytes, i);
        if let Some(end) = end {
            if matches!(bytes.get(end), Some(b'+' | b'-')) {
                b.push_source(&text[copied..end], origin, copied);
                b.push_generated(" ");
                repairs.push(Repair::ExponentSign);
                copied = end;
            }
            i = end;
        } else {
            while i < bytes.len() && (is_ident_byte(bytes[i]) || bytes[i] == b'.') {
                i += 1;
            }
        }
    }
    b.push_source(&text[copied..], origin, copied);
}

fn is_ident_byte(c: u8) -> bool {
    c.is_ascii_alphanumeric() || c == b'_'
}

/// End of a float literal with an exponent starting at `i` (`1.5e-3`, `2E4f`), or `None` when the
/// number there has no exponent.
fn exponent_number_end(bytes: &[u8], mut i: usize) -> Option<usize> {
    if bytes[i] == b'0' && matches!(bytes.get(i + 1), Some(b'x' | b'X')) {
        return None;
    }
    while i < bytes.len() && bytes[i].is_ascii_digit() {
        i += 1;
    }
    if bytes.get(i) == Some(&b'.') {
        i += 1;
        while i < bytes.len() && bytes[i].is_ascii_digit() {
            i += 1;
        }
    }
    if !matches!(bytes.get(i), Some(b'e' | b'E')) {
        return None;
    }
    i += 1;
    if matches!(bytes.get(i), Some(b'+' | b'-')) {
        i += 1;
    }
    if !bytes.get(i).is_some_and(u8::is_ascii_digit) {
        return None;
    }
    while i < bytes.len() && bytes[i].is_ascii_digit() {
        i += 1;
    }
    if matches!(bytes.get(i), Some(b'f' | b'F')) {
        i += 1;
    } else if bytes
        .get(i..i + 2)
        .is_some_and(|s| s.eq_ignore_ascii_case(b"lf"))
    {
        i += 2;
    }
    Some(i)
}

/// Byte range of the `#version` line (without its line end), if the file has one.
pub fn version_line(text: &str) -> Option<Range<usize>> {
    let mut offset = 0;
    for line in text.split_inclusive('\n') {
        let trimmed = line.trim_start_matches(['\u{feff}', ' ', '\t']);
        if let Some(rest) = trimmed.strip_prefix('#') {
            if rest.trim_start().starts_with("version") {
                let end = offset + line.trim_end_matches(['\n', '\r']).len();
                return Some(offset..end);
            }
        }
        offset += line.len();
    }
    None
}

#[cfg(test)]
mod tests {
    use super::*;

    fn user(text: &str) -> SourceFile {
        SourceFile::new("u.glsl", text)
    }

    #[test]
    fn inserts_space_after_exponent_float_before_sign() {
        let c = compose(&user("x = 5e-4+t; y = 1.5E3-z; w = a5e-4+1.0;"), None);
        assert_eq!(c.text(), "x = 5e-4 +t; y = 1.5E3 -z; w = a5e-4+1.0;");
        let plus = c.text().find("+t").unwrap();
        assert_eq!(c.location(plus).offset, 8);
        assert_eq!(c.location(plus).origin, Origin::User);
    }

    #[test]
    fn verbatim_keeps_the_bytes_and_every_repair_is_recorded() {
        let user = SourceFile::new(
            "u.glsl",
            "\u{feff}float f(float t) { return 5e-4+t + 1.5E3-t + 0x1e-1; } /* x **/",
        );
        let common = SourceFile::new("c.glsl", "#version 300 es\nfloat g;");
        let naga = compose_with(&user, Some(&common), ComposeOptions { verbatim: true });
        assert_eq!(
            naga.text(),
            "               \nfloat g;\n   float f(float t) { return 5e-4+t + 1.5E3-t + 0x1e-1; } /* x **/"
        );
        assert_eq!(naga.repairs(), &[Repair::LateVersion, Repair::Bom]);
        let at = naga.text().find("return").unwrap();
        assert_eq!(naga.location(at).origin, Origin::User);
        assert_eq!(
            naga.location(at).offset,
            user.text().find("return").unwrap()
        );
        let glsl_lang = compose(&user, Some(&common));
        assert!(
            glsl_lang
                .text()
                .ends_with("return 5e-4 +t + 1.5E3 -t + 0x1e-1; } /* x  */"),
            "{}",
            glsl_lang.text()
        );
        assert_eq!(
            glsl_lang.repairs(),
            &[
                Repair::LateVersion,
                Repair::Bom,
                Repair::ExponentSign,
                Repair::CommentStarRun
            ]
        );
        let shadow = compose(
            &SourceFile::new(
                "s.glsl",
                "struct d { float v; }; float f(float d) { return d; }",
            ),
            None,
        );
        assert_eq!(shadow.repairs(), &[Repair::StructShadow]);
        assert!(compose(&SourceFile::new("p.glsl", "float x;"), None)
            .repairs()
            .is_empty());
    }

    #[test]
    fn leaves_comments_and_plain_numbers_alone() {
        let src = "// 1e-4+x\nfloat a = 1.0-x; /* 2e3-1 */ float b = 0x1e-1;";
        assert_eq!(compose(&user(src), None).text(), src);
    }

    #[test]
    fn closes_comments_ended_by_a_run_of_stars() {
        let c = compose(
            &user("/* a **/ float x; /***/ float y; /****/ /**/ z"),
            None,
        );
        assert_eq!(c.text(), "/* a  */ float x; /* */ float y; /*  */ /**/ z");
        let y = c.text().find('y').unwrap();
        assert_eq!(c.location(y).offset, y);
        assert_eq!(c.location(y).origin, Origin::User);
        // An unterminated comment is left for the parser to report.
        assert_eq!(compose(&user("x /* open **"), None).text(), "x /* open **");
    }

    #[test]
    fn blanks_bom_keeping_offsets() {
        let c = compose(&user("\u{feff}float x;"), None);
        assert_eq!(c.text(), "   float x;");
        assert_eq!(c.location(3).offset, 3);
        assert_eq!(c.location(3).origin, Origin::User);
    }

    #[test]
    fn common_tab_precedes_user_and_maps_back() {
        let common = SourceFile::new("common.glsl", "struct S { float d; };");
        let c = compose(&user("S f();"), Some(&common));
        assert_eq!(c.text(), "struct S { float d; };\nS f();");
        let at = c.text().find("f()").unwrap();
        assert_eq!(
            c.location(at),
            Location {
                origin: Origin::User,
                offset: 2
            }
        );
        assert_eq!(c.location(7).origin, Origin::Common);
        assert_eq!(c.user_range(at..at + 3), Some(2..5));
        assert_eq!(c.user_range(0..at), None);
    }

    #[test]
    fn renamed_struct_shadows_map_onto_the_users_name() {
        let src = "struct light { vec3 c; };\nvec3 f(light light) { return light.c + x; }";
        let c = compose(&user(src), None);
        assert_eq!(
            c.text(),
            "struct light { vec3 c; };\nvec3 f(light light_v) { return light_v.c + x; }"
        );
        // The renamed identifier spans the user's `light`, and what follows keeps its offset.
        let param = c.text().find("light_v").unwrap();
        let user_param = src.find("light light").unwrap() + 6;
        assert_eq!(
            c.user_range(param..param + 7),
            Some(user_param..user_param + 5)
        );
        let x = c.text().find('x').unwrap();
        assert_eq!(c.location(x).offset, src.find('x').unwrap());
        assert_eq!(c.find_user_offset(src.find('x').unwrap()), Some(x));
        let renamed: Vec<_> = c.renamed().collect();
        assert_eq!(renamed.len(), 2);
        assert!(renamed
            .iter()
            .all(|(out, origin, at)| &c.text()[out.clone()] == "light_v"
                && *origin == Origin::User
                && &src[at.clone()] == "light"));
        // Quotes of the parsed text are given back in the user's spelling.
        assert_eq!(c.user_spelling("light_v.c*light_vx"), "light.c*light_vx");
        assert_eq!(
            compose(&user("x"), None).user_spelling("light_v"),
            "light_v"
        );
        // A second layer (the harness) keeps the renamed piece.
        let mut b = TextBuilder::new();
        b.push_generated("#version 450\n");
        b.push_mapped(&c, 0..c.text().len());
        let h = b.finish();
        let at = h.text().find("light_v.c").unwrap();
        let use_at = src.find("light.c").unwrap();
        assert_eq!(h.user_range(at..at + 7), Some(use_at..use_at + 5));
    }

    #[test]
    fn struct_shadow_in_user_file_of_a_common_struct() {
        let common = SourceFile::new("common.glsl", "struct d { float v; };");
        let c = compose(
            &user("float f() { float d = 1.0; return d; }"),
            Some(&common),
        );
        assert!(
            c.text().ends_with("float d_v = 1.0; return d_v; }"),
            "{}",
            c.text()
        );
        assert!(c.renamed().all(|(_, origin, _)| origin == Origin::User));
    }

    #[test]
    fn push_mapped_keeps_origins_through_a_second_layer() {
        let c = compose(&user("a 5e-4+b"), None);
        let mut b = TextBuilder::new();
        b.push_generated("#version 450\n");
        b.push_mapped(&c, 0..c.text().len());
        let h = b.finish();
        let at = h.text().find('b').unwrap();
        assert_eq!(
            h.location(at),
            Location {
                origin: Origin::User,
                offset: 7
            }
        );
        assert_eq!(h.location(0).origin, Origin::Generated);
    }
}
