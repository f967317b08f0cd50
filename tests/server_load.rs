//! `sdf-normals server` under a keystroke storm, over stdio as an editor runs it: 2,000
//! `didChange` messages across three documents, written as fast as the server reads them, with
//! hover and code-action requests in between, a document closed while its check runs, and a
//! change that lands while a code action waits for its fixes. Then `shutdown` and `exit`.
//!
//! Asserted: every request is answered; the last diagnostics published for each document are
//! those `check` gives its final text; the server's peak resident memory (`VmHWM`) stays under
//! 200 MB; it exits 0. Linux only (`/proc`).

#![cfg(target_os = "linux")]

use std::collections::{HashMap, HashSet};
use std::io::{BufRead, BufReader, Read, Write};
use std::path::Path;
use std::process::{Child, ChildStdin, Command, Stdio};
use std::sync::mpsc::{self, Receiver, RecvTimeoutError};
use std::time::{Duration, Instant};

use serde_json::{json, Value};

const CHANGES: usize = 2_000;
/// Far beyond what the storm takes in a debug build on a loaded machine: past it, a hang.
const HANG: Duration = Duration::from_secs(300);
const PEAK_LIMIT_KB: u64 = 200 * 1024;

fn fixture(name: &str) -> String {
    let p = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("fixtures/check")
        .join(name);
    std::fs::read_to_string(&p).unwrap_or_else(|e| panic!("{}: {e}", p.display()))
}

struct Server {
    child: Child,
    stdin: ChildStdin,
    /// Every message the server writes, in order (read on a thread of its own, so the server
    /// never blocks on a full pipe while the test is still writing).
    messages: Receiver<Value>,
}

impl Server {
    fn start() -> Server {
        let mut child = Command::new(env!("CARGO_BIN_EXE_sdf-normals"))
            .args(["server", "--no-config"])
            .stdin(Stdio::piped())
            .stdout(Stdio::piped())
            .stderr(Stdio::null())
            .spawn()
            .expect("start the server");
        let mut stdout = BufReader::new(child.stdout.take().unwrap());
        let (tx, messages) = mpsc::channel();
        std::thread::spawn(move || loop {
            let mut len = None;
            loop {
                let mut line = String::new();
                if stdout.read_line(&mut line).unwrap_or(0) == 0 {
                    return;
                }
                let line = line.trim_end();
                if line.is_empty() {
                    break;
                }
                if let Some(v) = line.strip_prefix("Content-Length: ") {
                    len = v.parse().ok();
                }
            }
            let mut body = vec![0; len.expect("Content-Length")];
            stdout.read_exact(&mut body).expect("message body");
            if tx
                .send(serde_json::from_slice(&body).expect("JSON"))
                .is_err()
            {
                return;
            }
        });
        let stdin = child.stdin.take().unwrap();
        let mut s = Server {
            child,
            stdin,
            messages,
        };
        s.send(json!({"jsonrpc": "2.0", "id": 0, "method": "initialize", "params": {"capabilities": {}}}));
        s.send(json!({"jsonrpc": "2.0", "method": "initialized", "params": {}}));
        s
    }

    fn send(&mut self, v: Value) {
        let body = v.to_string();
        write!(self.stdin, "Content-Length: {}\r\n\r\n{body}", body.len()).unwrap();
        self.stdin.flush().unwrap();
    }

    fn next(&self, start: Instant) -> Value {
        match self
            .messages
            .recv_timeout(HANG.saturating_sub(start.elapsed()))
        {
            Ok(v) => v,
            Err(RecvTimeoutError::Timeout) => panic!("no message for {HANG:?}: a hang"),
            Err(RecvTimeoutError::Disconnected) => panic!("the server closed its output"),
        }
    }

    fn peak_kb(&self) -> u64 {
        let status = std::fs::read_to_string(format!("/proc/{}/status", self.child.id())).unwrap();
        status
            .lines()
            .find_map(|l| l.strip_prefix("VmHWM:"))
            .and_then(|v| v.split_whitespace().next()?.parse().ok())
            .expect("VmHWM")
    }
}

/// A publishDiagnostics: its version and `(code, line)` of each diagnostic.
type Published = (Option<i64>, Vec<(String, u64)>);

/// What the server last said about each document, and the answers to requests.
#[derive(Default)]
struct Seen {
    /// uri -> the last publishDiagnostics for it.
    last: HashMap<String, Published>,
    answers: HashMap<i64, Value>,
}

impl Seen {
    fn note(&mut self, m: Value) {
        if m["method"] == "textDocument/publishDiagnostics" {
            let p = &m["params"];
            let found = p["diagnostics"]
                .as_array()
                .unwrap()
                .iter()
                .map(|d| {
                    (
                        d["code"].as_str().unwrap_or("").to_string(),
                        d["range"]["start"]["line"].as_u64().unwrap() + 1,
                    )
                })
                .collect();
            self.last.insert(
                p["uri"].as_str().unwrap().to_string(),
                (p["version"].as_i64(), found),
            );
        } else if let Some(id) = m["id"].as_i64() {
            assert!(m.get("method").is_none(), "a request from the server: {m}");
            self.answers.insert(id, m);
        }
    }
}

/// `(code, line)` of what `check` reports for `text`, sorted.
fn check_says(text: &str) -> Vec<(String, u64)> {
    let d = tempfile::tempdir().unwrap();
    let p = d.path().join("final.glsl");
    std::fs::write(&p, text).unwrap();
    let o = Command::new(env!("CARGO_BIN_EXE_sdf-normals"))
        .args(["check", "--no-config", "--format", "json"])
        .arg(&p)
        .output()
        .unwrap();
    let v: Value = serde_json::from_slice(&o.stdout).expect("check's JSON");
    let mut found: Vec<(String, u64)> = v["files"][0]["diagnostics"]
        .as_array()
        .unwrap()
        .iter()
        .map(|d| {
            (
                d["code"].as_str().unwrap().to_string(),
                d["line"].as_u64().unwrap(),
            )
        })
        .collect();
    found.sort();
    found
}

fn change(uri: &str, version: i64, text: &str) -> Value {
    json!({"jsonrpc": "2.0", "method": "textDocument/didChange", "params": {
        "textDocument": {"uri": uri, "version": version},
        "contentChanges": [{"text": text}]
    }})
}

fn open(uri: &str, text: &str) -> Value {
    json!({"jsonrpc": "2.0", "method": "textDocument/didOpen", "params": {
        "textDocument": {"uri": uri, "languageId": "glsl", "version": 1, "text": text}
    }})
}

fn code_action(id: i64, uri: &str) -> Value {
    json!({"jsonrpc": "2.0", "id": id, "method": "textDocument/codeAction", "params": {
        "textDocument": {"uri": uri},
        "range": {"start": {"line": 0, "character": 0}, "end": {"line": 10_000, "character": 0}},
        "context": {"diagnostics": []}
    }})
}

fn hover(id: i64, uri: &str, line: u64) -> Value {
    json!({"jsonrpc": "2.0", "id": id, "method": "textDocument/hover", "params": {
        "textDocument": {"uri": uri}, "position": {"line": line, "character": 8}
    }})
}

/// The versions of the text documents a code action's edits are for.
fn edit_versions(answer: &Value) -> Vec<i64> {
    answer["result"]
        .as_array()
        .into_iter()
        .flatten()
        .flat_map(|a| {
            a["edit"]["documentChanges"]
                .as_array()
                .cloned()
                .unwrap_or_default()
        })
        .map(|c| {
            c["textDocument"]["version"]
                .as_i64()
                .expect("a versioned edit")
        })
        .collect()
}

#[test]
fn a_keystroke_storm_is_answered_and_ends_on_the_final_text() {
    let bases = [
        fixture("tetrahedron.glsl"),
        fixture("central.glsl"),
        fixture("forward.glsl"),
    ];
    let uris: Vec<String> = (0..3)
        .map(|i| format!("file:///load/doc{i}.glsl"))
        .collect();
    // Each edit types a comment line over a document; the last edit of document i gives it the
    // text of document i + 1, so its final findings differ from those of most of its edits.
    let text_of = |doc: usize, k: usize| format!("// edit {k}\n{}", bases[doc]);
    let mut s = Server::start();
    let start = Instant::now();
    for (uri, base) in uris.iter().zip(&bases) {
        s.send(open(uri, base));
    }
    let mut versions = [1i64; 3];
    let mut finals: Vec<String> = bases.to_vec();
    let mut asked: HashSet<i64> = HashSet::new();
    let mut next_id = 1;
    for k in 0..CHANGES {
        let doc = k % 3;
        versions[doc] += 1;
        let last = k + 3 >= CHANGES;
        let text = if last {
            format!("// final\n{}", bases[(doc + 1) % 3])
        } else {
            text_of(doc, k)
        };
        s.send(change(&uris[doc], versions[doc], &text));
        finals[doc] = text;
        if k % 7 == 0 {
            s.send(hover(next_id, &uris[doc], 15));
            asked.insert(next_id);
            next_id += 1;
        }
        if k % 11 == 0 {
            s.send(code_action(next_id, &uris[doc]));
            asked.insert(next_id);
            next_id += 1;
        }
    }

    // A change that lands while a code action waits for its text's fixes: the request was
    // made on version v (not yet checked), the fixes it gets are those of v + 1.
    let waiting = next_id;
    next_id += 1;
    versions[0] += 1;
    s.send(change(
        &uris[0],
        versions[0],
        &format!("// v\n{}", bases[0]),
    ));
    s.send(code_action(waiting, &uris[0]));
    versions[0] += 1;
    finals[0] = format!("// v + 1\n{}", bases[0]);
    s.send(change(&uris[0], versions[0], &finals[0]));
    asked.insert(waiting);

    // A document closed while its check runs: a large one, so the check is still going.
    let closed = "file:///load/closed.glsl";
    let mut large = bases[0].clone();
    for i in 0..4_000 {
        large.push_str(&format!(
            "float blob{i}(vec3 p){{ return length(p - vec3({i}.0)) - 0.5; }}\n"
        ));
    }
    s.send(open(closed, &large));
    s.send(
        json!({"jsonrpc": "2.0", "method": "textDocument/didClose", "params": {
            "textDocument": {"uri": closed}
        }}),
    );

    // Wait for every answer and for the final version's diagnostics of each document.
    let mut seen = Seen::default();
    let done = |seen: &Seen| {
        asked.iter().all(|id| seen.answers.contains_key(id))
            && uris
                .iter()
                .zip(&versions)
                .all(|(u, v)| seen.last.get(u).is_some_and(|(pv, _)| *pv == Some(*v)))
    };
    while !done(&seen) {
        seen.note(s.next(start));
    }
    // Let anything still in flight (the closed document's check) arrive.
    std::thread::sleep(Duration::from_millis(500));
    while let Ok(m) = s.messages.try_recv() {
        seen.note(m);
    }

    for id in &asked {
        let a = &seen.answers[id];
        assert!(a.get("error").is_none(), "request {id}: {a}");
    }
    let edits = edit_versions(&seen.answers[&waiting]);
    assert!(
        !edits.is_empty(),
        "the tetrahedron's rewrite is offered: {}",
        seen.answers[&waiting]
    );
    assert!(
        edits.iter().all(|&v| v == versions[0]),
        "fixes planned on the newest text, version {}: {edits:?}",
        versions[0]
    );
    for ((uri, v), text) in uris.iter().zip(&versions).zip(&finals) {
        let (pv, mut found) = seen.last[uri].clone();
        assert_eq!(pv, Some(*v), "{uri}");
        found.sort();
        assert_eq!(
            found,
            check_says(text),
            "{uri}: the findings of its final text"
        );
        assert!(!found.is_empty(), "{uri}: every final text has findings");
    }
    let (_, after_close) = &seen.last[closed];
    assert!(
        after_close.is_empty(),
        "a closed document is left with no diagnostics: {after_close:?}"
    );

    let peak = s.peak_kb();
    assert!(peak < PEAK_LIMIT_KB, "peak resident memory {peak} KiB");
    let shutdown = next_id;
    s.send(json!({"jsonrpc": "2.0", "id": shutdown, "method": "shutdown"}));
    loop {
        let m = s.next(start);
        if m["id"] == shutdown {
            assert!(m.get("error").is_none(), "{m}");
            break;
        }
    }
    s.send(json!({"jsonrpc": "2.0", "method": "exit"}));
    let status = s.child.wait().unwrap();
    assert_eq!(status.code(), Some(0));
    eprintln!(
        "{CHANGES} changes, {} requests, peak {:.1} MiB, {:.1} s",
        asked.len(),
        peak as f64 / 1024.0,
        start.elapsed().as_secs_f64()
    );
}
