//! Which files a command works on: files as given, directories searched for shader extensions,
//! `-` for standard input.

use std::collections::{HashMap, HashSet};
use std::path::{Path, PathBuf};
use std::sync::Arc;

use clap::Args;
use sdf_normals::config::{Config, ConfigError, Resolver};
use sdf_normals::source::SourceFile;

/// Extensions searched for in directories.
pub const SHADER_EXTENSIONS: &[&str] = &["glsl", "frag", "fs", "fsh", "shader"];

/// One input.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Input {
    Stdin,
    /// A file and whether it was named explicitly (vs found in a directory).
    File {
        path: PathBuf,
        explicit: bool,
    },
}

/// A path that gave no input, and why.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct PathError {
    pub path: PathBuf,
    pub message: String,
    /// The line and column in `path` the message is about (a malformed export, a manifest).
    pub position: Option<(usize, usize)>,
}

impl From<super::multipass::ShaderError> for PathError {
    fn from(e: super::multipass::ShaderError) -> PathError {
        PathError {
            path: tidy(&e.path),
            message: e.message,
            position: e.position,
        }
    }
}

impl PathError {
    fn new(path: &Path, message: impl Into<String>) -> PathError {
        PathError {
            path: path.to_path_buf(),
            message: message.into(),
            position: None,
        }
    }

    /// `PATH:LINE:COL: message`, or `PATH: message`.
    pub fn describe(&self) -> String {
        match self.position {
            Some((l, c)) => format!("{}:{l}:{c}: {}", self.path.display(), self.message),
            None => format!("{}: {}", self.path.display(), self.message),
        }
    }
}

/// An input and the configuration that governs it.
#[derive(Debug, Clone)]
pub struct Target {
    pub input: Input,
    pub config: Arc<Config>,
    /// The Common tab it is checked with ([`attach_commons`]).
    pub common: Option<Arc<SourceFile>>,
    /// The pass of a whole shader it is (a JSON export's, or a file of a shader folder).
    pub pass: Option<Arc<super::multipass::PassTarget>>,
}

/// Where configuration comes from (`check`, `fix`, `emit`, `verify`, `measure`, `server`).
#[derive(Debug, Args)]
pub struct ConfigArgs {
    /// Use this configuration file for every input instead of looking for `sdf-normals.toml`
    /// above each file.
    #[arg(long, value_name = "PATH", conflicts_with = "no_config")]
    pub config: Option<PathBuf>,
    /// Ignore configuration files: built-in defaults and command-line flags only.
    #[arg(long)]
    pub no_config: bool,
}

impl ConfigArgs {
    /// [`expand`] with the configuration these flags name; standard input is governed by the
    /// configuration of `stdin_name` (the file an editor is piping, `--stdin-filename`) when
    /// given, else by the working directory's.
    pub fn expand(
        &self,
        paths: &[PathBuf],
        stdin_name: Option<&Path>,
    ) -> Result<(Vec<Target>, Vec<PathError>), ConfigError> {
        let mut resolver = self.resolver()?;
        let (mut targets, errors) = expand(paths, &mut resolver)?;
        if let Some(name) = stdin_name {
            for t in targets.iter_mut().filter(|t| t.input == Input::Stdin) {
                t.config = resolver.for_path(name, false)?;
            }
        }
        Ok((targets, errors))
    }

    /// What `check` and `fix` run on: the targets `paths` name ([`ConfigArgs::expand`]), each
    /// with its Common tab (`common`, the `--common FILE`, for all when given, else its
    /// configuration's: [`attach_commons`]), and the paths that cannot be read. `None` when
    /// `--common`, a configuration or a path cannot be read, said on standard error.
    pub fn targets(
        &self,
        paths: &[PathBuf],
        common: Option<&Path>,
        stdin_name: Option<&Path>,
    ) -> Option<(Vec<Target>, Vec<PathError>)> {
        let found = load_common(common).and_then(|common| {
            let (targets, errors) = self
                .expand(paths, stdin_name)
                .map_err(|e| format!("error: {e}"))?;
            let targets =
                attach_commons(targets, common, stdin_name).map_err(|e| format!("error: {e}"))?;
            Ok((targets, errors))
        });
        found.map_err(|line| eprintln!("{line}")).ok()
    }

    pub fn resolver(&self) -> Result<Resolver, ConfigError> {
        let cwd = std::env::current_dir().unwrap_or_else(|_| PathBuf::from("."));
        match (&self.config, self.no_config) {
            (Some(p), _) => Resolver::fixed(p),
            (None, true) => Ok(Resolver::defaults(&cwd)),
            (None, false) => Ok(Resolver::discover(&cwd)),
        }
    }
}

/// The paths of `check` and `fix`: as ruff, no path means the current directory, or the
/// editor's buffer (standard input) when it names one (`editor`: `--stdin-filename` given).
pub fn or_default(paths: &mut Vec<PathBuf>, editor: bool) {
    if paths.is_empty() {
        paths.push(PathBuf::from(if editor { "-" } else { "." }));
    }
}

/// `path` as it should be printed and put in diffs: without `.` components (`./a/b.glsl` and
/// `a/./b.glsl` are `a/b.glsl`), so `check .` names files as `check a` would and `fix --diff .`
/// writes `a/a/b.glsl`, which `git apply` accepts (it rejects `a/./b.glsl`). `..` is kept: it
/// may cross a symbolic link, so dropping it could name another file.
pub fn tidy(path: &Path) -> PathBuf {
    let tidy: PathBuf = path
        .components()
        .filter(|c| !matches!(c, std::path::Component::CurDir))
        .collect();
    if tidy.as_os_str().is_empty() {
        PathBuf::from(".")
    } else {
        tidy
    }
}

/// Loads the `--common FILE` of `check`, `fix` and `measure`; `Err` is the line to print.
pub fn load_common(path: Option<&Path>) -> Result<Option<SourceFile>, String> {
    path.map(|p| SourceFile::load(p).map_err(|e| format!("error: --common {e}")))
        .transpose()
}

/// Gives every target its Common tab: `--common FILE` (`cli`) for all when given, else the
/// one its configuration resolves ([`Config::common_for`]: `[common]`, then `NAME.common.EXT`
/// or `common.EXT` beside it; standard input uses `stdin_name`'s). A Common tab that another
/// target is checked with is dropped from the targets: its normal functions are reported with
/// those passes. One that no target uses is still checked on its own, so a hook that is given
/// only the Common file still lints the normal functions in it, and need not find one there.
pub fn attach_commons(
    targets: Vec<Target>,
    cli: Option<SourceFile>,
    stdin_name: Option<&Path>,
) -> Result<Vec<Target>, ConfigError> {
    if let Some(cli) = cli {
        let cli = Arc::new(cli);
        return Ok(targets
            .into_iter()
            .map(|t| Target {
                // A JSON export's own Common pass wins: it is that shader's tab.
                common: t.common.or_else(|| Some(cli.clone())),
                ..t
            })
            .collect());
    }
    // Loaded once each: every pass of a directory shares one.
    let mut loaded: HashMap<PathBuf, Arc<SourceFile>> = HashMap::new();
    let mut used: HashSet<PathBuf> = HashSet::new();
    let mut out = Vec::with_capacity(targets.len());
    for mut t in targets {
        if t.common.is_some() {
            // A pass of a JSON export, with the export's Common pass.
            out.push(t);
            continue;
        }
        let path = match &t.input {
            Input::File { path, .. } => Some(path.as_path()),
            Input::Stdin => stdin_name,
        };
        if let Some(tab) = path.map(|p| t.config.common_for(p)).transpose()?.flatten() {
            let key = std::fs::canonicalize(&tab.path).unwrap_or_else(|_| tab.path.clone());
            let file = match loaded.get(&key) {
                Some(f) => f.clone(),
                None => {
                    let f = Arc::new(tab.load()?);
                    loaded.insert(key.clone(), f.clone());
                    f
                }
            };
            used.insert(key);
            t.common = Some(file);
        }
        out.push(t);
    }
    if !used.is_empty() {
        out.retain(|t| match &t.input {
            Input::File { path, .. } => {
                !std::fs::canonicalize(path).is_ok_and(|p| used.contains(&p))
            }
            Input::Stdin => true,
        });
    }
    // A Common tab checked on its own need not have a normal function, even when named: it
    // is a library of the passes, not a pass.
    for t in &mut out {
        if let Input::File { path, explicit } = &mut t.input {
            if *explicit && t.config.is_common_tab(path) {
                *explicit = false;
            }
        }
    }
    Ok(out)
}

/// Expands the command-line paths in order; directories are walked depth-first in sorted
/// order, skipping hidden entries and what the governing configuration excludes.
pub fn expand(
    paths: &[PathBuf],
    resolver: &mut Resolver,
) -> Result<(Vec<Target>, Vec<PathError>), ConfigError> {
    let mut targets = Vec::new();
    let mut errors = Vec::new();
    for p in paths {
        if p.as_os_str() == "-" {
            let cwd = std::env::current_dir().unwrap_or_else(|_| PathBuf::from("."));
            targets.push(Target {
                input: Input::Stdin,
                config: resolver.for_path(&cwd, true)?,
                common: None,
                pass: None,
            });
            continue;
        }
        match std::fs::metadata(p) {
            Err(e) => errors.push(PathError::new(
                p,
                if e.kind() == std::io::ErrorKind::NotFound {
                    "no such file or directory".into()
                } else {
                    e.to_string()
                },
            )),
            Ok(m) if m.is_dir() => {
                let config = resolver.for_path(p, true)?;
                if config.excludes(p, true) {
                    continue;
                }
                let before = targets.len();
                let errors_before = errors.len();
                let mut excluded = 0;
                walk(p, resolver, &mut targets, &mut errors, &mut excluded)?;
                if targets.len() == before && excluded == 0 && errors.len() == errors_before {
                    errors.push(PathError::new(
                        p,
                        format!(
                            "directory has no shader files (*.{})",
                            SHADER_EXTENSIONS.join(", *.")
                        ),
                    ));
                }
            }
            Ok(_) => {
                let config = resolver.for_path(p, false)?;
                if !config.excludes(p, false) {
                    push_file(p, true, config, &mut targets, &mut errors);
                }
            }
        }
    }
    Ok((targets, errors))
}

fn walk(
    dir: &Path,
    resolver: &mut Resolver,
    targets: &mut Vec<Target>,
    errors: &mut Vec<PathError>,
    excluded: &mut usize,
) -> Result<(), ConfigError> {
    let entries = match std::fs::read_dir(dir) {
        Ok(e) => e,
        Err(e) => {
            errors.push(PathError::new(dir, e.to_string()));
            return Ok(());
        }
    };
    // A shader folder that cannot be read is one error, and none of its passes is a target:
    // `fix` writes nothing to a shader it cannot read whole.
    let config = resolver.for_path(dir, true)?;
    if let Err(e) = super::multipass::folder_passes(dir, &config) {
        errors.push(e.into());
        return Ok(());
    }
    let mut paths: Vec<PathBuf> = entries.filter_map(|e| e.ok().map(|e| e.path())).collect();
    paths.sort();
    for p in paths {
        let hidden = p
            .file_name()
            .and_then(|n| n.to_str())
            .is_some_and(|n| n.starts_with('.'));
        if hidden {
            continue;
        }
        let is_dir = p.is_dir();
        let config = resolver.for_path(&p, is_dir)?;
        if config.excludes(&p, is_dir) {
            *excluded += 1;
        } else if is_dir {
            walk(&p, resolver, targets, errors, excluded)?;
        } else if config.includes(&p, is_shader(&p)) {
            push_file(&p, false, config, targets, errors);
        }
    }
    Ok(())
}

/// The targets of one file: itself (the pass it is, in a shader folder), or each pass of a
/// JSON export; an export or a shader folder that cannot be read is one error.
fn push_file(
    p: &Path,
    explicit: bool,
    config: Arc<Config>,
    targets: &mut Vec<Target>,
    errors: &mut Vec<PathError>,
) {
    let path = tidy(p);
    let found = if sdf_normals::multipass::is_export(p) {
        super::multipass::export_passes(&path).map(|passes| {
            passes
                .into_iter()
                .map(|p| Target {
                    // A pass with no normal function is not an error: the Image pass of a
                    // shader that marches in a buffer is often post-processing alone.
                    input: Input::File {
                        path: path.clone(),
                        explicit: false,
                    },
                    config: config.clone(),
                    common: p.common,
                    pass: Some(p.pass),
                })
                .collect()
        })
    } else {
        super::multipass::folder_pass(&path, &config).map(|pass| {
            vec![Target {
                input: Input::File {
                    path: path.clone(),
                    explicit,
                },
                config,
                common: None,
                pass,
            }]
        })
    };
    match found {
        Ok(t) => targets.extend(t),
        Err(e) => errors.push(e.into()),
    }
}

pub fn is_shader(p: &Path) -> bool {
    p.extension()
        .and_then(|e| e.to_str())
        .is_some_and(|e| SHADER_EXTENSIONS.iter().any(|x| x.eq_ignore_ascii_case(e)))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn walks_directories_for_shader_extensions_in_order() {
        let d = tempfile::tempdir().unwrap();
        std::fs::create_dir(d.path().join("sub")).unwrap();
        std::fs::create_dir(d.path().join(".git")).unwrap();
        for f in ["b.frag", "a.glsl", "notes.txt", "sub/c.fs", ".git/x.glsl"] {
            std::fs::write(d.path().join(f), "").unwrap();
        }
        let mut r = Resolver::defaults(d.path());
        let (inputs, errors) = expand(&[d.path().to_path_buf()], &mut r).unwrap();
        assert!(errors.is_empty());
        let names = names(&inputs, d.path());
        assert_eq!(names, ["a.glsl", "b.frag", "sub/c.fs"]);
    }

    /// The targets' paths below `root`, `-` for standard input.
    fn names(targets: &[Target], root: &Path) -> Vec<String> {
        targets
            .iter()
            .map(|t| match &t.input {
                Input::File { path, .. } => path.strip_prefix(root).unwrap().display().to_string(),
                Input::Stdin => "-".into(),
            })
            .collect()
    }

    #[test]
    fn tidy_drops_dot_components_only() {
        assert_eq!(tidy(Path::new("./a/./b.glsl")), Path::new("a/b.glsl"));
        assert_eq!(tidy(Path::new(".")), Path::new("."));
        assert_eq!(tidy(Path::new("../x/b.glsl")), Path::new("../x/b.glsl"));
        assert_eq!(tidy(Path::new("/abs/./b.glsl")), Path::new("/abs/b.glsl"));
    }

    #[test]
    fn reports_missing_paths_and_empty_directories() {
        let d = tempfile::tempdir().unwrap();
        let mut r = Resolver::defaults(d.path());
        let (_, errors) = expand(
            &[d.path().join("nope.glsl"), d.path().to_path_buf()],
            &mut r,
        )
        .unwrap();
        assert_eq!(errors.len(), 2);
        assert_eq!(errors[0].message, "no such file or directory");
        assert!(errors[1]
            .message
            .starts_with("directory has no shader files"));
    }

    #[test]
    fn configuration_excludes_and_includes() {
        let d = tempfile::tempdir().unwrap();
        for dir in ["vendor", "src", "src/gen"] {
            std::fs::create_dir(d.path().join(dir)).unwrap();
        }
        for f in [
            "vendor/v.glsl",
            "src/a.glsl",
            "src/b.comp",
            "src/gen/g.glsl",
            "top.glsl",
        ] {
            std::fs::write(d.path().join(f), "").unwrap();
        }
        std::fs::write(
            d.path().join("sdf-normals.toml"),
            "include = [\"*.glsl\", \"*.comp\"]\nexclude = [\"vendor/\", \"src/gen\"]\n",
        )
        .unwrap();
        let mut r = Resolver::discover(d.path());
        let explicit = d.path().join("vendor/v.glsl");
        let (targets, errors) = expand(&[d.path().to_path_buf(), explicit], &mut r).unwrap();
        assert!(errors.is_empty(), "{errors:?}");
        let names = names(&targets, d.path());
        assert_eq!(names, ["src/a.glsl", "src/b.comp", "top.glsl"]);
    }
}
