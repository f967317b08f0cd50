//! `sdf-normals completions SHELL` and `sdf-normals man`: generated from the clap definition,
//! so they never drift from the real flags.

use std::path::{Path, PathBuf};

use clap::{Args, CommandFactory};
use clap_complete::{Generator, Shell};

use super::{Cli, EXIT_ERROR, EXIT_OK};

#[derive(Debug, Args)]
pub struct CompletionsArgs {
    /// The shell to complete for.
    #[arg(value_enum)]
    pub shell: Shell,
    /// Write the script into this directory, under the name the shell looks for
    /// (`_sdf-normals` for zsh, `sdf-normals.fish`, `sdf-normals.bash`, ...), creating
    /// the directory if needed, instead of printing it.
    #[arg(long, value_name = "DIR")]
    pub out_dir: Option<PathBuf>,
}

#[derive(Debug, Args)]
pub struct ManArgs {
    /// Write one page per subcommand (`sdf-normals.1`, `sdf-normals-check.1`, ...) into this
    /// directory instead of printing the main page.
    #[arg(long, value_name = "DIR")]
    pub out_dir: Option<PathBuf>,
}

pub fn run_completions(args: CompletionsArgs) -> i32 {
    let script = completion_script(args.shell);
    let Some(dir) = args.out_dir else {
        super::output::print(&script);
        return EXIT_OK;
    };
    let file = dir.join(args.shell.file_name("sdf-normals"));
    match create_dir(&dir).and_then(|()| {
        std::fs::write(&file, script).map_err(|e| format!("{}: {e}", file.display()))
    }) {
        Ok(()) => {
            eprintln!("wrote {}", file.display());
            EXIT_OK
        }
        Err(e) => {
            eprintln!("error: {e}");
            EXIT_ERROR
        }
    }
}

/// `--out-dir` names where the files should end up: a folder that does not exist yet is made,
/// as `mkdir -p` would.
fn create_dir(dir: &Path) -> Result<(), String> {
    std::fs::create_dir_all(dir).map_err(|e| format!("{}: {e}", dir.display()))
}

/// The bin name clap_complete's bash generator gets: without the hyphen. For a hyphenated
/// name it derives the subcommand state (`sdf__normals__subcmd__check`) and the case labels
/// that test it (`sdf__subcmd__normals__subcmd__check`) differently, so no subcommand's
/// options ever complete; with an underscore both agree.
const BASH_BIN_NAME: &str = "sdf_normals";

/// The completion script for `shell`.
pub fn completion_script(shell: Shell) -> String {
    let mut cmd = Cli::command();
    let mut buf = Vec::new();
    if shell != Shell::Bash {
        clap_complete::generate(shell, &mut cmd, "sdf-normals", &mut buf);
        return String::from_utf8_lossy(&buf).into_owned();
    }
    clap_complete::generate(shell, &mut cmd, BASH_BIN_NAME, &mut buf);
    let script = String::from_utf8_lossy(&buf);
    // The function keeps the underscore name; the command it is registered for is the real one.
    // Only the `complete -F` lines name the command: the script matches the command word as
    // `$1`, whatever it is called.
    script
        .lines()
        .map(|line| match line.strip_suffix(BASH_BIN_NAME) {
            Some(head) if line.trim_start().starts_with("complete -F") => {
                format!("{head}sdf-normals\n")
            }
            _ => format!("{line}\n"),
        })
        .collect()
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
        Some(dir) => {
            if let Err(e) = create_dir(&dir) {
                eprintln!("error: {e}");
                return EXIT_ERROR;
            }
            match clap_mangen::generate_to(cmd, &dir) {
                Ok(()) => {
                    eprintln!("wrote the man pages to {}", dir.display());
                    EXIT_OK
                }
                Err(e) => {
                    eprintln!("error: writing man pages to {}: {e}", dir.display());
                    EXIT_ERROR
                }
            }
        }
    }
}
