//! Bytes -> a sequence of LSP messages inside a valid session (`initialize`, `initialized`, ...,
//! `shutdown`, `exit`) -> `sdf_normals::server::serve` over an in-memory connection, as the
//! protocol tests in `src/server/tests.rs` drive it. The bytes pick each message (open, change
//! by full text or by range, save, close, hover, code action) and its document, positions and
//! text, so ranges past a line's end, changes to closed documents and text that is no shader are
//! all reached. Properties: nothing panics, every request is answered (within 60 s, so a hang
//! or a request parked forever is a failure), and `serve` returns `Ok` after `exit`.

#![no_main]

use std::path::Path;
use std::time::Duration;

use libfuzzer_sys::fuzz_target;
use lsp_server::{Connection, Message, Notification, Request, RequestId};
use sdf_normals::config::Resolver;
use sdf_normals::server::{serve, Options};
use serde_json::{json, Value};

const ANSWER_WITHIN: Duration = Duration::from_secs(60);

/// Shader texts the bytes choose among and cut into, so most documents are real code.
const TEXTS: [&str; 3] = [
    include_str!("../../fixtures/check/tetrahedron.glsl"),
    include_str!("../../fixtures/check/central.glsl"),
    include_str!("../../fixtures/check/forward.glsl"),
];

struct Bytes<'a>(&'a [u8]);

impl Bytes<'_> {
    fn byte(&mut self) -> Option<u8> {
        let (&b, rest) = self.0.split_first()?;
        self.0 = rest;
        Some(b)
    }

    /// A text: one of [`TEXTS`] cut at a point the bytes choose, with up to 255 bytes of
    /// their own spliced in there (lossily UTF-8, as a client would only send text).
    fn text(&mut self) -> Option<String> {
        let base = TEXTS[self.byte()? as usize % TEXTS.len()];
        let at = (self.byte()? as usize * base.len()) / 256;
        let at = (0..=at)
            .rev()
            .find(|&i| base.is_char_boundary(i))
            .unwrap_or(0);
        let n = (self.byte()? as usize).min(self.0.len());
        let (own, rest) = self.0.split_at(n);
        self.0 = rest;
        Some(format!(
            "{}{}{}",
            &base[..at],
            String::from_utf8_lossy(own),
            &base[at..]
        ))
    }

    fn position(&mut self) -> Option<Value> {
        Some(json!({"line": self.byte()? % 64, "character": self.byte()? % 96}))
    }
}

fn run(data: &[u8]) {
    let (server, client) = Connection::memory();
    let handle = std::thread::spawn(move || {
        serve(
            &server,
            Options {
                resolver: Box::new(|| Ok(Resolver::defaults(Path::new("/nonexistent")))),
                common: None,
                debounce: Duration::ZERO,
                explain_dir: None,
            },
        )
        .map_err(|e| e.to_string())
    });
    let send = |m: Message| client.sender.send(m).expect("the server is listening");
    let notify =
        |method: &str, params: Value| send(Notification::new(method.into(), params).into());
    let mut next_id = 0;
    let mut asked = Vec::new();
    let mut request = |method: &str, params: Value| {
        next_id += 1;
        asked.push(RequestId::from(next_id));
        send(Request::new(RequestId::from(next_id), method.into(), params).into());
    };
    request("initialize", json!({"capabilities": {}}));
    notify("initialized", json!({}));

    let mut bytes = Bytes(data);
    let mut versions = [0i32; 3];
    // At most 64 messages: a session, not a stress test.
    for _ in 0..64 {
        let Some(op) = bytes.byte() else { break };
        let doc = (op as usize / 8) % 3;
        let uri = format!("file:///fuzz/doc{doc}.glsl");
        versions[doc] += 1;
        let version = versions[doc];
        let step = (|| -> Option<()> {
            match op % 8 {
                0 => notify(
                    "textDocument/didOpen",
                    json!({"textDocument": {"uri": uri, "languageId": "glsl", "version": version, "text": bytes.text()?}}),
                ),
                1 => notify(
                    "textDocument/didChange",
                    json!({"textDocument": {"uri": uri, "version": version}, "contentChanges": [{"text": bytes.text()?}]}),
                ),
                2 => {
                    let (start, end) = (bytes.position()?, bytes.position()?);
                    let text =
                        String::from_utf8_lossy(&[bytes.byte()?, bytes.byte()?]).into_owned();
                    notify(
                        "textDocument/didChange",
                        json!({"textDocument": {"uri": uri, "version": version}, "contentChanges": [{"range": {"start": start, "end": end}, "text": text}]}),
                    )
                }
                3 => notify(
                    "textDocument/didSave",
                    json!({"textDocument": {"uri": uri}}),
                ),
                4 => notify(
                    "textDocument/didClose",
                    json!({"textDocument": {"uri": uri}}),
                ),
                5 | 6 => request(
                    "textDocument/hover",
                    json!({"textDocument": {"uri": uri}, "position": bytes.position()?}),
                ),
                _ => {
                    let (start, end) = (bytes.position()?, bytes.position()?);
                    request(
                        "textDocument/codeAction",
                        json!({"textDocument": {"uri": uri}, "range": {"start": start, "end": end}, "context": {"diagnostics": []}}),
                    )
                }
            }
            Some(())
        })();
        if step.is_none() {
            break;
        }
    }

    // Every request is answered before the session ends.
    let mut answered = Vec::new();
    while answered.len() < asked.len() {
        match client.receiver.recv_timeout(ANSWER_WITHIN) {
            Ok(Message::Response(r)) => answered.push(r.id),
            Ok(_) => {}
            Err(e) => panic!(
                "{} of {} requests answered: {e}",
                answered.len(),
                asked.len()
            ),
        }
    }
    answered.sort_by_key(|id| id.to_string());
    asked.sort_by_key(|id| id.to_string());
    assert_eq!(answered, asked, "each request answered once");
    let shutdown = RequestId::from(next_id + 1);
    send(Request::new(shutdown.clone(), "shutdown".into(), Value::Null).into());
    loop {
        match client.receiver.recv_timeout(ANSWER_WITHIN) {
            Ok(Message::Response(r)) if r.id == shutdown => break,
            Ok(_) => {}
            Err(e) => panic!("shutdown not answered: {e}"),
        }
    }
    send(Notification::new("exit".into(), Value::Null).into());
    let result = handle.join().expect("serve panicked");
    assert!(result.is_ok(), "serve: {result:?}");
}

fuzz_target!(|data: &[u8]| run(data));
