//! The normal probe, run: which functions to compare, the capture render that finds the points
//! where the scene evaluates them, and the compute evaluations of both shaders' functions at
//! those points.
//!
//! It is split around the device work so that `verify` can run the capture render beside the
//! two renders it compares: [`Plan::new`] does everything that needs no device (the analysis,
//! and every shader compiled), [`Plan::capture_job`] is the one render, [`Plan::finish`] the
//! rest.

use crate::analysis::NormalFunction;
use crate::glsl::shadertoy::FrameInputs;
use crate::gpu::{
    self, ComputeJob, Dispatch, GpuError, GpuRunner, LoopSummary, RenderJob, RenderOutput,
    StorageBuffer,
};
use crate::harness::{Entry, HarnessOptions, FIRST_FREE_BINDING};
use crate::source::SourceFile;

use super::report::{ProbeLoops, ProbeResult};
use super::signature::Signature;
use super::{
    analyse, angles, both, compile, probe, render_job, unfinished, Compiled, ProbeMode, Shader,
    Sphere, VerifyError, VerifyOptions,
};
use crate::rewrite::tetra_loop::{wrapper_of, Wrap};

/// One function both shaders have, probed.
struct Probed {
    name: String,
    sig_a: Signature,
    sig_b: Signature,
    function: NormalFunction,
    /// The value its position reaches the SDF inside, which a traced ray rebuilds around its
    /// own point, or why the four samples build no one value.
    wrap: Result<Option<Wrap>, String>,
}

/// A compute evaluation of one side's function, compiled, or why it cannot be.
type Evaluation = Result<Compiled, String>;

/// Everything the probe needs before the device.
pub(super) struct Plan {
    probed: Vec<Probed>,
    /// Per probed function: the original's and the rewrite's evaluation shaders.
    evaluations: Vec<(Evaluation, Evaluation)>,
    /// Functions that cannot be probed, with why.
    skipped: Vec<ProbeResult>,
    /// The capture render (camera mode with something to probe).
    capture: Option<Compiled>,
    /// Names the original declares at file scope, its structs' included (a traced ray's SDF
    /// call may use them).
    globals: Vec<String>,
    mode: ProbeMode,
}

/// The normal functions to probe: `(name in a, signature in a, signature in b)`, or why not.
pub(super) type Pairs = Vec<(
    String,
    Result<
        (
            Signature,
            Signature,
            NormalFunction,
            Result<Option<Wrap>, String>,
        ),
        String,
    >,
)>;

/// The pairs to probe, and the names `a` declares at file scope (globals and macros, which a
/// traced probe ray may use in an SDF call), from one analysis of each shader.
pub(super) fn pairs(
    a: &Shader,
    b: &Shader,
    functions: Option<&[String]>,
) -> Result<(Pairs, Vec<String>), VerifyError> {
    let (na, globals) = analyse(a, |an| {
        let normals: Vec<_> = an
            .normals
            .iter()
            .map(|n| {
                let sig = Signature::of(an, n).map(|s| (s, wrapper_of(&an.program, n)));
                (n.clone(), sig)
            })
            .collect();
        let mut globals: Vec<String> = an.program.globals.keys().cloned().collect();
        globals.extend(an.program.unit.macros.iter().map(|m| m.name.clone()));
        // A struct's name constructs the value a traced ray's SDF call may wrap its point in.
        globals.extend(an.program.structs.keys().cloned());
        (normals, globals)
    })?;
    let nb = analyse(b, |an| {
        an.normals
            .iter()
            .map(|n| (n.name.clone(), Signature::of(an, n)))
            .collect::<Vec<_>>()
    })?;
    let mut names: Vec<(String, String)> = match functions {
        Some(f) => f.iter().map(|n| (n.clone(), n.clone())).collect(),
        None => na
            .iter()
            .filter(|(n, _)| nb.iter().any(|(m, _)| *m == n.name))
            .map(|(n, _)| (n.name.clone(), n.name.clone()))
            .collect(),
    };
    if names.is_empty() && na.len() == 1 && nb.len() == 1 {
        names.push((na[0].0.name.clone(), nb[0].0.clone()));
    }
    names.dedup();
    let pairs = names
        .into_iter()
        .map(|(an, bn)| {
            let sa = na.iter().find(|(n, _)| n.name == an);
            let sb = nb.iter().find(|(n, _)| *n == bn);
            let r = match (sa, sb) {
                (Some((n, Ok((x, w)))), Some((_, Ok(y)))) => {
                    Ok((x.clone(), y.clone(), n.clone(), w.clone()))
                }
                (Some((_, Err(e))), _) | (_, Some((_, Err(e)))) => Err(e.clone()),
                _ => Err(format!("`{an}` is not a normal function in both shaders")),
            };
            (an, r)
        })
        .collect();
    Ok((pairs, globals))
}

/// The compute shader evaluating `sig`'s function of `shader` at given points; a shader that
/// does not compile as a compute shader is why the function cannot be probed.
fn evaluation(
    shader: &Shader,
    sig: &Signature,
    opts: &VerifyOptions,
) -> Result<Evaluation, VerifyError> {
    let (declarations, main_body) = probe::eval_entry(sig, &sig.name, FIRST_FREE_BINDING);
    let hopts = HarnessOptions {
        channels: opts.channel_kinds.clone(),
        entry: Entry::Compute {
            declarations,
            main_body,
            local_size: probe::LOCAL_SIZE,
        },
    };
    match compile(&shader.file, shader.common.as_ref(), &hopts) {
        Ok(mut c) => {
            // Only the function and what it calls: the driver builds its pipeline from every
            // function in the module, and the user's `mainImage` is most of a big pass.
            naga::compact::compact(&mut c.1.module, naga::compact::KeepUnused::No);
            c.1.info = naga::valid::Validator::new(
                naga::valid::ValidationFlags::all(),
                naga::valid::Capabilities::all(),
            )
            .validate(&c.1.module)
            .map_err(|e| VerifyError::Harness(format!("the pruned probe shader: {e}")))?;
            Ok(Ok(c))
        }
        // The probe's compute entry point cannot hold what a fragment shader can (an
        // implicit-LOD `texture()` in the SDF): the images still compare the two.
        Err(VerifyError::Emit { diagnostics, .. }) => {
            let why = diagnostics
                .first()
                .map_or("unknown error".to_string(), |d| d.message.clone());
            Ok(Err(format!(
                "`{}` does not compile as a compute shader ({why}); an SDF that calls `texture()` needs the implicit LOD of a fragment shader; compared the images only",
                sig.name
            )))
        }
        Err(e) => Err(e),
    }
}

impl Plan {
    pub(super) fn new(
        a: &Shader,
        b: &Shader,
        functions: Option<&[String]>,
        mode: ProbeMode,
        opts: &VerifyOptions,
    ) -> Result<Plan, VerifyError> {
        let (pairs, globals) = pairs(a, b, functions)?;
        let mut probed = Vec::new();
        let mut skipped = Vec::new();
        for (name, r) in pairs {
            match r {
                Ok((sig_a, sig_b, function, wrap)) => probed.push(Probed {
                    name,
                    sig_a,
                    sig_b,
                    function,
                    wrap,
                }),
                Err(e) => skipped.push(ProbeResult::skipped(&name, &e)),
            }
        }
        let evaluations = probed
            .iter()
            .map(|p| {
                Ok((
                    evaluation(a, &p.sig_a, opts)?,
                    evaluation(b, &p.sig_b, opts)?,
                ))
            })
            .collect::<Result<Vec<_>, VerifyError>>()?;
        let capture = if mode == ProbeMode::Camera && !probed.is_empty() {
            let sigs: Vec<Signature> = probed.iter().map(|p| p.sig_a.clone()).collect();
            let text = probe::instrument(a.file.text(), &sigs, opts.width, FIRST_FREE_BINDING);
            let instrumented = SourceFile::new(a.file.name(), text);
            let frag = HarnessOptions {
                channels: opts.channel_kinds.clone(),
                entry: Entry::Fragment,
            };
            Some(compile(&instrumented, a.common.as_ref(), &frag)?)
        } else {
            None
        };
        Ok(Plan {
            probed,
            evaluations,
            skipped,
            capture,
            globals,
            mode,
        })
    }

    /// The capture render: every frame in one job, each frame's capture buffers read back on
    /// their own.
    pub(super) fn capture_job(
        &self,
        opts: &VerifyOptions,
    ) -> Result<Option<RenderJob>, VerifyError> {
        let Some(compiled) = &self.capture else {
            return Ok(None);
        };
        let mut job = render_job(compiled, opts)?;
        job.readback = gpu::ImageReadback::None;
        job.storage_per_frame = true;
        let pixel_bytes = opts.width as usize * opts.height as usize * 32;
        job.storage = (0..self.probed.len())
            .map(|k| {
                StorageBuffer::zeroed(probe::capture_binding(FIRST_FREE_BINDING, k), pixel_bytes)
            })
            .collect();
        Ok(Some(job))
    }

    /// The probe's results. `capture` is the capture render's outcome (`Err` holds why it did
    /// not finish); `None` when there was none to run.
    pub(super) fn finish(
        self,
        a: &Shader,
        opts: &VerifyOptions,
        capture: Option<Result<&RenderOutput, String>>,
        runner: &dyn GpuRunner,
    ) -> Result<Vec<ProbeResult>, VerifyError> {
        let mut results = self.skipped.clone();
        let n = self.probed.len();
        let mut points: Vec<Vec<[f32; 8]>> = vec![Vec::new(); n];
        match capture {
            Some(Ok(out)) => {
                // Frame after frame, one buffer per probed function in each.
                for (i, buf) in out.storage.iter().enumerate() {
                    points[i % n.max(1)].extend(probe::hits(buf));
                }
            }
            Some(Err(why)) => {
                for p in &self.probed {
                    results.push(ProbeResult::unverified(p.name.as_str(), &why));
                }
                results.sort_by(|x, y| x.function.cmp(&y.function));
                return Ok(results);
            }
            None => {}
        }
        let mut source: Vec<&'static str> = vec!["camera"; n];
        let mut no_points: Vec<Option<String>> = vec![None; n];
        let sphere = match self.mode {
            ProbeMode::Sphere(s) => s,
            _ => Sphere {
                radius: 4.0,
                rays: 65_536,
            },
        };
        let globals = &self.globals;
        let is_global = |id: &str| {
            globals.iter().any(|g| g == id)
                || crate::glsl::shadertoy::Uniform::from_name(id).is_some()
        };
        for (k, p) in self.probed.iter().enumerate() {
            if !points[k].is_empty() {
                continue;
            }
            // Not called by the render (or sphere mode asked for): trace rays instead.
            source[k] = "sphere";
            let traced = p.wrap.as_ref().map_err(Clone::clone).and_then(|w| {
                probe::trace_entry(
                    &p.function,
                    &p.sig_a,
                    w.as_ref(),
                    sphere,
                    FIRST_FREE_BINDING,
                    is_global,
                )
            });
            match traced {
                Ok((declarations, main_body)) => {
                    let opts_c = HarnessOptions {
                        channels: opts.channel_kinds.clone(),
                        entry: Entry::Compute {
                            declarations,
                            main_body,
                            local_size: probe::LOCAL_SIZE,
                        },
                    };
                    let (h, c) = match compile(&a.file, a.common.as_ref(), &opts_c) {
                        Ok(x) => x,
                        Err(VerifyError::Emit { diagnostics, .. }) => {
                            no_points[k] = Some(format!(
                                "the render never calls it and the ray tracer does not compile as a compute shader ({}); compared the images only",
                                diagnostics.first().map_or("unknown error", |d| d.message.as_str())
                            ));
                            continue;
                        }
                        Err(e) => return Err(e),
                    };
                    let (bind, _) = probe::eval_bindings(FIRST_FREE_BINDING);
                    let job = compute_job(
                        &(h, c),
                        opts,
                        vec![StorageBuffer::zeroed(bind, sphere.rays as usize * 32)],
                        sphere.rays as u64,
                    )?;
                    match runner.compute(&job) {
                        Ok(out) => points[k] = probe::hits(&out.storage[0]),
                        Err(GpuError::Timeout { seconds }) => {
                            no_points[k] = Some(unfinished(
                                &format!("tracing probe rays for `{}`", p.name),
                                seconds,
                            ));
                        }
                        Err(e) => return Err(e.into()),
                    }
                }
                Err(why) => no_points[k] = Some(format!("the render never calls it and {why}")),
            }
        }

        let progress = &*opts.progress.0;
        progress.stage("comparing the normal functions", n as u64);
        for (k, (p, (eval_a, eval_b))) in self.probed.iter().zip(&self.evaluations).enumerate() {
            let _step = Step(progress);
            let pts = thin(&points[k], opts.max_points);
            if pts.is_empty() {
                let why = no_points[k]
                    .clone()
                    .unwrap_or_else(|| "no ray hit the surface".into());
                results.push(ProbeResult::skipped(&p.name, &why));
                continue;
            }
            let (ca, cb) = match (eval_a, eval_b) {
                (Ok(ca), Ok(cb)) => (ca, cb),
                (Err(why), _) | (_, Err(why)) => {
                    results.push(ProbeResult::skipped(&p.name, why));
                    continue;
                }
            };
            // The two evaluations are independent: one on each core.
            let (ra, rb) = both(
                || evaluate(ca, &pts, opts, runner),
                || evaluate(cb, &pts, opts, runner),
            );
            let timed_out = |r: &Result<_, VerifyError>, whose: &str| match r {
                Err(VerifyError::Gpu(GpuError::Timeout { seconds })) => Some(unfinished(
                    &format!("evaluating {whose} `{}` at {} points", p.name, pts.len()),
                    *seconds,
                )),
                _ => None,
            };
            if let Some(why) = timed_out(&ra, "the original's").or(timed_out(&rb, "the rewrite's"))
            {
                results.push(ProbeResult::unverified(&p.name, &why));
                continue;
            }
            let ((na, la), (nb, lb)) = (ra?, rb?);
            let stats = angles::compare(&na, &nb);
            let loops = match (la, lb) {
                (Some(la), Some(lb)) => Some(ProbeLoops::new(la, lb)),
                _ => None,
            };
            results
                .push(ProbeResult::new(&p.name, source[k], stats, &opts.limits).with_loops(loops));
        }
        results.sort_by(|x, y| x.function.cmp(&y.function));
        Ok(results)
    }
}

/// One shader of the probe as WebGPU runs it: its WGSL, and the std140 uniform block of each
/// frame it runs at (the capture every compared frame, an evaluation the first).
pub(super) struct WgslShader {
    pub source: String,
    pub block_size: usize,
    pub blocks: Vec<Vec<u8>>,
}

/// A probed function as WebGPU evaluates it: both sides' compute shaders, or why it cannot.
pub(super) struct WgslFunction {
    pub name: String,
    pub eval: Result<[WgslShader; 2], String>,
}

/// The camera probe for WebGPU: lavapipe's capture render and compute evaluations, written as
/// WGSL for Dawn and Tint. `capture` is `Err` with why when there is none to run.
pub(super) struct WgslProbe {
    pub capture: Result<WgslShader, String>,
    pub functions: Vec<WgslFunction>,
    pub skipped: Vec<ProbeResult>,
}

impl Plan {
    /// The shaders this plan compiled, as WGSL (camera mode: the capture and every
    /// evaluation), with each one's uniform blocks.
    pub(super) fn wgsl(&self, opts: &VerifyOptions) -> Result<WgslProbe, VerifyError> {
        let shader = |c: &Compiled, frames: &[(f32, i32)]| -> Result<WgslShader, String> {
            let (h, c) = c;
            let source = crate::emit::to_wgsl(c).map_err(|e| {
                e.diagnostics
                    .first()
                    .map_or("unknown error".to_string(), |d| d.message.clone())
            })?;
            let channels =
                gpu::channel_textures(&h.layout, &opts.channel_files).map_err(|e| e.to_string())?;
            let mut inputs: Vec<FrameInputs> = frames
                .iter()
                .map(|&(t, f)| FrameInputs::at(t, f, opts.width, opts.height))
                .collect();
            gpu::set_channel_resolutions(&mut inputs, &channels);
            Ok(WgslShader {
                source,
                block_size: h.layout.block_size,
                blocks: inputs.iter().map(|f| h.layout.uniform_bytes(f)).collect(),
            })
        };
        let capture = match &self.capture {
            Some(c) => shader(c, &opts.frames)
                .map_err(|e| format!("the capture render has no WGSL ({e}); compared the images only")),
            None => Err("the render never calls it, and WebGPU traces no probe rays (lavapipe does); compared the images only".to_string()),
        };
        let first = &opts.frames[..opts.frames.len().min(1)];
        let functions = self
            .probed
            .iter()
            .zip(&self.evaluations)
            .map(|(p, (ea, eb))| {
                let eval = match (ea, eb) {
                    (Ok(a), Ok(b)) => shader(a, first).and_then(|a| Ok([a, shader(b, first)?])),
                    (Err(why), _) | (_, Err(why)) => Err(why.clone()),
                };
                WgslFunction {
                    name: p.name.clone(),
                    eval,
                }
            })
            .collect();
        Ok(WgslProbe {
            capture,
            functions,
            skipped: self.skipped.clone(),
        })
    }
}

/// One step of the progress, counted when it goes out of scope (whichever way the step ends).
struct Step<'a>(&'a dyn crate::gpu::Progress);

impl Drop for Step<'_> {
    fn drop(&mut self) {
        self.0.advance(1);
    }
}

/// Every `step`-th point, so that at most `max` remain, spread over the whole set.
fn thin(points: &[[f32; 8]], max: usize) -> Vec<[f32; 8]> {
    if points.len() <= max || max == 0 {
        return points.to_vec();
    }
    let step = points.len().div_ceil(max);
    points.iter().step_by(step).copied().collect()
}

fn compute_job(
    compiled: &Compiled,
    opts: &VerifyOptions,
    storage: Vec<StorageBuffer>,
    n: u64,
) -> Result<ComputeJob, VerifyError> {
    let (h, c) = compiled;
    let channels = gpu::channel_textures(&h.layout, &opts.channel_files)?;
    let (t, f) = opts.frames.first().copied().unwrap_or((0.0, 0));
    let mut frames = vec![FrameInputs::at(t, f, opts.width, opts.height)];
    gpu::set_channel_resolutions(&mut frames, &channels);
    Ok(ComputeJob {
        module: c.module.clone(),
        layout: h.layout.clone(),
        frames,
        channels,
        storage,
        dispatch: Dispatch::Invocations(n),
        count_loops: true,
    })
}

/// Evaluates a compiled evaluation shader at `points`: the normals, and its loop counts.
fn evaluate(
    compiled: &Compiled,
    points: &[[f32; 8]],
    opts: &VerifyOptions,
    runner: &dyn GpuRunner,
) -> Result<(Vec<[f32; 3]>, Option<LoopSummary>), VerifyError> {
    let (pb, nb) = probe::eval_bindings(FIRST_FREE_BINDING);
    let storage = vec![
        StorageBuffer {
            binding: pb,
            data: probe::points_bytes(points),
        },
        StorageBuffer::zeroed(nb, points.len() * 16),
    ];
    let out = runner.compute(&compute_job(compiled, opts, storage, points.len() as u64)?)?;
    let loops = out.loops.and_then(Result::ok);
    Ok((probe::normals(&out.storage[1]), loops))
}
