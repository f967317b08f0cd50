//! Text edits against one version of a [`MappedText`] (the composed pass, the harness text),
//! applied all at once into the next one so that every byte kept or moved still maps back to
//! the user's files. The front end's one edit type: the harness's gap passes write these, and
//! a rewrite of the composed text can too.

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
    /// Ranges of the old text this edit copies from.
    fn copies(&self) -> impl Iterator<Item = &Range<usize>> + '_ {
        self.pieces.iter().filter_map(|p| match p {
            Piece::Copy(r) => Some(r),
            Piece::Text(_) => None,
        })
    }
}

/// A set of edits against one text. Edits may nest: one inside a range another edit replaces
/// is dropped with the text it was in, one inside a range another edit copies is applied to
/// the copy (a moved function keeps the fixes made inside it). Edits that overlap partially
/// are refused.
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct Edits {
    list: Vec<Edit>,
}

/// Whether `inner` lies within `outer`; a point at either end of `outer` does not.
fn within(inner: &Range<usize>, outer: &Range<usize>) -> bool {
    if inner.is_empty() {
        outer.start < inner.start && inner.start < outer.end
    } else {
        outer.start <= inner.start && inner.end <= outer.end && inner != outer
    }
}

/// Whether two ranges overlap without one lying within the other (or are the same range).
fn clash(a: &Range<usize>, b: &Range<usize>) -> bool {
    if a.is_empty() || b.is_empty() {
        return false;
    }
    if a == b {
        return true;
    }
    a.start < b.end && b.start < a.end && !within(a, b) && !within(b, a)
}

/// A copied range and an edited one clash only when they overlap partially: an edit of the
/// whole copied range (the delete half of a move) or of a part of it is fine.
fn copy_clash(copied: &Range<usize>, edited: &Range<usize>) -> bool {
    copied != edited && clash(copied, edited) && !within(copied, edited)
}

fn edits_clash(a: &Edit, b: &Edit) -> bool {
    clash(&a.range, &b.range)
        || a.copies().any(|r| copy_clash(r, &b.range))
        || b.copies().any(|r| copy_clash(r, &a.range))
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

    pub fn iter(&self) -> impl Iterator<Item = &Edit> + '_ {
        self.list.iter()
    }

    /// Whether an edit of `other` overlaps one of `self` partially.
    pub fn conflicts(&self, other: &Edits) -> bool {
        self.list
            .iter()
            .any(|a| other.list.iter().any(|b| edits_clash(a, b)))
    }

    /// Whether the edits of one pass fit together.
    pub fn is_consistent(&self) -> bool {
        self.list
            .iter()
            .enumerate()
            .all(|(i, a)| self.list[i + 1..].iter().all(|b| !edits_clash(a, b)))
    }

    pub fn extend(&mut self, other: Edits) {
        self.list.extend(other.list);
    }

    /// The edited plain text (a user's file as `fix` writes it back).
    pub fn apply_to_str(&self, old: &str) -> String {
        let mut b = TextBuilder::new();
        b.push_source(old, crate::source::Origin::User, 0);
        self.apply(&b.finish()).text().to_string()
    }

    /// The edited text. Insertions at the same offset keep the order they were added in.
    pub fn apply(&self, old: &MappedText) -> MappedText {
        let mut order: Vec<usize> = (0..self.list.len()).collect();
        // At one offset: insertions first, then the widest replacement (which swallows the
        // narrower ones nested in it).
        order.sort_by_key(|&i| {
            let r = &self.list[i].range;
            (r.start, !r.is_empty(), std::cmp::Reverse(r.end), i)
        });
        let mut b = TextBuilder::new();
        self.emit(old, 0..old.text().len(), true, &order, &mut b);
        b.finish()
    }

    /// Writes `range` of the old text with the edits that belong to it: all of them at the
    /// top level, those within it in a copy.
    fn emit(
        &self,
        old: &MappedText,
        range: Range<usize>,
        top: bool,
        order: &[usize],
        b: &mut TextBuilder,
    ) {
        let mut at = range.start;
        for &i in order {
            let e = &self.list[i];
            if (!top && !within(&e.range, &range)) || e.range.start < at {
                continue;
            }
            b.push_mapped(old, at..e.range.start);
            for p in &e.pieces {
                match p {
                    Piece::Text(t) => b.push_generated(t),
                    Piece::Copy(r) => self.emit(old, r.clone(), false, order, b),
                }
            }
            at = e.range.end;
        }
        b.push_mapped(old, at..range.end);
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
    fn nested_edits_follow_copies_and_vanish_with_replaced_text() {
        let user = SourceFile::new("u", "f(){const x;}g(){y;}");
        let old = compose(&user, None);
        let mut e = Edits::new();
        // Move f after g, drop `const ` inside f, and rename `y` inside g's replaced body.
        e.delete(0..13);
        e.push(Edit {
            range: 20..20,
            pieces: vec![Piece::Copy(0..13)],
        });
        e.delete(4..10);
        e.replace(16..20, "{}");
        e.replace(17..18, "z");
        assert!(e.is_consistent());
        assert_eq!(e.apply(&old).text(), "g(){}f(){x;}");
    }

    #[test]
    fn detects_partial_overlaps_only() {
        let mut a = Edits::new();
        a.push(Edit {
            range: 20..20,
            pieces: vec![Piece::Copy(0..10)],
        });
        let mut inside = Edits::new();
        inside.replace(3..4, "x");
        assert!(
            !a.conflicts(&inside),
            "an edit inside a copied range goes along"
        );
        let mut partial = Edits::new();
        partial.replace(8..12, "x");
        assert!(a.conflicts(&partial));
        let mut same_point = Edits::new();
        same_point.insert(20, "y");
        assert!(
            !a.conflicts(&same_point),
            "two insertions at one point are ordered"
        );
        let mut b = Edits::new();
        b.replace(5..7, "p");
        let mut c = Edits::new();
        c.replace(5..7, "q");
        assert!(b.conflicts(&c), "two different replacements of one range");
    }
}
