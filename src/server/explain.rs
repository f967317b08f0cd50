//! The rules' `explain` text, reachable from the editor: as Markdown in hovers over a finding,
//! and as files the diagnostics' `codeDescription` links open (the project publishes no web
//! documentation to link to, so the server writes one file per rule under the temporary
//! directory at start-up).

use std::collections::HashMap;
use std::path::Path;

use lsp_types::Url;

use crate::rules;

/// The text `sdf-normals explain CODE` prints, for a rule code or name.
pub fn markdown(code: &str) -> Option<String> {
    rules::explain(code)
}

/// Per rule code, the URI of a file holding its explanation.
#[derive(Debug, Default, Clone)]
pub struct Links {
    by_code: HashMap<&'static str, Url>,
}

impl Links {
    /// Writes one `CODE.md` per rule into `dir`; a rule whose file cannot be written just has no
    /// link (the hover still shows its text).
    pub fn write(dir: &Path) -> Links {
        let mut by_code = HashMap::new();
        if std::fs::create_dir_all(dir).is_err() {
            return Links { by_code };
        }
        for rule in rules::ALL {
            let path = dir.join(format!("{}.md", rule.code()));
            let Some(text) = markdown(rule.code()) else {
                continue;
            };
            let written = std::fs::read_to_string(&path).is_ok_and(|t| t == text)
                || std::fs::write(&path, &text).is_ok();
            let abs = std::path::absolute(&path).unwrap_or(path);
            if let (true, Ok(uri)) = (written, Url::from_file_path(abs)) {
                by_code.insert(rule.code(), uri);
            }
        }
        Links { by_code }
    }

    /// Where the files go by default: one directory per tool version, shared by every server.
    pub fn default_dir() -> std::path::PathBuf {
        std::env::temp_dir().join(format!("sdf-normals-{}-explain", env!("CARGO_PKG_VERSION")))
    }

    pub fn get(&self, code: &str) -> Option<Url> {
        self.by_code.get(code).cloned()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_rule_gets_a_file_with_its_explanation() {
        let d = tempfile::tempdir().unwrap();
        let links = Links::write(d.path());
        for rule in rules::ALL {
            let uri = links.get(rule.code()).expect("a link per rule");
            let text = std::fs::read_to_string(uri.to_file_path().unwrap()).unwrap();
            assert!(text.starts_with(&format!("# {} ({})", rule.code(), rule.name())));
            assert!(text.contains(rule.explanation().trim_end()));
        }
        assert!(links.get("parse").is_none());
    }
}
