//! The scene moved far from the origin, for the extremes: world points rounded to f32 where
//! the estimators run, and their references at the exact local coordinates.

use super::error::MeasureError;
use super::extremes::{self, DISTANCES};
use super::geometry::{f64s, sub};
use super::jobs::FRAME_SIZE;
use super::options::MeasureOptions;
use super::reference::{self, CpuSdf, RefNormal};
use super::select_reference::References;
use super::target::Scene;
use super::trace::Hit;
use crate::glsl::shadertoy::FrameInputs;

/// The translated copies of the extremes: per distance, the world points, the offset and
/// each point's reference.
pub struct Translated {
    pub distance: f64,
    pub offset: [f32; 3],
    pub world: Vec<[f32; 3]>,
    pub refs: Vec<RefNormal>,
}

pub fn translated(
    scene: &Scene,
    base: &[(Hit, RefNormal)],
    refs: &References,
    opts: &MeasureOptions,
) -> Result<Vec<Translated>, MeasureError> {
    let frame = FrameInputs::at(opts.time, 0, FRAME_SIZE, FRAME_SIZE);
    let probe = if refs.cpu {
        Some(reference::cpu_module(scene)?)
    } else {
        None
    };
    let sdf = match &probe {
        Some(p) => Some(CpuSdf::new(p, &frame).map_err(|e| MeasureError::Internal(e.message))?),
        None => None,
    };
    let mut out = Vec::new();
    for &distance in DISTANCES.iter().filter(|&&d| d > 1.0) {
        let offset = extremes::offset(distance);
        let o = f64s(offset);
        let world: Vec<[f32; 3]> = base
            .iter()
            .map(|(h, _)| [0, 1, 2].map(|i| (h.p[i] as f64 + o[i]) as f32))
            .collect();
        let refs = match &sdf {
            // The world point rounded to f32 is where the estimators are evaluated; its exact
            // local coordinates (a difference of f32 values, exact in f64) carry the reference.
            Some(sdf) => world
                .iter()
                .zip(base)
                .map(|(w, (_, fallback))| {
                    let local = sub(f64s(*w), o);
                    reference::reference_at(&|q| sdf.eval(q), local).unwrap_or(*fallback)
                })
                .collect(),
            // An f32 reference cannot be computed far away: use the untranslated point's.
            None => base.iter().map(|(_, r)| *r).collect(),
        };
        out.push(Translated {
            distance,
            offset,
            world,
            refs,
        });
    }
    Ok(out)
}
