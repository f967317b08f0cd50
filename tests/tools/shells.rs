//! The zsh and fish completion scripts, loaded by the shells themselves. (bash is always there:
//! tests/cli_ruff.rs completes through its script.)

use std::path::Path;
use std::process::{Command, Output};

const BIN: &str = env!("CARGO_BIN_EXE_sdf-normals");

fn script(shell: &str) -> String {
    let o = Command::new(BIN)
        .args(["completions", shell])
        .output()
        .unwrap();
    assert!(o.status.success());
    String::from_utf8(o.stdout).unwrap()
}

fn text(o: &Output) -> String {
    format!(
        "{}{}",
        String::from_utf8_lossy(&o.stdout),
        String::from_utf8_lossy(&o.stderr)
    )
}

/// zsh parses the script, and `compinit` finds it on `fpath` and registers it for the command.
pub fn zsh_registers_the_completion_for_the_command(zsh: &Path) {
    let d = tempfile::tempdir().unwrap();
    let file = d.path().join("_sdf-normals");
    std::fs::write(&file, script("zsh")).unwrap();
    let o = Command::new(zsh).arg("-n").arg(&file).output().unwrap();
    assert!(o.status.success(), "zsh -n: {}", text(&o));
    let o = Command::new(zsh)
        .arg("-f")
        .arg("-c")
        .arg(format!(
            "fpath=({dir} $fpath); autoload -U compinit; compinit -u -d {dir}/zcompdump; \
             print -r -- ${{_comps[sdf-normals]}}",
            dir = d.path().display()
        ))
        .env("HOME", d.path())
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", text(&o));
    assert_eq!(String::from_utf8_lossy(&o.stdout).trim(), "_sdf-normals");
}

/// fish sources the script and completes subcommands, flags and flag values through it.
pub fn fish_completes_through_the_script(fish: &Path) {
    let d = tempfile::tempdir().unwrap();
    let file = d.path().join("sdf-normals.fish");
    std::fs::write(&file, script("fish")).unwrap();
    let complete = |line: &str| -> Vec<String> {
        let o = Command::new(fish)
            .arg("--no-config")
            .arg("-c")
            .arg(format!("source {}; complete -C '{line}'", file.display()))
            .env("HOME", d.path())
            .env("XDG_CONFIG_HOME", d.path())
            .env("XDG_DATA_HOME", d.path())
            .output()
            .unwrap();
        assert!(o.status.success(), "{line}: {}", text(&o));
        // Each candidate is `word<TAB>description`.
        String::from_utf8_lossy(&o.stdout)
            .lines()
            .map(|l| l.split('\t').next().unwrap().to_string())
            .collect()
    };
    assert!(
        complete("sdf-normals ch").contains(&"check".to_string()),
        "{:?}",
        complete("sdf-normals ch")
    );
    assert_eq!(complete("sdf-normals check --form"), ["--format"]);
    let formats = complete("sdf-normals check --format ");
    for f in ["human", "concise", "json", "sarif", "github"] {
        assert!(formats.contains(&f.to_string()), "{f}: {formats:?}");
    }
    assert_eq!(complete("sdf-normals fix --di"), ["--diff"]);
}
