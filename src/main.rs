fn main() {
    std::process::exit(sdf_normals_cli::run());
}

#[path = "cli/mod.rs"]
mod sdf_normals_cli;
