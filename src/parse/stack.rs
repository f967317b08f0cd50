//! A thread with room for deep syntax trees.

/// glsl-lang builds (and drops) a chain like `a+a+...+a` as a tree as deep as it is long; 1 GiB
/// of stack holds the deepest tree a [`MAX_FILE_BYTES`](crate::source::MAX_FILE_BYTES) file can
/// produce. The memory is only reserved; pages are touched as the recursion goes.
const STACK_BYTES: usize = 1 << 30;

/// Runs `f` on a fresh thread with a large stack and returns its result; a panic in `f` is
/// resumed on the caller's thread.
pub fn with_large_stack<T, F>(f: F) -> T
where
    T: Send + 'static,
    F: FnOnce() -> T + Send + 'static,
{
    let handle = std::thread::Builder::new()
        .name("sdf-normals-parse".into())
        .stack_size(STACK_BYTES)
        .spawn(f)
        .expect("spawn parser thread");
    match handle.join() {
        Ok(v) => v,
        Err(panic) => std::panic::resume_unwind(panic),
    }
}
