//! Catching panics from naga (and glsl-lang) per file, without the default hook printing a
//! message and backtrace for a panic the tool reports as an internal error anyway.
//!
//! A process-wide hook is installed once. While a thread runs inside [`catch`], the hook records
//! the message and location for that thread instead of printing; panics anywhere else (other
//! threads, test failures) still go to the hook that was there before.

use std::cell::{Cell, RefCell};
use std::panic::{self, AssertUnwindSafe};
use std::sync::Once;

thread_local! {
    static GUARDED: Cell<bool> = const { Cell::new(false) };
    static LAST: RefCell<Option<String>> = const { RefCell::new(None) };
}

static INSTALL: Once = Once::new();

fn install() {
    INSTALL.call_once(|| {
        let previous = panic::take_hook();
        panic::set_hook(Box::new(move |info| {
            if GUARDED.with(Cell::get) {
                let message = payload_message(info.payload());
                let at = info
                    .location()
                    .map(|l| format!(" at {}:{}", l.file(), l.line()))
                    .unwrap_or_default();
                LAST.with(|l| *l.borrow_mut() = Some(format!("{message}{at}")));
            } else {
                previous(info);
            }
        }));
    });
}

fn payload_message(payload: &(dyn std::any::Any + Send)) -> String {
    if let Some(s) = payload.downcast_ref::<&str>() {
        s.to_string()
    } else if let Some(s) = payload.downcast_ref::<String>() {
        s.clone()
    } else {
        "panic with a non-text payload".to_string()
    }
}

/// Runs `f`; a panic inside becomes `Err(message with location)`.
pub fn catch<R>(f: impl FnOnce() -> R) -> Result<R, String> {
    install();
    let outer = GUARDED.with(|g| g.replace(true));
    let result = panic::catch_unwind(AssertUnwindSafe(f));
    GUARDED.with(|g| g.set(outer));
    result.map_err(|payload| {
        LAST.with(|l| l.borrow_mut().take())
            .unwrap_or_else(|| payload_message(payload.as_ref()))
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn records_message_and_location() {
        let err = catch(|| -> u32 { panic!("Expression [3] is not cached!") }).unwrap_err();
        assert!(
            err.starts_with("Expression [3] is not cached! at "),
            "{err}"
        );
        assert!(err.contains("guard.rs"), "{err}");
        assert_eq!(catch(|| 7).unwrap(), 7);
    }

    #[test]
    fn nested_catches_restore_state() {
        let r = catch(|| {
            let inner = catch(|| -> () { panic!("inner") });
            assert!(inner.unwrap_err().starts_with("inner"));
            1
        });
        assert_eq!(r.unwrap(), 1);
        assert!(!GUARDED.with(Cell::get));
    }
}
