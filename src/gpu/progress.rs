//! Progress reporting for long device work (verify's renders, measure's stages), kept abstract
//! so the library has no terminal dependency: the CLI prints it, tests pass [`NoProgress`].
//! It sits with the GPU layer because device jobs are what takes seconds, and both `verify`
//! and `measure` (above it) report through it.

pub trait Progress: Sync {
    /// A new stage of `total` steps begins.
    fn stage(&self, name: &str, total: u64);
    /// `n` more steps of the current stage are done.
    fn advance(&self, n: u64);
    /// The work is over (before its results are printed): nothing more is shown.
    fn finish(&self) {}
}

pub struct NoProgress;

impl Progress for NoProgress {
    fn stage(&self, _: &str, _: u64) {}
    fn advance(&self, _: u64) {}
}
