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

/// Maps `f` over `items` on `threads` worker threads (at least one), each with the same large
/// stack as [`with_large_stack`], and returns the results in input order. A panic in `f` is
/// resumed on the caller's thread.
pub fn map_on_large_stacks<T, R, F>(items: &[T], threads: usize, f: F) -> Vec<R>
where
    T: Sync,
    R: Send,
    F: Fn(&T) -> R + Sync,
{
    use rayon::prelude::*;
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads.max(1))
        .stack_size(STACK_BYTES)
        .thread_name(|i| format!("sdf-normals-worker-{i}"))
        .build()
        .expect("start worker threads");
    pool.install(|| items.par_iter().map(&f).collect())
}

#[cfg(test)]
mod tests {
    #[test]
    fn keeps_input_order_and_uses_deep_stacks() {
        fn depth(n: u64) -> u64 {
            // Frames large enough that 100k of them need far more than the default 2 MiB.
            let pad = std::hint::black_box([n; 16]);
            if n == 0 {
                pad[0]
            } else {
                depth(n - 1) + pad[1] / n.max(1)
            }
        }
        let items: Vec<u64> = (0..64).collect();
        let out = super::map_on_large_stacks(&items, 3, |&i| (i, depth(100_000)));
        assert_eq!(out.iter().map(|x| x.0).collect::<Vec<_>>(), items);
    }
}
