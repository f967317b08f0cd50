//! Which reference a measurement uses: the f64 one on the CPU when the interpreter can run the
//! SDF (and the f64 function is the f32 one without rounding), else the f32 fit on the GPU.

use super::error::MeasureError;
use super::geometry::{f64s, length, V3};
use super::interp::{InterpError, InterpErrorKind};
use super::jobs::FRAME_SIZE;
use super::options::{MeasureOptions, ReferenceChoice};
use super::progress::Progress;
use super::reference::{self, CpuSdf, RefNormal};
use super::reference_gpu;
use super::target::Scene;
use super::trace::Hit;
use crate::glsl::shadertoy::FrameInputs;
use crate::gpu::GpuRunner;

/// References for the points: how they were computed, one per point.
#[derive(Debug, Clone)]
pub struct References {
    pub method: String,
    pub refs: Vec<RefNormal>,
    /// Computed in f64 on the CPU (else fitted to f32 samples on the GPU).
    pub cpu: bool,
    pub warnings: Vec<String>,
}

/// Seconds of CPU reference computation accepted before falling back to the GPU fit.
const CPU_BUDGET_S: f64 = 180.0;

fn cpu_references(
    scene: &Scene,
    hits: &[Hit],
    frame: &FrameInputs,
    insist: bool,
    progress: &dyn Progress,
) -> Result<Result<Vec<RefNormal>, String>, MeasureError> {
    let probe = reference::cpu_module(scene)?;
    let sdf = match CpuSdf::new(&probe, frame) {
        Ok(s) => s,
        Err(e) => return Ok(Err(e.message)),
    };
    // The f64 function must be the f32 one without its rounding: code that depends on f32
    // rounding (hashes of sin(x) * 43758.5) evaluates to something else in f64.
    let mut mismatched = 0;
    let checked = hits.len().min(64);
    let started = std::time::Instant::now();
    for h in &hits[..checked] {
        let p = f64s(h.p);
        match sdf.eval(p) {
            Ok(d) => {
                let tol = 1e-4 * length(p).max(1.0);
                // A NaN on either side is a mismatch too.
                let close = (d - h.d as f64).abs() <= tol;
                mismatched += usize::from(!close);
            }
            Err(e) => return Ok(Err(e.message)),
        }
    }
    if mismatched * 20 > checked {
        return Ok(Err(format!(
            "the SDF evaluates differently in f64 at {mismatched} of {checked} points (code \
             that depends on f32 rounding, such as a sin-based hash)"
        )));
    }
    // Each reference takes 18 evaluations (more where the step shrinks), the extremes add
    // some: past a few minutes the interpreter is the wrong tool for this SDF.
    let threads = std::thread::available_parallelism().map_or(1, |n| n.get()) as f64;
    let per_eval = started.elapsed().as_secs_f64() / checked.max(1) as f64;
    let estimate = per_eval * 18.0 * hits.len() as f64 / threads;
    if estimate > CPU_BUDGET_S && !insist {
        return Ok(Err(format!(
            "the f64 interpreter would need about {estimate:.0} s for this SDF (--reference cpu \
             insists)"
        )));
    }
    let points: Vec<V3> = hits.iter().map(|h| f64s(h.p)).collect();
    let results = reference::references(&sdf, &points, &|| progress.advance(1));
    let mut refs = Vec::with_capacity(results.len());
    for r in results {
        match r {
            Ok(r) => refs.push(r),
            Err(InterpError {
                kind: InterpErrorKind::Unsupported | InterpErrorKind::Limit,
                message,
            }) => return Ok(Err(message)),
            Err(e) => return Err(MeasureError::Internal(e.message)),
        }
    }
    Ok(Ok(refs))
}

/// Reference normals at the surface points.
pub fn references(
    scene: &Scene,
    runner: &dyn GpuRunner,
    hits: &[Hit],
    opts: &MeasureOptions,
    progress: &dyn Progress,
) -> Result<References, MeasureError> {
    let frame = FrameInputs::at(opts.time, 0, FRAME_SIZE, FRAME_SIZE);
    let mut warnings = Vec::new();
    if opts.reference != ReferenceChoice::Gpu {
        let insist = opts.reference == ReferenceChoice::Cpu;
        match cpu_references(scene, hits, &frame, insist, progress)? {
            Ok(refs) => {
                return Ok(References {
                    method: format!(
                        "4th-order central difference of the SDF in f64 (CPU interpreter), \
                         h = {:e} x max(1, |p|), self-checked against 2nd order",
                        reference::STEP
                    ),
                    refs,
                    cpu: true,
                    warnings,
                })
            }
            Err(why) if opts.reference == ReferenceChoice::Cpu => {
                return Err(MeasureError::Options(format!("--reference cpu: {why}")))
            }
            Err(why) => warnings.push(format!(
                "reference falls back to an f32 fit on the GPU: {why}; errors below about \
                 1e-4 degrees are not resolved"
            )),
        }
    }
    let points: Vec<[f32; 3]> = hits.iter().map(|h| h.p).collect();
    let refs = reference_gpu::gpu_references(scene, runner, &points, opts.time)?;
    progress.advance(hits.len() as u64);
    Ok(References {
        method: format!(
            "least-squares cubic fit to 1025 f32 samples per point (GPU), radius {} x max(1, |p|) \
             (down to {} where the SDF is not smooth), exact offsets; error bound 3 sigma",
            reference_gpu::FIT_STEP,
            reference_gpu::FIT_RADII[reference_gpu::FIT_RADII.len() - 1]
        ),
        refs,
        cpu: false,
        warnings,
    })
}
