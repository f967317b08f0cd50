//! Shader source files as the user has them: loading with clear errors, and byte offset to
//! line/column mapping.
//!
//! Every position the tool reports is a byte offset into one of these files' original text;
//! everything derived (the composed text glsl-lang parses, the harness naga compiles) maps back
//! here through a [`MappedText`](compose::MappedText), and an edit of such a text
//! ([`edit::Edits`]) keeps that map through moved and rewritten code.

pub mod compose;
pub mod edit;
pub mod expansion;
pub mod int_literals;
pub mod keyword_names;
pub mod lex;
pub mod macro_alias;
pub mod macro_nesting;
pub mod struct_shadow;
pub mod token_edit;

use std::fmt;
use std::path::{Path, PathBuf};

pub use compose::{Composed, Origin, Repair};

/// Shaders on Shadertoy are at most a few hundred KB; anything far larger is generated or not a
/// shader, and glsl-lang's parse time and memory grow with it.
pub const MAX_FILE_BYTES: usize = 4 * 1024 * 1024;

const BOM: &str = "\u{feff}";

/// One shader file: its display name and its exact text (a UTF-8 BOM, CRLF line ends and all).
#[derive(Debug, Clone)]
pub struct SourceFile {
    name: String,
    text: String,
    line_starts: Vec<usize>,
}

/// Why a file could not be read as shader source.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum LoadError {
    Io {
        path: PathBuf,
        message: String,
    },
    TooLarge {
        path: PathBuf,
        bytes: u64,
    },
    NotUtf8 {
        path: PathBuf,
        line: usize,
        column: usize,
    },
    Binary {
        path: PathBuf,
        line: usize,
        column: usize,
    },
}

impl fmt::Display for LoadError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            LoadError::Io { path, message } => write!(f, "{}: {message}", path.display()),
            LoadError::TooLarge { path, bytes } => write!(
                f,
                "{}: file is {:.1} MB, larger than the {} MB limit for one shader",
                path.display(),
                *bytes as f64 / 1e6,
                MAX_FILE_BYTES / (1024 * 1024)
            ),
            LoadError::NotUtf8 { path, line, column } => write!(
                f,
                "{}:{line}:{column}: not UTF-8 text (invalid byte sequence here)",
                path.display()
            ),
            LoadError::Binary { path, line, column } => write!(
                f,
                "{}:{line}:{column}: binary file (NUL byte here), not GLSL source",
                path.display()
            ),
        }
    }
}

impl std::error::Error for LoadError {}

impl LoadError {
    /// The message without the path and position (for printers that show those themselves).
    pub fn reason(&self) -> String {
        match self {
            LoadError::Io { message, .. } => message.clone(),
            LoadError::TooLarge { bytes, .. } => format!(
                "file is {:.1} MB, larger than the {} MB limit for one shader",
                *bytes as f64 / 1e6,
                MAX_FILE_BYTES / (1024 * 1024)
            ),
            LoadError::NotUtf8 { .. } => "not UTF-8 text (invalid byte sequence here)".into(),
            LoadError::Binary { .. } => "binary file (NUL byte here), not GLSL source".into(),
        }
    }
}

/// `text` with every run of whitespace, line breaks included, as one space, and none at either
/// end: code or a driver's report quoted on one line of a message. Here, at the bottom, so
/// that every layer that quotes text can call it.
pub fn collapse_whitespace(text: &str) -> String {
    text.split_whitespace().collect::<Vec<_>>().join(" ")
}

impl SourceFile {
    /// A file from text already in memory (stdin, tests, library callers).
    pub fn new(name: impl Into<String>, text: impl Into<String>) -> SourceFile {
        let text = text.into();
        let line_starts = line_starts(&text);
        SourceFile {
            name: name.into(),
            text,
            line_starts,
        }
    }

    /// Reads a file, rejecting what is not shader text with a positioned error.
    #[cfg(feature = "native")]
    pub fn load(path: &Path) -> Result<SourceFile, LoadError> {
        let io_err = |e: std::io::Error| LoadError::Io {
            path: path.to_path_buf(),
            message: e.to_string(),
        };
        let meta = std::fs::metadata(path).map_err(io_err)?;
        if meta.is_dir() {
            return Err(LoadError::Io {
                path: path.to_path_buf(),
                message: "is a directory".into(),
            });
        }
        if meta.len() > MAX_FILE_BYTES as u64 {
            return Err(LoadError::TooLarge {
                path: path.to_path_buf(),
                bytes: meta.len(),
            });
        }
        let bytes = std::fs::read(path).map_err(io_err)?;
        Self::from_bytes(path.display().to_string(), bytes, path)
    }

    /// Reads standard input as a file named `<stdin>`, with the same size limit and checks as
    /// [`load`](Self::load) (at most one byte past the limit is read).
    #[cfg(feature = "native")]
    pub fn read_stdin() -> Result<SourceFile, LoadError> {
        use std::io::Read;
        let path = Path::new("<stdin>");
        let mut bytes = Vec::new();
        std::io::stdin()
            .take(MAX_FILE_BYTES as u64 + 1)
            .read_to_end(&mut bytes)
            .map_err(|e| LoadError::Io {
                path: path.to_path_buf(),
                message: e.to_string(),
            })?;
        Self::from_bytes("<stdin>".into(), bytes, path)
    }

    /// Validates raw bytes as shader text; `path` only names the file in errors.
    pub fn from_bytes(name: String, bytes: Vec<u8>, path: &Path) -> Result<SourceFile, LoadError> {
        if bytes.len() > MAX_FILE_BYTES {
            return Err(LoadError::TooLarge {
                path: path.to_path_buf(),
                bytes: bytes.len() as u64,
            });
        }
        let text = match String::from_utf8(bytes) {
            Ok(text) => text,
            Err(e) => {
                let valid = e.utf8_error().valid_up_to();
                let prefix = String::from_utf8_lossy(&e.as_bytes()[..valid]).into_owned();
                let (line, column) = SourceFile::new("", prefix.clone()).line_col(prefix.len());
                return Err(LoadError::NotUtf8 {
                    path: path.to_path_buf(),
                    line,
                    column,
                });
            }
        };
        let file = SourceFile::new(name, text);
        if let Some(nul) = file.text.find('\0') {
            let (line, column) = file.line_col(nul);
            return Err(LoadError::Binary {
                path: path.to_path_buf(),
                line,
                column,
            });
        }
        Ok(file)
    }

    pub fn name(&self) -> &str {
        &self.name
    }

    pub fn text(&self) -> &str {
        &self.text
    }

    pub fn has_bom(&self) -> bool {
        self.text.starts_with(BOM)
    }

    /// `true` when most line ends are CRLF, so generated lines should use it too.
    pub fn uses_crlf(&self) -> bool {
        let crlf = self.text.matches("\r\n").count();
        crlf > 0 && crlf * 2 >= self.line_starts.len().saturating_sub(1)
    }

    pub fn line_ending(&self) -> &'static str {
        if self.uses_crlf() {
            "\r\n"
        } else {
            "\n"
        }
    }

    /// 1-based line and column (in characters, as rustc counts) of a byte offset. A BOM is not a
    /// column: editors do not show it.
    pub fn line_col(&self, offset: usize) -> (usize, usize) {
        let offset = offset.min(self.text.len());
        let line = match self.line_starts.binary_search(&offset) {
            Ok(i) => i,
            Err(i) => i - 1,
        };
        let mut start = self.line_starts[line];
        if line == 0 && self.has_bom() && offset >= BOM.len() {
            start = BOM.len();
        }
        let column = self.text[start..floor_char_boundary(&self.text, offset)]
            .chars()
            .count()
            + 1;
        (line + 1, column)
    }

    /// Byte range of a 1-based line, without its line end.
    pub fn line_range(&self, line: usize) -> std::ops::Range<usize> {
        let start = self.line_starts[line - 1];
        let end = self
            .line_starts
            .get(line)
            .copied()
            .unwrap_or(self.text.len());
        let mut text_end = end;
        let bytes = self.text.as_bytes();
        while text_end > start && matches!(bytes[text_end - 1], b'\n' | b'\r') {
            text_end -= 1;
        }
        start..text_end
    }

    pub fn line_count(&self) -> usize {
        self.line_starts.len()
    }

    /// The text of a byte range, clamped to the file and to character boundaries.
    pub fn slice(&self, range: std::ops::Range<usize>) -> &str {
        let end = floor_char_boundary(&self.text, range.end.min(self.text.len()));
        let start = floor_char_boundary(&self.text, range.start.min(end));
        &self.text[start..end]
    }
}

/// The identifiers of a piece of GLSL text, in order (runs of letters, digits and `_` that do
/// not start with a digit). Comments are not skipped: callers use this to find names a text
/// may refer to, where a false positive only makes them more careful.
pub fn identifiers(text: &str) -> impl Iterator<Item = &str> {
    text.split(|c: char| !(c.is_ascii_alphanumeric() || c == '_'))
        .filter(|w| !w.is_empty() && !w.starts_with(|c: char| c.is_ascii_digit()))
}

fn line_starts(text: &str) -> Vec<usize> {
    std::iter::once(0)
        .chain(text.match_indices('\n').map(|(i, _)| i + 1))
        .collect()
}

pub(crate) fn floor_char_boundary(text: &str, mut offset: usize) -> usize {
    while offset > 0 && !text.is_char_boundary(offset) {
        offset -= 1;
    }
    offset
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn line_col_counts_characters_and_skips_bom() {
        let f = SourceFile::new("a", "\u{feff}ab\nµx\r\ny");
        assert_eq!(f.line_col(3), (1, 1));
        assert_eq!(f.line_col(4), (1, 2));
        assert_eq!(f.line_col(6), (2, 1));
        assert_eq!(f.line_col(8), (2, 2), "µ is one column");
        assert_eq!(f.line_col(11), (3, 1));
        assert_eq!(f.line_range(2), 6..9);
    }

    #[test]
    fn rejects_invalid_utf8_with_position() {
        let err =
            SourceFile::from_bytes("x".into(), b"ok\nab\xff".to_vec(), Path::new("x")).unwrap_err();
        assert_eq!(
            err,
            LoadError::NotUtf8 {
                path: "x".into(),
                line: 2,
                column: 3
            }
        );
    }

    #[test]
    fn rejects_nul_bytes_as_binary() {
        let err = SourceFile::from_bytes("x".into(), b"a\0".to_vec(), Path::new("x")).unwrap_err();
        assert!(matches!(
            err,
            LoadError::Binary {
                line: 1,
                column: 2,
                ..
            }
        ));
    }

    #[test]
    fn identifiers_skip_numbers_and_punctuation() {
        let ids: Vec<&str> = identifiers("0.001*t + e.xyy*map(p, 2u) // k_1").collect();
        assert_eq!(ids, ["t", "e", "xyy", "map", "p", "k_1"]);
    }

    #[test]
    fn detects_crlf() {
        assert!(SourceFile::new("a", "a\r\nb\r\nc").uses_crlf());
        assert!(!SourceFile::new("a", "a\nb\r\nc\n").uses_crlf());
    }
}
