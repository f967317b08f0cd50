//! The protocol layer over an in-memory connection: a scripted client speaks JSON-RPC to
//! [`serve`] as an editor would.

use std::path::Path;
use std::time::Duration;

use lsp_server::{Connection, Message, Notification, Request, RequestId};
use lsp_types::{Diagnostic, DiagnosticSeverity, NumberOrString, PublishDiagnosticsParams, Url};
use serde_json::{json, Value};

use super::*;
use crate::config::Resolver;

const TIMEOUT: Duration = Duration::from_secs(60);

fn fixture(name: &str) -> String {
    let path = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("fixtures/check")
        .join(name);
    std::fs::read_to_string(path).unwrap()
}

struct Client {
    conn: Connection,
    next_id: i32,
    /// Notifications that arrived while waiting for a response.
    backlog: Vec<Notification>,
    server: Option<std::thread::JoinHandle<ServerResult<()>>>,
    _dir: tempfile::TempDir,
}

impl Client {
    fn start_with(resolver: ResolverFactory, debounce: Duration) -> Client {
        Client::start_full(resolver, debounce, None)
    }

    fn start_full(
        resolver: ResolverFactory,
        debounce: Duration,
        common: Option<SourceFile>,
    ) -> Client {
        let dir = tempfile::tempdir().unwrap();
        let explain_dir = dir.path().join("explain");
        let (server, conn) = Connection::memory();
        let handle = std::thread::spawn(move || {
            serve(
                &server,
                Options {
                    resolver,
                    common,
                    debounce,
                    explain_dir: Some(explain_dir),
                },
            )
        });
        let mut c = Client {
            conn,
            next_id: 0,
            backlog: Vec::new(),
            server: Some(handle),
            _dir: dir,
        };
        let init = c.request("initialize", json!({ "capabilities": {} }));
        assert_eq!(init["serverInfo"]["name"], "sdf-normals");
        assert_eq!(init["capabilities"]["textDocumentSync"]["change"], 2);
        c.notify("initialized", json!({}));
        c
    }

    fn start() -> Client {
        let cwd = std::env::current_dir().unwrap();
        Client::start_with(
            Box::new(move || Ok(Resolver::defaults(&cwd))),
            Duration::from_millis(10),
        )
    }

    fn notify(&self, method: &str, params: Value) {
        self.conn
            .sender
            .send(Notification::new(method.into(), params).into())
            .unwrap();
    }

    fn request(&mut self, method: &str, params: Value) -> Value {
        self.next_id += 1;
        let id = RequestId::from(self.next_id);
        self.conn
            .sender
            .send(Request::new(id.clone(), method.into(), params).into())
            .unwrap();
        loop {
            match self
                .conn
                .receiver
                .recv_timeout(TIMEOUT)
                .expect("a response")
            {
                Message::Response(r) if r.id == id => {
                    return r
                        .response_result
                        .unwrap_or_else(|e| panic!("{method}: {e:?}"));
                }
                Message::Notification(n) => self.backlog.push(n),
                other => panic!("unexpected {other:?}"),
            }
        }
    }

    fn next_notification(&mut self) -> Notification {
        if !self.backlog.is_empty() {
            return self.backlog.remove(0);
        }
        match self
            .conn
            .receiver
            .recv_timeout(TIMEOUT)
            .expect("a notification")
        {
            Message::Notification(n) => n,
            other => panic!("unexpected {other:?}"),
        }
    }

    /// Waits for the diagnostics of `version`, returning them with every publication seen.
    fn diagnostics(&mut self, uri: &Url, version: i32) -> (Vec<Diagnostic>, usize) {
        let mut seen = 0;
        loop {
            let n = self.next_notification();
            assert_eq!(n.method, "textDocument/publishDiagnostics");
            let p: PublishDiagnosticsParams = serde_json::from_value(n.params).unwrap();
            if p.uri != *uri {
                continue;
            }
            seen += 1;
            let got = p.version.expect("a version with every publication");
            assert!(
                got <= version,
                "published {got} after waiting for {version}"
            );
            if got == version {
                return (p.diagnostics, seen);
            }
        }
    }

    fn open(&self, uri: &Url, text: &str) {
        self.notify(
            "textDocument/didOpen",
            json!({ "textDocument": { "uri": uri, "languageId": "glsl", "version": 1, "text": text } }),
        );
    }

    fn replace(&self, uri: &Url, version: i32, text: &str) {
        self.notify(
            "textDocument/didChange",
            json!({ "textDocument": { "uri": uri, "version": version }, "contentChanges": [{ "text": text }] }),
        );
    }

    fn code_actions(&mut self, uri: &Url, d: &Diagnostic, only: Option<&str>) -> Vec<Value> {
        let mut context = json!({ "diagnostics": [d] });
        if let Some(kind) = only {
            context["only"] = json!([kind]);
        }
        let r = self.request(
            "textDocument/codeAction",
            json!({ "textDocument": { "uri": uri }, "range": d.range, "context": context }),
        );
        r.as_array().cloned().unwrap_or_default()
    }

    fn shutdown(mut self) {
        self.request("shutdown", Value::Null);
        self.notify("exit", Value::Null);
        self.server.take().unwrap().join().unwrap().unwrap();
    }
}

fn code(d: &Diagnostic) -> &str {
    match &d.code {
        Some(NumberOrString::String(s)) => s,
        _ => "",
    }
}

/// Applies an action's edits for `uri` to `text`, last edit first (they do not overlap).
fn apply(text: &str, action: &Value) -> String {
    let changes = &action["edit"]["documentChanges"][0];
    let mut edits: Vec<lsp_types::TextEdit> =
        serde_json::from_value(changes["edits"].clone()).unwrap();
    edits.sort_by_key(|e| std::cmp::Reverse(e.range.start));
    let idx = LineIndex::new(text);
    let mut out = text.to_string();
    for e in edits {
        let (s, t) = (
            idx.offset(text, e.range.start),
            idx.offset(text, e.range.end),
        );
        out.replace_range(s..t, &e.new_text);
    }
    out
}

fn uri(name: &str) -> Url {
    // A path that does not exist: the text must come from the client, never the disk.
    Url::parse(&format!("file:///nonexistent-sdf-normals/{name}")).unwrap()
}

#[test]
fn unsaved_buffer_gets_findings_and_the_sn201_quick_fix_rewrites_it() {
    let mut c = Client::start();
    let u = uri("tetra.glsl");
    let text = fixture("tetrahedron.glsl");
    c.open(&u, &text);
    let (diags, _) = c.diagnostics(&u, 1);
    let sn201 = diags.iter().find(|d| code(d) == "SN201").expect("SN201");
    assert_eq!(sn201.source.as_deref(), Some("sdf-normals"));
    assert!(sn201.severity.is_some());
    // The finding is in calcNormal, lines 15-23 (0-based 14-22) of the fixture.
    assert!(
        (14..=22).contains(&sn201.range.start.line),
        "{:?}",
        sn201.range
    );
    let link = sn201.code_description.as_ref().expect("an explain link");
    let explained = std::fs::read_to_string(link.href.to_file_path().unwrap()).unwrap();
    assert!(
        explained.starts_with("# SN201 (unrolled-tetrahedron)"),
        "{explained}"
    );

    let actions = c.code_actions(&u, sn201, None);
    let titles: Vec<&str> = actions.iter().filter_map(|a| a["title"].as_str()).collect();
    let fix = actions
        .iter()
        .find(|a| a["title"] == "Fix SN201 in `calcNormal`")
        .unwrap_or_else(|| panic!("no SN201 fix in {titles:?}"));
    assert_eq!(fix["kind"], "quickfix");
    assert_eq!(fix["isPreferred"], true);
    assert_eq!(
        fix["edit"]["documentChanges"][0]["textDocument"]["version"],
        1
    );
    assert!(titles
        .iter()
        .any(|t| t.starts_with("Suppress SN201 on this line")));
    assert!(titles
        .iter()
        .any(|t| t.starts_with("Suppress SN201 in this file")));
    let fixed = apply(&text, fix);
    assert!(fixed.contains("for( int i=ZERO; i<4; i++ )"), "{fixed}");

    // The client applies it and sends the new text: SN201 is gone.
    c.replace(&u, 2, &fixed);
    let (diags, _) = c.diagnostics(&u, 2);
    assert!(diags.iter().all(|d| code(d) != "SN201"), "{diags:?}");
    c.shutdown();
}

#[test]
fn fix_all_and_file_suppression_each_clear_the_finding() {
    let mut c = Client::start();
    let u = uri("tetra.glsl");
    let text = fixture("tetrahedron.glsl");
    c.open(&u, &text);
    let (diags, _) = c.diagnostics(&u, 1);
    let sn201 = diags.iter().find(|d| code(d) == "SN201").unwrap().clone();

    let all = c.code_actions(&u, &sn201, Some("source.fixAll"));
    assert_eq!(all.len(), 1, "{all:?}");
    assert_eq!(all[0]["kind"], "source.fixAll.sdf-normals");
    let quick = c.code_actions(&u, &sn201, Some("quickfix"));
    assert!(quick.iter().all(|a| a["kind"] == "quickfix"));

    let suppress = quick
        .iter()
        .find(|a| {
            a["title"]
                .as_str()
                .unwrap()
                .starts_with("Suppress SN201 in this file")
        })
        .unwrap();
    let suppressed = apply(&text, suppress);
    assert!(suppressed.starts_with("// sdf-normals: allow-file(SN201)\n"));
    c.replace(&u, 2, &suppressed);
    let (diags, _) = c.diagnostics(&u, 2);
    // Gone, and the new comment is used (no SN901).
    assert!(
        diags
            .iter()
            .all(|d| code(d) != "SN201" && code(d) != "SN901"),
        "{diags:?}"
    );

    let line = quick
        .iter()
        .find(|a| {
            a["title"]
                .as_str()
                .unwrap()
                .starts_with("Suppress SN201 on this line")
        })
        .unwrap();
    c.replace(&u, 3, &apply(&text, line));
    let (diags, _) = c.diagnostics(&u, 3);
    assert!(
        diags
            .iter()
            .all(|d| code(d) != "SN201" && code(d) != "SN901"),
        "{diags:?}"
    );
    c.shutdown();
}

#[test]
fn a_parse_error_is_a_diagnostic_and_the_server_keeps_serving() {
    let mut c = Client::start();
    let u = uri("broken.glsl");
    c.open(&u, "float map(vec3 p) {\n    return length(p) - ;\n}\n");
    let (diags, _) = c.diagnostics(&u, 1);
    assert_eq!(diags.len(), 1, "{diags:?}");
    assert_eq!(code(&diags[0]), "parse");
    assert_eq!(diags[0].severity, Some(DiagnosticSeverity::ERROR));
    assert_eq!(diags[0].range.start.line, 1);
    // Fixed in the editor: the error goes, the findings come.
    c.replace(&u, 2, &fixture("tetrahedron.glsl"));
    let (diags, _) = c.diagnostics(&u, 2);
    assert!(diags.iter().any(|d| code(d) == "SN201"), "{diags:?}");
    c.shutdown();
}

#[test]
fn secondary_labels_become_related_information() {
    let mut c = Client::start();
    let u = uri("twice.glsl");
    c.open(&u, &fixture("sn302_normalized_twice.glsl"));
    let (diags, _) = c.diagnostics(&u, 1);
    let d = diags.iter().find(|d| code(d) == "SN302").expect("SN302");
    let related = d.related_information.as_ref().expect("related information");
    assert_eq!(related[0].location.uri, u);
    assert_eq!(related[0].message, "normalizes its result already");
    // The secondary label is the function's name, on line 16 (0-based 15).
    assert_eq!(related[0].location.range.start.line, 15);
    c.shutdown();
}

#[test]
fn hover_summarises_a_normal_function_and_explains_a_finding() {
    let mut c = Client::start();
    let u = uri("tetra.glsl");
    let text = fixture("tetrahedron.glsl");
    c.open(&u, &text);
    let (diags, _) = c.diagnostics(&u, 1);
    let idx = LineIndex::new(&text);
    // At the call site in mainImage, not the definition.
    let call = text.find("calcNormal(pos)").unwrap() + 3;
    let h = c.request(
        "textDocument/hover",
        json!({ "textDocument": { "uri": u }, "position": idx.position(&text, call) }),
    );
    let v = h["contents"]["value"].as_str().unwrap();
    assert!(
        v.contains("**`calcNormal`**: tetrahedron (unrolled) estimator, 4 samples of `map`"),
        "{v}"
    );
    assert!(v.contains("- epsilon: `"), "{v}");
    assert!(v.contains("- normalized: yes"), "{v}");
    assert!(v.contains("- loop bound: no loop"), "{v}");

    let sn201 = diags.iter().find(|d| code(d) == "SN201").unwrap();
    let h = c.request(
        "textDocument/hover",
        json!({ "textDocument": { "uri": u }, "position": sn201.range.start }),
    );
    let v = h["contents"]["value"].as_str().unwrap();
    assert!(v.contains("# SN201 (unrolled-tetrahedron)"), "{v}");

    // The loop form, at its definition: the bound and an adaptive epsilon.
    let u = uri("loop.glsl");
    let text = fixture("tetrahedron_loop.glsl");
    c.open(&u, &text);
    c.diagnostics(&u, 1);
    let def = text.find("calcNormal(in vec3").unwrap();
    let h = c.request(
        "textDocument/hover",
        json!({ "textDocument": { "uri": u }, "position": LineIndex::new(&text).position(&text, def) }),
    );
    let v = h["contents"]["value"].as_str().unwrap();
    assert!(v.contains("tetrahedron (loop) estimator"), "{v}");
    assert!(v.contains("- loop bound: a `ZERO`-style macro"), "{v}");
    assert_eq!(h["range"]["start"]["line"], 15);
    c.shutdown();
}

#[test]
fn a_burst_of_edits_is_checked_once_with_stale_versions_never_published_after() {
    // A long debounce: twenty keystrokes sent at once collapse into (nearly) one check.
    let cwd = std::env::current_dir().unwrap();
    let mut c = Client::start_with(
        Box::new(move || Ok(Resolver::defaults(&cwd))),
        Duration::from_millis(300),
    );
    let u = uri("tetra.glsl");
    let text = fixture("tetrahedron.glsl");
    c.open(&u, &text);
    let (before, _) = c.diagnostics(&u, 1);
    // Type twenty characters into the first line's comment, one incremental change per
    // keystroke, as an editor sends them.
    for v in 2..22 {
        c.notify(
            "textDocument/didChange",
            json!({
                "textDocument": { "uri": u, "version": v },
                "contentChanges": [{ "range": { "start": { "line": 0, "character": 2 }, "end": { "line": 0, "character": 2 } }, "text": "x" }]
            }),
        );
    }
    let (diags, published) = c.diagnostics(&u, 21);
    assert!(published < 10, "{published} publications for one burst");
    let sn201 = |ds: &[Diagnostic]| ds.iter().find(|d| code(d) == "SN201").map(|d| d.range);
    assert_eq!(sn201(&diags), sn201(&before));
    assert!(sn201(&diags).is_some());
    c.shutdown();
}

#[test]
fn the_configuration_above_the_file_selects_rules_and_excludes_files() {
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(
        dir.path().join("sdf-normals.toml"),
        "ignore = [\"SN201\"]\nexclude = [\"vendor/\"]\n",
    )
    .unwrap();
    let root = dir.path().to_path_buf();
    let mut c = Client::start_with(
        Box::new(move || Ok(Resolver::discover(&root))),
        Duration::from_millis(10),
    );
    let text = fixture("tetrahedron.glsl");
    let mine = Url::from_file_path(dir.path().join("a.glsl")).unwrap();
    c.open(&mine, &text);
    let (diags, _) = c.diagnostics(&mine, 1);
    assert!(diags.iter().all(|d| code(d) != "SN201"), "{diags:?}");
    let vendored = Url::from_file_path(dir.path().join("vendor/b.glsl")).unwrap();
    c.open(&vendored, &text);
    let (diags, _) = c.diagnostics(&vendored, 1);
    assert!(diags.is_empty(), "{diags:?}");

    // A broken configuration is reported in the document, with its place.
    std::fs::write(
        dir.path().join("sdf-normals.toml"),
        "ignore = [\"SN999\"]\n",
    )
    .unwrap();
    c.replace(&mine, 2, &text);
    let (diags, _) = c.diagnostics(&mine, 2);
    assert_eq!(diags.len(), 1, "{diags:?}");
    assert_eq!(code(&diags[0]), "config");
    let related = diags[0].related_information.as_ref().unwrap();
    assert!(related[0].location.uri.path().ends_with("sdf-normals.toml"));
    c.shutdown();
}

#[test]
fn unknown_requests_get_an_error_and_closing_clears_the_diagnostics() {
    let mut c = Client::start();
    c.next_id += 1;
    let id = RequestId::from(c.next_id);
    c.conn
        .sender
        .send(Request::new(id.clone(), "textDocument/completion".into(), json!({})).into())
        .unwrap();
    match c.conn.receiver.recv_timeout(TIMEOUT).unwrap() {
        Message::Response(r) => {
            assert_eq!(r.id, id);
            assert_eq!(
                r.response_result.unwrap_err().code,
                lsp_server::ErrorCode::MethodNotFound as i32
            );
        }
        other => panic!("{other:?}"),
    }
    let u = uri("tetra.glsl");
    c.open(&u, &fixture("tetrahedron.glsl"));
    c.diagnostics(&u, 1);
    c.notify(
        "textDocument/didClose",
        json!({ "textDocument": { "uri": u } }),
    );
    let n = c.next_notification();
    let p: PublishDiagnosticsParams = serde_json::from_value(n.params).unwrap();
    assert_eq!(p.uri, u);
    assert!(p.diagnostics.is_empty());
    c.shutdown();
}

#[test]
fn a_code_action_asked_right_after_an_edit_waits_for_that_texts_fixes() {
    let mut c = Client::start();
    let u = uri("tetra.glsl");
    c.open(&u, "float map(vec3 p) { return length(p) - 1.0; }\n");
    c.diagnostics(&u, 1);
    // Paste a whole unrolled estimator and ask for actions at once, before any check ran.
    let text = fixture("tetrahedron.glsl");
    c.replace(&u, 2, &text);
    let r = c.request(
        "textDocument/codeAction",
        json!({
            "textDocument": { "uri": u },
            "range": { "start": { "line": 0, "character": 0 }, "end": { "line": 999, "character": 0 } },
            "context": { "diagnostics": [] }
        }),
    );
    let fix = r
        .as_array()
        .unwrap()
        .iter()
        .find(|a| a["title"] == "Fix SN201 in `calcNormal`")
        .unwrap_or_else(|| panic!("{r}"))
        .clone();
    // Planned on version 2, the text the client has.
    assert_eq!(
        fix["edit"]["documentChanges"][0]["textDocument"]["version"],
        2
    );
    assert!(apply(&text, &fix).contains("for( int i=ZERO; i<4; i++ )"));
    c.shutdown();
}

fn defaults() -> ResolverFactory {
    let cwd = std::env::current_dir().unwrap();
    Box::new(move || Ok(Resolver::defaults(&cwd)))
}

#[test]
fn the_common_tab_is_prepended_and_its_parse_errors_point_into_it() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("fixtures/common");
    let common = SourceFile::load(&dir.join("common.glsl")).unwrap();
    let image = std::fs::read_to_string(dir.join("image.glsl")).unwrap();
    let mut c = Client::start_full(defaults(), Duration::from_millis(10), Some(common));
    let u = uri("image.glsl");
    c.open(&u, &image);
    let (diags, _) = c.diagnostics(&u, 1);
    // `map` and `Hit` come from the Common tab: the estimator is found and checked.
    assert!(diags.iter().any(|d| code(d) == "SN201"), "{diags:?}");
    assert!(diags.iter().all(|d| code(d) != "parse"), "{diags:?}");
    c.shutdown();

    let d = tempfile::tempdir().unwrap();
    let broken = d.path().join("common.glsl");
    std::fs::write(&broken, "// Common\nfloat broken( {\n").unwrap();
    let common = SourceFile::load(&broken).unwrap();
    let mut c = Client::start_full(defaults(), Duration::from_millis(10), Some(common));
    c.open(&u, &image);
    let (diags, _) = c.diagnostics(&u, 1);
    assert_eq!(diags.len(), 1, "{diags:?}");
    assert_eq!(code(&diags[0]), "parse");
    // Shown at the top of the document, with the place in the Common tab as related info.
    assert_eq!(diags[0].range.start, lsp_types::Position::new(0, 0));
    let related = &diags[0].related_information.as_ref().unwrap()[0];
    assert_eq!(related.location.uri, Url::from_file_path(&broken).unwrap());
    assert_eq!(related.location.range.start.line, 1);
    c.shutdown();
}

#[test]
fn a_large_file_never_blocks_the_protocol_loop() {
    // ~200 KB: its check takes far longer than answering a request.
    let mut text = fixture("tetrahedron.glsl");
    let mut i = 0;
    while text.len() < 200 * 1024 {
        text.push_str(&format!(
            "float blob{i}(vec3 p) {{ return length(p - vec3({i}.0)) - 0.5; }}\n"
        ));
        i += 1;
    }
    let mut c = Client::start();
    let u = uri("large.glsl");
    c.open(&u, &text);
    // Asked while the check runs: answered at once (no result yet, so no hover), before the
    // diagnostics arrive.
    let h = c.request(
        "textDocument/hover",
        json!({ "textDocument": { "uri": u }, "position": { "line": 14, "character": 6 } }),
    );
    assert!(h.is_null(), "{h}");
    assert!(
        c.backlog.is_empty(),
        "the diagnostics came first: the loop waited for the check"
    );
    let (diags, _) = c.diagnostics(&u, 1);
    assert!(diags.iter().any(|d| code(d) == "SN201"));
    c.shutdown();
}

#[test]
fn each_document_is_checked_with_its_own_common_tab() {
    // No `--common`: one pass picks up the `common.glsl` beside it, another the file
    // `[common]` maps it to, a third has none and says so (SN902).
    let dir = tempfile::tempdir().unwrap();
    let root = dir.path().to_path_buf();
    let common = "#define ZERO (min(iFrame, 0))\nfloat map(vec3 p) { return length(p) - 1.0; }\n";
    std::fs::create_dir_all(root.join("beside")).unwrap();
    std::fs::create_dir_all(root.join("mapped")).unwrap();
    std::fs::create_dir_all(root.join("lib")).unwrap();
    std::fs::write(root.join("beside/common.glsl"), common).unwrap();
    std::fs::write(root.join("lib/scene.glsl"), common).unwrap();
    std::fs::write(
        root.join("sdf-normals.toml"),
        "[common]\n\"mapped/*\" = \"lib/scene.glsl\"\n",
    )
    .unwrap();
    // An inward tetrahedron loop from the Common tab's ZERO over its map.
    // Lit as it is, so SN004 (a hint) reports it.
    let pass = "vec3 calcNormal(vec3 p) {\n    vec3 n = vec3(0.0);\n    for (int i = ZERO; i < 4; i++) {\n        vec3 e = 0.5773 * (2.0 * vec3((((i + 3) >> 1) & 1), ((i >> 1) & 1), (i & 1)) - 1.0);\n        n -= e * map(p + 0.0005 * e);\n    }\n    return normalize(n);\n}\nvoid mainImage(out vec4 c, in vec2 u) { c = vec4(dot(calcNormal(vec3(u, 1.0)), vec3(0.0, 1.0, 0.0))); }\n";
    let resolver_root = root.clone();
    let mut c = Client::start_with(
        Box::new(move || Ok(Resolver::discover(&resolver_root))),
        Duration::from_millis(10),
    );
    for name in ["beside/a.glsl", "mapped/a.glsl"] {
        let u = Url::from_file_path(root.join(name)).unwrap();
        c.open(&u, pass);
        let (diags, _) = c.diagnostics(&u, 1);
        assert!(
            diags.iter().any(|d| code(d) == "SN004"),
            "{name}: {diags:?}"
        );
        assert!(
            diags.iter().all(|d| code(d) != "SN902"),
            "{name}: {diags:?}"
        );
    }
    let alone = Url::from_file_path(root.join("a.glsl")).unwrap();
    c.open(&alone, pass);
    let (diags, _) = c.diagnostics(&alone, 1);
    assert!(diags.iter().any(|d| code(d) == "SN902"), "{diags:?}");

    // A mapping to a file that is not there: one config diagnostic at its place.
    std::fs::write(
        root.join("sdf-normals.toml"),
        "[common]\n\"mapped/*\" = \"lib/gone.glsl\"\n",
    )
    .unwrap();
    let u = Url::from_file_path(root.join("mapped/a.glsl")).unwrap();
    c.replace(&u, 2, pass);
    let (diags, _) = c.diagnostics(&u, 2);
    assert_eq!(diags.len(), 1, "{diags:?}");
    assert_eq!(code(&diags[0]), "config");
    assert!(diags[0].message.contains("gone.glsl"), "{:?}", diags[0]);
    c.shutdown();
}

#[test]
fn each_change_is_parsed_once_and_each_fix_proved_once() {
    // Before: one parse for the check, then `fix` run per fixable code and once more for "fix
    // all", each parsing the text and proving its rewrite twice: 7 parses per change. Now the
    // check's parse plans the fixes, and the one SN201 rewrite is proved once for both its
    // quick fix and "fix all": two parses, the text and the rewritten text.
    let marker = "parse-count-marker-each-change";
    crate::parse::counted::watch(marker);
    let mut c = Client::start();
    let u = uri("counted.glsl");
    let text = format!("// {marker}\n{}", fixture("tetrahedron.glsl"));
    c.open(&u, &text);
    let (diags, _) = c.diagnostics(&u, 1);
    let sn201 = diags
        .iter()
        .find(|d| code(d) == "SN201")
        .expect("SN201")
        .clone();
    // Asking for the actions waits for the proved fixes.
    let actions = c.code_actions(&u, &sn201, None);
    assert!(actions
        .iter()
        .any(|a| a["title"] == "Fix SN201 in `calcNormal`"));
    assert!(actions
        .iter()
        .any(|a| a["title"].as_str().unwrap().starts_with("Fix all safe")));
    assert_eq!(crate::parse::counted::parses(marker), 2);
    // A keystroke: the same again.
    c.replace(&u, 2, &text.replacen("//", "// x", 1));
    let (diags, _) = c.diagnostics(&u, 2);
    let sn201 = diags
        .iter()
        .find(|d| code(d) == "SN201")
        .expect("SN201")
        .clone();
    c.code_actions(&u, &sn201, None);
    assert_eq!(crate::parse::counted::parses(marker), 4);
    c.shutdown();
}
