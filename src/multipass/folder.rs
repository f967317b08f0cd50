//! A shader as a folder, one file per pass: `image.glsl`, `buffer_a.glsl` to `buffer_d.glsl`,
//! `common.glsl`, and a manifest, `shadertoy.toml`, that binds the channels:
//!
//! ```toml
//! [image]
//! iChannel0 = "buffer_a"     # a pass of the folder, by its file's name
//!
//! [buffer_a]
//! iChannel0 = "buffer_a"     # itself: the previous frame
//! iChannel1 = "keyboard"     # an input Shadertoy supplies
//! ```
//!
//! A folder is one shader when it has the manifest, or `image.glsl` and a `buffer_*.glsl`
//! beside it; the manifest may then be left out (no channel is bound). The same tables may
//! instead be written in an `sdf-normals.toml`, under `[shaders."PATH"]` (see
//! [`crate::config`]); that makes the folder a shader as a `shadertoy.toml` would, and the
//! bindings go through the same validation ([`read`] with [`BoundElsewhere`]).

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use toml::Spanned;

use super::{Channel, ExportError, Pass, PassKind, Shader, Source, BUFFER_IDS};

pub const MANIFEST: &str = "shadertoy.toml";

/// The pass files, in the folder's pass order (a pass's index).
pub const PASS_FILES: [(&str, PassKind, &str); 6] = [
    ("image", PassKind::Image, "Image"),
    ("buffer_a", PassKind::Buffer, "Buffer A"),
    ("buffer_b", PassKind::Buffer, "Buffer B"),
    ("buffer_c", PassKind::Buffer, "Buffer C"),
    ("buffer_d", PassKind::Buffer, "Buffer D"),
    ("common", PassKind::Common, "Common"),
];

/// The input kinds a manifest may bind besides the passes: Shadertoy's input types.
pub const INPUT_KINDS: &[&str] = &[
    "texture",
    "cubemap",
    "volume",
    "keyboard",
    "webcam",
    "video",
    "music",
    "musicstream",
    "mic",
];

/// A folder read as one shader: the shader, each pass's file (by index) and the file its
/// channel bindings were read from, when it has them (its `shadertoy.toml`, or the
/// `sdf-normals.toml` that binds it).
#[derive(Debug, Clone)]
pub struct FolderShader {
    pub shader: Shader,
    pub files: Vec<PathBuf>,
    pub manifest: Option<PathBuf>,
}

/// A folder that is a shader but cannot be read: the file at fault and the error in it.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct FolderError {
    pub file: PathBuf,
    pub error: ExportError,
}

impl FolderError {
    /// `FILE:LINE:COL: message`.
    pub fn describe(&self) -> String {
        let text = std::fs::read_to_string(&self.file).unwrap_or_default();
        format!("{}: {}", self.file.display(), self.error.describe(&text))
    }
}

/// Whether `dir` is laid out as one shader by its own files (a `[shaders]` entry of an
/// `sdf-normals.toml` makes any folder one too: `Config::shader_folder`).
pub fn is_shader_folder(dir: &Path) -> bool {
    dir.join(MANIFEST).is_file()
        || (dir.join("image.glsl").is_file()
            && PASS_FILES[1..5]
                .iter()
                .any(|(stem, ..)| dir.join(format!("{stem}.glsl")).is_file()))
}

/// The pass a file of a shader folder is, by its name: (index in [`PASS_FILES`], name).
pub fn pass_of_file(path: &Path) -> Option<(usize, &'static str)> {
    if path.extension()? != "glsl" {
        return None;
    }
    let stem = path.file_stem()?.to_str()?;
    PASS_FILES
        .iter()
        .position(|(s, ..)| *s == stem)
        .map(|i| (i, PASS_FILES[i].2))
}

/// Channel bindings as a manifest writes them: a table per pass (`image`, `buffer_a` ...), in
/// it `iChannelN = "source"`; every name keeps its byte span in the file it was read from, so
/// that an error points there.
pub type Bindings = BTreeMap<Spanned<String>, BTreeMap<Spanned<String>, Spanned<String>>>;

/// The bindings of a folder written outside it, in an `sdf-normals.toml` `[shaders]` entry
/// (see [`crate::config::Config::shader_folder`]): the file they are in (as it is to be
/// printed), the bindings (spans into that file), and the byte of the entry's key, where an
/// error about the entry as a whole goes.
#[derive(Debug, Clone, Copy)]
pub struct BoundElsewhere<'a> {
    pub file: &'a Path,
    pub bindings: &'a Bindings,
    pub at: usize,
}

/// Reads the folder `dir` as one shader (call when [`is_shader_folder`], or when `elsewhere`
/// binds its channels). Its channels are bound by its `shadertoy.toml`, or by `elsewhere`;
/// both at once is an error, since which one was meant cannot be guessed.
pub fn read(
    dir: &Path,
    elsewhere: Option<BoundElsewhere<'_>>,
) -> Result<FolderShader, FolderError> {
    let manifest_path = dir.join(MANIFEST);
    let mut passes = Vec::new();
    let mut files = Vec::new();
    for (slot, (stem, kind, name)) in PASS_FILES.iter().enumerate() {
        let file = dir.join(format!("{stem}.glsl"));
        if !file.is_file() {
            continue;
        }
        let code = std::fs::read_to_string(&file).map_err(|e| FolderError {
            file: file.clone(),
            error: ExportError {
                offset: None,
                message: format!("{name}: {e}"),
            },
        })?;
        passes.push(Pass {
            index: passes.len(),
            name: (*name).into(),
            kind: *kind,
            code,
            code_span: None,
            channels: Vec::new(),
            outputs: match *kind {
                PassKind::Buffer => vec![BUFFER_IDS[slot - 1].into()],
                _ => Vec::new(),
            },
        });
        files.push(file);
    }
    let has_manifest = manifest_path.is_file();
    if let Some(e) = elsewhere {
        let at = |message: String| FolderError {
            file: e.file.to_path_buf(),
            error: ExportError {
                offset: Some(e.at),
                message,
            },
        };
        if has_manifest {
            return Err(at(format!(
                "the channels of {} are bound both here and in {}: keep one of the two",
                dir.display(),
                manifest_path.display()
            )));
        }
        if !passes.iter().any(|p| p.kind == PassKind::Image) {
            return Err(at(format!(
                "{} is named here as a shader folder, but it has no image.glsl",
                dir.display()
            )));
        }
    }
    if !passes.iter().any(|p| p.kind == PassKind::Image) {
        return Err(FolderError {
            file: dir.join("image.glsl"),
            error: ExportError {
                offset: None,
                message: "the shader folder has no image.glsl".into(),
            },
        });
    }
    let manifest = match elsewhere {
        Some(e) => Some((e.file.to_path_buf(), bind(&mut passes, e.bindings))),
        None if has_manifest => {
            let text = std::fs::read_to_string(&manifest_path).map_err(|e| FolderError {
                file: manifest_path.clone(),
                error: ExportError {
                    offset: None,
                    message: e.to_string(),
                },
            })?;
            let bound = toml::from_str::<Bindings>(&text)
                .map_err(|e| ExportError {
                    offset: e.span().map(|s| s.start),
                    message: e.message().to_string(),
                })
                .and_then(|bindings| bind(&mut passes, &bindings));
            Some((manifest_path, bound))
        }
        None => None,
    };
    let manifest = match manifest {
        Some((file, Err(error))) => return Err(FolderError { file, error }),
        Some((file, Ok(()))) => Some(file),
        None => None,
    };
    Ok(FolderShader {
        shader: Shader {
            title: dir.file_name().map(|n| n.to_string_lossy().into_owned()),
            passes,
        },
        files,
        manifest,
    })
}

/// Binds the channels of `passes` (the folder's, no channel bound yet) as `bindings` says:
/// the one validation of a manifest, wherever it is written. The error's offset is a span
/// start in the text `bindings` was read from.
fn bind(passes: &mut [Pass], bindings: &Bindings) -> Result<(), ExportError> {
    let at = |offset: usize, message: String| ExportError {
        offset: Some(offset),
        message,
    };
    for (table, channels) in bindings {
        let Some(slot) = PASS_FILES.iter().position(|(s, ..)| s == table.get_ref()) else {
            return Err(at(
                table.span().start,
                format!(
                    "`[{}]` is not a pass: expected image, buffer_a to buffer_d",
                    table.get_ref()
                ),
            ));
        };
        let (stem, _, name) = PASS_FILES[slot];
        let Some(index) = passes.iter().position(|p| p.name == name) else {
            return Err(at(
                table.span().start,
                format!("`[{stem}]` binds channels of {name}, but there is no {stem}.glsl"),
            ));
        };
        for (key, value) in channels {
            let channel = key
                .get_ref()
                .strip_prefix("iChannel")
                .and_then(|n| n.parse::<u8>().ok())
                .filter(|n| *n < 4)
                .ok_or_else(|| {
                    at(
                        key.span().start,
                        format!(
                            "{name}: `{}` is not a channel: expected iChannel0 to iChannel3",
                            key.get_ref()
                        ),
                    )
                })?;
            let v = value.get_ref().as_str();
            let source = if let Some(s) = PASS_FILES[..5].iter().position(|(s, ..)| *s == v) {
                match passes.iter().position(|p| p.name == PASS_FILES[s].2) {
                    Some(j) if PASS_FILES[s].1 == PassKind::Buffer => Source::Pass(j),
                    Some(_) => {
                        return Err(at(
                            value.span().start,
                            format!("{name}: iChannel{channel} cannot read the Image pass"),
                        ))
                    }
                    None => {
                        return Err(at(
                            value.span().start,
                            format!(
                                "{name}: iChannel{channel} reads {v}, but there is no {v}.glsl"
                            ),
                        ))
                    }
                }
            } else if INPUT_KINDS.contains(&v) {
                Source::Input(v.into())
            } else {
                return Err(at(
                    value.span().start,
                    format!(
                        "{name}: iChannel{channel} = `{v}`: expected buffer_a to buffer_d or one \
                         of {}",
                        INPUT_KINDS.join(", ")
                    ),
                ));
            };
            passes[index].channels.push(Channel { channel, source });
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn folder(files: &[(&str, &str)]) -> tempfile::TempDir {
        let d = tempfile::tempdir().unwrap();
        for (name, text) in files {
            std::fs::write(d.path().join(name), text).unwrap();
        }
        d
    }

    #[test]
    fn reads_passes_and_bindings() {
        let d = folder(&[
            ("image.glsl", "void mainImage(){}"),
            ("buffer_a.glsl", "// a"),
            ("common.glsl", "float k;"),
            (
                MANIFEST,
                "[image]\niChannel0 = \"buffer_a\"\n[buffer_a]\niChannel0 = \"buffer_a\"\niChannel3 = \"keyboard\"\n",
            ),
        ]);
        assert!(is_shader_folder(d.path()));
        let f = read(d.path(), None).unwrap();
        let s = &f.shader;
        let names: Vec<&str> = s.passes.iter().map(|p| p.name.as_str()).collect();
        assert_eq!(names, ["Image", "Buffer A", "Common"]);
        assert_eq!(s.passes[0].channels[0].source, Source::Pass(1));
        assert_eq!(s.passes[1].channels[0].source, Source::Pass(1));
        assert_eq!(
            s.passes[1].channels[1].source,
            Source::Input("keyboard".into())
        );
        assert_eq!(s.required(), [1, 0]);
        assert_eq!(s.common().unwrap().code, "float k;");
    }

    #[test]
    fn without_a_manifest_image_and_a_buffer_make_a_shader() {
        let d = folder(&[("image.glsl", ""), ("buffer_b.glsl", "")]);
        assert!(is_shader_folder(d.path()));
        assert!(!is_shader_folder(folder(&[("image.glsl", "")]).path()));
        assert_eq!(
            read(d.path(), None).unwrap().shader.passes[1].name,
            "Buffer B"
        );
    }

    #[test]
    fn bad_manifests_name_the_pass_and_the_place() {
        for (manifest, message) in [
            (
                "[image]\niChannel0 = \"buffer_c\"\n",
                "2:13: Image: iChannel0 reads buffer_c, but there is no buffer_c.glsl",
            ),
            (
                "[image]\niChannel4 = \"buffer_a\"\n",
                "2:1: Image: `iChannel4` is not a channel: expected iChannel0 to iChannel3",
            ),
            (
                "[buffer_b]\niChannel0 = \"buffer_a\"\n",
                "1:2: `[buffer_b]` binds channels of Buffer B, but there is no buffer_b.glsl",
            ),
            (
                "[image]\niChannel0 = \"bufer_a\"\n",
                "2:13: Image: iChannel0 = `bufer_a`: expected buffer_a to buffer_d or one of texture, cubemap, volume, keyboard, webcam, video, music, musicstream, mic",
            ),
            ("[image\n", "1:7: invalid table header\nexpected `.`, `]`"),
        ] {
            let d = folder(&[("image.glsl", ""), ("buffer_a.glsl", ""), (MANIFEST, manifest)]);
            let e = read(d.path(), None).unwrap_err();
            assert_eq!(e.file, d.path().join(MANIFEST));
            assert_eq!(e.error.describe(manifest), message, "{manifest}");
        }
    }

    /// Bindings from another file: bound the same as a manifest's, and its errors are in that
    /// file; a folder with its own manifest too, or without image.glsl, is an error at the
    /// entry's key.
    #[test]
    fn bindings_written_elsewhere() {
        let config = "[x]\nimage.iChannel0 = \"buffer_a\"\n";
        let bindings: BTreeMap<Spanned<String>, Bindings> = toml::from_str(config).unwrap();
        let (key, bindings) = bindings.iter().next().unwrap();
        let cfg = Path::new("sdf-normals.toml");
        let bound = BoundElsewhere {
            file: cfg,
            bindings,
            at: key.span().start,
        };
        let d = folder(&[("image.glsl", ""), ("buffer_a.glsl", "")]);
        let f = read(d.path(), Some(bound)).unwrap();
        assert_eq!(f.shader.passes[0].channels[0].source, Source::Pass(1));
        assert_eq!(f.manifest.as_deref(), Some(cfg));
        std::fs::write(d.path().join(MANIFEST), "").unwrap();
        let e = read(d.path(), Some(bound)).unwrap_err();
        assert_eq!(e.file, cfg);
        assert_eq!(
            e.error.describe(config),
            format!(
                "1:2: the channels of {} are bound both here and in {}: keep one of the two",
                d.path().display(),
                d.path().join(MANIFEST).display()
            )
        );
        let d = folder(&[("buffer_a.glsl", "")]);
        let e = read(d.path(), Some(bound)).unwrap_err();
        assert_eq!(e.file, cfg);
        assert!(e.error.describe(config).starts_with("1:2: "));
        assert!(e.error.message.ends_with("has no image.glsl"));
        // Without bindings, that folder is no shader at all; with them it is one to read.
        assert!(!is_shader_folder(d.path()));
    }
}
