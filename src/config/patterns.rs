//! `include` and `exclude` patterns, in the `.gitignore` style described in [`super`].

use std::ops::Range;

use globset::{GlobBuilder, GlobSet, GlobSetBuilder};

/// A compiled pattern list; an empty one matches nothing.
#[derive(Debug, Clone, Default)]
pub struct Patterns {
    /// Patterns that match files and directories.
    any: Option<GlobSet>,
    /// Patterns written with a trailing `/`: directories (and so everything below them).
    dirs: Option<GlobSet>,
}

impl Patterns {
    /// Compiles patterns given with their spans; `Err` carries the bad pattern's span.
    pub fn new<'a>(
        patterns: impl IntoIterator<Item = (&'a str, Range<usize>)>,
    ) -> Result<Patterns, (Range<usize>, String)> {
        let (mut any, mut dirs) = (GlobSetBuilder::new(), GlobSetBuilder::new());
        let (mut any_n, mut dirs_n) = (0, 0);
        for (pattern, span) in patterns {
            let dir_only = pattern.ends_with('/');
            let body = pattern.trim_end_matches('/');
            let anchored = body.contains('/');
            let body = body.trim_start_matches('/');
            if body.is_empty() {
                return Err((span, format!("`{pattern}` matches nothing")));
            }
            let base = if anchored {
                body.to_string()
            } else {
                format!("**/{body}")
            };
            let builder = if dir_only { &mut dirs } else { &mut any };
            // A match of a directory covers the files below it.
            for glob in [base.clone(), format!("{base}/**")] {
                let g = GlobBuilder::new(&glob)
                    .literal_separator(true)
                    .build()
                    .map_err(|e| (span.clone(), format!("bad pattern `{pattern}`: {e}")))?;
                builder.add(g);
            }
            if dir_only {
                dirs_n += 1;
            } else {
                any_n += 1;
            }
        }
        let build = |b: GlobSetBuilder, n: usize| -> Option<GlobSet> {
            (n > 0).then(|| b.build().expect("each glob compiled on its own"))
        };
        Ok(Patterns {
            any: build(any, any_n),
            dirs: build(dirs, dirs_n),
        })
    }

    /// Whether `rel` (a `/`-separated relative path) matches; a directory-only pattern matches
    /// a directory itself when `is_dir`, and every path below a directory.
    pub fn matches(&self, rel: &str, is_dir: bool) -> bool {
        if self.any.as_ref().is_some_and(|g| g.is_match(rel)) {
            return true;
        }
        let Some(dirs) = &self.dirs else {
            return false;
        };
        if is_dir && dirs.is_match(rel) {
            return true;
        }
        // Below a matching directory: test each ancestor of the path.
        let mut at = 0;
        while let Some(i) = rel[at..].find('/') {
            if dirs.is_match(&rel[..at + i]) {
                return true;
            }
            at += i + 1;
        }
        false
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn p(list: &[&str]) -> Patterns {
        Patterns::new(list.iter().map(|s| (*s, 0..0))).unwrap()
    }

    #[test]
    fn names_match_at_any_depth() {
        let x = p(&["*.frag", "generated"]);
        assert!(x.matches("a.frag", false));
        assert!(x.matches("deep/er/a.frag", false));
        assert!(!x.matches("a.glsl", false));
        assert!(x.matches("src/generated", true));
        assert!(x.matches("src/generated/x.glsl", false));
    }

    #[test]
    fn slashes_anchor_at_the_root() {
        let x = p(&["shaders/*.glsl", "/top.glsl"]);
        assert!(x.matches("shaders/a.glsl", false));
        assert!(!x.matches("shaders/sub/a.glsl", false), "* stops at /");
        assert!(!x.matches("other/shaders/a.glsl", false));
        assert!(x.matches("top.glsl", false));
        assert!(!x.matches("sub/top.glsl", false));
        assert!(p(&["shaders/**/*.glsl"]).matches("shaders/a/b/c.glsl", false));
    }

    #[test]
    fn trailing_slash_means_directories() {
        let x = p(&["vendor/"]);
        assert!(x.matches("vendor", true));
        assert!(!x.matches("vendor", false), "a file named vendor");
        assert!(x.matches("vendor/a.glsl", false));
        assert!(x.matches("lib/vendor/a.glsl", false));
    }

    #[test]
    fn bad_patterns_are_errors_with_their_span() {
        let e = Patterns::new([("ok", 0..2), ("a[", 5..9)]).unwrap_err();
        assert_eq!(e.0, 5..9);
        assert!(e.1.contains("a["), "{}", e.1);
        assert!(Patterns::new([("/", 1..2)]).is_err());
    }
}
