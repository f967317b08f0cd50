fn main() {
    // The GPU watchdog's child; dispatched before clap so it stays out of the public CLI.
    if std::env::args().nth(1).as_deref() == Some(sdf_normals::gpu::WORKER_ARG) {
        std::process::exit(gpu_worker::run_worker());
    }
    std::process::exit(sdf_normals_cli::run());
}

#[path = "cli/mod.rs"]
mod sdf_normals_cli;

#[path = "cli/gpu_worker.rs"]
mod gpu_worker;
