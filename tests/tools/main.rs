//! The tests that need a program from outside the Rust toolchain: Neovim, zsh, fish, Tint,
//! pre-commit and Chromium (verify's browser backends, the playground page). Each finds its program at run time; when it is missing, the test is
//! reported as `ignored` in the summary, with the program and how to get it on its line, never
//! as `ok`.
//! With `CI=true` (as `.ci/run` sets) a missing program that `.ci/run` installs is a failure
//! instead, so CI cannot pass without running them. Tint is not a Debian package, so CI cannot
//! install it: without it the Tint test is ignored in CI too, saying so.
//!
//! This binary has its own harness (libtest-mimic, `harness = false` in Cargo.toml) because
//! libtest decides what is ignored when it compiles (`#[ignore]`), not when the test runs: a
//! test that returns early for a missing program is counted as passed.
//!
//! No `#[test]` here: without libtest it would never run. A test is a function in one of the
//! modules, listed in [`TESTS`] with the program it needs.

mod browser;
mod nvim;
mod playground;
mod pre_commit;
mod shells;
#[path = "../support/mod.rs"]
mod support;
mod tint;
#[path = "../support/tint_gaps.rs"]
mod tint_gaps;

use std::path::{Path, PathBuf};

use libtest_mimic::{Arguments, Failed, Trial};

/// A program some tests need.
struct Tool {
    /// The executable's name, looked up on `PATH`.
    program: &'static str,
    /// An environment variable that may name the executable instead.
    env: Option<&'static str>,
    /// Whether `.ci/run` installs it, so that with `CI=true` a missing one is a failure.
    ci_installs: bool,
    /// How to get it.
    install: &'static str,
}

const NVIM: Tool = Tool {
    program: "nvim",
    env: None,
    ci_installs: true,
    install: "apt-get install neovim",
};
const ZSH: Tool = Tool {
    program: "zsh",
    env: None,
    ci_installs: true,
    install: "apt-get install zsh",
};
const FISH: Tool = Tool {
    program: "fish",
    env: None,
    ci_installs: true,
    install: "apt-get install fish",
};
const PRE_COMMIT: Tool = Tool {
    program: "pre-commit",
    env: None,
    ci_installs: true,
    install: "apt-get install pre-commit, or pip install pre-commit",
};
const TINT: Tool = Tool {
    program: "tint",
    env: Some("TINT"),
    ci_installs: false,
    install: "not a Debian package (Debian's `tint` is a game): build the `tint` executable \
              from Dawn's source and put it on PATH or name it in $TINT",
};

const CHROMIUM: Tool = Tool {
    program: "chromium",
    env: Some("SDF_NORMALS_CHROMIUM"),
    ci_installs: true,
    install: "apt-get install chromium",
};

/// One test: its name, the program it needs, and the test, given that program's path.
struct Test {
    name: &'static str,
    tool: &'static Tool,
    run: fn(&Path),
}

const TESTS: &[Test] = &[
    Test {
        name: "browser::a_correct_rewrite_is_the_same_on_every_backend",
        tool: &CHROMIUM,
        run: browser::a_correct_rewrite_is_the_same_on_every_backend,
    },
    Test {
        name: "browser::a_flipped_vertex_is_different_on_every_backend",
        tool: &CHROMIUM,
        run: browser::a_flipped_vertex_is_different_on_every_backend,
    },
    Test {
        name: "browser::the_backends_render_the_same_picture_of_textured_scenes",
        tool: &CHROMIUM,
        run: browser::the_backends_render_the_same_picture_of_textured_scenes,
    },
    Test {
        name: "browser::the_browsers_flips_are_excused_on_their_own_normal_probe",
        tool: &CHROMIUM,
        run: browser::the_browsers_flips_are_excused_on_their_own_normal_probe,
    },
    Test {
        name: "browser::a_lost_webgl_context_is_unverified_with_the_reason",
        tool: &CHROMIUM,
        run: browser::a_lost_webgl_context_is_unverified_with_the_reason,
    },
    Test {
        name: "browser::a_name_webgl2_reserves_is_reported_per_backend",
        tool: &CHROMIUM,
        run: browser::a_name_webgl2_reserves_is_reported_per_backend,
    },
    Test {
        name: "browser::a_shader_that_never_ends_is_unverified_and_leaves_no_browser",
        tool: &CHROMIUM,
        run: browser::a_shader_that_never_ends_is_unverified_and_leaves_no_browser,
    },
    Test {
        name: "playground::the_page_checks_fixes_and_renders_the_quick_start_fixture",
        tool: &CHROMIUM,
        run: playground::the_page_checks_fixes_and_renders_the_quick_start_fixture,
    },
    Test {
        name: "nvim::neovim_shows_the_findings_and_applies_the_sn201_quick_fix",
        tool: &NVIM,
        run: nvim::neovim_shows_the_findings_and_applies_the_sn201_quick_fix,
    },
    Test {
        name: "shells::zsh_registers_the_completion_for_the_command",
        tool: &ZSH,
        run: shells::zsh_registers_the_completion_for_the_command,
    },
    Test {
        name: "shells::fish_completes_through_the_script",
        tool: &FISH,
        run: shells::fish_completes_through_the_script,
    },
    Test {
        name: "tint::tint_accepts_the_wgsl_of_every_fixture",
        tool: &TINT,
        run: tint::tint_accepts_the_wgsl_of_every_fixture,
    },
    Test {
        name: "tint::naga_alone_fails_tint_on_each_gap",
        tool: &TINT,
        run: tint::naga_alone_fails_tint_on_each_gap,
    },
    Test {
        name: "tint::the_uniformity_opt_out_is_written_exactly_where_tint_needs_it",
        tool: &TINT,
        run: tint::the_uniformity_opt_out_is_written_exactly_where_tint_needs_it,
    },
    Test {
        name: "pre_commit::the_documented_configuration_commits_through_real_pre_commit",
        tool: &PRE_COMMIT,
        run: pre_commit::the_documented_configuration_commits_through_real_pre_commit,
    },
];

/// Where `tool` is: the file its environment variable names, else the first `program` on
/// `PATH` that is an executable file.
fn locate(tool: &Tool) -> Option<PathBuf> {
    use std::os::unix::fs::PermissionsExt;
    let executable = |p: &Path| {
        std::fs::metadata(p).is_ok_and(|m| m.is_file() && m.permissions().mode() & 0o111 != 0)
    };
    if let Some(path) = tool.env.and_then(std::env::var_os).map(PathBuf::from) {
        return executable(&path).then_some(path);
    }
    std::env::split_paths(&std::env::var_os("PATH")?)
        .map(|dir| dir.join(tool.program))
        .find(|p| executable(p))
}

fn missing(tool: &Tool) -> String {
    let place = match tool.env {
        Some(var) => format!("on PATH nor at ${var}"),
        None => "on PATH".to_string(),
    };
    format!("`{}` is not {place} ({})", tool.program, tool.install)
}

/// Without libtest, a `#[test]` function in this binary is compiled out and never runs: a test
/// added here that way would pass without a word. It belongs in [`TESTS`].
fn no_libtest_attributes() -> Result<(), Failed> {
    let attribute = concat!("#[", "test]");
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/tools");
    let mut found = Vec::new();
    for entry in std::fs::read_dir(&dir).map_err(|e| format!("{}: {e}", dir.display()))? {
        let path = entry.map_err(|e| e.to_string())?.path();
        let text = std::fs::read_to_string(&path).unwrap_or_default();
        for (n, line) in text.lines().enumerate() {
            if line.trim_start().starts_with(attribute) {
                found.push(format!("{}:{}", path.display(), n + 1));
            }
        }
    }
    if found.is_empty() {
        Ok(())
    } else {
        Err(format!(
            "{attribute} never runs in tests/tools (its own harness): list the test in TESTS \
             in tests/tools/main.rs instead:\n{}",
            found.join("\n")
        )
        .into())
    }
}

fn main() {
    let args = Arguments::from_args();
    let ci = std::env::var("CI").is_ok_and(|v| v == "true");
    let mut skipped = Vec::new();
    let mut trials: Vec<Trial> = TESTS
        .iter()
        .map(|t| match locate(t.tool) {
            Some(path) => Trial::test(t.name, move || {
                (t.run)(&path);
                Ok(())
            }),
            None if ci && t.tool.ci_installs => {
                let why = format!("{}; CI=true, and .ci/run installs it", missing(t.tool));
                Trial::test(t.name, move || Err(Failed::from(why)))
            }
            None => {
                let why = missing(t.tool);
                skipped.push((t.name, why.clone()));
                // Run anyway (`--ignored`), it fails with the reason rather than passing.
                Trial::test(t.name, move || Err(Failed::from(why)))
                    .with_ignored_flag(true)
                    .with_kind(format!("needs {}", t.tool.program))
            }
        })
        .collect();
    trials.push(Trial::test(
        "no_libtest_attributes_here_that_would_never_run",
        no_libtest_attributes,
    ));
    let conclusion = libtest_mimic::run(&args, trials);
    // The summary counts them as ignored; these lines, past the summary, say why.
    for (name, why) in &skipped {
        if args.filter.as_deref().is_none_or(|f| name.contains(f)) {
            println!("skipped {name}: {why}");
        }
    }
    conclusion.exit();
}
