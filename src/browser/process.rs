//! Finding Chromium, starting it headless on the page, and making sure it is gone afterwards.

use std::os::unix::process::CommandExt;
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

use super::BrowserError;

/// The environment variable that may name the Chromium executable.
pub const CHROMIUM_ENV: &str = "SDF_NORMALS_CHROMIUM";

/// Names tried on `PATH`, in order: Debian's package, other distributions', Google's build.
const NAMES: &[&str] = &["chromium", "chromium-browser", "google-chrome"];

/// Flags for every run. `--headless=new` is the full browser without a window; the sandbox
/// needs user namespaces that containers and CI runners often lack; ANGLE on SwiftShader is
/// WebGL2 on the CPU (no GPU needed, the same pixels on every machine); Vulkan on SwiftShader
/// gives WebGPU a CPU adapter. The rest keeps a fresh profile from doing anything but load the
/// page.
const FLAGS: &[&str] = &[
    "--headless=new",
    "--no-sandbox",
    "--use-angle=swiftshader",
    "--enable-unsafe-swiftshader",
    "--enable-unsafe-webgpu",
    "--enable-features=Vulkan",
    "--use-vulkan=swiftshader",
    "--use-webgpu-adapter=swiftshader",
    "--no-first-run",
    "--no-default-browser-check",
    "--disable-extensions",
    "--disable-background-networking",
    "--disable-component-update",
    "--disable-sync",
    "--mute-audio",
];

fn executable(p: &Path) -> bool {
    use std::os::unix::fs::PermissionsExt;
    std::fs::metadata(p).is_ok_and(|m| m.is_file() && m.permissions().mode() & 0o111 != 0)
}

/// Where Chromium is: `explicit`, else `$SDF_NORMALS_CHROMIUM`, else the first of `chromium`,
/// `chromium-browser` and `google-chrome` on `PATH`.
pub fn locate(explicit: Option<&Path>) -> Result<PathBuf, BrowserError> {
    let how = "install it (`apt-get install chromium`), or name the executable with --chromium PATH or $SDF_NORMALS_CHROMIUM";
    if let Some(p) = explicit {
        return if executable(p) {
            Ok(p.to_path_buf())
        } else {
            Err(BrowserError::NotFound(format!(
                "--chromium {}: not an executable file; {how}",
                p.display()
            )))
        };
    }
    if let Some(p) = std::env::var_os(CHROMIUM_ENV).filter(|v| !v.is_empty()) {
        let p = PathBuf::from(p);
        return if executable(&p) {
            Ok(p)
        } else {
            Err(BrowserError::NotFound(format!(
                "${CHROMIUM_ENV}={}: not an executable file; {how}",
                p.display()
            )))
        };
    }
    let path = std::env::var_os("PATH").unwrap_or_default();
    std::env::split_paths(&path)
        .flat_map(|dir| NAMES.iter().map(move |n| dir.join(n)))
        .find(|p| executable(p))
        .ok_or_else(|| {
            BrowserError::NotFound(format!(
                "no Chromium found ({} not on PATH, ${CHROMIUM_ENV} not set): {how}",
                NAMES.join(", ")
            ))
        })
}

/// A private profile directory, removed when dropped.
struct Profile(PathBuf);

impl Profile {
    fn new() -> std::io::Result<Profile> {
        use std::sync::atomic::{AtomicU32, Ordering};
        static N: AtomicU32 = AtomicU32::new(0);
        let nanos = std::time::SystemTime::now()
            .duration_since(std::time::UNIX_EPOCH)
            .map_or(0, |d| d.subsec_nanos());
        let dir = std::env::temp_dir().join(format!(
            "sdf-normals-chromium-{}-{}-{nanos}",
            std::process::id(),
            N.fetch_add(1, Ordering::SeqCst)
        ));
        // `create_dir`, not `create_dir_all`: a directory that exists is someone else's.
        std::fs::create_dir(&dir)?;
        let profile = Profile(dir);
        std::fs::create_dir(profile.temp())?;
        Ok(profile)
    }

    /// Chromium's `TMPDIR`. Chromium makes its own directories in the temporary folder (the
    /// process singleton's `org.chromium.Chromium.*` socket folder), and removes them only on
    /// a clean exit; it is always killed here, so outside the profile they would pile up in
    /// the user's /tmp, one per run.
    fn temp(&self) -> PathBuf {
        self.0.join("tmp")
    }
}

impl Drop for Profile {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.0);
    }
}

/// Kills Chromium's whole process group (the wrapper script, the browser, its zygote, GPU and
/// renderer processes) and reaps the child. Then any process still naming the private
/// profile on its command line (one that left the group) is killed by its id.
fn kill_all(child: &mut Child, profile: &Path) {
    let pgid = child.id() as libc::pid_t;
    // SAFETY: `kill` has no memory effects; the group is the one `process_group(0)` made for
    // this child, so it holds only the browser's processes.
    unsafe {
        libc::kill(-pgid, libc::SIGKILL);
    }
    let _ = child.kill();
    let _ = child.wait();
    let needle = format!("--user-data-dir={}", profile.display());
    let Ok(entries) = std::fs::read_dir("/proc") else {
        return;
    };
    for e in entries.flatten() {
        let Some(pid) = e.file_name().to_str().and_then(|s| s.parse::<i32>().ok()) else {
            continue;
        };
        let cmdline = std::fs::read(e.path().join("cmdline")).unwrap_or_default();
        if cmdline
            .split(|b| *b == 0)
            .any(|arg| arg == needle.as_bytes())
        {
            // SAFETY: as above; `pid` is a process started with our private profile.
            unsafe {
                libc::kill(pid, libc::SIGKILL);
            }
        }
    }
}

/// Runs Chromium on `url` until `done` gives the page's result, Chromium exits, or `limit`
/// passes; Chromium is killed in every case.
pub(super) fn run_until(
    path: &Path,
    url: &str,
    limit: Duration,
    done: impl FnMut() -> Option<serde_json::Value>,
) -> Result<serde_json::Value, BrowserError> {
    run_watched(path, &[], url, limit, done, || 0).0
}

/// [`run_until`] with `extra` flags after the usual ones (`--screenshot=PATH`).
pub(super) fn run_until_with(
    path: &Path,
    extra: &[String],
    url: &str,
    limit: Duration,
    done: impl FnMut() -> Option<serde_json::Value>,
) -> Result<serde_json::Value, BrowserError> {
    run_watched(path, extra, url, limit, done, || 0).0
}

/// [`run_until`] for a page that works in stages: `stages` counts the stages finished so far,
/// and each one finished restarts the clock, so `limit` applies to each stage, not to the
/// whole run. Also returns when each stage was seen finished (seconds after the start, to
/// the 10 ms the loop polls at).
pub(super) fn run_watched(
    path: &Path,
    extra: &[String],
    url: &str,
    limit: Duration,
    mut done: impl FnMut() -> Option<serde_json::Value>,
    mut stages: impl FnMut() -> usize,
) -> (Result<serde_json::Value, BrowserError>, Vec<f64>) {
    let mut finished = Vec::new();
    let outcome = watch(
        path,
        extra,
        url,
        limit,
        &mut done,
        &mut stages,
        &mut finished,
    );
    (outcome, finished)
}

fn watch(
    path: &Path,
    extra: &[String],
    url: &str,
    limit: Duration,
    done: &mut dyn FnMut() -> Option<serde_json::Value>,
    stages: &mut dyn FnMut() -> usize,
    finished: &mut Vec<f64>,
) -> Result<serde_json::Value, BrowserError> {
    let profile = Profile::new()
        .map_err(|e| BrowserError::Launch(format!("cannot make a profile directory: {e}")))?;
    let log_path = profile.0.join("chromium-stderr.log");
    let log = std::fs::File::create(&log_path)
        .map_err(|e| BrowserError::Launch(format!("{}: {e}", log_path.display())))?;
    let mut child = Command::new(path)
        .args(FLAGS)
        .args(extra)
        .arg(format!("--user-data-dir={}", profile.0.display()))
        .arg(url)
        .env("TMPDIR", profile.temp())
        .stdin(Stdio::null())
        .stdout(Stdio::null())
        .stderr(log)
        .process_group(0)
        .spawn()
        .map_err(|e| BrowserError::Launch(format!("cannot start {}: {e}", path.display())))?;
    let start = Instant::now();
    let mut stage_start = start;
    let outcome = loop {
        if let Some(v) = done() {
            break Ok(v);
        }
        let n = stages();
        if n > finished.len() {
            stage_start = Instant::now();
            let at = start.elapsed().as_secs_f64();
            finished.resize(n, at);
        }
        match child.try_wait() {
            Ok(Some(status)) => {
                // The wrapper may exit while the browser it started keeps running: only a
                // failure status is a crash; otherwise keep waiting for the page.
                if !status.success() {
                    let log = std::fs::read_to_string(&log_path).unwrap_or_default();
                    let tail: Vec<&str> = log.lines().rev().take(5).collect();
                    break Err(BrowserError::Crashed(format!(
                        "{} exited with {status}{}",
                        path.display(),
                        if tail.is_empty() {
                            String::new()
                        } else {
                            format!(
                                ": {}",
                                tail.into_iter().rev().collect::<Vec<_>>().join(" | ")
                            )
                        }
                    )));
                }
            }
            Ok(None) => {}
            Err(e) => break Err(BrowserError::Crashed(e.to_string())),
        }
        if stage_start.elapsed() >= limit {
            break Err(BrowserError::Timeout {
                seconds: limit.as_secs_f64(),
            });
        }
        std::thread::sleep(Duration::from_millis(10));
    };
    kill_all(&mut child, &profile.0);
    outcome
}
