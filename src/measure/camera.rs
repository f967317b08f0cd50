//! The points the scene's own render shades: a capture render of the user's pass (its camera,
//! its march, its hit threshold) records, per pixel, where the normal function is first called
//! and with which arguments, as `verify`'s normal probe does. The estimators are then measured
//! there, each point with the ray distance the scene itself passed, rather than on probe rays
//! from a sphere of viewpoints.

use super::error::MeasureError;
use super::options::MeasureOptions;
use super::target::{ProbeArg, Scene};
use super::trace::{self, Hit};
use crate::glsl::shadertoy::FrameInputs;
use crate::gpu::{self, GpuRunner, ImageReadback, RenderJob, StorageBuffer};
use crate::harness::FIRST_FREE_BINDING;
use crate::source::SourceFile;
use crate::verify::probe;

/// Size of the capture render: 57,600 pixels, of which a typical scene covers a third to all,
/// ample for the few hundred points measured, and quick on lavapipe.
pub const WIDTH: u32 = 320;
pub const HEIGHT: u32 = 180;

/// Points captured from the scene's render, or why there are none (the caller falls back to
/// the sphere probe and says so).
pub struct Capture {
    pub hits: Vec<Hit>,
    /// Whether each hit's `t` is the ray distance the scene passed to its normal function
    /// (`false`: the function takes none, and adaptive `k*t` epsilons cannot be measured here).
    pub has_ray_distance: bool,
    /// The adapter that rendered it.
    pub adapter: String,
    /// Set when lavapipe's loop limit cut the capture render short somewhere.
    pub loop_warning: Option<String>,
}

/// Captures up to `opts.points` points of the render at `opts.time`, evenly spread over the
/// pixels that call the normal function.
pub fn capture(
    scene: &Scene,
    runner: &dyn GpuRunner,
    opts: &MeasureOptions,
) -> Result<Result<Capture, String>, MeasureError> {
    let sig = match &scene.signature {
        Ok(s) => s,
        Err(why) => return Ok(Err(why.clone())),
    };
    let text = probe::instrument(
        scene.file.text(),
        std::slice::from_ref(sig),
        WIDTH,
        FIRST_FREE_BINDING,
    );
    let instrumented = SourceFile::new(scene.file.name(), text);
    let fragment = match super::probe_shader::build_fragment_of(scene, &instrumented) {
        Ok(p) => p,
        Err(MeasureError::Shader(m)) => {
            return Ok(Err(format!("the capture render does not compile: {m}")))
        }
        Err(e) => return Err(e),
    };
    let mut job = RenderJob::new(fragment.module, fragment.layout, WIDTH, HEIGHT);
    job.frames = vec![FrameInputs::at(opts.time, 0, WIDTH, HEIGHT)];
    gpu::set_channel_resolutions(&mut job.frames, &job.channels);
    job.readback = ImageReadback::None;
    job.count_loops = true;
    job.storage = vec![StorageBuffer::zeroed(
        probe::capture_binding(FIRST_FREE_BINDING, 0),
        WIDTH as usize * HEIGHT as usize * 32,
    )];
    let out = runner.render(&job)?;
    let adapter = format!("{} ({})", out.adapter.name, out.adapter.driver_info);
    let loop_warning = match &out.loops {
        Some(Ok(frames)) => frames
            .iter()
            .map(gpu::LoopCounts::limited_pixels)
            .max()
            .filter(|&n| n > 0)
            .map(|n| {
                format!(
                    "lavapipe cut the loops of the camera capture short at {n} of {} pixels ({} loop iterations per group of invocations, all loops together): the points there may not be where your scene shades its normals on a GPU",
                    WIDTH * HEIGHT,
                    gpu::LOOP_LIMIT
                )
            }),
        _ => None,
    };
    let captured = out
        .storage
        .first()
        .map_or_else(Vec::new, |b| probe::hits(b));
    let captured: Vec<[f32; 8]> = captured
        .into_iter()
        .filter(|c| c[..3].iter().all(|x| x.is_finite()))
        .collect();
    if captured.is_empty() {
        return Ok(Err(format!(
            "the render at iTime {} never calls `{}`",
            opts.time, sig.name
        )));
    }
    let picked = spread(&captured, opts.points);

    // The ray distance: the float parameter the scene's probe call treats as one, else the
    // one every call passes as `k*t` (read back as the capture's value over `k`).
    let call = scene.current.as_ref().and_then(|c| c.call.as_ref());
    let slot = |i: usize| {
        sig.names
            .get(i)
            .and_then(|name| sig.packed.iter().find(|p| &p.name == name && p.width == 1))
            .map(|p| 4 + p.offset)
    };
    let t_slot = call.and_then(|call| {
        let args = &call.args;
        match args.iter().position(|a| *a == ProbeArg::RayDistance) {
            Some(i) => slot(i).map(|s| (s, 1.0)),
            None => args.iter().enumerate().find_map(|(i, a)| match a {
                ProbeArg::ScaledRayDistance(k) => {
                    let k: f32 = k.parse().ok()?;
                    slot(i).map(|s| (s, k))
                }
                _ => None,
            }),
        }
    });

    let positions: Vec<[f32; 3]> = picked.iter().map(|c| [c[0], c[1], c[2]]).collect();
    let d = trace::sdf_at(scene, runner, &positions, opts.time)?;
    let hits = picked
        .iter()
        .zip(d)
        .filter(|(_, d)| d.is_finite())
        .map(|(c, d)| Hit {
            p: [c[0], c[1], c[2]],
            t: t_slot.map_or(f32::NAN, |(at, k)| c[at] / k),
            d,
        })
        .filter(|h| t_slot.is_none() || (h.t.is_finite() && h.t > 0.0))
        .collect::<Vec<_>>();
    if hits.is_empty() {
        return Ok(Err(format!(
            "no captured point of `{}` has a finite distance and ray distance",
            sig.name
        )));
    }
    Ok(Ok(Capture {
        hits,
        has_ray_distance: t_slot.is_some(),
        adapter,
        loop_warning,
    }))
}

/// At most `n` of `all`, evenly spaced in pixel order (deterministic, and spread over the
/// whole image rather than its first rows).
fn spread<T: Copy>(all: &[T], n: usize) -> Vec<T> {
    if all.len() <= n {
        return all.to_vec();
    }
    (0..n).map(|k| all[k * all.len() / n]).collect()
}

#[cfg(test)]
mod tests {
    use super::spread;

    #[test]
    fn spreads_evenly_over_the_pixels() {
        let all: Vec<usize> = (0..100).collect();
        assert_eq!(spread(&all, 4), vec![0, 25, 50, 75]);
        assert_eq!(spread(&all[..3], 4), vec![0, 1, 2]);
    }
}
