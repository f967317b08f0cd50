//! The `sdf-normals` command line.

use clap::{Parser, Subcommand};

#[derive(Debug, Parser)]
#[command(
    name = "sdf-normals",
    version,
    about = "Lint, rewrite, compile, verify and measure SDF normal estimators in Shadertoy GLSL"
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Debug, Subcommand)]
enum Command {}

/// Runs the command line and returns the process exit code.
pub fn run() -> i32 {
    let cli = Cli::parse();
    match cli.command {}
}
