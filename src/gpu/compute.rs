//! Compute dispatches over the same bindings as a render, plus storage buffers.

use super::bindings;
use super::device::Gpu;
use super::error::GpuError;
use super::job::{ComputeJob, ComputeOutput, ComputeTimings, Dispatch, StorageBuffer};
use super::loops::{self, LoopSummary};
use super::render::{counting_build, ms_since, require_entry_point};
use std::time::Instant;

/// The workgroup grid for a dispatch. Counts beyond `max` workgroups per dimension become
/// `gy` rows of `gx` workgroups, with `gx` as small as possible so little work is wasted.
pub fn workgroup_grid(
    dispatch: Dispatch,
    workgroup_size: [u32; 3],
    max: u32,
) -> Result<[u32; 3], GpuError> {
    match dispatch {
        Dispatch::Workgroups(g) => {
            if g.contains(&0) || g.iter().any(|&n| n > max) {
                return Err(GpuError::Input(format!(
                    "workgroup grid {g:?} is outside 1..={max} per dimension"
                )));
            }
            Ok(g)
        }
        Dispatch::Invocations(n) => {
            if workgroup_size[1] != 1 || workgroup_size[2] != 1 {
                return Err(GpuError::Input(format!(
                    "Dispatch::Invocations needs a workgroup size (X, 1, 1), the module has \
                     {workgroup_size:?}; use Dispatch::Workgroups"
                )));
            }
            if n == 0 {
                return Err(GpuError::Input("zero invocations".to_string()));
            }
            let groups = n.div_ceil(workgroup_size[0].max(1) as u64);
            let max = max as u64;
            let rows = groups.div_ceil(max);
            if rows > max {
                return Err(GpuError::Input(format!(
                    "{n} invocations need {groups} workgroups, more than {max} x {max}"
                )));
            }
            let per_row = groups.div_ceil(rows);
            Ok([per_row as u32, rows as u32, 1])
        }
    }
}

pub(crate) fn compute(gpu: &Gpu, job: &ComputeJob) -> Result<ComputeOutput, GpuError> {
    if job.frames.is_empty() {
        return Err(GpuError::Input(
            "a compute job needs at least one dispatch".to_string(),
        ));
    }
    let entry = require_entry_point(&job.module, naga::ShaderStage::Compute)?;
    let grid = workgroup_grid(
        job.dispatch,
        entry.workgroup_size,
        gpu.limits().max_compute_workgroups_per_dimension,
    )?;
    let counting = job
        .count_loops
        .then(|| counting_build(&job.module, &job.storage, naga::ShaderStage::Compute, 0));
    let module = match &counting {
        Some(Ok((m, _))) => m,
        _ => &job.module,
    };
    let mut storage = job.storage.clone();
    if let Some(Ok((_, binding))) = &counting {
        storage.push(StorageBuffer::zeroed(*binding, loops::COMPUTE_WORDS * 4));
    }
    let bindings = bindings::build(
        gpu,
        &job.layout,
        &job.channels,
        &storage,
        wgpu::ShaderStages::COMPUTE,
    )?;

    let (shader, shader_module_ms) = gpu.naga_shader("compute", module)?;
    let pipeline_layout = gpu.pipeline_layout("compute", &bindings.layout);
    let t = Instant::now();
    let (pipeline, err) = gpu.scoped(|| {
        gpu.device
            .create_compute_pipeline(&wgpu::ComputePipelineDescriptor {
                label: Some("compute"),
                layout: Some(&pipeline_layout),
                module: &shader,
                entry_point: Some("main"),
                compilation_options: Default::default(),
                cache: None,
            })
    });
    let pipeline_ms = ms_since(t);
    if let Some(e) = err {
        return Err(GpuError::Pipeline(e));
    }

    let mut dispatch_ms = Vec::with_capacity(job.frames.len());
    for (k, frame) in job.frames.iter().enumerate() {
        let t = Instant::now();
        let ((), err) = gpu.scoped(|| {
            bindings.write_uniforms(gpu, &job.layout, frame);
            let mut enc = gpu
                .device
                .create_command_encoder(&wgpu::CommandEncoderDescriptor { label: None });
            {
                let mut pass = enc.begin_compute_pass(&wgpu::ComputePassDescriptor {
                    label: Some("compute"),
                    timestamp_writes: None,
                });
                pass.set_pipeline(&pipeline);
                pass.set_bind_group(0, &bindings.group, &[]);
                pass.dispatch_workgroups(grid[0], grid[1], grid[2]);
            }
            gpu.queue.submit([enc.finish()]);
        });
        if let Some(e) = err {
            return Err(GpuError::Execution(format!("dispatch {k}: {e}")));
        }
        gpu.wait()?;
        dispatch_ms.push(ms_since(t));
    }
    let mut storage = bindings::read_buffers(gpu, &bindings.storage)?;
    if let Some(e) = gpu.take_stray_errors() {
        return Err(GpuError::Execution(e));
    }
    let loops =
        counting.map(|c| c.map(|_| LoopSummary::from_bytes(&storage.pop().unwrap_or_default())));
    Ok(ComputeOutput {
        adapter: gpu.adapter().clone(),
        timings: ComputeTimings {
            shader_module_ms,
            pipeline_ms,
            first_dispatch_ms: dispatch_ms[0],
            later_dispatches_ms: dispatch_ms[1..].to_vec(),
        },
        workgroups: grid,
        storage,
        loops,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn small_counts_stay_one_dimensional() {
        let g = workgroup_grid(Dispatch::Invocations(1000), [64, 1, 1], 65535).unwrap();
        assert_eq!(g, [16, 1, 1]);
    }

    #[test]
    fn large_counts_split_into_rows_covering_every_invocation() {
        let n = 65_535u64 * 64 + 12_345;
        let g = workgroup_grid(Dispatch::Invocations(n), [64, 1, 1], 65535).unwrap();
        assert_eq!(g[1], 2);
        assert!(g[0] <= 65535);
        assert!(g[0] as u64 * g[1] as u64 * 64 >= n);
        // Waste is under one row of one workgroup.
        assert!(g[0] as u64 * g[1] as u64 * 64 - n < 64 * 2);
    }

    #[test]
    fn impossible_grids_are_input_errors() {
        assert!(workgroup_grid(Dispatch::Invocations(10), [8, 8, 1], 65535).is_err());
        assert!(workgroup_grid(Dispatch::Invocations(0), [8, 1, 1], 65535).is_err());
        assert!(workgroup_grid(Dispatch::Invocations(u64::MAX), [1, 1, 1], 65535).is_err());
        assert!(workgroup_grid(Dispatch::Workgroups([0, 1, 1]), [1, 1, 1], 65535).is_err());
        assert_eq!(
            workgroup_grid(Dispatch::Workgroups([3, 2, 1]), [1, 1, 1], 65535).unwrap(),
            [3, 2, 1]
        );
    }
}
