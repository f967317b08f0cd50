//! Headless Chromium as a second and third renderer: the page in `page.html` compiles the two
//! shaders in the browser's WebGL2 (ANGLE on SwiftShader, what Shadertoy runs on) or WebGPU
//! (Dawn, Tint, SwiftShader), renders every frame and sends the pixels back.
//!
//! Why no DevTools-protocol crate: `headless_chrome` and `chromiumoxide` bring a WebSocket
//! stack (and, for the second, an async runtime) to do three things a page can do itself:
//! fetch its job, render, and post its results. So the process serves the page and the job from
//! a tiny HTTP server on 127.0.0.1 (std's `TcpListener` on a port the system picks, closed when
//! the run ends), starts Chromium headless on it with a private profile directory (removed
//! after), and waits for the page's `POST /done`. Chromium runs in a process group of its own,
//! killed as a whole when the result arrives or at the deadline, so no renderer or GPU process
//! is left behind; a shader that hangs the browser ends the wait, never the run.

mod http;
mod process;

use std::collections::HashMap;
use std::path::{Path, PathBuf};
use std::time::Duration;

pub use process::{locate, CHROMIUM_ENV};

/// The page Chromium loads: fetches `/job`, renders, posts `/post/NAME` blobs and `/done`.
pub const PAGE: &str = include_str!("page.html");

/// What the page is served: the job (JSON) and binary blobs it fetches by name
/// (`GET /blob/NAME`: texture levels).
#[derive(Debug, Default)]
pub struct Served {
    pub job: String,
    pub blobs: HashMap<String, Vec<u8>>,
}

/// What the page sent back: its final JSON (`POST /done`) and every blob it posted
/// (`POST /post/NAME`: read-back images).
#[derive(Debug, Default)]
pub struct Received {
    pub done: serde_json::Value,
    pub posts: HashMap<String, Vec<u8>>,
}

/// Why the browser gave no result.
#[derive(Debug, Clone, PartialEq)]
pub enum BrowserError {
    /// No Chromium was found: the message says where it was looked for and how to install it.
    NotFound(String),
    /// It could not be started, or the server could not be set up.
    Launch(String),
    /// No result within the limit (a shader that never terminates, or a browser that hangs).
    Timeout { seconds: f64 },
    /// Chromium exited before the page sent its result.
    Crashed(String),
}

impl std::fmt::Display for BrowserError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            BrowserError::NotFound(m) | BrowserError::Launch(m) => f.write_str(m),
            BrowserError::Timeout { seconds } => write!(
                f,
                "the browser sent no result within --timeout {seconds} s (killed)"
            ),
            BrowserError::Crashed(m) => {
                write!(f, "the browser exited before the page finished: {m}")
            }
        }
    }
}

impl std::error::Error for BrowserError {}

/// A Chromium executable and the flags its renderers need here.
#[derive(Debug, Clone)]
pub struct Chromium {
    pub path: PathBuf,
}

impl Chromium {
    /// `explicit` (`--chromium PATH`), else `$SDF_NORMALS_CHROMIUM`, else `chromium` (or
    /// `chromium-browser`, `google-chrome`) on `PATH`.
    pub fn find(explicit: Option<&Path>) -> Result<Chromium, BrowserError> {
        locate(explicit).map(|path| Chromium { path })
    }

    /// Serves `served` to the page, runs Chromium on it and returns what the page sent, or why
    /// nothing came within `limit`.
    pub fn run(&self, served: Served, limit: Duration) -> Result<Received, BrowserError> {
        let server = http::Server::start(served).map_err(|e| {
            BrowserError::Launch(format!("cannot serve the page on 127.0.0.1: {e}"))
        })?;
        let url = format!("http://127.0.0.1:{}/", server.port());
        let outcome = process::run_until(&self.path, &url, limit, || server.done());
        let posts = server.stop();
        outcome.map(|done| Received { done, posts })
    }

    /// [`Chromium::run`] for a page that works in stages, each ending with a post whose name
    /// `ends_stage` accepts: `limit` applies to each stage, and what the page posted is kept
    /// when the run ends without its result (a later stage hung or crashed the browser).
    pub fn run_stages(
        &self,
        served: Served,
        limit: Duration,
        ends_stage: impl Fn(&str) -> bool,
    ) -> Session {
        let server = match http::Server::start(served) {
            Ok(s) => s,
            Err(e) => {
                return Session {
                    outcome: Err(BrowserError::Launch(format!(
                        "cannot serve the page on 127.0.0.1: {e}"
                    ))),
                    posts: HashMap::new(),
                    stages_s: Vec::new(),
                }
            }
        };
        let url = format!("http://127.0.0.1:{}/", server.port());
        let (outcome, stages_s) = process::run_watched(
            &self.path,
            &[],
            &url,
            limit,
            || server.done(),
            || server.posted(&ends_stage),
        );
        Session {
            outcome,
            posts: server.stop(),
            stages_s,
        }
    }
}

/// What a [`Chromium::run_stages`] gave.
#[derive(Debug)]
pub struct Session {
    /// The page's final JSON (`POST /done`), or why it never came.
    pub outcome: Result<serde_json::Value, BrowserError>,
    /// Every blob the page posted, also when the outcome is an error.
    pub posts: HashMap<String, Vec<u8>>,
    /// When each stage was seen finished, in seconds after Chromium started.
    pub stages_s: Vec<f64>,
}

/// Static files served on 127.0.0.1 by the same server (the playground page): `GET /PATH`
/// gives the file, `GET /` is `/index.html`, and a page's `POST /done` (the playground's
/// self-test) is kept for [`Site::done`]. The port is closed when the site is stopped or
/// dropped.
pub struct Site {
    server: Option<http::Server>,
}

impl Site {
    /// Serves `files` (path, content type, bytes) on `port`; 0 lets the system pick a free one.
    pub fn start(port: u16, files: Vec<(String, &'static str, Vec<u8>)>) -> std::io::Result<Site> {
        let files = files.into_iter().map(|(p, k, b)| (p, (k, b))).collect();
        Ok(Site {
            server: Some(http::Server::start_site(port, files)?),
        })
    }

    pub fn port(&self) -> u16 {
        self.server.as_ref().map_or(0, http::Server::port)
    }

    /// What a page posted to `/done`, once it has.
    pub fn done(&self) -> Option<serde_json::Value> {
        self.server.as_ref().and_then(http::Server::done)
    }

    /// Closes the port.
    pub fn stop(mut self) {
        if let Some(s) = self.server.take() {
            s.stop();
        }
    }
}

impl Drop for Site {
    fn drop(&mut self) {
        if let Some(s) = self.server.take() {
            s.stop();
        }
    }
}

impl Chromium {
    /// Opens `path` (`/?selftest=1`) of `site` in headless Chromium, with `extra` flags, and
    /// returns what `done` gives (by default the page's `POST /done`), or why nothing came
    /// within `limit`. Chromium is killed in every case.
    pub fn open(
        &self,
        site: &Site,
        path: &str,
        extra: &[String],
        limit: Duration,
        mut done: impl FnMut() -> Option<serde_json::Value>,
    ) -> Result<serde_json::Value, BrowserError> {
        let url = format!("http://127.0.0.1:{}{path}", site.port());
        process::run_until_with(&self.path, extra, &url, limit, || {
            site.done().or_else(&mut done)
        })
    }
}
