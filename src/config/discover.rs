//! Finding the configuration that governs each file.

use std::collections::HashMap;
use std::path::{Path, PathBuf};
use std::sync::Arc;

use super::{Config, ConfigError, FILE_NAMES};

/// Resolves the configuration for each path, reading each directory's file once.
#[derive(Debug)]
pub enum Resolver {
    /// One configuration for every file (`--config PATH`, or the defaults with `--no-config`).
    Fixed(Arc<Config>),
    /// The nearest configuration file above each file; directories already looked at are
    /// remembered, with the configuration they resolve to.
    Discover {
        cache: HashMap<PathBuf, Arc<Config>>,
        defaults: Arc<Config>,
    },
}

impl Resolver {
    /// Looks for configuration files above each file; `cwd` anchors the defaults' patterns.
    pub fn discover(cwd: &Path) -> Resolver {
        Resolver::Discover {
            cache: HashMap::new(),
            defaults: Arc::new(Config::defaults(cwd)),
        }
    }

    /// Uses one configuration file for everything.
    pub fn fixed(path: &Path) -> Result<Resolver, ConfigError> {
        Ok(Resolver::Fixed(Arc::new(Config::load(path)?)))
    }

    /// Uses the built-in defaults for everything.
    pub fn defaults(cwd: &Path) -> Resolver {
        Resolver::Fixed(Arc::new(Config::defaults(cwd)))
    }

    /// The configuration for a file (or, for a directory, for what is inside it).
    pub fn for_path(&mut self, path: &Path, is_dir: bool) -> Result<Arc<Config>, ConfigError> {
        let (cache, defaults) = match self {
            Resolver::Fixed(c) => return Ok(c.clone()),
            Resolver::Discover { cache, defaults } => (cache, defaults),
        };
        let abs = std::path::absolute(path).map_err(|e| ConfigError {
            path: path.to_path_buf(),
            position: None,
            message: e.to_string(),
        })?;
        let start = if is_dir {
            abs.as_path()
        } else {
            abs.parent().unwrap_or(&abs)
        };
        let mut visited = Vec::new();
        let mut found = None;
        for dir in start.ancestors() {
            if let Some(c) = cache.get(dir) {
                found = Some(c.clone());
                break;
            }
            visited.push(dir.to_path_buf());
            if let Some(file) = FILE_NAMES.iter().map(|n| dir.join(n)).find(|f| f.is_file()) {
                found = Some(Arc::new(Config::load(&file)?));
                break;
            }
        }
        let config = found.unwrap_or_else(|| defaults.clone());
        for dir in visited {
            cache.insert(dir, config.clone());
        }
        Ok(config)
    }
}
