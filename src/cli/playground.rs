//! `sdf-normals playground`: serves the playground page (check, fix and emit compiled to
//! WebAssembly, the renders in the browser's WebGL2) on 127.0.0.1, or writes its files into a
//! folder for any static host. The page's files are in the binary; the `.wasm` module is built
//! separately (the command is in [`BUILD`]) and found at run time.

use std::path::{Path, PathBuf};

use clap::Args;

use super::{EXIT_ERROR, EXIT_OK};
use sdf_normals::browser::Site;

/// How the module is built (docs/playground.md says why it is a separate build).
pub const BUILD: &str = "rustup target add wasm32-unknown-unknown && cargo rustc --release --target wasm32-unknown-unknown --no-default-features --features wasm --lib --crate-type cdylib";

/// The environment variable that may name the module.
pub const WASM_ENV: &str = "SDF_NORMALS_WASM";

/// The module's path below a cargo target directory.
const WASM_IN_TARGET: &str = "wasm32-unknown-unknown/release/sdf_normals.wasm";

#[derive(Debug, Args)]
pub struct PlaygroundArgs {
    /// The port on 127.0.0.1 (0: any free one, printed).
    #[arg(long, default_value_t = 0)]
    pub port: u16,
    /// Write the page's files into DIR (for any static host) instead of serving them.
    #[arg(long, value_name = "DIR")]
    pub out: Option<PathBuf>,
    /// The WebAssembly module (default: $SDF_NORMALS_WASM, else the target directory this
    /// binary was built in, else ./target).
    #[arg(long, value_name = "FILE")]
    pub wasm: Option<PathBuf>,
}

/// The page's files: path, content type, bytes.
fn files(wasm: Vec<u8>) -> Vec<(String, &'static str, Vec<u8>)> {
    let text = |p: &str, k, s: &str| (p.to_string(), k, s.as_bytes().to_vec());
    vec![
        text(
            "/index.html",
            "text/html; charset=utf-8",
            include_str!("../../playground/index.html"),
        ),
        text(
            "/playground.js",
            "text/javascript; charset=utf-8",
            include_str!("../../playground/playground.js"),
        ),
        text(
            "/sdf_normals.js",
            "text/javascript; charset=utf-8",
            include_str!("../../playground/sdf_normals.js"),
        ),
        // The quick-start fixture, preloaded in the editor.
        text(
            "/quickstart.glsl",
            "text/plain; charset=utf-8",
            include_str!("../../fixtures/check/tetrahedron.glsl"),
        ),
        ("/sdf_normals.wasm".to_string(), "application/wasm", wasm),
    ]
}

/// Where the module is looked for, in order.
fn candidates(explicit: Option<&Path>) -> Vec<(PathBuf, &'static str)> {
    if let Some(p) = explicit {
        return vec![(p.to_path_buf(), "--wasm")];
    }
    if let Some(p) = std::env::var_os(WASM_ENV).filter(|v| !v.is_empty()) {
        return vec![(PathBuf::from(p), "$SDF_NORMALS_WASM")];
    }
    let mut out = Vec::new();
    // target/{debug,release}/sdf-normals: the module sits in the same target directory.
    if let Some(target) = std::env::current_exe()
        .ok()
        .and_then(|e| e.parent()?.parent().map(Path::to_path_buf))
    {
        out.push((
            target.join(WASM_IN_TARGET),
            "this binary's target directory",
        ));
    }
    out.push((Path::new("target").join(WASM_IN_TARGET), "./target"));
    out
}

fn load_wasm(explicit: Option<&Path>) -> Result<Vec<u8>, String> {
    let tried = candidates(explicit);
    for (path, _) in &tried {
        match std::fs::read(path) {
            Ok(bytes) if bytes.starts_with(b"\0asm") => return Ok(bytes),
            Ok(_) => {
                return Err(format!(
                    "error: {}: not a WebAssembly module (no `\\0asm` header)",
                    path.display()
                ))
            }
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => continue,
            Err(e) => return Err(format!("error: {}: {e}", path.display())),
        }
    }
    let list: Vec<String> = tried
        .iter()
        .map(|(p, why)| format!("{} ({why})", p.display()))
        .collect();
    Err(format!(
        "error: the playground's WebAssembly module is not built: not at {}\nhelp: build it with `{BUILD}`, or name it with --wasm FILE",
        list.join(", ")
    ))
}

pub fn run(args: PlaygroundArgs) -> i32 {
    let wasm = match load_wasm(args.wasm.as_deref()) {
        Ok(w) => w,
        Err(e) => {
            eprintln!("{e}");
            return EXIT_ERROR;
        }
    };
    let files = files(wasm);
    if let Some(dir) = &args.out {
        if let Err(e) = std::fs::create_dir_all(dir) {
            eprintln!("error: {}: {e}", dir.display());
            return EXIT_ERROR;
        }
        for (path, _, bytes) in &files {
            let to = dir.join(path.trim_start_matches('/'));
            if let Err(e) = std::fs::write(&to, bytes) {
                eprintln!("error: {}: {e}", to.display());
                return EXIT_ERROR;
            }
        }
        println!("wrote the playground to {}", dir.display());
        return EXIT_OK;
    }
    let site = match Site::start(args.port, files) {
        Ok(s) => s,
        Err(e) => {
            eprintln!("error: cannot serve on 127.0.0.1:{}: {e}", args.port);
            return EXIT_ERROR;
        }
    };
    // The URL on stdout, alone on its line, for people and for scripts; the rest on stderr.
    println!("http://127.0.0.1:{}/", site.port());
    eprintln!("serving the playground; Ctrl-C stops it (the port is freed when the process exits)");
    loop {
        // The server runs on its own threads; the page's self-test result is printed.
        if let Some(v) = site.done() {
            println!("{v}");
        }
        std::thread::sleep(std::time::Duration::from_millis(200));
    }
}
