//! `sdf-normals server` as a binary: its stdio framing and exit codes. The run with a real
//! client, Neovim's built-in LSP client driven by tests/nvim/server.lua, needs `nvim` and is in
//! tests/tools/nvim.rs, which reports it as ignored when Neovim is missing.

use std::io::{BufRead, BufReader, Write};
use std::process::{Command, Stdio};

const BIN: &str = env!("CARGO_BIN_EXE_sdf-normals");

fn frame(msg: &serde_json::Value) -> Vec<u8> {
    let body = msg.to_string();
    format!("Content-Length: {}\r\n\r\n{body}", body.len()).into_bytes()
}

fn read_message(r: &mut impl BufRead) -> serde_json::Value {
    let mut len = 0;
    loop {
        let mut line = String::new();
        assert!(r.read_line(&mut line).unwrap() > 0, "server closed stdout");
        let line = line.trim_end();
        if line.is_empty() {
            break;
        }
        if let Some(v) = line.strip_prefix("Content-Length: ") {
            len = v.parse().unwrap();
        }
    }
    let mut body = vec![0; len];
    r.read_exact(&mut body).unwrap();
    serde_json::from_slice(&body).unwrap()
}

#[test]
fn the_binary_speaks_lsp_over_stdio_and_exits_zero_after_shutdown() {
    let d = tempfile::tempdir().unwrap();
    let mut child = Command::new(BIN)
        .args(["server", "--no-config"])
        .env("TMPDIR", d.path())
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .spawn()
        .unwrap();
    let mut stdin = child.stdin.take().unwrap();
    let mut stdout = BufReader::new(child.stdout.take().unwrap());
    let text = std::fs::read_to_string("fixtures/check/tetrahedron.glsl").unwrap();
    let send = |stdin: &mut std::process::ChildStdin, v: serde_json::Value| {
        stdin.write_all(&frame(&v)).unwrap();
        stdin.flush().unwrap();
    };
    send(
        &mut stdin,
        serde_json::json!({"jsonrpc": "2.0", "id": 1, "method": "initialize", "params": {"capabilities": {}}}),
    );
    let init = read_message(&mut stdout);
    assert_eq!(init["id"], 1);
    assert_eq!(init["result"]["capabilities"]["hoverProvider"], true);
    send(
        &mut stdin,
        serde_json::json!({"jsonrpc": "2.0", "method": "initialized", "params": {}}),
    );
    send(
        &mut stdin,
        serde_json::json!({"jsonrpc": "2.0", "method": "textDocument/didOpen", "params": {
            "textDocument": {"uri": "untitled:Untitled-1", "languageId": "glsl", "version": 7, "text": text}
        }}),
    );
    let diags = read_message(&mut stdout);
    assert_eq!(diags["method"], "textDocument/publishDiagnostics");
    assert_eq!(diags["params"]["version"], 7);
    let codes: Vec<&str> = diags["params"]["diagnostics"]
        .as_array()
        .unwrap()
        .iter()
        .filter_map(|d| d["code"].as_str())
        .collect();
    assert!(codes.contains(&"SN201"), "{codes:?}");
    send(
        &mut stdin,
        serde_json::json!({"jsonrpc": "2.0", "id": 2, "method": "shutdown"}),
    );
    assert_eq!(read_message(&mut stdout)["id"], 2);
    send(
        &mut stdin,
        serde_json::json!({"jsonrpc": "2.0", "method": "exit"}),
    );
    assert!(child.wait().unwrap().success());
}

#[test]
fn a_configuration_that_cannot_be_read_stops_the_server_at_start() {
    let d = tempfile::tempdir().unwrap();
    let bad = d.path().join("sdf-normals.toml");
    std::fs::write(&bad, "select = [\"SN999\"]\n").unwrap();
    let o = Command::new(BIN)
        .args(["server", "--config"])
        .arg(&bad)
        .stdin(Stdio::null())
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(2));
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(err.contains("sdf-normals.toml:1:"), "{err}");
}
