//! The `sdf-normals` command line: one module per subcommand, each turning its arguments into
//! library calls and an exit code.

mod check;
mod emit;
mod explain;
mod fix;
mod fix_grade;
mod generate;
mod gpu_worker;
mod measure;
mod multipass;
mod noqa;
mod output;
mod paths;
mod playground;
mod progress;
mod server;
mod verify;

use clap::{Parser, Subcommand, ValueEnum};

/// Exit code when nothing at or above the failure threshold was found.
pub const EXIT_OK: i32 = 0;
/// Exit code when findings (or pending fixes, for `fix --check`) were reported.
pub const EXIT_FINDINGS: i32 = 1;
/// Exit code for usage, I/O and parse errors.
pub const EXIT_ERROR: i32 = 2;
/// `verify`'s exit code when the comparison could not be made (lavapipe's loop limit cut the
/// renders short where they differ, or a job did not finish within `--timeout`): neither
/// equivalent nor different.
pub const EXIT_UNVERIFIED: i32 = 3;

#[derive(Debug, Parser)]
#[command(
    name = "sdf-normals",
    version,
    about = "Lint, rewrite, compile, verify and measure the normal estimators of Shadertoy raymarching shaders"
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Debug, Subcommand)]
enum Command {
    /// Find normal functions and report mistakes in them.
    Check(check::CheckArgs),
    /// Apply the fixes of check's findings, or change a normal's estimator.
    ///
    /// Safe fixes: unrolled tetrahedra into the anti-inlining loop form (SN201), loop starts to
    /// `ZERO` (SN202, SN203). With --unsafe-fixes also the fixes that change the image on
    /// purpose (SN502, SN503, SN505). With --estimator, a normal rewritten to another estimator.
    Fix(fix::FixArgs),
    /// Compile a Shadertoy pass to SPIR-V or WGSL through naga.
    Emit(emit::EmitArgs),
    /// Render the original and the rewritten shader on the GPU and compare images and normals.
    Verify(verify::VerifyArgs),
    /// Print a rule's documentation.
    Explain(explain::ExplainArgs),
    /// List the rules.
    Rules(explain::RulesArgs),
    /// Measure every estimator's accuracy and cost on the scene and recommend the cheapest.
    Measure(measure::MeasureArgs),
    /// Run the Language Server (LSP over stdio): findings, quick fixes and hovers in the editor.
    Server(server::ServerArgs),
    /// Serve the playground page on 127.0.0.1 (check, fix and emit in WebAssembly, both
    /// renders in WebGL2), or write its files into a folder with --out.
    Playground(playground::PlaygroundArgs),
    /// Print a shell completion script (bash, zsh, fish, elvish, powershell).
    Completions(generate::CompletionsArgs),
    /// Print the man page (roff), or write one per subcommand with --out-dir.
    Man(generate::ManArgs),
}

/// When to colour terminal output.
/// `--format` of `measure` and `verify`: a report for people, or one JSON document.
#[derive(Debug, Clone, Copy, ValueEnum, Default, PartialEq, Eq)]
pub enum HumanOrJson {
    #[default]
    Human,
    Json,
}

#[derive(Debug, Clone, Copy, ValueEnum, Default)]
pub enum ColorChoice {
    #[default]
    Auto,
    Always,
    Never,
}

impl ColorChoice {
    pub fn for_stdout(self) -> termcolor::ColorChoice {
        use std::io::IsTerminal;
        match self {
            ColorChoice::Always => termcolor::ColorChoice::Always,
            ColorChoice::Never => termcolor::ColorChoice::Never,
            ColorChoice::Auto
                if std::io::stdout().is_terminal() && std::env::var_os("NO_COLOR").is_none() =>
            {
                termcolor::ColorChoice::Auto
            }
            ColorChoice::Auto => termcolor::ColorChoice::Never,
        }
    }
}

/// Runs the command line and returns the process exit code.
pub fn main() -> i32 {
    // The GPU watchdog's child; dispatched before clap so it stays out of the public CLI.
    if std::env::args().nth(1).as_deref() == Some(sdf_normals::gpu::WORKER_ARG) {
        return gpu_worker::run_worker();
    }
    let cli = match Cli::try_parse() {
        Ok(cli) => cli,
        Err(e) => {
            let code = if e.use_stderr() { EXIT_ERROR } else { EXIT_OK };
            let _ = e.print();
            return code;
        }
    };
    match cli.command {
        Command::Check(args) => check::run(args),
        Command::Fix(args) => fix::run(args),
        Command::Emit(args) => emit::run(args),
        Command::Verify(args) => verify::run(args),
        Command::Explain(args) => explain::run_explain(args),
        Command::Rules(args) => explain::run_rules(args),
        Command::Measure(args) => measure::run(args),
        Command::Server(args) => server::run(args),
        Command::Playground(args) => playground::run(args),
        Command::Completions(args) => generate::run_completions(args),
        Command::Man(args) => generate::run_man(args),
    }
}
