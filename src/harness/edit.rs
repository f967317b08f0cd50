//! Text edits against one version of the harness text, applied all at once into the next
//! [`MappedText`] so that every byte kept or moved still maps back to the user's files.

use std::ops::Range;

use crate::source::compose::{MappedText, TextBuilder};

/// What replaces a range: generated text, or a copy of a range of the same (old) text, which
/// keeps its origin (a moved function still points into the user's file).
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Piece {
    Text(String),
    Copy(Range<usize>),
}

#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Edit {
    /// Range of the old text replaced (empty: an insertion).
    pub range: Range<usize>,
    pub pieces: Vec<Piece>,
}

impl Edit {
    /// Ranges of the old text this edit depends on: the one it replaces and any it copies.
    fn reads(&self) -> impl Iterator<Item = Range<usize>> + '_ {
        std::iter::once(self.range.clone()).chain(self.pieces.iter().filter_map(|p| match p {
            Piece::Copy(r) => Some(r.clone()),
            Piece::Text(_) => None,
        }))
    }
}

/// A set of edits that do not overlap.
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct Edits {
    list: Vec<Edit>,
}

fn overlaps(a: &Range<usize>, b: &Range<usize>) -> bool {
    if a.is_empty() && b.is_empty() {
        return false;
    }
    if a.is_empty() {
        return b.start < a.start && a.start < b.end;
    }
    if b.is_empty() {
        return a.start < b.start && b.start < a.end;
    }
    a.start < b.end && b.start < a.end
}

impl Edits {
    pub fn new() -> Edits {
        Edits::default()
    }

    pub fn is_empty(&self) -> bool {
        self.list.is_empty()
    }

    pub fn len(&self) -> usize {
        self.list.len()
    }

    pub fn replace(&mut self, range: Range<usize>, text: impl Into<String>) {
        self.list.push(Edit {
            range,
            pieces: vec![Piece::Text(text.into())],
        });
    }

    pub fn insert(&mut self, at: usize, text: impl Into<String>) {
        self.replace(at..at, text);
    }

    pub fn delete(&mut self, range: Range<usize>) {
        self.list.push(Edit {
            range,
            pieces: Vec::new(),
        });
    }

    pub fn push(&mut self, edit: Edit) {
        self.list.push(edit);
    }

    /// Whether any edit of `other` touches text an edit of `self` reads or writes.
    pub fn conflicts(&self, other: &Edits) -> bool {
        self.list.iter().any(|a| {
            other
                .list
                .iter()
                .any(|b| a.reads().any(|ra| b.reads().any(|rb| overlaps(&ra, &rb))))
        })
    }

    /// Whether the edits within this set are disjoint (a pass's own sanity check).
    pub fn is_consistent(&self) -> bool {
        self.list.iter().enumerate().all(|(i, a)| {
            self.list[i + 1..]
                .iter()
                .all(|b| !overlaps(&a.range, &b.range))
        })
    }

    pub fn extend(&mut self, other: Edits) {
        self.list.extend(other.list);
    }

    /// The edited text. Insertions at the same offset keep the order they were added in.
    pub fn apply(&self, old: &MappedText) -> MappedText {
        let mut order: Vec<usize> = (0..self.list.len()).collect();
        order.sort_by_key(|&i| (self.list[i].range.start, self.list[i].range.end, i));
        let mut b = TextBuilder::new();
        let mut at = 0;
        for i in order {
            let e = &self.list[i];
            if e.range.start < at {
                // Overlapping edits are rejected by `conflicts`; never emit text twice.
                continue;
            }
            b.push_mapped(old, at..e.range.start);
            for p in &e.pieces {
                match p {
                    Piece::Text(t) => b.push_generated(t),
                    Piece::Copy(r) => b.push_mapped(old, r.clone()),
                }
            }
            at = e.range.end;
        }
        b.push_mapped(old, at..old.text().len());
        b.finish()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::source::{compose::compose, Origin, SourceFile};

    #[test]
    fn applies_replacements_insertions_and_moves_keeping_origins() {
        let user = SourceFile::new("u", "A();B();C();");
        let old = compose(&user, None);
        let mut e = Edits::new();
        e.replace(0..1, "AA");
        e.insert(4, "/*x*/");
        e.delete(4..8);
        e.push(Edit {
            range: 12..12,
            pieces: vec![Piece::Copy(4..8)],
        });
        let new = e.apply(&old);
        assert_eq!(new.text(), "AA();/*x*/C();B();");
        let b = new.text().find('B').unwrap();
        assert_eq!(new.location(b).origin, Origin::User);
        assert_eq!(new.location(b).offset, 4);
        assert_eq!(new.location(0).origin, Origin::Generated);
    }

    #[test]
    fn detects_conflicts_including_copied_ranges() {
        let mut a = Edits::new();
        a.push(Edit {
            range: 20..20,
            pieces: vec![Piece::Copy(0..10)],
        });
        let mut b = Edits::new();
        b.replace(3..4, "x");
        assert!(a.conflicts(&b));
        let mut c = Edits::new();
        c.insert(20, "y");
        assert!(
            !a.conflicts(&c),
            "two insertions at one point are ordered, not conflicting"
        );
        let mut d = Edits::new();
        d.replace(10..12, "z");
        assert!(!a.conflicts(&d));
    }
}
