//! The watchdog: GPU work runs in a child process that is killed at a deadline.
//!
//! A shader that never terminates hangs `vkQueueWaitIdle` for good (lavapipe has no GPU reset),
//! and a thread stuck in the driver cannot be cancelled, so the only reliable stop is killing a
//! process. The parent re-executes the `sdf-normals` binary as `sdf-normals __gpu-worker`,
//! writes the job to its stdin (see [`wire`](super::wire)) and reads the answer from its stdout.

use super::device::{private_runtime_dir, Gpu, GpuOptions, ShaderCache, TempDir};
use super::error::{one_line, GpuError};
use super::job::{ComputeJob, ComputeOutput, GpuRunner, RenderJob, RenderOutput, StorageBuffer};
use super::loops::LoopCounts;
use super::wire::{
    read_message, write_message, FrameWire, JobHeader, LayoutWire, Request, Response, TextureWire,
    WireFormat,
};
use crate::image::RgbaImage;
use std::ffi::OsString;
use std::io::{Read, Write};
use std::path::PathBuf;
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

/// The hidden subcommand that runs [`serve_worker`].
pub const WORKER_ARG: &str = "__gpu-worker";

/// Runs jobs in a child process with a deadline.
#[derive(Debug, Clone)]
pub struct Worker {
    /// The `sdf-normals` binary (tests: `env!("CARGO_BIN_EXE_sdf-normals")`).
    pub exe: PathBuf,
    /// For the whole child: device creation, compile and every frame.
    pub timeout: Duration,
    /// The child applies these; a fresh shader cache is created (and removed) by the parent.
    pub options: GpuOptions,
    pub wire: WireFormat,
    /// Extra environment for the child, e.g. `LP_NUM_THREADS` (lavapipe's rasterizer threads)
    /// for steadier timings.
    pub env: Vec<(OsString, OsString)>,
}

impl Worker {
    pub const DEFAULT_TIMEOUT: Duration = Duration::from_secs(60);

    pub fn new(exe: impl Into<PathBuf>) -> Worker {
        Worker {
            exe: exe.into(),
            timeout: Worker::DEFAULT_TIMEOUT,
            options: GpuOptions::default(),
            wire: WireFormat::Auto,
            env: Vec::new(),
        }
    }

    /// A worker running this very executable (for the CLI).
    pub fn current_exe() -> Result<Worker, GpuError> {
        let exe = std::env::current_exe()
            .map_err(|e| GpuError::Worker(format!("cannot find the running executable: {e}")))?;
        Ok(Worker::new(exe))
    }

    pub fn with_timeout(mut self, timeout: Duration) -> Worker {
        self.timeout = timeout;
        self
    }

    pub fn with_options(mut self, options: GpuOptions) -> Worker {
        self.options = options;
        self
    }

    pub fn with_env(mut self, key: impl Into<OsString>, value: impl Into<OsString>) -> Worker {
        self.env.push((key.into(), value.into()));
        self
    }

    /// Sends a request, waits for the answer or the deadline.
    fn exchange(
        &self,
        shader: (WireFormat, Vec<u8>),
        job: JobHeader,
        blobs: Vec<&[u8]>,
        cache: Option<&ShaderCache>,
    ) -> Result<(Response, Vec<Vec<u8>>), GpuError> {
        let mut cmd = Command::new(&self.exe);
        cmd.arg(WORKER_ARG)
            .stdin(Stdio::piped())
            .stdout(Stdio::piped())
            .stderr(Stdio::piped());
        if std::env::var_os("XDG_RUNTIME_DIR").is_none() {
            cmd.env("XDG_RUNTIME_DIR", private_runtime_dir()?);
        }
        cmd.envs(self.env.iter().map(|(k, v)| (k, v)));
        // Only the child's environment changes; the parent's stays as it was.
        let mut child_options = self.options.clone();
        child_options.shader_cache = ShaderCache::Default;
        let _fresh = match cache.unwrap_or(&self.options.shader_cache) {
            ShaderCache::Default => None,
            ShaderCache::Dir(d) => {
                cmd.env("MESA_SHADER_CACHE_DIR", d);
                None
            }
            ShaderCache::Fresh => {
                let d = TempDir::new("shader-cache")?;
                cmd.env("MESA_SHADER_CACHE_DIR", d.path());
                Some(d)
            }
        };
        let request = Request {
            options: child_options,
            shader: shader.0,
            job,
        };
        let mut all_blobs = vec![shader.1.as_slice()];
        all_blobs.extend(blobs);
        let mut bytes = Vec::new();
        write_message(&mut bytes, &request, &all_blobs)
            .map_err(|e| GpuError::Worker(format!("cannot encode the job: {e}")))?;

        let mut child = cmd.spawn().map_err(|e| {
            GpuError::Worker(format!(
                "cannot start {} {WORKER_ARG}: {e}",
                self.exe.display()
            ))
        })?;
        let pid = child.id();
        let stdin = child.stdin.take();
        let writer = std::thread::spawn(move || {
            // A child that dies early closes the pipe; its exit status tells the story.
            if let Some(mut s) = stdin {
                let _ = s.write_all(&bytes);
            }
        });
        let out_reader = child.stdout.take().map(|mut s| {
            std::thread::spawn(move || {
                let mut v = Vec::new();
                let _ = s.read_to_end(&mut v);
                v
            })
        });
        let err_reader = child.stderr.take().map(|mut s| {
            std::thread::spawn(move || {
                let mut v = Vec::new();
                let _ = s.read_to_end(&mut v);
                v
            })
        });

        let deadline = Instant::now() + self.timeout;
        let status = loop {
            match child.try_wait() {
                Ok(Some(status)) => break status,
                Ok(None) => {}
                Err(e) => {
                    let _ = child.kill();
                    let _ = child.wait();
                    return Err(GpuError::Worker(format!("lost worker {pid}: {e}")));
                }
            }
            let now = Instant::now();
            if now >= deadline {
                let _ = child.kill();
                // Reap it, so no zombie is left and its pipes close.
                let _ = child.wait();
                let _ = writer.join();
                return Err(GpuError::Timeout {
                    seconds: self.timeout.as_secs_f64(),
                });
            }
            std::thread::sleep((deadline - now).min(Duration::from_millis(10)));
        };
        let _ = writer.join();
        let stdout = out_reader.and_then(|h| h.join().ok()).unwrap_or_default();
        let stderr = err_reader.and_then(|h| h.join().ok()).unwrap_or_default();
        match read_message::<Response>(&stdout) {
            Ok((Response::Failed(e), _)) => Err(e),
            Ok(answer) if status.success() => Ok(answer),
            Ok(_) | Err(_) => Err(GpuError::Worker(format!(
                "worker {pid} {status} without an answer{}",
                stderr_tail(&stderr)
            ))),
        }
    }
}

/// The last lines of the child's stderr, on one line.
fn stderr_tail(stderr: &[u8]) -> String {
    let text = String::from_utf8_lossy(stderr);
    let lines: Vec<&str> = text.lines().filter(|l| !l.trim().is_empty()).collect();
    if lines.is_empty() {
        return String::new();
    }
    let tail = &lines[lines.len().saturating_sub(4)..];
    format!("; stderr: {}", one_line(&tail.join(" | ")))
}

/// Validates the module and writes it in the wire format.
fn encode_module(
    module: &naga::Module,
    format: WireFormat,
    stage: naga::ShaderStage,
) -> Result<(WireFormat, Vec<u8>), GpuError> {
    let info = naga::valid::Validator::new(
        naga::valid::ValidationFlags::all(),
        naga::valid::Capabilities::all(),
    )
    .validate(module)
    .map_err(|e| GpuError::Shader(one_line(&error_chain(&e))))?;
    let wgsl = || {
        naga::back::wgsl::write_string(module, &info, naga::back::wgsl::WriterFlags::empty())
            .map(|s| (WireFormat::Wgsl, s.into_bytes()))
    };
    let spirv = || {
        let options = super::spirv_options();
        let pipeline = naga::back::spv::PipelineOptions {
            shader_stage: stage,
            entry_point: "main".to_string(),
        };
        naga::back::spv::write_vec(module, &info, &options, Some(&pipeline)).map(|words| {
            let bytes = words.iter().flat_map(|w| w.to_le_bytes()).collect();
            (WireFormat::SpirV, bytes)
        })
    };
    let fail = |what: &str, e: &dyn std::error::Error| {
        GpuError::Shader(format!(
            "cannot send the module to the worker as {what}: {}",
            one_line(&error_chain(e))
        ))
    };
    match format {
        WireFormat::Wgsl => wgsl().map_err(|e| fail("WGSL", &e)),
        WireFormat::SpirV => spirv().map_err(|e| fail("SPIR-V", &e)),
        WireFormat::Auto => wgsl().or_else(|_| spirv().map_err(|e| fail("WGSL or SPIR-V", &e))),
    }
}

fn decode_module(format: WireFormat, bytes: &[u8]) -> Result<naga::Module, GpuError> {
    let bad = |e: String| GpuError::Worker(format!("the worker cannot read the module: {e}"));
    match format {
        WireFormat::Wgsl => {
            let text = std::str::from_utf8(bytes).map_err(|e| bad(e.to_string()))?;
            naga::front::wgsl::parse_str(text).map_err(|e| bad(one_line(&e.emit_to_string(text))))
        }
        WireFormat::SpirV => {
            let options = naga::front::spv::Options {
                adjust_coordinate_space: false,
                strict_capabilities: false,
                block_ctx_dump_prefix: None,
            };
            naga::front::spv::parse_u8_slice(bytes, &options).map_err(|e| bad(e.to_string()))
        }
        WireFormat::Auto => Err(bad("no format given".to_string())),
    }
}

pub(crate) fn error_chain(e: &dyn std::error::Error) -> String {
    let mut s = e.to_string();
    let mut cur = e.source();
    while let Some(c) = cur {
        s.push_str(": ");
        s.push_str(&c.to_string());
        cur = c.source();
    }
    s
}

fn texture_blobs(channels: &[(u8, super::ChannelTexture)]) -> (Vec<TextureWire>, Vec<&[u8]>) {
    let headers = channels
        .iter()
        .map(|(i, t)| TextureWire::new(*i, t))
        .collect();
    let blobs = channels
        .iter()
        .flat_map(|(_, t)| t.levels.iter().map(Vec::as_slice))
        .collect();
    (headers, blobs)
}

fn storage_back(
    n: usize,
    blobs: &mut impl Iterator<Item = Vec<u8>>,
) -> Result<Vec<Vec<u8>>, GpuError> {
    (0..n)
        .map(|_| {
            blobs
                .next()
                .ok_or_else(|| GpuError::Worker("the answer lacks a storage buffer".to_string()))
        })
        .collect()
}

impl GpuRunner for Worker {
    fn render(&self, job: &RenderJob) -> Result<RenderOutput, GpuError> {
        let shader = encode_module(&job.module, self.wire, naga::ShaderStage::Fragment)?;
        let (channels, mut blobs) = texture_blobs(&job.channels);
        blobs.extend(job.storage.iter().map(|s| s.data.as_slice()));
        let header = JobHeader::Render {
            layout: LayoutWire::from_layout(&job.layout),
            width: job.width,
            height: job.height,
            frames: job.frames.iter().map(FrameWire::from).collect(),
            channels,
            storage: job.storage.iter().map(|s| s.binding).collect(),
            storage_per_frame: job.storage_per_frame,
            readback: job.readback,
            count_loops: job.count_loops,
        };
        let (answer, blobs) = self.exchange(shader, header, blobs, job.shader_cache.as_ref())?;
        let Response::Render {
            adapter,
            timings,
            images,
            loops,
        } = answer
        else {
            return Err(GpuError::Worker(
                "the worker answered another job".to_string(),
            ));
        };
        let mut blobs = blobs.into_iter();
        let images = images
            .iter()
            .map(|&(w, h)| {
                let px = blobs.next().unwrap_or_default();
                RgbaImage::new(w, h, px).map_err(|e| GpuError::Worker(e.to_string()))
            })
            .collect::<Result<_, _>>()?;
        let buffers = if job.storage_per_frame {
            job.storage.len() * job.frames.len()
        } else {
            job.storage.len()
        };
        let storage = storage_back(buffers, &mut blobs)?;
        let loops = loops.map(|l| {
            l.map(|frames| {
                (0..frames)
                    .map(|_| {
                        let bytes = blobs.next().unwrap_or_default();
                        LoopCounts::from_bytes(job.width, job.height, &bytes)
                    })
                    .collect()
            })
        });
        Ok(RenderOutput {
            adapter,
            timings,
            images,
            storage,
            loops,
        })
    }

    fn compute(&self, job: &ComputeJob) -> Result<ComputeOutput, GpuError> {
        let shader = encode_module(&job.module, self.wire, naga::ShaderStage::Compute)?;
        let (channels, mut blobs) = texture_blobs(&job.channels);
        blobs.extend(job.storage.iter().map(|s| s.data.as_slice()));
        let header = JobHeader::Compute {
            layout: LayoutWire::from_layout(&job.layout),
            frames: job.frames.iter().map(FrameWire::from).collect(),
            channels,
            storage: job.storage.iter().map(|s| s.binding).collect(),
            dispatch: job.dispatch,
            count_loops: job.count_loops,
        };
        let (answer, blobs) = self.exchange(shader, header, blobs, None)?;
        let Response::Compute {
            adapter,
            timings,
            workgroups,
            loops,
        } = answer
        else {
            return Err(GpuError::Worker(
                "the worker answered another job".to_string(),
            ));
        };
        let storage = storage_back(job.storage.len(), &mut blobs.into_iter())?;
        Ok(ComputeOutput {
            adapter,
            timings,
            workgroups,
            storage,
            loops,
        })
    }
}

/// The child's side: reads one job from `input`, runs it in-process, writes the answer to
/// `output`. Returns the process exit code (0 whenever an answer, even an error, was written).
pub fn serve_worker(input: &mut dyn Read, output: &mut dyn Write) -> i32 {
    let mut bytes = Vec::new();
    let (answer, blobs) = match input.read_to_end(&mut bytes) {
        Ok(_) => run_request(&bytes).unwrap_or_else(|e| (Response::Failed(e), Vec::new())),
        Err(e) => (
            Response::Failed(GpuError::Worker(format!("cannot read the job: {e}"))),
            Vec::new(),
        ),
    };
    let refs: Vec<&[u8]> = blobs.iter().map(Vec::as_slice).collect();
    match write_message(output, &answer, &refs) {
        Ok(()) => 0,
        Err(e) => {
            eprintln!("sdf-normals {WORKER_ARG}: cannot write the answer: {e}");
            2
        }
    }
}

fn run_request(bytes: &[u8]) -> Result<(Response, Vec<Vec<u8>>), GpuError> {
    let bad = |e: String| GpuError::Worker(format!("unreadable job: {e}"));
    let (request, blobs) = read_message::<Request>(bytes).map_err(bad)?;
    let mut blobs = blobs.into_iter();
    let shader = blobs.next().ok_or_else(|| bad("no shader".to_string()))?;
    let module = decode_module(request.shader, &shader)?;
    let take_storage =
        |bindings: &[u32], blobs: &mut dyn Iterator<Item = Vec<u8>>| -> Result<_, GpuError> {
            bindings
                .iter()
                .map(|&binding| {
                    let data = blobs
                        .next()
                        .ok_or_else(|| bad("missing storage".to_string()))?;
                    Ok(StorageBuffer { binding, data })
                })
                .collect::<Result<Vec<_>, _>>()
        };
    let gpu = Gpu::new(&request.options)?;
    match request.job {
        JobHeader::Render {
            layout,
            width,
            height,
            frames,
            channels,
            storage,
            storage_per_frame,
            readback,
            count_loops,
        } => {
            let channels = channels
                .iter()
                .map(|c| c.take(&mut blobs))
                .collect::<Result<_, _>>()
                .map_err(bad)?;
            let job = RenderJob {
                module,
                layout: layout.to_layout().map_err(bad)?,
                width,
                height,
                frames: frames.iter().map(Into::into).collect(),
                channels,
                storage: take_storage(&storage, &mut blobs)?,
                storage_per_frame,
                readback,
                count_loops,
                // The parent set this process's cache already.
                shader_cache: None,
            };
            let out = gpu.render(&job)?;
            let images = out.images.iter().map(|i| (i.width, i.height)).collect();
            let mut data: Vec<Vec<u8>> = out.images.into_iter().map(|i| i.pixels).collect();
            data.extend(out.storage);
            let loops = out.loops.map(|l| {
                l.map(|frames| {
                    let n = frames.len();
                    data.extend(frames.iter().map(LoopCounts::to_bytes));
                    n
                })
            });
            let answer = Response::Render {
                adapter: out.adapter,
                timings: out.timings,
                images,
                loops,
            };
            Ok((answer, data))
        }
        JobHeader::Compute {
            layout,
            frames,
            channels,
            storage,
            dispatch,
            count_loops,
        } => {
            let channels = channels
                .iter()
                .map(|c| c.take(&mut blobs))
                .collect::<Result<_, _>>()
                .map_err(bad)?;
            let job = ComputeJob {
                module,
                layout: layout.to_layout().map_err(bad)?,
                frames: frames.iter().map(Into::into).collect(),
                channels,
                storage: take_storage(&storage, &mut blobs)?,
                dispatch,
                count_loops,
            };
            let out = gpu.compute(&job)?;
            let answer = Response::Compute {
                adapter: out.adapter,
                timings: out.timings,
                workgroups: out.workgroups,
                loops: out.loops,
            };
            Ok((answer, out.storage))
        }
    }
}
