//! Whole Shadertoy shaders: the passes of an export (`.json`, as the site's export or its API
//! gives) or of a folder with one file per pass ([`folder`]), and what each pass's
//! `iChannelN` reads.
//!
//! A shader is its `renderpass` list: one Image pass, up to four Buffer passes (A to D), at
//! most one Common pass (its code is the Common tab of every other pass), and passes the tool
//! does not model (Sound, Cube A), which are kept so that indices match the file. Each pass's
//! inputs name a channel and a source: another pass (a buffer, matched by the id of the pass's
//! output, the way Shadertoy links them) or an input kind (texture, keyboard, ...).
//!
//! Buffers may read each other in a cycle, and a buffer may read itself: Shadertoy renders
//! the buffers in order A to D and then the Image each frame, and a read of a buffer not yet
//! rendered this frame (itself included) sees the previous frame. So a cycle is not an
//! error; a read of a buffer the shader does not have is.

pub mod folder;
pub mod json;

use std::ops::Range;

use json::{Kind, Value};

/// What a pass is.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "lowercase")]
pub enum PassKind {
    Image,
    Buffer,
    Common,
    /// `mainSound`: not modelled.
    Sound,
    /// Cube A (`mainCubemap`): not modelled.
    Cubemap,
}

impl PassKind {
    /// The `type` of a pass in an export.
    pub fn parse(s: &str) -> Option<PassKind> {
        Some(match s {
            "image" => PassKind::Image,
            "buffer" => PassKind::Buffer,
            "common" => PassKind::Common,
            "sound" => PassKind::Sound,
            "cubemap" => PassKind::Cubemap,
            _ => return None,
        })
    }

    /// Whether `check` and `fix` read the pass (Image, Buffer) or its code joins the others'
    /// (Common); Sound and Cube A are listed and left alone.
    pub fn modelled(self) -> bool {
        !matches!(self, PassKind::Sound | PassKind::Cubemap)
    }
}

/// Where an `iChannelN` reads from.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Source {
    /// A buffer pass's output (or the pass's own, the previous frame's), by index.
    Pass(usize),
    /// An input kind Shadertoy supplies (`texture`, `cubemap`, `keyboard`, `volume`, `music`,
    /// `webcam`, `video`, `mic`, ...), as the export names it.
    Input(String),
}

#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Channel {
    /// 0 to 3: `iChannel0` to `iChannel3`.
    pub channel: u8,
    pub source: Source,
}

#[derive(Debug, Clone, PartialEq)]
pub struct Pass {
    /// Its place in the export's `renderpass` list (or in the folder's order).
    pub index: usize,
    /// As the export names it (`Buffer A`), else from its kind.
    pub name: String,
    pub kind: PassKind,
    /// The code, decoded.
    pub code: String,
    /// In a JSON export: the bytes of the `code` string, quotes included.
    pub code_span: Option<Range<usize>>,
    pub channels: Vec<Channel>,
    /// The ids of its outputs, which other passes' inputs name.
    pub outputs: Vec<String>,
}

#[derive(Debug, Clone, PartialEq)]
pub struct Shader {
    /// `info.name` when the export has one.
    pub title: Option<String>,
    pub passes: Vec<Pass>,
}

/// A shader that cannot be read: the message (naming the pass where one is at fault) and the
/// byte of the file it is about, when it has one.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct ExportError {
    pub offset: Option<usize>,
    pub message: String,
}

impl ExportError {
    fn at(v: &Value, message: impl Into<String>) -> ExportError {
        ExportError {
            offset: Some(v.span.start),
            message: message.into(),
        }
    }

    /// `LINE:COL: message` (the position in `text`, the file's contents), or the message.
    pub fn describe(&self, text: &str) -> String {
        match self.offset {
            Some(o) => {
                let (l, c) = json::line_col(text, o);
                format!("{l}:{c}: {}", self.message)
            }
            None => self.message.clone(),
        }
    }
}

/// Whether `path` is read as a Shadertoy export.
pub fn is_export(path: &std::path::Path) -> bool {
    path.extension()
        .and_then(|e| e.to_str())
        .is_some_and(|e| e.eq_ignore_ascii_case("json"))
}

/// The shaders of a JSON export: `{"Shader": {...}}` as the API gives one, a bare shader
/// object (`{"ver", "info", "renderpass"}`) as the site's export gives, or a list of either.
pub fn from_json(text: &str) -> Result<Vec<Shader>, ExportError> {
    let doc = json::parse(text).map_err(|e| ExportError {
        offset: Some(e.offset),
        message: format!("malformed JSON: {}", e.message),
    })?;
    match &doc.kind {
        Kind::Array(items) => items.iter().map(shader).collect(),
        _ => Ok(vec![shader(&doc)?]),
    }
}

fn shader(v: &Value) -> Result<Shader, ExportError> {
    let v = v.get("Shader").unwrap_or(v);
    let Some(list) = v.get("renderpass") else {
        return Err(ExportError::at(
            v,
            "not a Shadertoy shader: no `renderpass` list (expected {\"Shader\": {...}}, \
             a shader object or a list of them)",
        ));
    };
    let Some(items) = list.as_array() else {
        return Err(ExportError::at(list, "`renderpass` is not a list"));
    };
    let title = v
        .get("info")
        .and_then(|i| i.get("name"))
        .and_then(Value::as_str)
        .map(str::to_string);
    let mut passes = Vec::new();
    let mut raw_inputs = Vec::new();
    for (index, p) in items.iter().enumerate() {
        let (pass, inputs) = pass(index, p)?;
        passes.push(pass);
        raw_inputs.push(inputs);
    }
    for (index, inputs) in raw_inputs.into_iter().enumerate() {
        let mut channels = Vec::new();
        for (channel, kind, id, at) in inputs {
            // A `cubemap` input, Cube A's output included (that pass is not modelled), is a
            // cube map like Shadertoy's own: a stand-in.
            let source = match kind.as_str() {
                "buffer" => match passes.iter().position(|p| p.outputs.contains(&id)) {
                    Some(i) => Source::Pass(i),
                    None => {
                        return Err(ExportError {
                            offset: Some(at),
                            message: format!(
                                "pass {index} ({}): iChannel{channel} reads buffer `{id}`, \
                                 which no pass of the shader writes",
                                passes[index].name
                            ),
                        })
                    }
                },
                _ => Source::Input(kind),
            };
            channels.push(Channel { channel, source });
        }
        passes[index].channels = channels;
    }
    let shader = Shader { title, passes };
    shader.validate().map_err(|(i, message)| ExportError {
        offset: Some(i.map_or(list.span.start, |i| items[i].span.start)),
        message,
    })?;
    Ok(shader)
}

/// One raw input: (channel, kind, id, offset).
type RawInput = (u8, String, String, usize);

fn pass(index: usize, p: &Value) -> Result<(Pass, Vec<RawInput>), ExportError> {
    if !matches!(p.kind, Kind::Object(_)) {
        return Err(ExportError::at(p, format!("pass {index} is not an object")));
    }
    let named = p.get("name").and_then(Value::as_str).map(str::to_string);
    let label = |n: &Option<String>| match n {
        Some(n) => format!("pass {index} ({n})"),
        None => format!("pass {index}"),
    };
    let Some(ty) = p.get("type") else {
        return Err(ExportError::at(
            p,
            format!("{}: has no `type`", label(&named)),
        ));
    };
    let kind = ty.as_str().and_then(PassKind::parse).ok_or_else(|| {
        ExportError::at(
            ty,
            format!(
                "{}: unknown pass type {}: expected image, buffer, common, sound or cubemap",
                label(&named),
                ty.as_str()
                    .map_or("(not a string)".into(), |s| format!("`{s}`"))
            ),
        )
    })?;
    let code = p.get("code");
    let (code, code_span) = match code.map(|c| (c.as_str(), c.span.clone())) {
        Some((Some(s), span)) => (s.to_string(), Some(span)),
        Some((None, _)) => {
            return Err(ExportError::at(
                code.expect("some"),
                format!("{}: `code` is not a string", label(&named)),
            ))
        }
        None if kind.modelled() => {
            return Err(ExportError::at(
                p,
                format!("{}: has no `code`", label(&named)),
            ))
        }
        None => (String::new(), None),
    };
    let outputs = p
        .get("outputs")
        .and_then(Value::as_array)
        .unwrap_or_default()
        .iter()
        .filter_map(|o| o.get("id").and_then(Value::as_scalar).map(str::to_string))
        .collect();
    let name = named.clone().unwrap_or_else(|| default_name(kind).into());
    let mut inputs = Vec::new();
    for i in p
        .get("inputs")
        .and_then(Value::as_array)
        .unwrap_or_default()
    {
        // The site's export says `type`, the API `ctype`.
        let ty = i
            .get("type")
            .or_else(|| i.get("ctype"))
            .and_then(Value::as_str);
        let channel = i
            .get("channel")
            .and_then(Value::as_scalar)
            .and_then(|c| c.parse::<u8>().ok())
            .filter(|c| *c < 4);
        let (Some(ty), Some(channel)) = (ty, channel) else {
            return Err(ExportError::at(
                i,
                format!(
                    "{}: an input needs a `type` (or `ctype`) and a `channel` 0 to 3",
                    label(&named)
                ),
            ));
        };
        let id = i
            .get("id")
            .and_then(Value::as_scalar)
            .unwrap_or_default()
            .to_string();
        inputs.push((channel, ty.to_string(), id, i.span.start));
    }
    Ok((
        Pass {
            index,
            name,
            kind,
            code,
            code_span,
            channels: Vec::new(),
            outputs,
        },
        inputs,
    ))
}

fn default_name(kind: PassKind) -> &'static str {
    match kind {
        PassKind::Image => "Image",
        PassKind::Buffer => "Buffer",
        PassKind::Common => "Common",
        PassKind::Sound => "Sound",
        PassKind::Cubemap => "Cube A",
    }
}

impl Shader {
    /// One Image pass, at most one Common pass, at most four buffers, one source per channel:
    /// `Err` is the pass at fault and why.
    fn validate(&self) -> Result<(), (Option<usize>, String)> {
        let of = |k: PassKind| self.passes.iter().filter(move |p| p.kind == k);
        match of(PassKind::Image).nth(1) {
            Some(p) => {
                return Err((
                    Some(p.index),
                    format!("pass {} ({}): a second Image pass", p.index, p.name),
                ))
            }
            None if of(PassKind::Image).next().is_none() => {
                return Err((None, "the shader has no Image pass".into()))
            }
            None => {}
        }
        if let Some(p) = of(PassKind::Common).nth(1) {
            return Err((
                Some(p.index),
                format!("pass {} ({}): a second Common pass", p.index, p.name),
            ));
        }
        if let Some(p) = of(PassKind::Buffer).nth(4) {
            return Err((
                Some(p.index),
                format!(
                    "pass {} ({}): a fifth Buffer pass (Shadertoy has A to D)",
                    p.index, p.name
                ),
            ));
        }
        for p in &self.passes {
            for (i, c) in p.channels.iter().enumerate() {
                if p.channels[..i].iter().any(|d| d.channel == c.channel) {
                    return Err((
                        Some(p.index),
                        format!(
                            "pass {} ({}): two inputs on iChannel{}",
                            p.index, p.name, c.channel
                        ),
                    ));
                }
            }
        }
        Ok(())
    }

    pub fn common(&self) -> Option<&Pass> {
        self.passes.iter().find(|p| p.kind == PassKind::Common)
    }

    /// The passes `check` and `fix` read: Image and Buffer passes, in the export's order.
    pub fn checked(&self) -> impl Iterator<Item = &Pass> {
        self.passes
            .iter()
            .filter(|p| matches!(p.kind, PassKind::Image | PassKind::Buffer))
    }

    /// Shadertoy's order within a frame: the buffers (A to D by their outputs, in the
    /// export's order otherwise), then the Image pass.
    pub fn frame_order(&self) -> Vec<usize> {
        let mut buffers: Vec<&Pass> = self
            .passes
            .iter()
            .filter(|p| p.kind == PassKind::Buffer)
            .collect();
        buffers.sort_by_key(|p| (buffer_slot(p).unwrap_or(4), p.index));
        let mut order: Vec<usize> = buffers.iter().map(|p| p.index).collect();
        order.extend(
            self.passes
                .iter()
                .filter(|p| p.kind == PassKind::Image)
                .map(|p| p.index),
        );
        order
    }

    /// The passes the Image pass needs, itself included: the buffers it reads, and those they
    /// read, transitively ("model only what the scene reads"), in [`Shader::frame_order`].
    pub fn required(&self) -> Vec<usize> {
        let Some(image) = self.passes.iter().find(|p| p.kind == PassKind::Image) else {
            return Vec::new();
        };
        let mut needed = vec![false; self.passes.len()];
        let mut stack = vec![image.index];
        while let Some(i) = stack.pop() {
            if std::mem::replace(&mut needed[i], true) {
                continue;
            }
            for c in &self.passes[i].channels {
                if let Source::Pass(j) = c.source {
                    stack.push(j);
                }
            }
        }
        self.frame_order()
            .into_iter()
            .filter(|&i| needed[i])
            .collect()
    }
}

impl Pass {
    /// The pass as a file name: `image`, `buffer_a` to `buffer_d` (by the buffer's output, as
    /// a shader folder names its files), `common`, else `pass` and its index.
    pub fn slug(&self) -> String {
        match (self.kind, buffer_slot(self)) {
            (PassKind::Image, _) => "image".into(),
            (PassKind::Common, _) => "common".into(),
            (PassKind::Buffer, Some(s)) => format!("buffer_{}", (b'a' + s as u8) as char),
            _ => format!("pass{}", self.index),
        }
    }
}

/// Shadertoy's fixed output ids of Buffers A to D.
const BUFFER_IDS: [&str; 4] = ["4dXGR8", "XsXGR8", "4sXGR8", "XdfGR8"];

/// 0 to 3 for Buffers A to D, by the output id Shadertoy gives each.
fn buffer_slot(p: &Pass) -> Option<usize> {
    p.outputs
        .iter()
        .find_map(|o| BUFFER_IDS.iter().position(|id| id == o))
}

/// What a report says about the pass a finding is in (`check`'s JSON and SARIF).
#[derive(Debug, Clone, PartialEq, Eq, serde::Serialize)]
pub struct PassRef {
    /// The file holding the pass: the export, or the pass's own file in a folder.
    #[serde(skip)]
    pub file: String,
    pub name: String,
    pub index: usize,
    /// The file holding the Common pass, when there is one.
    #[serde(skip)]
    pub common_file: Option<String>,
}

#[cfg(test)]
mod tests {
    use super::*;

    const TWO: &str = r#"{"Shader": {"info": {"name": "t"}, "renderpass": [
      {"inputs": [{"id": "4dXGR8", "type": "buffer", "channel": 0}],
       "outputs": [{"id": "4dfGRr", "channel": 0}], "code": "void mainImage(){}",
       "name": "Image", "type": "image"},
      {"inputs": [{"id": "4dXGR8", "ctype": "buffer", "channel": 1},
                  {"id": 30, "type": "keyboard", "channel": 0}],
       "outputs": [{"id": "4dXGR8", "channel": 0}], "code": "// a",
       "name": "Buffer A", "type": "buffer"},
      {"inputs": [], "outputs": [], "code": "float k;", "name": "Common", "type": "common"},
      {"inputs": [], "outputs": [], "code": "", "name": "Sound", "type": "sound"}
    ]}}"#;

    #[test]
    fn reads_passes_channels_and_order() {
        let s = &from_json(TWO).unwrap()[0];
        assert_eq!(s.title.as_deref(), Some("t"));
        let kinds: Vec<PassKind> = s.passes.iter().map(|p| p.kind).collect();
        use PassKind::*;
        assert_eq!(kinds, [Image, Buffer, Common, Sound]);
        assert_eq!(
            s.passes[0].channels,
            [Channel {
                channel: 0,
                source: Source::Pass(1)
            }]
        );
        assert_eq!(s.passes[1].channels[0].source, Source::Pass(1), "feedback");
        assert_eq!(
            s.passes[1].channels[1].source,
            Source::Input("keyboard".into())
        );
        assert_eq!(s.frame_order(), [1, 0]);
        assert_eq!(s.required(), [1, 0]);
        assert_eq!(s.common().unwrap().code, "float k;");
        assert_eq!(&TWO[s.passes[1].code_span.clone().unwrap()], "\"// a\"");
    }

    #[test]
    fn a_cube_a_input_is_a_stand_in_not_a_pass() {
        let text = r#"{"renderpass": [
          {"type": "image", "code": "", "inputs": [{"id": "4dX3Rr", "type": "cubemap", "channel": 0}]},
          {"type": "cubemap", "name": "Cube A", "code": "", "outputs": [{"id": "4dX3Rr"}]}]}"#;
        let s = &from_json(text).unwrap()[0];
        assert_eq!(
            s.passes[0].channels[0].source,
            Source::Input("cubemap".into())
        );
        assert_eq!(s.required(), [0]);
    }

    #[test]
    fn a_bare_shader_and_a_list_are_read_too() {
        let bare = r#"{"ver": "0.1", "renderpass": [{"type": "image", "code": "x"}]}"#;
        assert_eq!(from_json(bare).unwrap()[0].passes[0].name, "Image");
        let list = format!("[{bare}, {TWO}]");
        assert_eq!(from_json(&list).unwrap().len(), 2);
    }

    #[test]
    fn buffers_the_image_does_not_read_are_not_required() {
        let text = TWO.replace(
            r#""4dXGR8", "type": "buffer", "channel": 0"#,
            r#""x", "type": "texture", "channel": 0"#,
        );
        let s = &from_json(&text).unwrap()[0];
        assert_eq!(s.frame_order(), [1, 0]);
        assert_eq!(s.required(), [0]);
    }

    #[test]
    fn a_cycle_between_buffers_is_shadertoys_previous_frame() {
        let text = r#"{"renderpass": [
          {"type": "image", "code": "", "inputs": [{"id": "XsXGR8", "type": "buffer", "channel": 0}]},
          {"type": "buffer", "name": "Buffer B", "code": "", "outputs": [{"id": "XsXGR8"}],
           "inputs": [{"id": "4dXGR8", "type": "buffer", "channel": 0}]},
          {"type": "buffer", "name": "Buffer A", "code": "", "outputs": [{"id": "4dXGR8"}],
           "inputs": [{"id": "XsXGR8", "type": "buffer", "channel": 0}]}]}"#;
        let s = &from_json(text).unwrap()[0];
        // A before B whatever the export's order; both required.
        assert_eq!(s.frame_order(), [2, 1, 0]);
        assert_eq!(s.required(), [2, 1, 0]);
    }

    #[test]
    fn bad_shaders_name_the_pass_and_the_place() {
        let err = |text: &str| {
            let e = from_json(text).unwrap_err();
            e.describe(text)
        };
        assert_eq!(
            err("{\"renderpass\": [\n {\"type\": \"image\", \"code\": \"\"},\n {\"name\": \"Buffer A\", \"type\": \"bufer\", \"code\": \"\"}]}"),
            "3:31: pass 1 (Buffer A): unknown pass type `bufer`: expected image, buffer, common, sound or cubemap"
        );
        assert_eq!(
            err("{\"renderpass\": [{\"type\": \"image\", \"code\": \"\",\n \"inputs\": [{\"id\": \"XdfGR8\", \"type\": \"buffer\", \"channel\": 2}]}]}"),
            "2:13: pass 0 (Image): iChannel2 reads buffer `XdfGR8`, which no pass of the shader writes"
        );
        assert_eq!(
            err("{\"renderpass\": [{\"type\": \"image\", \"code\": \"a\n\"}]}"),
            "1:45: malformed JSON: control character in string (it must be escaped)"
        );
        assert_eq!(
            err("{\"renderpass\": [{\"type\": \"buffer\", \"code\": \"\"}]}"),
            "1:16: the shader has no Image pass"
        );
        assert_eq!(err("{\"Shader\": 3}"), "1:12: not a Shadertoy shader: no `renderpass` list (expected {\"Shader\": {...}}, a shader object or a list of them)");
    }
}
