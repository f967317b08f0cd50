//! What a token repair makes: its own file, below both [`super::compose`], which applies the
//! repairs, and the repairs that make the edits, so that neither names the other in a loop.

use std::ops::Range;

/// One change a token repair makes to a text: the bytes of `range` become `text`.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct TokenEdit {
    pub range: Range<usize>,
    pub text: String,
    /// `true` for a fresh name the repair made up for the identifier at `range` (quotes of
    /// the parsed text give it back in the user's spelling); `false` for any other respelling
    /// of a token (a number), or for generated text inserted at an empty `range`.
    pub fresh_name: bool,
}

/// `src` with `edits` (sorted, disjoint) made: what a repair's tests compare.
#[cfg(test)]
pub(crate) fn applied(src: &str, edits: &[TokenEdit]) -> String {
    let mut out = src.to_string();
    for e in edits.iter().rev() {
        out.replace_range(e.range.clone(), &e.text);
    }
    out
}
