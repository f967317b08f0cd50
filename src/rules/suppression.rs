//! Suppression comments.
//!
//! `// sdf-normals: allow(SN201, SN103)` applies to findings on its own line and on the next
//! one, and, written on or above the line of a function's name, to every finding in that
//! function. `// sdf-normals: allow-file(SN201)` anywhere applies to the whole file. Each code
//! remembers whether it suppressed something, so that SN901 can point at those that did not.

use std::cell::Cell;
use std::ops::Range;

/// Where a suppression applies.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Scope {
    /// The comment's line (1-based) and the one after it.
    Line(usize),
    File,
}

/// One code in one suppression comment.
#[derive(Debug)]
pub struct Suppression {
    /// The code (or rule name) as written.
    pub code: String,
    /// The rule it names, if any.
    pub rule: Option<&'static str>,
    pub scope: Scope,
    /// Byte range of the code in the file.
    pub range: Range<usize>,
    used: Cell<bool>,
}

impl Suppression {
    pub fn used(&self) -> bool {
        self.used.get()
    }
}

/// Every suppression comment of a file.
#[derive(Debug, Default)]
pub struct Suppressions {
    entries: Vec<Suppression>,
}

const MARKERS: [(&str, bool); 2] = [
    ("sdf-normals: allow-file(", true),
    ("sdf-normals: allow(", false),
];

impl Suppressions {
    pub fn scan(text: &str) -> Suppressions {
        let mut entries = Vec::new();
        let mut line_start = 0;
        for (i, line) in text.split_inclusive('\n').enumerate() {
            let comment = [line.find("//"), line.find("/*")]
                .into_iter()
                .flatten()
                .min();
            for (marker, whole_file) in MARKERS {
                let Some(at) = line.find(marker) else {
                    continue;
                };
                if comment.is_none_or(|c| c > at) {
                    continue;
                }
                let list_start = at + marker.len();
                let list = &line[list_start..];
                let list = &list[..list.find(')').unwrap_or(list.len())];
                let mut offset = list_start;
                for part in list.split(',') {
                    let trimmed = part.trim();
                    if !trimmed.is_empty() {
                        let lead = part.len() - part.trim_start().len();
                        let start = line_start + offset + lead;
                        entries.push(Suppression {
                            code: trimmed.to_string(),
                            rule: super::find(trimmed).map(|r| r.code()),
                            scope: if whole_file {
                                Scope::File
                            } else {
                                Scope::Line(i + 1)
                            },
                            range: start..start + trimmed.len(),
                            used: Cell::new(false),
                        });
                    }
                    offset += part.len() + 1;
                }
                // One suppression comment per line: the first marker found is the one.
                break;
            }
            line_start += line.len();
        }
        Suppressions { entries }
    }

    /// Whether a finding of `code` on any of `lines` is suppressed; the suppressions that
    /// apply are marked used.
    pub fn suppresses(&self, code: &str, lines: &[usize]) -> bool {
        let mut hit = false;
        for s in &self.entries {
            let applies = s.rule == Some(code)
                && match s.scope {
                    Scope::File => true,
                    Scope::Line(l) => lines.iter().any(|&x| x == l || x == l + 1),
                };
            if applies {
                s.used.set(true);
                hit = true;
            }
        }
        hit
    }

    pub fn iter(&self) -> impl Iterator<Item = &Suppression> {
        self.entries.iter()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn finds_codes_with_their_spans() {
        let text = "float a;\n// sdf-normals: allow(SN201, sn103 )\nvec3 f();\n";
        let s = Suppressions::scan(text);
        let got: Vec<(Option<&str>, Scope, &str)> = s
            .iter()
            .map(|e| (e.rule, e.scope, &text[e.range.clone()]))
            .collect();
        assert_eq!(
            got,
            [
                (Some("SN201"), Scope::Line(2), "SN201"),
                (Some("SN103"), Scope::Line(2), "sn103")
            ]
        );
    }

    #[test]
    fn applies_to_its_line_and_the_next_and_marks_use() {
        let s = Suppressions::scan("x\n/* sdf-normals: allow(SN001) */\ny\nz\n");
        assert!(!s.suppresses("SN001", &[1]));
        assert!(!s.iter().next().unwrap().used());
        assert!(!s.suppresses("SN002", &[2]));
        assert!(s.suppresses("SN001", &[3]));
        assert!(s.iter().next().unwrap().used());
        assert!(!s.suppresses("SN001", &[4]));
    }

    #[test]
    fn rule_names_work_like_codes_and_unknown_codes_name_no_rule() {
        let s = Suppressions::scan("// sdf-normals: allow(not-normalized, SN999)\nx\n");
        assert!(s.suppresses("SN301", &[2]));
        assert_eq!(s.iter().nth(1).unwrap().rule, None);
    }

    #[test]
    fn file_scope_applies_everywhere() {
        let s = Suppressions::scan("// sdf-normals: allow-file(SN301)\n");
        assert!(s.suppresses("SN301", &[400]));
    }

    #[test]
    fn a_marker_outside_a_comment_is_code_not_a_suppression() {
        let s = Suppressions::scan("float sdf-normals: allow(SN001);\n");
        assert_eq!(s.iter().count(), 0);
    }
}
