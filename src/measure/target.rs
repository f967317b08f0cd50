//! The scene to measure: the user's SDF and how their normal function calls it (callee,
//! distance accessor, extra arguments), plus their current estimator for comparison.

use std::collections::BTreeSet;

use super::error::MeasureError;
use crate::analysis::{self, Epsilon, Estimator};
use crate::glsl::shadertoy::Uniform;
use crate::parse;
use crate::source::compose::compose;
use crate::source::compose::MappedText;
use crate::source::{Origin, SourceFile};
use crate::verify::signature::Signature;

use super::call_locals::{self, ProbeLocal};
use super::estimators::PasteTarget;
use crate::rewrite::tetra_loop::{wrapper_of, Wrap};

/// How the estimators read the distance: `callee(<pos>, extra...)<.accessor>`.
#[derive(Debug, Clone, PartialEq, Eq, serde::Serialize)]
pub struct SdfCall {
    pub callee: String,
    pub accessor: Option<String>,
    pub extra_args: Vec<String>,
    pub position_arg: usize,
    /// Locals of the normal function the call passes to `out`/`inout` parameters, which every
    /// probe declares at file scope (see [`call_locals`]).
    pub locals: Vec<ProbeLocal>,
    /// The value the position reaches the SDF inside (`vec4(<pos>, iTime)`), rebuilt around
    /// each probe's point as the normal function builds it around its own.
    pub wrap: Option<Wrap>,
    /// Calls in one inlined copy of the SDF (see [`analysis::inline_size`]): what decides
    /// whether the tetrahedron's loop form pays (SN201's policy, which `measure` follows).
    pub inlined_calls: usize,
}

impl SdfCall {
    /// A call with `pos` (GLSL text) as the position.
    pub fn call(&self, pos: &str) -> String {
        let wrapped = self.wrap.as_ref().map(|w| w.around(pos));
        let pos = wrapped.as_deref().unwrap_or(pos);
        let mut args: Vec<&str> = self.extra_args.iter().map(String::as_str).collect();
        args.insert(self.position_arg.min(args.len()), pos);
        let mut s = format!("{}({})", self.callee, args.join(", "));
        if let Some(a) = &self.accessor {
            s.push('.');
            s.push_str(a);
        }
        s
    }

    /// File-scope declarations the call needs outside the user's normal function (empty for
    /// most SDFs).
    pub fn declarations(&self) -> String {
        self.locals
            .iter()
            .map(|l| format!("{} {};\n", l.ty, l.name))
            .collect()
    }
}

/// The user's own normal function, as `check` sees it.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct CurrentNormal {
    pub function: String,
    pub line: usize,
    pub estimator: Estimator,
    pub samples: usize,
    pub epsilon: Epsilon,
    /// Its samples make a consistent gradient estimate of its form (`check` finds no error).
    pub consistent: bool,
    /// How a probe calls it; `None` when it takes arguments a probe cannot supply.
    pub call: Option<ProbeCall>,
    /// The parameter every call passes a constant times the ray distance
    /// (`calcNormal(pos, 0.0002*t)`), and that constant: an epsilon written in it (`1.73*h`)
    /// is that many times the ray distance (`3.46e-4*t`).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub scaled_by_caller: Option<(String, f64)>,
}

#[derive(Debug, Clone, PartialEq, Eq, serde::Serialize)]
pub enum ProbeArg {
    Point,
    RayDistance,
    /// The constant every call passes (a step `h` called with `0.001`), as a GLSL literal.
    Constant(String),
    /// The ray distance times the constant every call scales it by (`0.0002*t`), the
    /// constant as a GLSL literal.
    ScaledRayDistance(String),
}

/// A call of the user's normal function from a probe.
#[derive(Debug, Clone, PartialEq, Eq, serde::Serialize)]
pub struct ProbeCall {
    pub function: String,
    pub args: Vec<ProbeArg>,
}

impl ProbeCall {
    pub fn render(&self, point: &str, ray_distance: &str) -> String {
        let args: Vec<String> = self
            .args
            .iter()
            .map(|a| match a {
                ProbeArg::Point => point.to_string(),
                ProbeArg::RayDistance => ray_distance.to_string(),
                ProbeArg::Constant(text) => text.clone(),
                ProbeArg::ScaledRayDistance(k) => format!("{k}*{ray_distance}"),
            })
            .collect();
        format!("{}({})", self.function, args.join(", "))
    }
}

/// What to measure when the file has several candidates.
#[derive(Debug, Clone, Default)]
pub struct SdfChoice {
    /// The normal function whose SDF call is measured (default: the first one).
    pub normal_function: Option<String>,
    /// An SDF function taking just a `vec3`, used as is (when there is no normal function, or
    /// to override it).
    pub sdf: Option<String>,
}

#[derive(Debug, Clone)]
pub struct Scene {
    pub file: SourceFile,
    pub common: Option<SourceFile>,
    /// The Common tab and the user's file as one text, with offsets back to both.
    pub composed: MappedText,
    pub sdf: SdfCall,
    pub current: Option<CurrentNormal>,
    /// Shadertoy uniforms the code names.
    pub uniforms: BTreeSet<Uniform>,
    /// Channels the code names.
    pub channels: Vec<u8>,
    /// How a capture render records the current normal function's calls, or why it cannot.
    pub signature: Result<Signature, String>,
    /// How code printed for the user must be declared to take the current function's place.
    pub paste: PasteTarget,
    /// Calls in the whole pass once inlined (`mainImage` and all it reaches).
    pub pass_inlined_calls: usize,
    /// Set when the normal function takes no ray distance but every caller has one (SN103):
    /// `file` is then the pass with the function passed it ([`crate::fix::ray_distance`]), so
    /// that `k*t` epsilons are measured at the scene's own `t`, and these are the edits.
    pub threaded: Option<crate::fix::ray_distance::Threading>,
    /// How code is declared to take the function's place as the user wrote it (`paste` with
    /// the ray distance added when `threaded`): what a fixed epsilon is printed with.
    pub paste_as_written: PasteTarget,
}

/// Finds the SDF of a pass. Parses on a large-stack thread.
pub fn load_scene(
    file: &SourceFile,
    common: Option<&SourceFile>,
    choice: &SdfChoice,
) -> Result<Scene, MeasureError> {
    let (file, common, choice) = (file.clone(), common.cloned(), choice.clone());
    parse::with_large_stack(move || load_on_this_thread(&file, common.as_ref(), &choice, true))
}

fn load_on_this_thread(
    file: &SourceFile,
    common: Option<&SourceFile>,
    choice: &SdfChoice,
    may_thread: bool,
) -> Result<Scene, MeasureError> {
    let composed = compose(file, common);
    let position = |offset: usize| -> String {
        let loc = composed.location(offset);
        match (loc.origin, common) {
            (Origin::Common, Some(c)) => {
                let (l, col) = c.line_col(loc.offset);
                format!("{}:{l}:{col}", c.name())
            }
            _ => {
                let (l, col) = file.line_col(loc.offset);
                format!("{}:{l}:{col}", file.name())
            }
        }
    };
    let unit = parse::parse(composed.clone())
        .map_err(|f| MeasureError::Source(format!("{}: {}", position(f.range.start), f.message)))?;
    let analysis = analysis::analyze(&unit);
    let prog = &analysis.program;

    let normal = match &choice.normal_function {
        Some(name) => Some(
            analysis
                .normals
                .iter()
                .find(|n| &n.name == name)
                .ok_or_else(|| {
                    let found: Vec<&str> =
                        analysis.normals.iter().map(|n| n.name.as_str()).collect();
                    MeasureError::NoSdf(format!(
                        "{}: no normal function named `{name}` (found: {})",
                        file.name(),
                        if found.is_empty() {
                            "none".to_string()
                        } else {
                            found.join(", ")
                        }
                    ))
                })?,
        ),
        None => analysis.normals.first(),
    };
    let current = normal.map(|n| CurrentNormal {
        function: n.name.clone(),
        line: file
            .line_col(composed.location(n.name_range.start).offset)
            .0,
        estimator: n.estimator,
        samples: n.samples,
        epsilon: n.epsilon.clone(),
        consistent: n.geometry.is_consistent(),
        call: probe_call(&analysis, n),
        scaled_by_caller: scaled_by_caller(&analysis, n),
    });

    let single_vec3 = |name: &str| {
        prog.functions.iter().find(|f| {
            f.name == name && f.def.is_some() && f.params.len() == 1 && f.params[0].ty.is_vec3()
        })
    };
    let sdf = match (&choice.sdf, normal) {
        (Some(name), _) => {
            let f = single_vec3(name).ok_or_else(|| {
                MeasureError::NoSdf(format!(
                    "{}: --sdf {name}: no function `{name}` taking one vec3",
                    file.name()
                ))
            })?;
            sdf_from_return(name, &f.ret)?
        }
        (None, Some(n)) => {
            let at = |why: String| {
                MeasureError::NoSdf(format!("{}: {why}", position(n.name_range.start)))
            };
            let wrap = wrapper_of(prog, n).map_err(at)?;
            SdfCall {
                callee: n.sdf.callee.clone(),
                accessor: n.sdf.accessor.clone(),
                extra_args: n.sdf.extra_args.clone(),
                position_arg: n.sdf.position_arg,
                locals: call_locals::probe_locals(prog, n, wrap.as_ref()).map_err(at)?,
                wrap,
                inlined_calls: 0,
            }
        }
        (None, None) => {
            let f = ["map", "sdf", "scene", "de"]
                .iter()
                .find_map(|name| single_vec3(name))
                .ok_or_else(|| {
                    MeasureError::NoSdf(format!(
                        "{}: no normal function found and no SDF `map(vec3)` to measure \
                         (name one with --sdf)",
                        file.name()
                    ))
                })?;
            sdf_from_return(&f.name, &f.ret)?
        }
    };

    let signature = match normal {
        Some(n) => Signature::of(&analysis, n).map_err(|why| format!("`{}`: {why}", n.name)),
        None => Err("the file has no normal function".to_string()),
    };
    let declarations = normal.and_then(|n| crate::verify::signature::declarations_of(&analysis, n));
    let paste = paste_target(
        &unit,
        normal,
        signature.as_ref().ok(),
        declarations,
        current.as_ref(),
    );
    // SN103 asks for `k*t` where the callers have `t`; to measure one at the scene's `t`, and
    // to print it with the caller edits it needs, measure the pass with `t` passed.
    if let (true, None, Some(n), Some(_)) = (
        may_thread,
        &paste.ray_distance,
        normal,
        current.as_ref().and_then(|c| c.call.as_ref()),
    ) {
        if choice.sdf.is_none() {
            if let Ok(t) = crate::fix::ray_distance::plan(&analysis, file, n) {
                let threaded = SourceFile::new(file.name(), t.apply(file.text()));
                let choice = SdfChoice {
                    normal_function: Some(n.name.clone()),
                    sdf: None,
                };
                if let Ok(mut scene) = load_on_this_thread(&threaded, common, &choice, false) {
                    if scene.paste.ray_distance.as_deref() == Some(t.param.as_str()) {
                        scene.paste_as_written = paste;
                        scene.threaded = Some(t);
                        return Ok(scene);
                    }
                }
            }
        }
    }
    let (uniforms, channels) = inputs_named(composed.text());
    let sizes = analysis::inline_size::InlineSizes::new(prog);
    let mut sdf = sdf;
    sdf.inlined_calls = sizes.of(&sdf.callee);
    let pass_inlined_calls = sizes.of("mainImage");
    Ok(Scene {
        file: file.clone(),
        common: common.cloned(),
        composed: composed.clone(),
        sdf,
        current,
        uniforms,
        channels,
        signature,
        paste_as_written: paste.clone(),
        paste,
        pass_inlined_calls,
        threaded: None,
    })
}

/// How printed code replaces the current function: its declaration as written, and the
/// file's runtime-zero macro (a `ZERO` that means something else gets a fresh name).
fn paste_target(
    unit: &parse::ParsedUnit,
    normal: Option<&analysis::NormalFunction>,
    sig: Option<&Signature>,
    declarations: Option<Vec<String>>,
    current: Option<&CurrentNormal>,
) -> PasteTarget {
    let mut t = PasteTarget::default();
    let compact = |b: &str| b.chars().filter(|c| !c.is_whitespace()).collect::<String>();
    if let Some(m) = unit.macros.iter().find(|m| {
        m.params.is_none()
            && matches!(
                compact(&m.body).as_str(),
                "(min(iFrame,0))" | "min(iFrame,0)"
            )
    }) {
        t.zero = m.name.clone();
        t.define_zero = false;
    } else if unit.macro_named("ZERO").is_some() {
        t.zero = "SN_ZERO".into();
    }
    // The user's name and parameters, also where a probe cannot carry them (a `bool inside`):
    // the printed code replaces their function, so its callers must still compile.
    let (Some(n), Some(declarations)) = (normal, declarations) else {
        return t;
    };
    // A function that computes its own point (`vec3 p = r.o + t*r.d`) cannot take the printed
    // body, which samples around a parameter: print a new `calcNormal(in vec3 p)` to call with
    // that point instead.
    if let Some(why) = n.local_position_reason() {
        t.cannot_replace = Some(why);
        return t;
    }
    t.name = n.name.clone();
    t.declarations = declarations;
    t.position = n.position_param.clone();
    t.normalizes = n.normalize_count > 0;
    let Some(sig) = sig else {
        return t;
    };
    t.ray_distance = current
        .and_then(|c| c.call.as_ref())
        .and_then(|call| call.args.iter().position(|a| *a == ProbeArg::RayDistance))
        .and_then(|i| sig.names.get(i).cloned());
    t
}

/// The point for the position parameter; for a float one, the ray distance where it is one,
/// else the constant every call passes.
fn probe_call(
    analysis: &analysis::Analysis<'_>,
    n: &analysis::NormalFunction,
) -> Option<ProbeCall> {
    use analysis::value::{Scalar, Ty};
    let prog = &analysis.program;
    let f = prog
        .functions
        .iter()
        .find(|f| f.name == n.name && f.def.is_some())?;
    let args: Option<Vec<ProbeArg>> = f
        .params
        .iter()
        .enumerate()
        .map(|(i, p)| {
            if p.name == n.position_param && p.ty.is_vec3() {
                Some(ProbeArg::Point)
            } else if p.ty == Ty::Scalar(Scalar::Float)
                && p.mode == analysis::program::ParamMode::In
            {
                match analysis.float_param(n, i)? {
                    analysis::FloatParam::RayDistance => Some(ProbeArg::RayDistance),
                    // The interpreter holds f32 constants widened to f64: printed as f32,
                    // `0.001` reads back as the value the user wrote.
                    analysis::FloatParam::Constant(v) => {
                        Some(ProbeArg::Constant(format!("{:?}", v as f32)))
                    }
                    analysis::FloatParam::ScaledRayDistance(k) => {
                        Some(ProbeArg::ScaledRayDistance(format!("{:?}", k as f32)))
                    }
                    analysis::FloatParam::Other => None,
                }
            } else {
                None
            }
        })
        .collect();
    let args = args?;
    let floats = args.iter().filter(|a| **a == ProbeArg::RayDistance).count();
    (floats <= 1 && f.ret.is_vec3()).then(|| ProbeCall {
        function: n.name.clone(),
        args,
    })
}

/// The float parameter of `n` that every call passes as a constant times its ray distance,
/// with that constant ([`analysis::FloatParam::ScaledRayDistance`]).
fn scaled_by_caller(
    analysis: &analysis::Analysis<'_>,
    n: &analysis::NormalFunction,
) -> Option<(String, f64)> {
    let f = analysis
        .program
        .functions
        .iter()
        .find(|f| f.name == n.name && f.def.is_some())?;
    f.params
        .iter()
        .enumerate()
        .find_map(|(i, p)| match analysis.float_param(n, i)? {
            analysis::FloatParam::ScaledRayDistance(k) => Some((p.name.clone(), k)),
            _ => None,
        })
}

fn sdf_from_return(name: &str, ret: &analysis::value::Ty) -> Result<SdfCall, MeasureError> {
    use analysis::value::{Scalar, Ty};
    let accessor = match ret {
        Ty::Scalar(Scalar::Float) => None,
        Ty::Vector(Scalar::Float, _) => Some("x".to_string()),
        other => {
            return Err(MeasureError::NoSdf(format!(
                "`{name}` returns {other:?}, not a distance (float, or a vector with the distance in x)"
            )))
        }
    };
    Ok(SdfCall {
        callee: name.to_string(),
        accessor,
        extra_args: Vec::new(),
        position_arg: 0,
        locals: Vec::new(),
        wrap: None,
        inlined_calls: 0,
    })
}

/// Uniforms and channels named anywhere in the text (comments included: declaring one too
/// many costs nothing).
fn inputs_named(text: &str) -> (BTreeSet<Uniform>, Vec<u8>) {
    let mut uniforms = BTreeSet::new();
    let mut channels = BTreeSet::new();
    for word in text.split(|c: char| !(c.is_ascii_alphanumeric() || c == '_')) {
        if let Some(u) = Uniform::from_name(word) {
            uniforms.insert(u);
        } else if let Some(d) = word.strip_prefix("iChannel") {
            if let Ok(i @ 0..=3) = d.parse::<u8>() {
                channels.insert(i);
            }
        }
    }
    (uniforms, channels.into_iter().collect())
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The probe's arguments for `nrm` and the parameter a printed adaptive epsilon would
    /// scale with, for a pass whose `nrm` is `signature` with `body` and whose hit calls it
    /// with `args`.
    fn probe_of(
        signature: &str,
        eps: &str,
        prefix: &str,
        args: &str,
    ) -> (Option<ProbeCall>, Option<String>) {
        let src = format!(
            "float map(vec3 p) {{ return length(p) - 1.0; }}\n\
             vec3 nrm({signature}) {{\n\
                 vec2 k = vec2(1.0, -1.0);\n\
                 return {prefix}normalize(k.xyy * map(p + k.xyy * {eps}) + k.yyx * map(p + k.yyx * {eps}) +\n\
                                  k.yxy * map(p + k.yxy * {eps}) + k.xxx * map(p + k.xxx * {eps}));\n\
             }}\n\
             void mainImage(out vec4 c, in vec2 u) {{\n\
                 vec3 ro = vec3(0.0, 0.0, 3.0), rd = normalize(vec3(u / iResolution.xy - 0.5, -1.5));\n\
                 float t = 0.0;\n\
                 for (int i = 0; i < 64; i++) {{ float d = map(ro + rd * t); if (d < 0.001) break; t += d; }}\n\
                 bool inside = iMouse.z > 0.0;\n\
                 c = vec4(nrm(ro + rd * t, {args}), 1.0);\n\
             }}\n"
        );
        let scene = load_scene(&SourceFile::new("a.glsl", src), None, &SdfChoice::default())
            .expect("loads");
        (scene.current.and_then(|c| c.call), scene.paste.ray_distance)
    }

    fn args(call: &Option<ProbeCall>) -> Option<Vec<ProbeArg>> {
        call.as_ref().map(|c| c.args.clone())
    }

    #[test]
    fn a_float_the_epsilon_scales_with_is_the_ray_distance() {
        let (call, t) = probe_of("vec3 p, float t", "0.001 * t", "", "t");
        assert_eq!(
            args(&call),
            Some(vec![ProbeArg::Point, ProbeArg::RayDistance])
        );
        assert_eq!(t.as_deref(), Some("t"));
    }

    #[test]
    fn a_float_every_call_passes_the_marched_distance_is_the_ray_distance() {
        let (call, _) = probe_of(
            "vec3 p, float dist",
            "0.001",
            "(dist > 0.0 ? 1.0 : 1.0) * ",
            "t",
        );
        assert_eq!(
            args(&call),
            Some(vec![ProbeArg::Point, ProbeArg::RayDistance])
        );
    }

    #[test]
    fn a_step_called_with_a_constant_is_passed_that_constant() {
        // The callers have `t` (SN103): the pass is measured with `t` passed beside the step,
        // which keeps the constant every call passes.
        let (call, t) = probe_of("vec3 p, float h", "h", "", "0.001");
        assert_eq!(
            args(&call),
            Some(vec![
                ProbeArg::Point,
                ProbeArg::Constant("0.001".into()),
                ProbeArg::RayDistance
            ])
        );
        assert_eq!(call.unwrap().render("q", "d"), "nrm(q, 0.001, d)");
        // A `k*t` is printed for the new `t`, never a `0.001*h`.
        assert_eq!(t.as_deref(), Some("t"));
    }

    #[test]
    fn an_epsilon_every_call_scales_by_the_ray_distance_is_passed_so() {
        // `nrm(pos, 0.0002*t)`: `h` is the epsilon, not the ray distance. The pass is measured
        // with `t` passed beside it, and the probe passes `h` as the calls do.
        let (call, t) = probe_of("vec3 p, float h", "h", "", "0.0002 * t");
        assert_eq!(
            args(&call),
            Some(vec![
                ProbeArg::Point,
                ProbeArg::ScaledRayDistance("0.0002".into()),
                ProbeArg::RayDistance
            ])
        );
        assert_eq!(call.unwrap().render("q", "d"), "nrm(q, 0.0002*d, d)");
        assert_eq!(t.as_deref(), Some("t"));
    }

    #[test]
    fn a_sign_called_with_a_runtime_choice_is_not_the_ray_distance() {
        let (call, t) = probe_of("vec3 p, float s", "0.001", "s * ", "inside ? -1.0 : 1.0");
        assert_eq!(call, None);
        assert_eq!(t, None);
    }

    #[test]
    fn an_unread_float_is_passed_the_ray_distance() {
        let (call, _) = probe_of("vec3 p, float unused", "0.001", "", "inside ? 2.0 : 3.0");
        assert_eq!(
            args(&call),
            Some(vec![ProbeArg::Point, ProbeArg::RayDistance])
        );
    }
}
