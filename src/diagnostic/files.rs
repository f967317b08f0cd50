//! The [`codespan_reporting::files::Files`] view of a [`SourceSet`], so the terminal renderer
//! counts lines and columns exactly as the JSON output does.

use std::ops::Range;

use codespan_reporting::files::{Error, Files};

use super::SourceSet;
use crate::source::Origin;

impl<'a> Files<'a> for SourceSet<'a> {
    type FileId = Origin;
    type Name = &'a str;
    type Source = &'a str;

    fn name(&'a self, id: Origin) -> Result<&'a str, Error> {
        Ok(self.file(id).name())
    }

    fn source(&'a self, id: Origin) -> Result<&'a str, Error> {
        Ok(self.file(id).text())
    }

    fn line_index(&'a self, id: Origin, byte_index: usize) -> Result<usize, Error> {
        Ok(self.file(id).line_col(byte_index).0 - 1)
    }

    fn column_number(
        &'a self,
        id: Origin,
        _line_index: usize,
        byte_index: usize,
    ) -> Result<usize, Error> {
        Ok(self.file(id).line_col(byte_index).1)
    }

    fn line_range(&'a self, id: Origin, line_index: usize) -> Result<Range<usize>, Error> {
        let file = self.file(id);
        if line_index >= file.line_count() {
            let end = file.text().len();
            return Ok(end..end);
        }
        let mut range = file.line_range(line_index + 1);
        if line_index == 0 && file.has_bom() {
            range.start = range.start.max(3).min(range.end.max(3));
            range.end = range.end.max(range.start);
        }
        // codespan expects the line end included, as its own line tables do.
        let text = file.text().as_bytes();
        while range.end < text.len() && matches!(text[range.end], b'\r' | b'\n') {
            range.end += 1;
            if text[range.end - 1] == b'\n' {
                break;
            }
        }
        Ok(range)
    }
}
