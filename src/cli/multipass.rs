//! Whole Shadertoy shaders as `check` and `fix` targets: each Image and Buffer pass of a JSON
//! export is a target of its own, checked with the export's Common pass, and written back
//! into the export's `code` string; each pass file of a shader folder is a target as any file
//! is, with its pass's name. See [`sdf_normals::multipass`].

use std::io;
use std::path::{Path, PathBuf};
use std::sync::Arc;

use sdf_normals::config::{Config, ConfigError, Resolver};
use sdf_normals::fix::write::{replace_if_unchanged, CHANGED};
use sdf_normals::multipass::{self, folder, json, PassKind, PassRef};
use sdf_normals::source::SourceFile;

/// A shader that cannot be read whole: the file at fault, why, and where in it.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct ShaderError {
    pub path: PathBuf,
    pub message: String,
    pub position: Option<(usize, usize)>,
}

impl ShaderError {
    /// `PATH:LINE:COL: message`, or `PATH: message`.
    pub fn describe(&self) -> String {
        match self.position {
            Some((l, c)) => format!("{}:{l}:{c}: {}", self.path.display(), self.message),
            None => format!("{}: {}", self.path.display(), self.message),
        }
    }
}

/// A pass of an export to check: the pass, and the shader's Common pass as its Common tab.
pub struct ExportPass {
    pub pass: Arc<PassTarget>,
    pub common: Option<Arc<SourceFile>>,
}

/// A pass of a whole shader.
#[derive(Debug, Clone)]
pub struct PassTarget {
    pub pass: PassRef,
    /// In a JSON export: which shader of the list it is in.
    pub shader: usize,
    /// In a JSON export: the pass's code, named `shader.json [Buffer A]`; `None` for a pass
    /// of a folder, which is read as its own file.
    pub source: Option<Arc<SourceFile>>,
}

/// The name a pass of an export is printed with: `shader.json [Buffer A]`, and in a list of
/// shaders `shader.json [2: Buffer A]` (the shader's place in the list).
fn pass_name(path: &Path, shaders: usize, shader: usize, pass: &str) -> String {
    if shaders == 1 {
        format!("{} [{pass}]", path.display())
    } else {
        format!("{} [{shader}: {pass}]", path.display())
    }
}

/// The export at `path`, read; `Err` is the error to report, positioned in the file.
fn read_export(path: &Path) -> Result<(SourceFile, Vec<multipass::Shader>), ShaderError> {
    let file = SourceFile::load(path).map_err(|e| ShaderError {
        path: path.to_path_buf(),
        message: e.reason(),
        position: None,
    })?;
    let shaders = multipass::from_json(file.text()).map_err(|e| ShaderError {
        path: path.to_path_buf(),
        message: e.message.clone(),
        position: e.offset.map(|o| json::line_col(file.text(), o)),
    })?;
    Ok((file, shaders))
}

/// The passes of a JSON export `check` and `fix` read: its Image and Buffer passes, each
/// with the shader's Common pass as its Common tab. Sound and Cube A passes are not
/// modelled: a note says so.
pub fn export_passes(path: &Path) -> Result<Vec<ExportPass>, ShaderError> {
    let (_, shaders) = read_export(path)?;
    let mut targets = Vec::new();
    for (si, shader) in shaders.iter().enumerate() {
        let common = shader.common().map(|c| {
            Arc::new(SourceFile::new(
                pass_name(path, shaders.len(), si, &c.name),
                c.code.as_str(),
            ))
        });
        for p in &shader.passes {
            if !p.kind.modelled() {
                eprintln!(
                    "note: {}: a {} pass is not modelled (not checked)",
                    pass_name(path, shaders.len(), si, &p.name),
                    match p.kind {
                        PassKind::Sound => "Sound",
                        _ => "Cube A",
                    }
                );
            }
        }
        for p in shader.checked() {
            let name = pass_name(path, shaders.len(), si, &p.name);
            targets.push(ExportPass {
                common: common.clone(),
                pass: Arc::new(PassTarget {
                    pass: PassRef {
                        file: path.display().to_string(),
                        name: p.name.clone(),
                        index: p.index,
                        common_file: common.as_ref().map(|_| path.display().to_string()),
                    },
                    shader: si,
                    source: Some(Arc::new(SourceFile::new(name, p.code.as_str()))),
                }),
            });
        }
    }
    Ok(targets)
}

fn folder_error(e: folder::FolderError) -> ShaderError {
    let text = std::fs::read_to_string(&e.file).unwrap_or_default();
    ShaderError {
        message: e.error.message.clone(),
        position: e.error.offset.map(|o| json::line_col(&text, o)),
        path: e.file,
    }
}

impl From<ConfigError> for ShaderError {
    fn from(e: ConfigError) -> ShaderError {
        ShaderError {
            path: e.path,
            message: e.message,
            position: e.position,
        }
    }
}

/// The folder `dir` read as one shader with `config`, the configuration that governs it;
/// `None` when it is not a shader folder, by its files or by a `[shaders]` entry of
/// `config` that names it (which binds its channels in place of a `shadertoy.toml`).
fn read_folder(dir: &Path, config: &Config) -> Option<Result<folder::FolderShader, ShaderError>> {
    if !is_shader_folder(dir, config) {
        return None;
    }
    let entry = config.shader_folder(dir);
    Some(folder::read(dir, entry.as_ref().map(|e| e.bound())).map_err(folder_error))
}

/// A shader folder is one by its files (`shadertoy.toml`, pass files) or by a `[shaders]`
/// entry of the configuration that governs it: the one test every reader of folders asks.
fn is_shader_folder(dir: &Path, config: &Config) -> bool {
    folder::is_shader_folder(dir) || config.shader_folder(dir).is_some()
}

/// `Err` when `dir` is a shader folder that cannot be read (its manifest is wrong); `config`
/// is the configuration that governs it.
pub fn folder_passes(dir: &Path, config: &Config) -> Result<(), ShaderError> {
    read_folder(dir, config).transpose().map(drop)
}

/// The pass `file` (as it is printed) is when it is a pass file of a shader folder; `config`
/// is the configuration that governs it (its folder's).
pub fn folder_pass(file: &Path, config: &Config) -> Result<Option<Arc<PassTarget>>, ShaderError> {
    let dir = match file.parent() {
        Some(d) if d.as_os_str().is_empty() => Path::new("."),
        Some(d) => d,
        None => return Ok(None),
    };
    let Some((slot, name)) = folder::pass_of_file(file) else {
        return Ok(None);
    };
    let Some(shader) = read_folder(dir, config).transpose()? else {
        return Ok(None);
    };
    let Some(index) = shader.shader.passes.iter().position(|p| p.name == name) else {
        return Ok(None);
    };
    // The Common pass is a Common tab, found beside the passes as any `common.glsl` is.
    if folder::PASS_FILES[slot].1 == PassKind::Common {
        return Ok(None);
    }
    let common_file = shader
        .shader
        .common()
        .map(|c| shader.files[c.index].display().to_string());
    Ok(Some(Arc::new(PassTarget {
        pass: PassRef {
            file: file.display().to_string(),
            name: name.into(),
            index,
            common_file,
        },
        shader: 0,
        source: None,
    })))
}

/// The text a target is checked and fixed as, and the file it is written to: a pass of an
/// export is its code; anything else, the file.
pub fn load(path: &Path, pass: Option<&PassTarget>) -> Result<SourceFile, String> {
    match pass.and_then(|p| p.source.as_ref()) {
        Some(src) => Ok((**src).clone()),
        None => SourceFile::load(path).map_err(|e| e.to_string()),
    }
}

/// Writes `new`, the fixed text of the target whose text was `original`, atomically: into
/// the export's `code` string for a pass of an export (only the bytes of the change, in the
/// file's escapes), else as the file. The export is read again first, so passes of one export
/// fixed one after the other each see the other's write; a pass whose code changed on disk
/// since it was read is left alone ([`CHANGED`]).
pub fn write(path: &Path, pass: Option<&PassTarget>, original: &str, new: &str) -> io::Result<()> {
    let Some(pass) = pass.filter(|p| p.source.is_some()) else {
        return replace_if_unchanged(path, original, new);
    };
    // `check --fix` fixes the passes of one export on several threads: one at a time here,
    // each reads what the other wrote (else the second would find the file changed).
    static ONE_EXPORT_WRITE_AT_A_TIME: std::sync::Mutex<()> = std::sync::Mutex::new(());
    let _turn = ONE_EXPORT_WRITE_AT_A_TIME
        .lock()
        .unwrap_or_else(|poisoned| poisoned.into_inner());
    let (file, shaders) = read_export(path).map_err(|e| io::Error::other(e.describe()))?;
    let span = shaders
        .get(pass.shader)
        .and_then(|s| s.passes.get(pass.pass.index))
        .filter(|p| p.name == pass.pass.name && p.code == original)
        .and_then(|p| p.code_span.clone())
        .ok_or_else(|| io::Error::other(CHANGED))?;
    let text = json::replace_string(file.text(), span, new);
    // The splice is checked by reading it back: the pass must decode to the new code.
    let back = multipass::from_json(&text)
        .ok()
        .and_then(|s| s.into_iter().nth(pass.shader))
        .and_then(|s| s.passes.into_iter().nth(pass.pass.index))
        .is_some_and(|p| p.code == new);
    if !back {
        return Err(io::Error::other(
            "internal error: the rewritten export does not read back (file not changed)",
        ));
    }
    replace_if_unchanged(path, file.text(), &text)
}

/// Whether `path` is a whole shader: a JSON export or a shader folder. Whether a directory
/// is a shader folder can depend on its configuration (`[shaders]`), which `resolver` finds.
pub fn is_whole_shader(path: &Path, resolver: &mut Resolver) -> Result<bool, ShaderError> {
    if multipass::is_export(path) {
        return Ok(true);
    }
    if !path.is_dir() {
        return Ok(false);
    }
    let config = resolver.for_path(path, true)?;
    Ok(is_shader_folder(path, &config))
}

/// A whole shader read for `emit`: the shader, each pass's code by index (named as `check`
/// names it), and the names its outputs take.
pub struct WholeShader {
    pub shader: multipass::Shader,
    pub sources: Vec<SourceFile>,
    /// Where outputs go by default: beside the export, or in the folder.
    pub dir: PathBuf,
    /// What output names start with: `two_pass.` for `two_pass.json`, nothing in a folder.
    pub prefix: String,
}

/// Reads the export or shader folder at `path` (one shader: a list is refused); a folder is
/// read with the configuration `resolver` finds for it.
pub fn read_whole(path: &Path, resolver: &mut Resolver) -> Result<WholeShader, ShaderError> {
    if multipass::is_export(path) {
        let (_, mut shaders) = read_export(path)?;
        if shaders.len() != 1 {
            return Err(ShaderError {
                path: path.to_path_buf(),
                message: format!(
                    "a list of {} shaders: emit takes an export of one shader",
                    shaders.len()
                ),
                position: None,
            });
        }
        let shader = shaders.remove(0);
        let sources = shader
            .passes
            .iter()
            .map(|p| SourceFile::new(pass_name(path, 1, 0, &p.name), p.code.as_str()))
            .collect();
        let stem = path.file_stem().unwrap_or_default().to_string_lossy();
        return Ok(WholeShader {
            shader,
            sources,
            dir: path.parent().unwrap_or(Path::new("")).to_path_buf(),
            prefix: format!("{stem}."),
        });
    }
    let config = resolver.for_path(path, true)?;
    let f = folder::read(path, config.shader_folder(path).as_ref().map(|e| e.bound()))
        .map_err(folder_error)?;
    let sources = f
        .shader
        .passes
        .iter()
        .zip(&f.files)
        .map(|(p, file)| SourceFile::new(file.display().to_string(), p.code.as_str()))
        .collect();
    Ok(WholeShader {
        shader: f.shader,
        sources,
        dir: path.to_path_buf(),
        prefix: String::new(),
    })
}

/// Prints a shader that cannot be read as `error: PATH:LINE:COL: message`.
pub fn print_error(e: &ShaderError) {
    eprintln!("error: {}", e.describe());
}
