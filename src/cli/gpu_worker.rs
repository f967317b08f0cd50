//! `sdf-normals __gpu-worker`: the child side of the GPU watchdog (hidden; see
//! `sdf_normals::gpu::Worker`).

/// Reads one job from stdin, writes the answer to stdout, returns the exit code.
pub fn run_worker() -> i32 {
    sdf_normals::gpu::serve_worker(&mut std::io::stdin().lock(), &mut std::io::stdout().lock())
}
