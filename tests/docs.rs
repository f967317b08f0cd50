//! The README and `docs/` hold together: every relative link and `#anchor` leads to a page and a
//! heading that exist, every repository path they name in backticks exists, and every page is
//! reachable from the README. (What the pages claim about the tool is tested where the tool is:
//! `tests/cli_ruff.rs` holds the SN201 numbers to `docs/benchmark.md`, and so on.)

use std::path::{Path, PathBuf};

const ROOT: &str = env!("CARGO_MANIFEST_DIR");

/// README.md and every page under docs/.
fn pages() -> Vec<PathBuf> {
    let root = Path::new(ROOT);
    let mut pages = vec![root.join("README.md")];
    let mut docs: Vec<PathBuf> = std::fs::read_dir(root.join("docs"))
        .expect("docs/ exists")
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "md"))
        .collect();
    docs.sort();
    assert!(docs.len() >= 10, "only {} pages under docs/", docs.len());
    pages.extend(docs);
    pages
}

/// The lines of `text` outside fenced code blocks, with their line numbers.
fn prose_lines(text: &str) -> Vec<(usize, &str)> {
    let mut fenced = false;
    let mut out = Vec::new();
    for (i, line) in text.lines().enumerate() {
        if line.trim_start().starts_with("```") {
            fenced = !fenced;
            continue;
        }
        if !fenced {
            out.push((i + 1, line));
        }
    }
    out
}

/// `line` without its code spans (`vec2[](...)` is code, not a link).
fn without_code(line: &str) -> String {
    line.split('`').step_by(2).collect::<Vec<_>>().join(" ")
}

/// The targets of the markdown links `[text](target)` on a line, outside code spans.
fn links(line: &str) -> Vec<String> {
    let line = without_code(line);
    let mut out = Vec::new();
    let mut rest = line.as_str();
    while let Some(at) = rest.find("](") {
        let after = &rest[at + 2..];
        match after.find(')') {
            Some(end) => {
                out.push(after[..end].to_string());
                rest = &after[end..];
            }
            None => break,
        }
    }
    out
}

/// GitHub's anchor for a heading: lower case, punctuation other than `-` and `_` dropped,
/// spaces turned into `-`.
fn slug(heading: &str) -> String {
    heading
        .trim()
        .to_lowercase()
        .chars()
        .filter(|c| c.is_alphanumeric() || *c == ' ' || *c == '-' || *c == '_')
        .map(|c| if c == ' ' { '-' } else { c })
        .collect()
}

fn anchors(text: &str) -> Vec<String> {
    prose_lines(text)
        .into_iter()
        .filter_map(|(_, l)| l.strip_prefix('#'))
        .map(|l| slug(l.trim_start_matches('#')))
        .collect()
}

fn rel(p: &Path) -> String {
    p.strip_prefix(ROOT).unwrap_or(p).display().to_string()
}

#[test]
fn every_link_in_the_docs_leads_to_a_page_and_heading_that_exist() {
    let mut broken = Vec::new();
    let mut checked = 0;
    for page in pages() {
        let text = std::fs::read_to_string(&page).unwrap();
        for (n, line) in prose_lines(&text) {
            for target in links(line) {
                if target.contains("://") || target.starts_with("mailto:") {
                    continue;
                }
                checked += 1;
                let (file, anchor) = match target.as_str().split_once('#') {
                    Some((f, a)) => (f, Some(a)),
                    None => (target.as_str(), None),
                };
                let dest = if file.is_empty() {
                    page.clone()
                } else {
                    page.parent().unwrap().join(file)
                };
                if !dest.exists() {
                    broken.push(format!("{}:{n}: {target}: no such file", rel(&page)));
                    continue;
                }
                if let Some(anchor) = anchor {
                    let there = std::fs::read_to_string(&dest).unwrap_or_default();
                    if !anchors(&there).iter().any(|a| a == anchor) {
                        broken.push(format!(
                            "{}:{n}: {target}: {} has no heading #{anchor}",
                            rel(&page),
                            rel(&dest)
                        ));
                    }
                }
            }
        }
    }
    assert!(
        checked > 20,
        "only {checked} links found: the scan is broken"
    );
    assert!(broken.is_empty(), "broken links:\n{}", broken.join("\n"));
}

#[test]
fn every_repository_path_the_docs_name_exists() {
    let prefixes = [
        "src/",
        "tests/",
        "fixtures/",
        "benches/",
        "glsl/",
        "fuzz/",
        ".ci/",
        "docs/",
    ];
    let mut missing = Vec::new();
    let mut checked = 0;
    for page in pages() {
        let text = std::fs::read_to_string(&page).unwrap();
        for (n, line) in prose_lines(&text) {
            // Backticked spans: the odd-numbered pieces between backticks.
            for span in line.split('`').skip(1).step_by(2) {
                if !prefixes.iter().any(|p| span.starts_with(p))
                    || span.contains([' ', '*', '<', '{'])
                {
                    continue;
                }
                // `tests/verify.rs::name` and `file.rs:12` name a place in a file.
                let path = span.split("::").next().unwrap();
                let path = path.split(':').next().unwrap();
                checked += 1;
                // A module may be named by its folder or file without `.rs` (`src/rules/settings`).
                let at = Path::new(ROOT).join(path);
                if !at.exists() && !at.with_extension("rs").exists() {
                    missing.push(format!("{}:{n}: `{span}`", rel(&page)));
                }
            }
        }
    }
    assert!(
        checked > 20,
        "only {checked} paths found: the scan is broken"
    );
    assert!(
        missing.is_empty(),
        "the docs name paths that do not exist:\n{}",
        missing.join("\n")
    );
}

#[test]
fn every_page_is_linked_from_the_readme() {
    let readme = std::fs::read_to_string(Path::new(ROOT).join("README.md")).unwrap();
    let linked: Vec<String> = prose_lines(&readme)
        .into_iter()
        .flat_map(|(_, l)| links(l))
        .collect();
    for page in pages().into_iter().skip(1) {
        let name = format!("docs/{}", page.file_name().unwrap().to_str().unwrap());
        assert!(
            linked
                .iter()
                .any(|t| t.split('#').next() == Some(name.as_str())),
            "README.md does not link {name}"
        );
    }
}

#[test]
fn the_checks_see_what_they_look_for() {
    assert_eq!(slug("sdf-normals.toml"), "sdf-normalstoml");
    assert_eq!(
        slug("Applying measure's trade: `--estimator`"),
        "applying-measures-trade---estimator"
    );
    assert_eq!(links("see [a](b.md#c) and [d](e.md)."), ["b.md#c", "e.md"]);
    assert!(links("`vec2[](...)` passed to `vec2[N]`").is_empty());
    let text = "# Top\n```sh\n# not a heading\n[x](nowhere.md)\n```\n## Next one\n";
    assert_eq!(anchors(text), ["top", "next-one"]);
    assert!(prose_lines(text)
        .iter()
        .all(|(_, l)| !l.contains("nowhere")));
}
