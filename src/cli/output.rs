//! Writing to standard output without panicking when the reader goes away (`| head`).

use std::io::Write;

/// Writes `text` to standard output; a closed pipe ends the output quietly.
pub fn print(text: &str) {
    let mut out = std::io::stdout().lock();
    if out
        .write_all(text.as_bytes())
        .and_then(|()| out.flush())
        .is_err()
    {
        // The reader is gone (or stdout is broken): nothing more can be shown.
    }
}
