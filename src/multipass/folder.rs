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
//! beside it; the manifest may then be left out (no channel is bound).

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

/// A folder read as one shader: the shader, each pass's file (by index) and the manifest's
/// path when it has one.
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

/// Whether `dir` is laid out as one shader.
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

type Manifest = BTreeMap<Spanned<String>, BTreeMap<Spanned<String>, Spanned<String>>>;

/// Reads the folder `dir` as one shader (call when [`is_shader_folder`]).
pub fn read(dir: &Path) -> Result<FolderShader, FolderError> {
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
    let at = |offset: Option<usize>, message: String| FolderError {
        file: manifest_path.clone(),
        error: ExportError { offset, message },
    };
    if !passes.iter().any(|p| p.kind == PassKind::Image) {
        return Err(FolderError {
            file: dir.join("image.glsl"),
            error: ExportError {
                offset: None,
                message: "the shader folder has no image.glsl".into(),
            },
        });
    }
    let has_manifest = manifest_path.is_file();
    if has_manifest {
        let text = std::fs::read_to_string(&manifest_path).map_err(|e| at(None, e.to_string()))?;
        let manifest: Manifest = toml::from_str(&text)
            .map_err(|e| at(e.span().map(|s| s.start), e.message().to_string()))?;
        for (table, channels) in &manifest {
            let Some(slot) = PASS_FILES.iter().position(|(s, ..)| s == table.get_ref()) else {
                return Err(at(
                    Some(table.span().start),
                    format!(
                        "`[{}]` is not a pass: expected image, buffer_a to buffer_d",
                        table.get_ref()
                    ),
                ));
            };
            let (stem, _, name) = PASS_FILES[slot];
            let Some(index) = passes.iter().position(|p| p.name == name) else {
                return Err(at(
                    Some(table.span().start),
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
                            Some(key.span().start),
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
                                Some(value.span().start),
                                format!("{name}: iChannel{channel} cannot read the Image pass"),
                            ))
                        }
                        None => {
                            return Err(at(
                                Some(value.span().start),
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
                        Some(value.span().start),
                        format!(
                            "{name}: iChannel{channel} = `{v}`: expected buffer_a to buffer_d or \
                             one of {}",
                            INPUT_KINDS.join(", ")
                        ),
                    ));
                };
                passes[index].channels.push(Channel { channel, source });
            }
        }
    }
    Ok(FolderShader {
        shader: Shader {
            title: dir.file_name().map(|n| n.to_string_lossy().into_owned()),
            passes,
        },
        files,
        manifest: has_manifest.then_some(manifest_path),
    })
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
        let f = read(d.path()).unwrap();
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
        assert_eq!(read(d.path()).unwrap().shader.passes[1].name, "Buffer B");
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
            let e = read(d.path()).unwrap_err();
            assert_eq!(e.file, d.path().join(MANIFEST));
            assert_eq!(e.error.describe(manifest), message, "{manifest}");
        }
    }
}
