//! `sdf-normals completions SHELL` and `sdf-normals man`: generated from the clap definition,
//! so they never drift from the real flags.

use std::path::PathBuf;

use clap::{Args, CommandFactory};
use clap_complete::Shell;

use super::{Cli, EXIT_ERROR, EXIT_OK};

#[derive(Debug, Args)]
pub struct CompletionsArgs {
    /// The shell to complete for.
    #[arg(value_enum)]
    pub shell: Shell,
}

#[derive(Debug, Args)]
pub struct ManArgs {
    /// Write one page per subcommand (`sdf-normals.1`, `sdf-normals-check.1`, ...) into this
    /// directory instead of printing the main page.
    #[arg(long, value_name = "DIR")]
    pub out_dir: Option<PathBuf>,
}

pub fn run_completions(args: CompletionsArgs) -> i32 {
    let mut cmd = Cli::command();
    let mut buf = Vec::new();
    clap_complete::generate(args.shell, &mut cmd, "sdf-normals", &mut buf);
    super::output::print(&String::from_utf8_lossy(&buf));
    EXIT_OK
}

pub fn run_man(args: ManArgs) -> i32 {
    let cmd = Cli::command();
    match args.out_dir {
        None => {
            let mut buf = Vec::new();
            if let Err(e) = clap_mangen::Man::new(cmd).render(&mut buf) {
                eprintln!("error: rendering the man page: {e}");
                return EXIT_ERROR;
            }
            super::output::print(&String::from_utf8_lossy(&buf));
            EXIT_OK
        }
        Some(dir) => match clap_mangen::generate_to(cmd, &dir) {
            Ok(()) => EXIT_OK,
            Err(e) => {
                eprintln!("error: writing man pages to {}: {e}", dir.display());
                EXIT_ERROR
            }
        },
    }
}
