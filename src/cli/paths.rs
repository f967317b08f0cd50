//! Which files a command works on: files as given, directories searched for shader extensions,
//! `-` for standard input.

use std::path::{Path, PathBuf};

/// Extensions searched for in directories.
pub const SHADER_EXTENSIONS: &[&str] = &["glsl", "frag", "fs", "fsh", "shader"];

/// One input.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Input {
    Stdin,
    /// A file and whether it was named explicitly (vs found in a directory).
    File {
        path: PathBuf,
        explicit: bool,
    },
}

/// A path that gave no input, and why.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct PathError {
    pub path: PathBuf,
    pub message: String,
}

/// Expands the command-line paths in order; directories are walked depth-first in sorted
/// order, skipping hidden entries.
pub fn expand(paths: &[PathBuf]) -> (Vec<Input>, Vec<PathError>) {
    let mut inputs = Vec::new();
    let mut errors = Vec::new();
    for p in paths {
        if p.as_os_str() == "-" {
            inputs.push(Input::Stdin);
            continue;
        }
        match std::fs::metadata(p) {
            Err(e) => errors.push(PathError {
                path: p.clone(),
                message: if e.kind() == std::io::ErrorKind::NotFound {
                    "no such file or directory".into()
                } else {
                    e.to_string()
                },
            }),
            Ok(m) if m.is_dir() => {
                let before = inputs.len();
                walk(p, &mut inputs, &mut errors);
                if inputs.len() == before {
                    errors.push(PathError {
                        path: p.clone(),
                        message: format!(
                            "directory has no shader files (*.{})",
                            SHADER_EXTENSIONS.join(", *.")
                        ),
                    });
                }
            }
            Ok(_) => inputs.push(Input::File {
                path: p.clone(),
                explicit: true,
            }),
        }
    }
    (inputs, errors)
}

fn walk(dir: &Path, inputs: &mut Vec<Input>, errors: &mut Vec<PathError>) {
    let entries = match std::fs::read_dir(dir) {
        Ok(e) => e,
        Err(e) => {
            errors.push(PathError {
                path: dir.to_path_buf(),
                message: e.to_string(),
            });
            return;
        }
    };
    let mut paths: Vec<PathBuf> = entries.filter_map(|e| e.ok().map(|e| e.path())).collect();
    paths.sort();
    for p in paths {
        let hidden = p
            .file_name()
            .and_then(|n| n.to_str())
            .is_some_and(|n| n.starts_with('.'));
        if hidden {
            continue;
        }
        if p.is_dir() {
            walk(&p, inputs, errors);
        } else if is_shader(&p) {
            inputs.push(Input::File {
                path: p,
                explicit: false,
            });
        }
    }
}

pub fn is_shader(p: &Path) -> bool {
    p.extension()
        .and_then(|e| e.to_str())
        .is_some_and(|e| SHADER_EXTENSIONS.iter().any(|x| x.eq_ignore_ascii_case(e)))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn walks_directories_for_shader_extensions_in_order() {
        let d = tempfile::tempdir().unwrap();
        std::fs::create_dir(d.path().join("sub")).unwrap();
        std::fs::create_dir(d.path().join(".git")).unwrap();
        for f in ["b.frag", "a.glsl", "notes.txt", "sub/c.fs", ".git/x.glsl"] {
            std::fs::write(d.path().join(f), "").unwrap();
        }
        let (inputs, errors) = expand(&[d.path().to_path_buf()]);
        assert!(errors.is_empty());
        let names: Vec<String> = inputs
            .iter()
            .map(|i| match i {
                Input::File { path, .. } => {
                    path.strip_prefix(d.path()).unwrap().display().to_string()
                }
                Input::Stdin => "-".into(),
            })
            .collect();
        assert_eq!(names, ["a.glsl", "b.frag", "sub/c.fs"]);
    }

    #[test]
    fn reports_missing_paths_and_empty_directories() {
        let d = tempfile::tempdir().unwrap();
        let (_, errors) = expand(&[d.path().join("nope.glsl"), d.path().to_path_buf()]);
        assert_eq!(errors.len(), 2);
        assert_eq!(errors[0].message, "no such file or directory");
        assert!(errors[1]
            .message
            .starts_with("directory has no shader files"));
    }
}
