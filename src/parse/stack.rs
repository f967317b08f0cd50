//! Threads with room for deep syntax trees.
//!
//! Every entry point that parses ([`check_file`](crate::check::check_file), `fix_file`, the
//! harness, the server's worker) runs its parse through [`with_large_stack`]. Starting a thread
//! with a 1 GiB stack for each of them costs a reservation, a thread start and, once the thread
//! ends, the page faults of a fresh stack the next time; a fuzz input or a keystroke makes
//! several such calls. So the large stack is set up once per thread: a call on a thread that
//! already has one runs in place, and any other thread hands its work to one worker of its own
//! that lives as long as it does.

#[cfg(not(target_arch = "wasm32"))]
use std::cell::{Cell, OnceCell};
#[cfg(not(target_arch = "wasm32"))]
use std::panic::{self, AssertUnwindSafe};
#[cfg(not(target_arch = "wasm32"))]
use std::sync::mpsc;

/// glsl-lang builds (and drops) a chain like `a+a+...+a` as a tree as deep as it is long; 1 GiB
/// of stack holds the deepest tree a [`MAX_FILE_BYTES`](crate::source::MAX_FILE_BYTES) file can
/// produce. The memory is only reserved; pages are touched as the recursion goes.
#[cfg(not(target_arch = "wasm32"))]
const STACK_BYTES: usize = 1 << 30;

/// How much of a large stack may already be in use for a call to still run in place. The
/// entry points are called near the top of their thread's stack, so in practice a call runs in
/// place; one made deeper than this (it would have less room than [`STACK_BYTES`] promises, by
/// more than this slack) gets a fresh thread as before.
#[cfg(not(target_arch = "wasm32"))]
const IN_PLACE_SLACK: usize = 16 << 20;

#[cfg(not(target_arch = "wasm32"))]
thread_local! {
    /// On a thread this module started: the address of a local near the top of its stack; 0
    /// on any other thread.
    static STACK_TOP: Cell<usize> = const { Cell::new(0) };
    /// The worker this (ordinary) thread hands its parses to, started on first use.
    static WORKER: OnceCell<Worker> = const { OnceCell::new() };
}

/// An approximate stack pointer: the address of a local of the caller's frame.
#[inline(never)]
#[cfg(not(target_arch = "wasm32"))]
fn stack_pointer() -> usize {
    let marker = 0u8;
    std::hint::black_box(&marker) as *const u8 as usize
}

/// Marks the calling thread as one with the large stack (its first frame is near the top).
#[cfg(not(target_arch = "wasm32"))]
fn mark_large() {
    STACK_TOP.with(|t| t.set(stack_pointer()));
}

/// Whether a call on this thread can run in place with the room [`STACK_BYTES`] promises.
#[cfg(not(target_arch = "wasm32"))]
fn has_room_here() -> bool {
    let top = STACK_TOP.with(Cell::get);
    // Stacks grow down on every target the tool builds for.
    top != 0 && top.saturating_sub(stack_pointer()) < IN_PLACE_SLACK
}

#[cfg(not(target_arch = "wasm32"))]
type Job = Box<dyn FnOnce() + Send>;

/// A thread with the large stack that runs the jobs of the one thread that owns it, in turn.
/// It ends when its owner does (the sender is dropped with the owner's thread-locals).
#[cfg(not(target_arch = "wasm32"))]
struct Worker {
    jobs: mpsc::Sender<Job>,
}

#[cfg(not(target_arch = "wasm32"))]
impl Worker {
    fn start() -> Worker {
        let (jobs, queue) = mpsc::channel::<Job>();
        std::thread::Builder::new()
            .name("sdf-normals-parse".into())
            .stack_size(STACK_BYTES)
            .spawn(move || {
                mark_large();
                for job in queue {
                    job();
                }
            })
            .expect("spawn parser thread");
        Worker { jobs }
    }
}

/// Runs `f` on a thread with a large stack and returns its result; a panic in `f` is resumed on
/// the caller's thread. On a thread that has the large stack already (one of this module's
/// threads) `f` runs in place; on any other thread it runs on that thread's worker.
#[cfg(not(target_arch = "wasm32"))]
pub fn with_large_stack<T, F>(f: F) -> T
where
    T: Send + 'static,
    F: FnOnce() -> T + Send + 'static,
{
    if has_room_here() {
        return f();
    }
    let (done, result) = mpsc::sync_channel(1);
    let job: Job = Box::new(move || {
        // The panic hook has already run (and printed, or recorded for the guard); catching the
        // unwind here keeps the worker for the next call, and the caller gets the panic back.
        let _ = done.send(panic::catch_unwind(AssertUnwindSafe(f)));
    });
    let mut job = Some(job);
    let sent = WORKER
        .try_with(|w| {
            let worker = w.get_or_init(Worker::start);
            match worker.jobs.send(job.take().expect("not sent yet")) {
                Ok(()) => true,
                Err(mpsc::SendError(back)) => {
                    job = Some(back);
                    false
                }
            }
        })
        .unwrap_or(false);
    if !sent {
        // This thread's worker is gone (its thread-locals are being torn down, or the worker
        // died): a thread for this one call, as before there were workers.
        let job = job.take().expect("the job came back");
        std::thread::Builder::new()
            .name("sdf-normals-parse".into())
            .stack_size(STACK_BYTES)
            .spawn(move || {
                mark_large();
                job();
            })
            .expect("spawn parser thread")
            .join()
            .expect("the job catches its own panic");
    }
    match result.recv().expect("every job sends its result") {
        Ok(v) => v,
        Err(panic) => panic::resume_unwind(panic),
    }
}

/// WebAssembly has no threads to start (`std::thread::spawn` panics on
/// `wasm32-unknown-unknown`): `f` runs in place, on the stack the module was linked with
/// (`.cargo/config.toml` sets its size for that target; see docs/playground.md).
#[cfg(target_arch = "wasm32")]
pub fn with_large_stack<T, F>(f: F) -> T
where
    T: Send + 'static,
    F: FnOnce() -> T + Send + 'static,
{
    f()
}

/// Maps `f` over `items` on `threads` worker threads (at least one), each with the same large
/// stack as [`with_large_stack`], and returns the results in input order. A panic in `f` is
/// resumed on the caller's thread.
#[cfg(feature = "native")]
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
        .start_handler(|_| mark_large())
        .build()
        .expect("start worker threads");
    pool.install(|| items.par_iter().map(&f).collect())
}

#[cfg(test)]
mod tests {
    use super::with_large_stack;
    use std::thread::{self, ThreadId};

    /// Recurses `frames` times through frames of about `pad` bytes, then calls `at_bottom`.
    fn deep<R>(frames: usize, at_bottom: &dyn Fn() -> R) -> R {
        let pad = std::hint::black_box([frames as u8; 4096]);
        if frames == 0 {
            at_bottom()
        } else {
            let r = deep(frames - 1, at_bottom);
            std::hint::black_box(pad[frames % 4096]);
            r
        }
    }

    fn here() -> ThreadId {
        thread::current().id()
    }

    #[test]
    fn an_ordinary_thread_reuses_one_worker_and_nested_calls_run_in_place() {
        // A fresh thread, so no other test's calls share its worker.
        thread::spawn(|| {
            let caller = here();
            let (first, nested) = with_large_stack(|| (here(), with_large_stack(here)));
            let second = with_large_stack(here);
            assert_ne!(first, caller, "runs on a thread with the large stack");
            assert_eq!(first, second, "the worker is started once per thread");
            assert_eq!(first, nested, "a call on the worker runs in place");
            // The worker's stack is the large one: 8,192 frames of 4 KiB is 32 MiB.
            assert_eq!(with_large_stack(|| deep(8192, &|| 7)), 7);
        })
        .join()
        .unwrap();
    }

    #[test]
    fn a_panic_comes_back_to_the_caller_and_the_worker_stays() {
        thread::spawn(|| {
            let worker = with_large_stack(here);
            let caught = std::panic::catch_unwind(|| with_large_stack(|| panic!("in the parse")));
            let payload = caught.expect_err("the panic is resumed here");
            assert_eq!(payload.downcast_ref::<&str>(), Some(&"in the parse"));
            assert_eq!(with_large_stack(here), worker);
        })
        .join()
        .unwrap();
    }

    #[test]
    fn a_call_deep_in_a_large_stack_gets_a_fresh_one() {
        thread::spawn(|| {
            let (worker, below) = with_large_stack(|| {
                // 32 MiB down, more than the slack a call may run in place with.
                (here(), deep(8192, &|| with_large_stack(here)))
            });
            assert_ne!(worker, below);
        })
        .join()
        .unwrap();
    }

    #[test]
    fn pool_threads_run_calls_in_place() {
        let items: Vec<u64> = (0..8).collect();
        for (outer, inner) in
            super::map_on_large_stacks(&items, 2, |_| (here(), with_large_stack(here)))
        {
            assert_eq!(outer, inner);
        }
    }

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
