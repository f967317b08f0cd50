//! The reference normal: a 4th-order central difference of the scene's SDF evaluated in f64
//! by the interpreter (see [`super::interp`]).
//!
//! Why it beats every f32 candidate: in f64 the SDF's rounding noise is ~1e-16 relative, so a
//! step of h = 1e-4 (scaled with the distance from the origin) leaves noise ~1e-12 and a
//! truncation error ~h^4 ~ 1e-16 in the gradient, about 1e-9 degrees, while the best f32
//! candidate (central) is limited to ~1e-4 degrees by f32 noise. Each point checks itself: the
//! 2nd-order difference at the same step must agree with the 4th-order one to 1e-6 rad (their
//! difference estimates the 2nd-order error, a bound on the 4th-order one); where it does not
//! (a crease closer than 2h, features smaller than h), the step shrinks tenfold, up to three
//! times. Points where no step agrees are not used.

use super::error::MeasureError;
use super::geometry::{add, angle_deg, length, normalize, scale, V3};
use super::interp::value::{Scalar, Value, Vector};
use super::interp::{InterpError, Interpreter};
use super::probe_shader::{self, Probe};
use super::target::Scene;
use crate::glsl::shadertoy::FrameInputs;

/// First step, per unit of distance from the origin.
pub const STEP: f64 = 1e-4;
/// Largest disagreement between the 2nd- and 4th-order differences accepted, in radians.
pub const AGREEMENT_RAD: f64 = 1e-6;
/// Step of the coarse difference that tells smooth points from points near sharp features.
pub const SHARP_STEP: f64 = 0.05;
/// Points whose coarse and reference normals differ by more than this are "near a sharp
/// feature" (an edge, a crease, or curvature radius below ~0.1).
pub const SHARP_DEG: f64 = 2.0;

/// The probe the interpreter runs: the scene and `float sn_sdf(vec3)` wrapping the SDF call.
pub fn cpu_module(scene: &Scene) -> Result<Probe, MeasureError> {
    let code = format!(
        "float sn_sdf(vec3 sn_q) {{ return {}; }}\nvoid main() {{}}\n",
        scene.sdf.call("sn_q")
    );
    // Not compacted: `main` does not call `sn_sdf`.
    probe_shader::build(scene, &code, false)
}

/// A uniform's value for the interpreter, by its GLSL name.
pub fn uniform_value(name: &str, f: &FrameInputs) -> Option<Value> {
    let v3 = |v: [f32; 3]| Value::vec3(v.map(|c| c as f64));
    let v4 = |v: [f32; 4]| Value::Vector(Vector::new(&v.map(|c| Scalar::F(c as f64))));
    Some(match name {
        "iResolution" => v3(f.resolution),
        "iTime" => Value::f(f.time as f64),
        "iTimeDelta" => Value::f(f.time_delta as f64),
        "iFrameRate" => Value::f(f.frame_rate as f64),
        "iFrame" => Value::Scalar(Scalar::I(f.frame)),
        "iMouse" => v4(f.mouse),
        "iDate" => v4(f.date),
        "iSampleRate" => Value::f(f.sample_rate as f64),
        "iChannelTime" => {
            Value::Composite(f.channel_time.iter().map(|&t| Value::f(t as f64)).collect())
        }
        "iChannelResolution" => {
            Value::Composite(f.channel_resolution.iter().map(|&r| v3(r)).collect())
        }
        _ => return None,
    })
}

/// The scene's SDF on the CPU, in f64.
pub struct CpuSdf<'m> {
    interp: Interpreter<'m>,
    function: naga::Handle<naga::Function>,
}

impl<'m> CpuSdf<'m> {
    pub fn new(probe: &'m Probe, frame: &FrameInputs) -> Result<CpuSdf<'m>, InterpError> {
        let interp = Interpreter::new(&probe.module, &|n| uniform_value(n, frame))?;
        let function = interp
            .function("sn_sdf")
            .ok_or_else(|| InterpError::internal("the probe has no sn_sdf"))?;
        Ok(CpuSdf { interp, function })
    }

    pub fn eval(&self, p: V3) -> Result<f64, InterpError> {
        self.interp
            .call(self.function, vec![Value::vec3(p)])?
            .ok_or_else(|| InterpError::internal("sn_sdf returned nothing"))?
            .as_f64()
    }
}

/// The reference at one point.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RefNormal {
    /// Unit normal (the normalized gradient).
    pub n: V3,
    /// Gradient length (1 for an exact SDF).
    pub gradient: f64,
    /// The step used.
    pub h: f64,
    /// Angle between the 2nd- and 4th-order differences, degrees: an upper estimate of this
    /// reference's own error.
    pub error_bound_deg: f64,
    /// The two differences agreed (else the point is not used).
    pub converged: bool,
    /// A step-0.05 difference differs by more than [`SHARP_DEG`]: a sharp feature is near.
    pub sharp: bool,
}

const AXES: [V3; 3] = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]];

/// 2nd- and 4th-order central gradients at step `h`.
fn differences(
    f: &dyn Fn(V3) -> Result<f64, InterpError>,
    p: V3,
    h: f64,
) -> Result<(V3, V3), InterpError> {
    let mut g2 = [0.0; 3];
    let mut g4 = [0.0; 3];
    for (a, e) in AXES.iter().enumerate() {
        let at = |k: f64| f(add(p, scale(*e, k * h)));
        let (p1, m1, p2, m2) = (at(1.0)?, at(-1.0)?, at(2.0)?, at(-2.0)?);
        g2[a] = (p1 - m1) / (2.0 * h);
        g4[a] = (8.0 * (p1 - m1) - (p2 - m2)) / (12.0 * h);
    }
    Ok((g2, g4))
}

/// The 2nd-order central gradient at step `h`: the first half of [`differences`], at half its
/// evaluations, for the sharp-feature test, which reads nothing else.
fn central(f: &dyn Fn(V3) -> Result<f64, InterpError>, p: V3, h: f64) -> Result<V3, InterpError> {
    let mut g = [0.0; 3];
    for (a, e) in AXES.iter().enumerate() {
        let (p1, m1) = (f(add(p, scale(*e, h)))?, f(add(p, scale(*e, -h)))?);
        g[a] = (p1 - m1) / (2.0 * h);
    }
    Ok(g)
}

/// The reference normal of `f` at `p` (local coordinates of the scene).
pub fn reference_at(
    f: &dyn Fn(V3) -> Result<f64, InterpError>,
    p: V3,
) -> Result<RefNormal, InterpError> {
    let h0 = STEP * length(p).max(1.0);
    let mut best: Option<RefNormal> = None;
    for k in 0..4 {
        let h = h0 / 10f64.powi(k);
        let (g2, g4) = differences(f, p, h)?;
        let gradient = length(g4);
        let disagreement = angle_deg(g2, g4);
        let candidate = RefNormal {
            n: normalize(g4),
            gradient,
            h,
            error_bound_deg: disagreement,
            converged: gradient > 1e-9 && disagreement.to_radians() <= AGREEMENT_RAD,
            sharp: false,
        };
        if best.is_none_or(|b| candidate.error_bound_deg < b.error_bound_deg) {
            best = Some(candidate);
        }
        if candidate.converged {
            break;
        }
    }
    let mut r = best.unwrap_or(RefNormal {
        n: [f64::NAN; 3],
        gradient: 0.0,
        h: h0,
        error_bound_deg: f64::INFINITY,
        converged: false,
        sharp: false,
    });
    if r.converged {
        let coarse = central(f, p, SHARP_STEP)?;
        // NaN (a coarse difference of zero) counts as sharp.
        r.sharp = angle_deg(coarse, r.n).partial_cmp(&SHARP_DEG) != Some(std::cmp::Ordering::Less);
    }
    Ok(r)
}

/// References at every point, on all cores. `done` is called once per finished point.
pub fn references(
    sdf: &CpuSdf<'_>,
    points: &[V3],
    done: &(dyn Fn() + Sync),
) -> Vec<Result<RefNormal, InterpError>> {
    let threads = std::thread::available_parallelism()
        .map_or(1, |n| n.get())
        .clamp(1, 16)
        .min(points.len().max(1));
    let f = |q: V3| sdf.eval(q);
    // Points differ in cost (a step shrunk near an edge takes more evaluations), so each
    // thread takes the next point when it is free. Each reference is computed alone, so the
    // order taken changes no result.
    super::jobs::each_on_threads(points, threads, |&p| {
        let r = reference_at(&f, p);
        done();
        r
    })
    .into_iter()
    .map(|r| r.unwrap_or_else(|| Err(InterpError::internal("a reference thread panicked"))))
    .collect()
}
