//! `[shaders."PATH"]`: the channel bindings of a shader folder, written in the configuration
//! instead of a `shadertoy.toml` beside its passes, with the same pass tables and values:
//!
//! ```toml
//! [shaders."scenes/ocean"]            # the folder, relative to this file's directory
//! image.iChannel0 = "buffer_a"
//! buffer_a.iChannel0 = "buffer_a"
//! buffer_a.iChannel1 = "keyboard"
//! ```
//!
//! The bindings are validated where the folder is read, by the same code as a
//! `shadertoy.toml` ([`crate::multipass::folder::read`]), so their errors are the same and
//! point into this file; that the key names a folder is checked when the file is loaded,
//! since nothing else would read a folder that is not there.

use std::path::{Path, PathBuf};

use toml::Spanned;

use super::{line_col, Config, ConfigError};
use crate::multipass::folder::{Bindings, BoundElsewhere};

/// One `[shaders]` entry.
#[derive(Debug, Clone)]
#[cfg_attr(not(feature = "native"), allow(dead_code))]
pub(super) struct ShaderEntry {
    /// The key as written, to name it in errors.
    pub text: String,
    /// The folder, joined to the configuration's directory.
    pub dir: PathBuf,
    /// The byte of the key in the configuration, and its line and column.
    pub offset: usize,
    pub position: (usize, usize),
    pub bindings: Bindings,
}

/// The `[shaders]` entries of a configuration's `text`, keys checked as paths (relative, not
/// empty); `error` makes a positioned error from a span.
pub(super) fn entries(
    raw: std::collections::BTreeMap<Spanned<String>, Bindings>,
    text: &str,
    root: &Path,
    error: impl Fn(Option<std::ops::Range<usize>>, String) -> ConfigError,
) -> Result<Vec<ShaderEntry>, ConfigError> {
    let mut out = Vec::new();
    for (key, bindings) in raw {
        let path = key.get_ref().trim_end_matches('/');
        if path.trim().is_empty() {
            return Err(error(
                Some(key.span()),
                "a [shaders] key is empty: give the folder, relative to this file's directory \
                 (\".\" for the directory itself)"
                    .into(),
            ));
        }
        if Path::new(path).is_absolute() {
            return Err(error(
                Some(key.span()),
                format!(
                    "[shaders] key `{}` is absolute: give the folder relative to this file's \
                     directory",
                    key.get_ref()
                ),
            ));
        }
        out.push(ShaderEntry {
            text: key.get_ref().clone(),
            dir: root.join(path),
            offset: key.span().start,
            position: line_col(text, key.span().start),
            bindings,
        });
    }
    // In the file's order, so that of two keys naming one folder the later one is reported.
    out.sort_by_key(|e| e.offset);
    Ok(out)
}

impl Config {
    /// Checks that each `[shaders]` key names a folder, and that no two name the same one
    /// (`a` and `./a`); called when the file is loaded from disk.
    #[cfg(feature = "native")]
    pub(super) fn check_shader_folders(&self) -> Result<(), ConfigError> {
        let path = self.path.clone().unwrap_or_default();
        let mut seen: Vec<(PathBuf, &ShaderEntry)> = Vec::new();
        for e in &self.shaders {
            let at = |message: String| ConfigError {
                path: path.clone(),
                position: Some(e.position),
                message,
            };
            if !e.dir.is_dir() {
                return Err(at(format!(
                    "[shaders] key `{}` is not a folder: {} {}",
                    e.text,
                    e.dir.display(),
                    if e.dir.exists() {
                        "is a file"
                    } else {
                        "does not exist"
                    }
                )));
            }
            let real = std::fs::canonicalize(&e.dir).map_err(|err| at(err.to_string()))?;
            if let Some((_, first)) = seen.iter().find(|(r, _)| *r == real) {
                return Err(at(format!(
                    "[shaders] keys `{}` and `{}` name the same folder",
                    first.text, e.text
                )));
            }
            seen.push((real, e));
        }
        Ok(())
    }

    /// The channel bindings `[shaders]` gives the folder `dir`, when an entry names it (the
    /// same folder, however the path is spelt). Errors in them point into the configuration,
    /// named relative to the working directory when it is below it (as passes are).
    #[cfg(feature = "native")]
    pub fn shader_folder(&self, dir: &Path) -> Option<ShaderFolder<'_>> {
        if self.shaders.is_empty() {
            return None;
        }
        let real = std::fs::canonicalize(dir).ok()?;
        let entry = self
            .shaders
            .iter()
            .find(|e| std::fs::canonicalize(&e.dir).is_ok_and(|d| d == real))?;
        Some(ShaderFolder {
            file: super::common::display_path(
                self.path
                    .as_deref()
                    .unwrap_or(Path::new(super::FILE_NAMES[0])),
            ),
            entry,
        })
    }
}

/// A `[shaders]` entry found for a folder ([`Config::shader_folder`]).
#[derive(Debug)]
#[cfg_attr(not(feature = "native"), allow(dead_code))]
pub struct ShaderFolder<'a> {
    file: PathBuf,
    entry: &'a ShaderEntry,
}

impl ShaderFolder<'_> {
    /// The bindings, as the folder reader takes them.
    pub fn bound(&self) -> BoundElsewhere<'_> {
        BoundElsewhere {
            file: &self.file,
            bindings: &self.entry.bindings,
            at: self.entry.offset,
        }
    }
}
