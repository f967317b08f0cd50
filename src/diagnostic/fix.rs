//! The fix a rule attaches to the diagnostic it reports (as ruff does): the edit to the user's
//! file, how sure it is, and what applying it takes. `check` prints only its applicability;
//! `fix` applies the fixes of the diagnostics `check` reports, proving each on the re-parsed
//! output first ([`crate::fix`]). The rewrites that build them are planned in
//! [`crate::rewrite`].

use std::ops::Range;

use serde::Serialize;

use super::Applicability;

/// One change to the user's text, with the rule, function and applicability it is for; the
/// change itself is applied through the front end's one edit type ([`crate::source::edit`]).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Edit {
    /// The rule the edit fixes.
    pub code: &'static str,
    /// The function it belongs to (empty for a file-level insertion).
    pub function: String,
    /// Byte range of the original text that is replaced (empty for an insertion).
    pub range: Range<usize>,
    pub replacement: String,
    pub applicability: Applicability,
}

/// A fix as the rule reports it. Unproved: `fix` proves it before anything is written.
#[derive(Debug, Clone, PartialEq)]
pub struct Fix {
    pub(crate) edit: Edit,
    /// Further candidates for the same rewrite (SN201), each with its unsafe reasons, tried in
    /// order when the proof rejects `edit`.
    pub(crate) alternatives: Vec<(Edit, Vec<String>)>,
    /// Why the fix may change the result (empty for a safe fix).
    pub(crate) unsafe_reasons: Vec<String>,
    /// The edit makes a loop start at the `ZERO` macro, which must then be defined, and be a
    /// runtime zero.
    pub(crate) uses_zero: bool,
    /// The SN203 edit of the constant macro the rewritten loops start at.
    pub(crate) fixes_zero: bool,
    /// Start of the function the edit is in, in the user's file (where a `#define` may go).
    pub(crate) anchor: usize,
}

impl Fix {
    /// A fix that is its one edit, needing nothing else.
    pub fn new(edit: Edit) -> Fix {
        let anchor = edit.range.start;
        Fix {
            edit,
            alternatives: Vec::new(),
            unsafe_reasons: Vec::new(),
            uses_zero: false,
            fixes_zero: false,
            anchor,
        }
    }

    /// A fix that replaces `range` of the user's file with `replacement`.
    pub fn replace(
        code: &'static str,
        range: Range<usize>,
        replacement: impl Into<String>,
        applicability: Applicability,
    ) -> Fix {
        Fix::new(Edit {
            code,
            function: String::new(),
            range,
            replacement: replacement.into(),
            applicability,
        })
    }

    /// The edit `fix` tries first.
    pub fn edit(&self) -> &Edit {
        &self.edit
    }

    pub fn applicability(&self) -> Applicability {
        self.edit.applicability
    }
}
