//! Which Shadertoy Common tab a pass is checked with: the `[common]` table, else the
//! convention of a `NAME.common.EXT` or `common.EXT` beside the pass.

use std::path::{Path, PathBuf};

use serde::Deserialize;

#[cfg(feature = "native")]
use super::ConfigError;
use super::{Config, Patterns};
#[cfg(feature = "native")]
use crate::source::SourceFile;

/// A `[common]` value: a path, or `false` for "no Common tab".
#[derive(Deserialize)]
#[serde(untagged)]
pub(super) enum RawCommon {
    Path(String),
    Off(bool),
}

/// One `[common]` entry.
#[derive(Debug, Clone)]
#[cfg_attr(not(feature = "native"), allow(dead_code))]
pub(super) struct CommonRule {
    /// The pattern as written, to name it in errors.
    pub text: String,
    pub pattern: Patterns,
    /// The Common file (already joined to the configuration's directory); `None` for `false`.
    pub tab: Option<PathBuf>,
    /// Line and column of the value, where a Common file that cannot be read is reported.
    pub position: (usize, usize),
}

/// The Common tab that governs a pass, and where that was decided.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct CommonTab {
    pub path: PathBuf,
    /// The configuration file and the place of the `[common]` value that names it; `None`
    /// when the tab was found by the naming convention.
    pub named_at: Option<(PathBuf, (usize, usize))>,
}

impl CommonTab {
    /// Reads the Common file. A file the configuration names that cannot be read is an error
    /// at that name (the configuration is wrong); one found by the convention exists, so
    /// failing to read it is an error about the file itself.
    #[cfg(feature = "native")]
    pub fn load(&self) -> Result<SourceFile, ConfigError> {
        let shown = display_path(&self.path);
        SourceFile::load(&shown).map_err(|e| match &self.named_at {
            Some((config, position)) => ConfigError {
                path: config.clone(),
                position: Some(*position),
                message: format!("[common] names a Common tab that cannot be read: {e}"),
            },
            None => ConfigError {
                path: shown.clone(),
                position: None,
                message: format!("cannot read this Common tab: {e}"),
            },
        })
    }
}

/// `path` relative to the working directory when it is below it, so messages name a mapped
/// Common file the way they name the passes.
#[cfg(feature = "native")]
pub(super) fn display_path(path: &Path) -> PathBuf {
    let Ok(cwd) = std::env::current_dir() else {
        return path.to_path_buf();
    };
    match std::path::absolute(path)
        .ok()
        .and_then(|abs| abs.strip_prefix(&cwd).ok().map(Path::to_path_buf))
    {
        Some(rel) if !rel.as_os_str().is_empty() => rel,
        _ => path.to_path_buf(),
    }
}

/// Whether a file's name makes it a Common tab by the convention: `common.EXT` or
/// `NAME.common.EXT`.
// Without `native` nothing looks for Common tabs on disk; the configuration still parses
// `[common]`, so a file using it is no error.
#[cfg_attr(not(feature = "native"), allow(dead_code))]
pub fn is_common_name(path: &Path) -> bool {
    let Some(stem) = path.file_stem().and_then(|s| s.to_str()) else {
        return false;
    };
    stem.eq_ignore_ascii_case("common") || stem.to_ascii_lowercase().ends_with(".common")
}

impl Config {
    /// The Common tab `path` is checked with: the `[common]` entry whose pattern matches it
    /// (`false` there means none), else `NAME.common.EXT` beside `NAME.EXT`, else `common.EXT`
    /// beside it. A Common tab has none of its own. Two entries that match the same file and
    /// name different tabs are an error: which one was meant cannot be guessed.
    #[cfg(feature = "native")]
    pub fn common_for(&self, path: &Path) -> Result<Option<CommonTab>, ConfigError> {
        let matching: Vec<&CommonRule> = match self.relative(path) {
            Some(rel) => self
                .common
                .iter()
                .filter(|r| r.pattern.matches(&rel, false))
                .collect(),
            None => Vec::new(),
        };
        if let Some(first) = matching.first() {
            if let Some(other) = matching.iter().find(|r| r.tab != first.tab) {
                return Err(ConfigError {
                    path: self.path.clone().unwrap_or_default(),
                    position: Some(other.position),
                    message: format!(
                        "[common] patterns `{}` and `{}` both match {} and name different Common tabs",
                        first.text,
                        other.text,
                        path.display()
                    ),
                });
            }
            // A pattern that also matches the Common file does not make it its own tab.
            let itself = |tab: &PathBuf| {
                std::fs::canonicalize(tab)
                    .ok()
                    .is_some_and(|t| std::fs::canonicalize(path).is_ok_and(|p| p == t))
            };
            return Ok(first
                .tab
                .as_ref()
                .filter(|t| !itself(t))
                .map(|tab| CommonTab {
                    path: tab.clone(),
                    named_at: Some((self.path.clone().unwrap_or_default(), first.position)),
                }));
        }
        if is_common_name(path) {
            return Ok(None);
        }
        let (Some(stem), Some(ext)) = (
            path.file_stem().and_then(|s| s.to_str()),
            path.extension().and_then(|s| s.to_str()),
        ) else {
            return Ok(None);
        };
        let dir = path.parent().unwrap_or(Path::new(""));
        let found = [format!("{stem}.common.{ext}"), format!("common.{ext}")]
            .into_iter()
            .map(|name| dir.join(name))
            .find(|p| p.is_file());
        Ok(found.map(|path| CommonTab {
            path,
            named_at: None,
        }))
    }
}

impl Config {
    /// Whether `path` is a Common tab rather than a pass: named by the convention, or the
    /// file a `[common]` entry names.
    #[cfg(feature = "native")]
    pub fn is_common_tab(&self, path: &Path) -> bool {
        if is_common_name(path) {
            return true;
        }
        // Canonical paths: `a/../b.glsl` and a link to the file are the same tab.
        let Ok(real) = std::fs::canonicalize(path) else {
            return false;
        };
        self.common
            .iter()
            .filter_map(|r| r.tab.as_ref())
            .any(|t| std::fs::canonicalize(t).is_ok_and(|t| t == real))
    }
}
