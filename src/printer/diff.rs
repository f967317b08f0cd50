//! Unified diffs of a rewrite (`fix --diff`).

use similar::TextDiff;

/// A unified diff between `old` and `new` with three lines of context, labelled with `name`.
pub fn unified(name: &str, old: &str, new: &str) -> String {
    TextDiff::from_lines(old, new)
        .unified_diff()
        .context_radius(3)
        .header(&format!("a/{name}"), &format!("b/{name}"))
        .to_string()
}

#[cfg(test)]
mod tests {
    #[test]
    fn shows_changed_lines_only() {
        let d = super::unified("s.glsl", "a\nb\nc\n", "a\nB\nc\n");
        assert!(
            d.starts_with("--- a/s.glsl\n+++ b/s.glsl\n@@ -1,3 +1,3 @@\n"),
            "{d}"
        );
        assert!(d.contains("-b\n+B\n"));
    }
}
