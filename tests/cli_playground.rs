//! `sdf-normals playground`: without its WebAssembly module it says how to build it; with one it
//! writes the page's files (`--out`) or serves them on 127.0.0.1, printing the URL, until the
//! process ends (which frees the port). The page itself is driven in Chromium by
//! tests/tools/playground.rs.

mod cli_support;

use std::io::{BufRead, BufReader, Read, Write};
use std::net::TcpStream;
use std::process::Stdio;

use cli_support::{bin, err};

/// The smallest valid module: the header and version, no sections.
const EMPTY_MODULE: &[u8] = b"\0asm\x01\0\0\0";

#[test]
fn without_the_module_it_names_the_build_command() {
    let dir = tempfile::tempdir().unwrap();
    let missing = dir.path().join("none.wasm");
    let o = bin()
        .args(["playground", "--wasm"])
        .arg(&missing)
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(2));
    let e = err(&o);
    assert!(e.contains(&missing.display().to_string()), "{e}");
    assert!(
        e.contains("cargo rustc --release --target wasm32-unknown-unknown --no-default-features --features wasm --lib --crate-type cdylib"),
        "{e}"
    );
    // A file that is not WebAssembly is refused, not served.
    let text = dir.path().join("x.wasm");
    std::fs::write(&text, "hello").unwrap();
    let o = bin()
        .args(["playground", "--wasm"])
        .arg(&text)
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(2));
    assert!(err(&o).contains("not a WebAssembly module"), "{}", err(&o));
}

#[test]
fn out_writes_the_page_the_glue_the_fixture_and_the_module() {
    let dir = tempfile::tempdir().unwrap();
    let wasm = dir.path().join("m.wasm");
    std::fs::write(&wasm, EMPTY_MODULE).unwrap();
    let site = dir.path().join("site");
    let o = bin()
        .args(["playground", "--wasm"])
        .arg(&wasm)
        .arg("--out")
        .arg(&site)
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(0), "{}", err(&o));
    let index = std::fs::read_to_string(site.join("index.html")).unwrap();
    assert!(index.contains(r#"src="playground.js""#));
    let app = std::fs::read_to_string(site.join("playground.js")).unwrap();
    assert!(app.contains("from './sdf_normals.js'") && app.contains("'sdf_normals.wasm'"));
    assert_eq!(
        std::fs::read(site.join("sdf_normals.wasm")).unwrap(),
        EMPTY_MODULE
    );
    let fixture = std::fs::read_to_string(site.join("quickstart.glsl")).unwrap();
    assert_eq!(fixture, include_str!("../fixtures/check/tetrahedron.glsl"));
}

#[test]
fn it_serves_on_the_printed_url_until_it_is_stopped() {
    let dir = tempfile::tempdir().unwrap();
    let wasm = dir.path().join("m.wasm");
    std::fs::write(&wasm, EMPTY_MODULE).unwrap();
    let mut child = bin()
        .args(["playground", "--port", "0", "--wasm"])
        .arg(&wasm)
        .stdout(Stdio::piped())
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    let mut line = String::new();
    BufReader::new(child.stdout.take().unwrap())
        .read_line(&mut line)
        .unwrap();
    let port: u16 = line
        .trim()
        .strip_prefix("http://127.0.0.1:")
        .and_then(|r| r.strip_suffix('/'))
        .unwrap_or_else(|| panic!("not the URL: {line:?}"))
        .parse()
        .unwrap();
    let get = |path: &str| {
        let mut s = TcpStream::connect(("127.0.0.1", port)).unwrap();
        write!(s, "GET {path} HTTP/1.1\r\n\r\n").unwrap();
        let mut out = Vec::new();
        s.read_to_end(&mut out).unwrap();
        out
    };
    let module = get("/sdf_normals.wasm");
    assert!(module.ends_with(EMPTY_MODULE));
    assert!(String::from_utf8_lossy(&module).contains("application/wasm"));
    assert!(String::from_utf8_lossy(&get("/")).contains("sdf-normals playground"));
    child.kill().unwrap();
    child.wait().unwrap();
    assert!(
        TcpStream::connect(("127.0.0.1", port)).is_err(),
        "the port is free once the process has ended"
    );
}
