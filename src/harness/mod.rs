//! The Shadertoy harness: a pass wrapped into a complete Vulkan GLSL shader naga compiles, with
//! source-to-source passes closing naga's GLSL gaps.
//!
//! ```text
//! user (+ Common) --compose, verbatim--> text --scan (tokens)--> inputs, channel kinds (guess)
//!                                             --wrap (glsl/)---> harness text --naga--> valid: done
//!                                                                              \-> rejected:
//! user (+ Common) --compose (the front end's repairs)--> scan --> code = pass + main()
//!     --front end's parse (crate::parse::parse_text)--> channel kinds from types
//!     --gap passes on the code (rounds)--> header (inputs) + code --naga--> done
//! ```
//!
//! The first line runs on tokens and naga alone: glsl-lang takes 1.5 to 2 times as long to
//! parse a pass as naga takes to compile it, so the parse is kept for texts naga rejects. Both
//! lines compose with [`crate::source::compose`], the front end's one composer: naga's look is
//! at the user's bytes as written (only a BOM and a late `#version` blanked), the gap passes
//! start from the text with every [`crate::source::Repair`] glsl-lang needs.
//!
//! The gap passes work on the *code*: the composed pass (its `#version` and re-declared
//! uniforms commented out) followed by the harness's `main()`, never on the generated
//! declarations before it. The harness does not parse: the front end parses the code, as the
//! Shadertoy GLSL `check` reads (the same dialect, repairs and type-name retry; the one
//! difference is that `HW_PERFORMANCE` is read as the harness defines it). What the
//! declarations give the code, the uniforms with their types and `iChannelN` as a sampler, is
//! told to the passes as a [`passes::Frame`]. So a change of channel kinds, which changes only
//! the declarations, needs no new parse. Where glsl-lang parses: once when naga rejects the
//! text; once per further round of the passes ([`passes::run_text_passes`], a round only when
//! one pass's edits had to wait for another's); and once more if naga still rejects the result
//! (or it still passes a pointer to a component of a local). Each re-parse is of the passes'
//! own output. The front end's parse of the user's file alone (which `check`, `fix`, `verify`
//! and `measure` make) is not that tree: the code ends with the harness's `main()`, which one
//! pass edits (a global's initializer naga cannot fold moves there).
//!
//! A naga panic anywhere is caught. naga's half ([`crate::naga_front`]) sits below the
//! harness; the module it validated comes back in [`Harness::validated`], which
//! [`crate::emit::compile`] takes for the back ends.
//!
//! The harness declares only what the pass reads: a std140 uniform block with the referenced
//! Shadertoy uniforms (set 0, binding 0) and, per referenced channel, a `texture2D` /
//! `textureCube` / `texture3D` plus a `sampler` with `#define iChannelN samplerXX(tex, smp)`
//! (naga rejects combined `uniform sampler2D`). The bindings come from
//! [`crate::glsl::shadertoy::InputLayout`], which the GPU side binds from.
//!
//! Gap passes run only when naga rejects the harness as written (or its module uses a math
//! function naga's WGSL back end cannot write, or passes a pointer to a component of a local,
//! which its SPIR-V back end panics on), so a pass naga already accepts is compiled
//! byte for byte as the user wrote it. Each pass then rewrites only the constructs it exists
//! for; see [`passes`].
//!
//! A file with its own `void main()` and no `mainImage` is taken as plain Vulkan GLSL: it is
//! compiled as it is (no wrapping, no inputs declared), passes still applied.

pub mod channel_kinds;
pub mod cond;
pub mod inputs;
pub mod passes;
pub mod syntax;
pub mod template;
pub mod types;

/// The token scanner lives in the front end, which repairs what glsl-lang cannot read with it;
/// the harness passes keep reaching it by this path.
pub use crate::source::lex;

use std::collections::{BTreeSet, HashMap};
use std::fmt;
use std::ops::Range;

use naga::ShaderStage;

use crate::diagnostic::{Diagnostic, FileSpan, Severity};
use crate::glsl::shadertoy::{ChannelKind, InputLayout, Uniform};
use crate::naga_front::errors::{self, Anchor};
use crate::naga_front::{self as front, guard, Checked, Failure};
use crate::parse::ty::Ty;
use crate::parse::Dialect;
use crate::source::compose::{self, ComposeOptions, MappedText};
use crate::source::Repair;
use crate::source::SourceFile;

pub use inputs::{ChannelUse, KindSource, SceneInputs};
pub use template::FIRST_FREE_BINDING;

/// How to wrap a pass.
#[derive(Debug, Clone, Default)]
pub struct HarnessOptions {
    /// Channel kinds that override inference (`--channel N=2d|cube|3d`).
    pub channels: Vec<(u8, ChannelKind)>,
    pub entry: Entry,
}

/// The entry point the harness generates.
#[derive(Debug, Clone, Default)]
pub enum Entry {
    /// A fragment shader whose `main()` calls `mainImage(color, fragCoord)` with Shadertoy's
    /// bottom-left origin and writes `color` to location 0.
    #[default]
    Fragment,
    /// A compute shader: the same inputs, then `declarations` (the caller's own resources; set
    /// 0 bindings from [`FIRST_FREE_BINDING`] on are free, e.g.
    /// `layout(std430, set = 0, binding = 20) buffer Points { vec4 p[]; };`), the pass's code,
    /// then `layout(local_size_x = local_size) in; void main() { main_body }`. `mainImage` is
    /// not called (and need not exist).
    Compute {
        declarations: String,
        main_body: String,
        local_size: u32,
    },
}

/// What kind of file was wrapped.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Mode {
    /// A Shadertoy pass with `mainImage`, wrapped by the harness.
    Shadertoy,
    /// A complete Vulkan GLSL shader with its own `main()`, compiled as it is.
    Vulkan,
}

/// How `main()` knows the render height for the y flip.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum FlipHeight {
    /// The pass reads `iResolution`, so the flip uses `iResolution.y`.
    Resolution,
    /// The pass does not: the block has a harness-private `vec3 sdfn_resolution` where
    /// `iResolution` would be, and [`Harness::layout`] lists [`Uniform::Resolution`] for it.
    Private,
    /// No flip (compute entry, plain Vulkan file).
    None,
}

/// A pass wrapped for naga.
#[derive(Debug)]
pub struct Harness {
    /// The complete shader text; every byte maps back to the user's file, the Common file or
    /// the harness.
    pub text: MappedText,
    /// The bindings the GPU side must provide.
    pub layout: InputLayout,
    /// What the pass itself references (the report); `layout` may hold more (the flip height).
    pub inputs: SceneInputs,
    /// Gap passes that changed the text, in the order they ran.
    pub passes: Vec<&'static str>,
    /// Constructs the gap passes found and left, and why: told with naga's error when naga
    /// still rejects the text.
    pub declined: Vec<passes::Declined>,
    pub mode: Mode,
    pub stage: ShaderStage,
    pub flip: FlipHeight,
    /// The user's file name, for messages.
    pub file_name: String,
    /// The module naga validated for `text`, when it did: the caller owns it
    /// ([`crate::emit::compile`] takes it rather than have naga compile the text again).
    pub validated: Option<Checked>,
    anchor: Range<usize>,
    /// naga can compile the text on an ordinary thread's stack.
    shallow: bool,
}

impl Harness {
    pub(crate) fn is_shallow(&self) -> bool {
        self.shallow
    }

    pub(crate) fn anchor(&self) -> Anchor {
        Anchor {
            range: self.anchor.clone(),
        }
    }
}

/// Why a file cannot be wrapped at all.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum HarnessError {
    /// Neither `mainImage` nor `main` is defined.
    NoEntryPoint { file: String },
    /// A plain Vulkan shader (own `main()`) given a Common file or a compute entry.
    NotAShadertoyPass { file: String, reason: String },
    /// Brackets nested or a statement long beyond anything hand-written.
    TooDeep { file: String },
    /// The tool itself failed on this file.
    Internal { file: String, message: String },
}

impl fmt::Display for HarnessError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            HarnessError::NoEntryPoint { file } => write!(
                f,
                "{file}: no `void mainImage(out vec4, in vec2)` (Shadertoy pass) or `void main()` (Vulkan shader) defined"
            ),
            HarnessError::NotAShadertoyPass { file, reason } => write!(f, "{file}: {reason}"),
            HarnessError::TooDeep { file } => write!(f, "{file}: {}", too_deep()),
            HarnessError::Internal { file, message } => {
                write!(f, "internal error while wrapping {file}: {message}")
            }
        }
    }
}

impl std::error::Error for HarnessError {}

fn too_deep() -> String {
    format!(
        "brackets nested more than {} deep, a statement of more than {} tokens or macros that expand to more than {} tokens: not a shader naga can compile safely",
        inputs::MAX_NESTING,
        inputs::MAX_STATEMENT_TOKENS,
        inputs::MAX_EXPANDED_TOKENS
    )
}

impl HarnessError {
    /// The error as a diagnostic on the user's file.
    pub fn diagnostic(&self) -> Diagnostic {
        let code = match self {
            HarnessError::Internal { .. } => errors::CODE_INTERNAL,
            _ => "harness",
        };
        let message = match self {
            HarnessError::NoEntryPoint { .. } => {
                "no `void mainImage(out vec4 fragColor, in vec2 fragCoord)` or `void main()` defined"
                    .to_string()
            }
            HarnessError::NotAShadertoyPass { reason, .. } => reason.clone(),
            HarnessError::TooDeep { .. } => too_deep(),
            HarnessError::Internal { message, .. } => format!("internal error: {message}"),
        };
        Diagnostic::new(code, Severity::Error, message, FileSpan::user(0..0))
    }
}

/// What [`crate::glsl::webgl2::fragment`] declares for a pass (its channels' sampler kinds,
/// the predefined macros and old uniform names it reads), from the harness's token scan and
/// the front end's types (a `vec3` coordinate reads a cube map); a pass the front end cannot
/// parse keeps the scan's kinds. No naga: the browser compiles the pass as written.
pub fn webgl2_inputs(
    pass: &str,
    common: Option<&str>,
    overrides: &[(u8, ChannelKind)],
) -> crate::glsl::webgl2::PassInputs {
    let scanned = match common {
        Some(c) => format!("{c}\n{pass}"),
        None => pass.to_string(),
    };
    let scan = inputs::scan(&scanned);
    let inferred = {
        let predefined = scan.predefined.clone();
        crate::parse::with_large_stack(move || {
            syntax::Ast::parse(&scanned, Dialect::Shadertoy, &predefined)
                .map(|ast| channel_kinds::infer(&ast))
                .unwrap_or_default()
        })
    };
    crate::glsl::webgl2::PassInputs {
        channels: inputs::resolve_channels(&scan, overrides, &inferred)
            .into_iter()
            .map(|c| (c.index, c.kind))
            .collect(),
        predefined: scan.predefined.clone(),
        aliases: scan.aliases.iter().copied().collect(),
    }
}

/// Wraps `user` (with `common` prepended) for naga and closes the gaps naga has with it.
///
/// Runs on the caller's thread, unless the text is deep enough (a statement of thousands of
/// tokens, brackets nested hundreds deep) to need a large stack for naga and glsl-lang: then
/// on a thread of its own.
pub fn build(
    user: &SourceFile,
    common: Option<&SourceFile>,
    opts: &HarnessOptions,
) -> Result<Harness, HarnessError> {
    let internal = |message: String| HarnessError::Internal {
        file: user.name().to_string(),
        message: format!("panic: {message}"),
    };
    let route = match guard::catch(|| build_inner(user, common, opts, Route::Fast)) {
        Ok(Ok(Some(h))) => return Ok(h),
        Ok(Ok(None)) => Route::Passes,
        Ok(Err(Retry::Deep)) => Route::Full,
        Ok(Err(Retry::Failed(e))) => return Err(e),
        Err(message) => return Err(internal(message)),
    };
    let (owned_user, owned_common, owned_opts) = (user.clone(), common.cloned(), opts.clone());
    let job = move || {
        guard::catch(|| build_inner(&owned_user, owned_common.as_ref(), &owned_opts, route))
    };
    match route {
        Route::Full => crate::parse::with_large_stack(job),
        // A shallow text (see `Scan::is_shallow`) parses and walks within any thread's stack.
        _ => job(),
    }
    .map_err(internal)?
    .map_err(|r| match r {
        Retry::Failed(e) => e,
        Retry::Deep => unreachable!("only the fast route asks for a large stack"),
    })
    .map(|h| h.expect("only the fast route gives up"))
}

/// Which part of [`build`] runs.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Route {
    /// On the caller's stack, only as far as a harness naga accepts: `None` when the gap
    /// passes are needed.
    Fast,
    /// The fast route found that naga rejects the text: straight to the gap passes.
    Passes,
    /// Everything (a text too deep for the fast route).
    Full,
}

/// Why the fast route stopped.
enum Retry {
    /// The text is too deep for an ordinary stack.
    Deep,
    Failed(HarnessError),
}

impl From<HarnessError> for Retry {
    fn from(e: HarnessError) -> Retry {
        Retry::Failed(e)
    }
}

/// Everything that decides the harness text, so it can be rebuilt when channel kinds change.
struct Plan<'a> {
    composed: &'a MappedText,
    scan: &'a inputs::Scan,
    opts: &'a HarnessOptions,
    mode: Mode,
    blank: Vec<Range<usize>>,
}

struct Built {
    text: MappedText,
    layout: InputLayout,
    inputs: SceneInputs,
    flip: FlipHeight,
    /// The generated text before the code.
    header: String,
}

impl<'a> Plan<'a> {
    fn new(
        composed: &'a MappedText,
        scan: &'a inputs::Scan,
        opts: &'a HarnessOptions,
        mode: Mode,
    ) -> Plan<'a> {
        Plan {
            composed,
            scan,
            opts,
            mode,
            blank: blanked(composed, scan, mode),
        }
    }

    /// The uniforms the harness binds and how `main()` knows the height.
    fn bound(&self) -> (BTreeSet<Uniform>, FlipHeight) {
        let mut bound: BTreeSet<Uniform> = self.scan.uniforms.clone();
        let flip = if !matches!(self.opts.entry, Entry::Fragment) {
            FlipHeight::None
        } else if bound.contains(&Uniform::Resolution) {
            FlipHeight::Resolution
        } else {
            bound.insert(Uniform::Resolution);
            FlipHeight::Private
        };
        (bound, flip)
    }

    fn wrap_with<R>(&self, flip: FlipHeight, f: impl FnOnce(&template::Wrap) -> R) -> R {
        let height = match flip {
            FlipHeight::Private => format!("{}.y", template::PRIVATE_RESOLUTION),
            _ => "iResolution.y".to_string(),
        };
        let wrap = match &self.opts.entry {
            Entry::Fragment => template::Wrap::Fragment { height: &height },
            Entry::Compute {
                declarations,
                main_body,
                local_size,
            } => template::Wrap::Compute {
                declarations,
                main_body,
                local_size: *local_size,
            },
        };
        f(&wrap)
    }

    /// The code the gap passes edit: the pass with what the wrapping takes out blanked, then
    /// the harness's `main()` (which they may edit too: a global's initializer moves there).
    /// A Vulkan file is its own code.
    fn code(&self) -> MappedText {
        if self.mode == Mode::Vulkan {
            return self.composed.clone();
        }
        let (_, flip) = self.bound();
        let footer = self.wrap_with(flip, |w| template::header_and_footer("", w).1);
        template::code(self.composed, &self.blank, &footer)
    }

    /// The harness text: the declarations for `code` (channel kinds from `inferred` where
    /// nothing stronger decides), then `code`.
    fn build(&self, code: &MappedText, inferred: &HashMap<u8, ChannelKind>) -> Built {
        if self.mode == Mode::Vulkan {
            return Built {
                text: code.clone(),
                layout: InputLayout::default(),
                inputs: SceneInputs {
                    uniforms: self.scan.uniforms.clone(),
                    channels: Vec::new(),
                },
                flip: FlipHeight::None,
                header: String::new(),
            };
        }
        let channels = inputs::resolve_channels(self.scan, &self.opts.channels, inferred);
        let (bound, flip) = self.bound();
        let layout = InputLayout::new(&bound, channels.iter().map(|c| (c.index, c.kind)).collect());
        let decls = template::input_declarations(
            &layout,
            flip == FlipHeight::Private,
            &self.scan.predefined,
            &self.scan.aliases,
        );
        let header = self.wrap_with(flip, |w| template::header_and_footer(&decls, w).0);
        Built {
            text: template::around(&header, code),
            layout,
            inputs: SceneInputs {
                uniforms: self.scan.uniforms.clone(),
                channels,
            },
            flip,
            header,
        }
    }

    /// How the passes read the code of `built`: what its header declares, typed, and every
    /// name it spells.
    fn frame(&self, built: &Built) -> passes::Frame {
        if self.mode == Mode::Vulkan {
            return passes::Frame::alone(Dialect::Vulkan);
        }
        let mut around: Vec<(String, Ty)> = Vec::new();
        for &(u, _) in &built.layout.uniforms {
            let name = match (u, built.flip) {
                (Uniform::Resolution, FlipHeight::Private) => template::PRIVATE_RESOLUTION,
                _ => u.name(),
            };
            around.push((name.to_string(), Ty::of_uniform(u)));
        }
        for &(alias, u) in crate::glsl::shadertoy::ALIASES {
            if self.scan.aliases.contains(alias)
                && built.layout.uniforms.iter().any(|&(v, _)| v == u)
            {
                around.push((alias.to_string(), Ty::of_uniform(u)));
            }
        }
        for &(i, kind) in &built.layout.channels {
            around.push((format!("iChannel{i}"), kind.ty()));
        }
        if matches!(self.opts.entry, Entry::Fragment) {
            around.push((
                template::FRAGMENT_OUTPUT.to_string(),
                Ty::Vector(crate::parse::ty::Scalar::Float, 4),
            ));
        }
        let names = lex::tokenize(&built.header)
            .iter()
            .filter(|t| t.kind == lex::TokKind::Ident)
            .map(|t| t.text(&built.header).to_string())
            .collect();
        passes::Frame {
            dialect: Dialect::Shadertoy,
            predefined: self.scan.predefined.clone(),
            around,
            names,
        }
    }
}

fn stage_of(mode: Mode, scan: &inputs::Scan, entry: &Entry) -> ShaderStage {
    match (mode, entry) {
        (Mode::Shadertoy, Entry::Compute { .. }) => ShaderStage::Compute,
        (Mode::Vulkan, _) if scan.has_local_size => ShaderStage::Compute,
        _ => ShaderStage::Fragment,
    }
}

/// The mode, after the checks that refuse a file, from the scan of its composed text.
fn mode_of(
    scan: &inputs::Scan,
    file: &str,
    common: Option<&SourceFile>,
    opts: &HarnessOptions,
) -> Result<Mode, HarnessError> {
    let file = file.to_string();
    if scan.is_too_deep() {
        return Err(HarnessError::TooDeep { file });
    }
    let mode = if scan.defines_main && !scan.defines_main_image {
        Mode::Vulkan
    } else if scan.defines_main_image || matches!(opts.entry, Entry::Compute { .. }) {
        Mode::Shadertoy
    } else {
        return Err(HarnessError::NoEntryPoint { file });
    };
    if mode == Mode::Vulkan {
        let reason = if common.is_some() {
            Some("a Common file applies to Shadertoy passes; this file defines its own `main()`")
        } else if matches!(opts.entry, Entry::Compute { .. }) {
            Some("the compute entry wraps a Shadertoy pass; this file defines its own `main()`")
        } else {
            None
        };
        if let Some(reason) = reason {
            return Err(HarnessError::NotAShadertoyPass {
                file,
                reason: reason.to_string(),
            });
        }
    }
    Ok(mode)
}

/// What the wrapping takes out of the composed text: re-declared uniforms, and a Shadertoy
/// pass's own `#version` line (the harness states its own).
fn blanked(composed: &MappedText, scan: &inputs::Scan, mode: Mode) -> Vec<Range<usize>> {
    let mut blank = scan.redeclared.clone();
    if mode == Mode::Shadertoy {
        if let Some(v) = compose::version_line(composed.text()) {
            blank.push(v);
        }
    }
    blank
}

fn build_inner(
    user: &SourceFile,
    common: Option<&SourceFile>,
    opts: &HarnessOptions,
    route: Route,
) -> Result<Option<Harness>, Retry> {
    if route != Route::Passes {
        // naga first, on the user's bytes as written (only a BOM and a late `#version` blanked).
        let composed = compose::compose_with(user, common, ComposeOptions { verbatim: true });
        let scan = inputs::scan(composed.text());
        let mode = mode_of(&scan, user.name(), common, opts)?;
        if route == Route::Fast && !scan.is_shallow() {
            return Err(Retry::Deep);
        }
        // A global initialized by a call of the user's is accepted by naga and never stored:
        // the gap passes run whatever naga says, so its first look would be wasted.
        if scan.global_init_calls_user_function {
            if route == Route::Fast {
                return Ok(None);
            }
        } else {
            let plan = Plan::new(&composed, &scan, opts, mode);
            let stage = stage_of(mode, &scan, &opts.entry);
            let built = plan.build(&plan.code(), &HashMap::new());
            match validate(built.text.text(), stage) {
                Ok(c) if !front::needs_gap_passes(&c.module) => {
                    return Ok(Some(finish(
                        user,
                        &scan,
                        built,
                        Vec::new(),
                        mode,
                        stage,
                        Some(c),
                    )));
                }
                _ if route == Route::Fast => return Ok(None),
                _ => {}
            }
        }
    }
    // The gap passes, on the front end's composition: glsl-lang parses the code, so it gets
    // the repairs glsl-lang needs (which naga reads the same).
    let composed = compose::compose(user, common);
    let scan = inputs::scan(composed.text());
    let mode = mode_of(&scan, user.name(), common, opts)?;
    let plan = Plan::new(&composed, &scan, opts, mode);
    let stage = stage_of(mode, &scan, &opts.entry);
    let code = plan.code();
    let mut built = plan.build(&code, &HashMap::new());
    let mut passes = Vec::new();
    // Repairs beyond the verbatim text's (a BOM, a late `#version`) change what naga reads.
    let repaired = composed
        .repairs()
        .iter()
        .any(|r| !matches!(r, Repair::Bom | Repair::LateVersion));
    let mut declined = Vec::new();
    let checked = {
        let before = built.text.text().to_string();
        let (outcome, mut gaps) = passes::close_gaps(&plan, code, &mut built, &mut passes);
        declined.extend(outcome.declined.iter().cloned());
        // One more round on the passes' own output (a fresh parse of it), wrapped again.
        let mut another_round = |built: &mut Built, passes: &mut Vec<&'static str>| {
            let more = passes::run_text_passes(&mut gaps.code, None, &gaps.frame, passes);
            if more.changed {
                *built = plan.build(&gaps.code, &gaps.kinds);
            }
            for d in more.declined {
                if !declined.contains(&d) {
                    declined.push(d);
                }
            }
            more.changed
        };
        if outcome.changed || repaired || built.text.text() != before {
            match validate(built.text.text(), stage) {
                Ok(c) if !front::passes_component_pointer(&c.module) => Some(c),
                // A component pointer left over (the call sat in code the passes could
                // not see on the first round): one more round, and keep the result only
                // if naga still accepts it; the SPIR-V writer's guard names the construct
                // otherwise.
                Ok(c) => {
                    if another_round(&mut built, &mut passes) {
                        validate(built.text.text(), stage).ok()
                    } else {
                        Some(c)
                    }
                }
                // A fix can uncover the next gap (or one edit gave way to another):
                // one more look at the new text.
                Err(_) => another_round(&mut built, &mut passes)
                    .then(|| validate(built.text.text(), stage).ok())
                    .flatten(),
            }
        } else {
            None
        }
    };
    let mut h = finish(user, &scan, built, passes, mode, stage, checked);
    h.declined = declined;
    Ok(Some(h))
}

/// The harness, with the IR passes of the module naga validated (if it did) listed after the
/// text passes.
fn finish(
    user: &SourceFile,
    scan: &inputs::Scan,
    built: Built,
    mut passes: Vec<&'static str>,
    mode: Mode,
    stage: ShaderStage,
    checked: Option<Checked>,
) -> Harness {
    for p in checked.iter().flat_map(|c| &c.ir_passes) {
        if !passes.contains(p) {
            passes.push(p);
        }
    }
    Harness {
        shallow: scan.is_shallow(),
        text: built.text,
        layout: built.layout,
        inputs: built.inputs,
        passes,
        declined: Vec::new(),
        mode,
        stage,
        flip: built.flip,
        file_name: user.name().to_string(),
        anchor: anchor_in(user.text()),
        validated: checked,
    }
}

/// naga's verdict on a harness text, with the harness's IR passes ([`passes::apply_ir`]) run
/// between its front end and the validator.
pub fn validate(text: &str, stage: ShaderStage) -> Result<Checked, Failure> {
    front::check(text, stage, passes::apply_ir)
}

/// Where errors in generated code point: the user's `mainImage` name, else the file start.
fn anchor_in(text: &str) -> Range<usize> {
    let toks = lex::tokenize(text);
    toks.windows(2)
        .find(|w| w[0].is(text, "mainImage") && w[1].is(text, "("))
        .map(|w| w[0].range())
        .unwrap_or(0..0)
}

/// A short report of what was wrapped: inputs used and passes applied.
pub fn report_text(h: &Harness) -> String {
    let mut s = String::new();
    s.push_str(&format!(
        "{}: {} ({})\n",
        h.file_name,
        match h.mode {
            Mode::Shadertoy => "Shadertoy pass",
            Mode::Vulkan => "Vulkan GLSL shader, compiled as is",
        },
        match h.stage {
            ShaderStage::Compute => "compute",
            _ => "fragment",
        }
    ));
    let uniforms: Vec<&str> = h.inputs.uniforms.iter().map(|u| u.name()).collect();
    s.push_str(&format!(
        "  uniforms: {}\n",
        if uniforms.is_empty() {
            "none".to_string()
        } else {
            uniforms.join(", ")
        }
    ));
    if h.inputs.channels.is_empty() {
        s.push_str("  channels: none\n");
    }
    for c in &h.inputs.channels {
        s.push_str(&format!(
            "  iChannel{}: {} ({})\n",
            c.index,
            c.kind.as_str(),
            match c.source {
                KindSource::Override => "--channel",
                KindSource::Declared => "declared by the pass",
                KindSource::Inferred => "inferred from sampling",
                KindSource::Default => "default",
            }
        ));
    }
    if h.flip == FlipHeight::Private {
        s.push_str("  y flip: harness-private `sdfn_resolution` (iResolution's slot)\n");
    }
    s.push_str(&format!(
        "  passes: {}\n",
        if h.passes.is_empty() {
            "none".to_string()
        } else {
            h.passes.join(", ")
        }
    ));
    s
}

/// The same report as JSON.
pub fn report_json(h: &Harness) -> serde_json::Value {
    serde_json::json!({
        "file": h.file_name,
        "mode": match h.mode { Mode::Shadertoy => "shadertoy", Mode::Vulkan => "vulkan" },
        "stage": match h.stage { ShaderStage::Compute => "compute", _ => "fragment" },
        "uniforms": h.inputs.uniforms.iter().map(|u| u.name()).collect::<Vec<_>>(),
        "channels": h.inputs.channels,
        "layout": {
            "uniforms": h.layout.uniforms.iter().map(|(u, at)| serde_json::json!({
                "name": u.name(), "offset": at })).collect::<Vec<_>>(),
            "block_size": h.layout.block_size,
        },
        "flip": match h.flip {
            FlipHeight::Resolution => "iResolution",
            FlipHeight::Private => template::PRIVATE_RESOLUTION,
            FlipHeight::None => "none",
        },
        "passes": h.passes,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The harness of a pass given as text, with the default options.
    fn wrap_pass(name: &str, src: impl Into<String>) -> Harness {
        build(
            &SourceFile::new(name, src.into()),
            None,
            &HarnessOptions::default(),
        )
        .unwrap()
    }

    /// The longest statement and deepest nesting the fast route takes, with a gap pass, on a
    /// test thread's 2 MiB stack.
    #[test]
    fn shallow_limits_fit_an_ordinary_stack() {
        let sum = vec!["p.x"; 250].join(" + ");
        let nested = format!("{}p.y{}", "(1.0 + ".repeat(90), ")".repeat(90));
        let src = format!(
            "float f(const in vec3 p) {{ float a = {sum}; return a + {nested}; }}\nvoid mainImage(out vec4 c, in vec2 g) {{ c = vec4(f(vec3(g, 1.0))); }}\n"
        );
        let scan = inputs::scan(&src);
        assert!(
            scan.is_shallow(),
            "{} tokens, {} deep",
            scan.max_statement_tokens,
            scan.max_nesting
        );
        assert!(scan.max_statement_tokens > 990 && scan.max_nesting > 90);
        let user = SourceFile::new("deep.glsl", src);
        let h = std::thread::Builder::new()
            .stack_size(2 << 20)
            .spawn(move || build(&user, None, &HarnessOptions::default()).map(|h| h.passes))
            .unwrap()
            .join()
            .unwrap()
            .unwrap();
        assert_eq!(h, vec!["const_params"]);
    }

    #[test]
    fn fast_route_keeps_bytes_and_slow_route_survives_glsl_langs_lexer() {
        let ok = "void mainImage(out vec4 c, in vec2 g) { c = vec4(5e-4+g.x); }\n";
        let h = wrap_pass("a.glsl", ok);
        assert!(h.text.text().contains(ok), "{}", h.text.text());
        let gap = "float f(const in float t) { return 5e-4+t; }\nvoid mainImage(out vec4 c, in vec2 g) { c = vec4(f(g.x)); }\n";
        let h = wrap_pass("b.glsl", gap);
        assert_eq!(h.passes, vec!["const_params"]);
        assert!(h.validated.is_some(), "naga rejects:\n{}", h.text.text());
    }

    /// A local named like a struct: naga and glsl-lang alike read it as the type. The repair
    /// is the front end's; the harness reports it among its gap passes.
    #[test]
    fn struct_shadow_is_the_front_ends_repair_and_closes_nagas_gap() {
        let src = passes::testing::repro("struct_name_shadow");
        assert!(passes::testing::naga(&src).is_err());
        let h = wrap_pass("s.frag", src);
        assert!(h.passes.contains(&passes::STRUCT_SHADOW), "{:?}", h.passes);
        let out = h.text.text();
        assert!(
            out.contains("float hit_v = gl_FragCoord.x * 0.5; fragColor = vec4(hit_v, 0.0"),
            "{out}"
        );
        assert!(out.contains("struct hit { float t; };"), "{out}");
        assert!(h.validated.is_some(), "{out}");
        let at = out.find("hit_v =").unwrap();
        assert_eq!(h.text.location(at).origin, crate::source::Origin::User);
    }

    #[test]
    fn struct_shadow_renames_parameters_and_members() {
        let src = "#version 450\nlayout(location=0) out vec4 o;\nstruct d { float v; };\nstruct S { float d; };\nfloat f(vec2 d){ S s; s.d = d.x; return s.d; }\nd g() { d r; r.v = 1.0; return r; }\nvoid main() { o = vec4(f(gl_FragCoord.xy) + g().v); }\n";
        assert!(passes::testing::naga(src).is_err());
        let out = compose::compose(&SourceFile::new("p.frag", src), None);
        let out = out.text();
        // The member named like a struct gets the same fresh name, at its declaration and
        // every read after a `.` (glsl-lang reads `float d;` as a type there too).
        assert!(
            out.contains("float f(vec2 d_v){ S s; s.d_v = d_v.x; return s.d_v; }"),
            "{out}"
        );
        assert!(out.contains("struct S { float d_v; };"), "{out}");
        assert!(out.contains("d g() { d r;"), "{out}");
        passes::testing::naga(out).unwrap();
    }

    #[test]
    fn deep_text_takes_the_large_stack() {
        let sum = vec!["p.x"; 3000].join(" + ");
        let src = format!(
            "float f(const in vec3 p) {{ return {sum}; }}\nvoid mainImage(out vec4 c, in vec2 g) {{ c = vec4(f(vec3(g, 1.0))); }}\n"
        );
        let user = SourceFile::new("deeper.glsl", src);
        let h = std::thread::Builder::new()
            .stack_size(2 << 20)
            .spawn(move || {
                let h = build(&user, None, &HarnessOptions::default()).unwrap();
                (h.passes.clone(), h.validated.is_some())
            })
            .unwrap()
            .join()
            .unwrap();
        assert_eq!(h, (vec!["const_params"], true));
    }

    /// The passes read the pass as the harness compiles it: `HW_PERFORMANCE` defined, so the
    /// live branch is the one they close the gap in.
    #[test]
    fn gap_passes_see_the_branch_hw_performance_selects() {
        let src = "#ifdef HW_PERFORMANCE\nfloat f(const in float t) { return t * 2.0; }\n#else\nfloat f(float t) { return t; }\n#endif\nvoid mainImage(out vec4 c, in vec2 g) { c = vec4(f(g.x)); }\n";
        let h = wrap_pass("hw.glsl", src);
        assert_eq!(h.passes, vec!["const_params"]);
        assert!(h.validated.is_some(), "naga rejects:\n{}", h.text.text());
        assert!(h.text.text().contains("#define HW_PERFORMANCE 1\n"));
    }

    /// A channel passed to a `sampler2D` parameter: in the pass `iChannel0` is a name the
    /// harness declares, and the call passes its texture and sampler.
    #[test]
    fn a_channel_argument_becomes_the_harness_texture_and_sampler() {
        let src = "vec4 tap(sampler2D s, vec2 uv) { return texture(s, uv); }\nvoid mainImage(out vec4 c, in vec2 g) { c = tap(iChannel0, g / iResolution.xy); }\n";
        let h = wrap_pass("tap.glsl", src);
        assert!(h.passes.contains(&"sampler_params"), "{:?}", h.passes);
        let out = h.text.text();
        assert!(
            out.contains("c = tap(iChannel0_tex, iChannel0_smp, g"),
            "{out}"
        );
        assert!(h.validated.is_some(), "naga rejects:\n{out}");
    }

    /// A cubemap told by a three-component coordinate: the declarations change, the code the
    /// passes edit does not.
    #[test]
    fn channel_kinds_from_types_rewrap_the_same_code() {
        let src = "float f(const in vec3 d) { return texture(iChannel0, d).r; }\nvoid mainImage(out vec4 c, in vec2 g) { c = vec4(f(vec3(g, 1.0))); }\n";
        let h = wrap_pass("cube.glsl", src);
        assert_eq!(h.layout.channels, vec![(0, ChannelKind::Cube)]);
        let out = h.text.text();
        assert!(out.contains("uniform textureCube iChannel0_tex;"), "{out}");
        assert!(
            out.contains("float f(vec3 d)") || out.contains("float f(in vec3 d)"),
            "{out}"
        );
        assert!(h.validated.is_some(), "naga rejects:\n{out}");
    }

    #[test]
    fn the_old_time_alias_reads_itime() {
        let src = "void mainImage(out vec4 c, in vec2 g) { c = vec4(sin(iGlobalTime)); }\n";
        let h = wrap_pass("alias.glsl", src);
        assert!(h.inputs.uniforms.contains(&Uniform::Time));
        assert!(h.text.text().contains("#define iGlobalTime iTime\n"));
        assert!(h.validated.is_some(), "naga rejects:\n{}", h.text.text());
        // A port that defines the alias itself keeps its own definition.
        let own = format!("#define iGlobalTime iTime\n{src}");
        let h = wrap_pass("own.glsl", own);
        assert_eq!(h.text.text().matches("#define iGlobalTime").count(), 1);
        assert!(h.validated.is_some(), "naga rejects:\n{}", h.text.text());
    }
}
