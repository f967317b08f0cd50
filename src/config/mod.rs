//! `sdf-normals.toml`: a project's settings, found by walking up from each checked file to the
//! nearest directory that has one (as ruff and rustfmt find theirs).
//!
//! ```toml
//! select = ["SN"]            # rule codes, prefixes or names that run (default: all)
//! ignore = ["SN401"]         # ... that do not; the more specific selector wins
//! fail-on = "warning"        # lowest severity that fails the run: error | warning | hint
//! include = ["*.glsl"]       # files searched for in directories (default: shader extensions)
//! exclude = ["third_party/"] # files and directories never checked or fixed
//!
//! [severity]                 # per-rule severity: error | warning | hint
//! SN103 = "error"
//!
//! [epsilon]                  # the bounds SN101 and SN102 apply
//! min = 1e-5
//! max = 0.05
//!
//! [per-file-ignores]         # pattern = rules not reported in the files it matches
//! "legacy/**" = ["SN201"]
//!
//! [common]                   # pattern = the Shadertoy Common tab of the passes it matches
//! "shaders/ocean/*" = "shaders/ocean/lib.glsl"   # relative to this file's directory
//! "standalone/*" = false     # no Common tab, whatever the convention finds
//!
//! [shaders."scenes/ocean"]   # a shader folder's channel bindings, as its shadertoy.toml's
//! image.iChannel0 = "buffer_a"
//! ```
//!
//! Without a `[common]` pattern that matches, a pass `NAME.EXT` has the Common tab
//! `NAME.common.EXT` beside it when there is one, else `common.EXT` beside it
//! ([`Config::common_for`]).
//!
//! Patterns are matched against the path relative to the configuration file's directory, in
//! the style of `.gitignore`: a pattern without `/` matches a file or directory name at any
//! depth, one with `/` matches from the configuration's directory, `*` stops at `/`, `**`
//! crosses directories, and a trailing `/` matches directories only. `exclude` applies to
//! files named on the command line too, so pre-commit, which names every staged file,
//! honours it.

mod common;
#[cfg(feature = "native")]
mod discover;
mod patterns;
mod shaders;

use std::collections::BTreeMap;
use std::fmt;
use std::path::{Path, PathBuf};

use serde::Deserialize;
use toml::Spanned;

pub use common::CommonTab;
#[cfg(feature = "native")]
pub use discover::Resolver;
pub use patterns::Patterns;
pub use shaders::ShaderFolder;

use crate::diagnostic::Severity;
use crate::rules::settings::{rule_for_override, validate_selector};
use crate::rules::RuleSettings;

/// File names looked for in each directory, in order.
pub const FILE_NAMES: &[&str] = &["sdf-normals.toml", ".sdf-normals.toml"];

/// The settings that apply to one file.
#[derive(Debug, Clone)]
pub struct Config {
    /// The file they were read from; `None` for the built-in defaults.
    pub path: Option<PathBuf>,
    /// The directory patterns are relative to.
    pub root: PathBuf,
    pub rules: RuleSettings,
    pub fail_on: Option<Severity>,
    include: Option<Patterns>,
    exclude: Patterns,
    /// `[per-file-ignores]`: selectors added to `ignore` for the files a pattern matches.
    per_file_ignores: Vec<(Patterns, Vec<String>)>,
    /// `[common]`, in key order.
    common: Vec<common::CommonRule>,
    /// `[shaders]`, in the file's order.
    shaders: Vec<shaders::ShaderEntry>,
}

/// A configuration file that cannot be used.
#[derive(Debug, Clone, PartialEq)]
pub struct ConfigError {
    pub path: PathBuf,
    /// 1-based line and column, when the problem has a place.
    pub position: Option<(usize, usize)>,
    pub message: String,
}

impl fmt::Display for ConfigError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self.position {
            Some((l, c)) => write!(f, "{}:{l}:{c}: {}", self.path.display(), self.message),
            None => write!(f, "{}: {}", self.path.display(), self.message),
        }
    }
}

impl std::error::Error for ConfigError {}

#[derive(Deserialize)]
#[serde(deny_unknown_fields, rename_all = "kebab-case")]
struct RawConfig {
    select: Option<Vec<Spanned<String>>>,
    ignore: Option<Vec<Spanned<String>>>,
    fail_on: Option<Spanned<String>>,
    include: Option<Vec<Spanned<String>>>,
    exclude: Option<Vec<Spanned<String>>>,
    severity: Option<BTreeMap<Spanned<String>, Spanned<String>>>,
    epsilon: Option<RawEpsilon>,
    per_file_ignores: Option<BTreeMap<Spanned<String>, Vec<Spanned<String>>>>,
    common: Option<BTreeMap<Spanned<String>, Spanned<common::RawCommon>>>,
    shaders: Option<BTreeMap<Spanned<String>, crate::multipass::folder::Bindings>>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawEpsilon {
    min: Option<Spanned<f64>>,
    max: Option<Spanned<f64>>,
}

impl Config {
    /// The built-in defaults, with patterns relative to `root`.
    pub fn defaults(root: &Path) -> Config {
        Config {
            path: None,
            root: root.to_path_buf(),
            rules: RuleSettings::default(),
            fail_on: None,
            include: None,
            exclude: Patterns::default(),
            per_file_ignores: Vec::new(),
            common: Vec::new(),
            shaders: Vec::new(),
        }
    }

    /// Reads and validates a configuration file.
    #[cfg(feature = "native")]
    pub fn load(path: &Path) -> Result<Config, ConfigError> {
        let text = std::fs::read_to_string(path).map_err(|e| ConfigError {
            path: path.to_path_buf(),
            position: None,
            message: format!("cannot read the configuration: {e}"),
        })?;
        let root = path
            .parent()
            .filter(|p| !p.as_os_str().is_empty())
            .map(Path::to_path_buf)
            .unwrap_or_else(|| PathBuf::from("."));
        let config = Config::parse(&text, path, &root)?;
        config.check_shader_folders()?;
        Ok(config)
    }

    /// Parses configuration text; `path` names it in errors, `root` anchors its patterns.
    pub fn parse(text: &str, path: &Path, root: &Path) -> Result<Config, ConfigError> {
        let error = |span: Option<std::ops::Range<usize>>, message: String| ConfigError {
            path: path.to_path_buf(),
            position: span.map(|s| line_col(text, s.start)),
            message,
        };
        let raw: RawConfig =
            toml::from_str(text).map_err(|e| error(e.span(), e.message().to_string()))?;
        let mut config = Config::defaults(root);
        config.path = Some(path.to_path_buf());
        let selectors = |list: Option<Vec<Spanned<String>>>| {
            list.unwrap_or_default()
                .into_iter()
                .map(|s| {
                    validate_selector(s.get_ref())
                        .map(|()| s.get_ref().clone())
                        .map_err(|m| error(Some(s.span()), m))
                })
                .collect::<Result<Vec<String>, ConfigError>>()
        };
        if raw.select.is_some() {
            config.rules.select = selectors(raw.select)?;
        }
        config.rules.ignore = selectors(raw.ignore)?;
        if let Some(level) = raw.fail_on {
            config.fail_on = Some(
                Severity::parse(level.get_ref())
                    .ok_or_else(|| error(Some(level.span()), severity_error(level.get_ref())))?,
            );
        }
        for (key, value) in raw.severity.unwrap_or_default() {
            let rule = rule_for_override(key.get_ref()).map_err(|m| error(Some(key.span()), m))?;
            let level = Severity::parse(value.get_ref())
                .ok_or_else(|| error(Some(value.span()), severity_error(value.get_ref())))?;
            config.rules.severity.insert(rule.code(), level);
        }
        if let Some(eps) = raw.epsilon {
            for (bound, target) in [
                (eps.min, &mut config.rules.epsilon.min),
                (eps.max, &mut config.rules.epsilon.max),
            ] {
                if let Some(v) = bound {
                    if !(v.get_ref().is_finite() && *v.get_ref() > 0.0) {
                        return Err(error(
                            Some(v.span()),
                            "an epsilon bound must be a positive number".into(),
                        ));
                    }
                    *target = *v.get_ref();
                }
            }
            if config.rules.epsilon.min >= config.rules.epsilon.max {
                return Err(error(
                    None,
                    format!(
                        "[epsilon] min ({}) must be below max ({})",
                        config.rules.epsilon.min, config.rules.epsilon.max
                    ),
                ));
            }
        }
        let patterns = |list: Vec<Spanned<String>>| {
            Patterns::new(list.iter().map(|p| (p.get_ref().as_str(), p.span())))
                .map_err(|(span, m)| error(Some(span), m))
        };
        if let Some(list) = raw.include {
            config.include = Some(patterns(list)?);
        }
        if let Some(list) = raw.exclude {
            config.exclude = patterns(list)?;
        }
        for (pattern, codes) in raw.per_file_ignores.unwrap_or_default() {
            let compiled = patterns(vec![pattern])?;
            config
                .per_file_ignores
                .push((compiled, selectors(Some(codes))?));
        }
        for (pattern, target) in raw.common.unwrap_or_default() {
            let position = line_col(text, target.span().start);
            let tab = match target.get_ref() {
                common::RawCommon::Path(p) if !p.trim().is_empty() => Some(root.join(p)),
                common::RawCommon::Path(_) => {
                    return Err(error(
                        Some(target.span()),
                        "a Common tab path is empty: give a file, or false for none".into(),
                    ))
                }
                common::RawCommon::Off(false) => None,
                common::RawCommon::Off(true) => {
                    return Err(error(
                        Some(target.span()),
                        "`true` is not a Common tab: give a file, or false for none".into(),
                    ))
                }
            };
            config.common.push(common::CommonRule {
                text: pattern.get_ref().clone(),
                pattern: patterns(vec![pattern])?,
                tab,
                position,
            });
        }
        if let Some(raw) = raw.shaders {
            config.shaders = shaders::entries(raw, text, root, error)?;
        }
        Ok(config)
    }

    /// The rule settings for one file: [`Config::rules`] with the `[per-file-ignores]` whose
    /// pattern matches `path` added to `ignore`.
    pub fn rules_for(&self, path: &Path) -> RuleSettings {
        let mut rules = self.rules.clone();
        if let Some(rel) = self.relative(path) {
            for (pattern, codes) in &self.per_file_ignores {
                if pattern.matches(&rel, false) {
                    rules.ignore.extend(codes.iter().cloned());
                }
            }
        }
        rules
    }

    /// Whether `path` (a file, or a directory when `is_dir`) is excluded.
    pub fn excludes(&self, path: &Path, is_dir: bool) -> bool {
        self.relative(path)
            .is_some_and(|rel| self.exclude.matches(&rel, is_dir))
    }

    /// Whether a file found in a directory is one to check; `default` says whether it is when
    /// no `include` is configured.
    pub fn includes(&self, path: &Path, default: bool) -> bool {
        match &self.include {
            None => default,
            Some(p) => self
                .relative(path)
                .is_some_and(|rel| p.matches(&rel, false)),
        }
    }

    /// `path` relative to the configuration's directory, `/`-separated; `None` outside it.
    fn relative(&self, path: &Path) -> Option<String> {
        let abs = std::path::absolute(path).ok()?;
        let root = std::path::absolute(&self.root).ok()?;
        let rel = abs.strip_prefix(&root).ok()?;
        let parts: Vec<String> = rel
            .components()
            .map(|c| c.as_os_str().to_string_lossy().into_owned())
            .collect();
        (!parts.is_empty()).then(|| parts.join("/"))
    }
}

fn severity_error(got: &str) -> String {
    format!("`{got}` is not a severity: use \"error\", \"warning\" or \"hint\"")
}

fn line_col(text: &str, offset: usize) -> (usize, usize) {
    let mut end = offset.min(text.len());
    while !text.is_char_boundary(end) {
        end -= 1;
    }
    let before = &text[..end];
    let line = before.matches('\n').count() + 1;
    let col = before.rsplit('\n').next().map_or(0, |l| l.chars().count()) + 1;
    (line, col)
}

#[cfg(test)]
mod tests;
