//! The C ABI the playground page calls (`--features wasm`, built for `wasm32-unknown-unknown`):
//! one entry point, [`sn_call`], taking a UTF-8 JSON request in the module's linear memory and
//! returning a UTF-8 JSON response there, plus [`sn_alloc`] and [`sn_free`] for those buffers.
//!
//! Why not wasm-bindgen: four operations on strings need no generated bindings, and a plain ABI
//! needs no `wasm-bindgen` CLI (whose version must match the crate's) to build the page; the
//! glue is the 38 lines of `playground/sdf_normals.js`.
//!
//! Requests (`{"op": ..., "pass": TEXT, "common": TEXT or null}`) and responses:
//! - `check`: `{"report": <the --format json document>, "findings": [...], "error"}`: every
//!   finding with its span in UTF-16 code units of the pass (what a textarea counts), whether it
//!   is in the Common tab, and its rule's `explain` text;
//! - `fix` (`"unsafe": bool`): `{"text", "changed", "diff", "skipped", "error": null}`, or
//!   `{"error"}` where the pass does not parse; the fixes are proved as `sdf-normals fix`
//!   proves them (a rewrite the proof rejects is skipped, with the reason);
//! - `emit`: `{"wgsl"}` or `{"errors": [...]}` (the harness and naga's back end, as
//!   `sdf-normals emit --target wgsl`);
//! - `webgl2`: the fragment shader Shadertoy's WebGL2 would compile for the pass
//!   ([`crate::glsl::webgl2`]), its vertex shader, the uniforms to set with their WebGL setters,
//!   the sampler type of each channel the pass reads, and the `#line` source numbers of the
//!   pass and the Common tab.
//!
//! A malformed request gets `{"error": ...}`. A panic cannot be caught here (the target aborts
//! on panic): the page sees the module trap and starts a fresh instance.

use serde::Deserialize;
use serde_json::{json, Value};

use crate::check::{check_file, CheckOptions};
use crate::diagnostic::SourceSet;
use crate::glsl::shadertoy::Uniform;
use crate::glsl::webgl2;
use crate::harness::{self, HarnessOptions};
use crate::rules::{self, RuleSettings};
use crate::source::Origin;
use crate::source::SourceFile;

#[derive(Deserialize)]
struct Request {
    op: String,
    #[serde(default)]
    pass: String,
    #[serde(default)]
    common: Option<String>,
    #[serde(default, rename = "unsafe")]
    unsafe_fixes: bool,
}

/// The name findings and errors give the pass (the page has no file names).
const PASS_NAME: &str = "pass.glsl";
const COMMON_NAME: &str = "common.glsl";

/// A buffer of `len` bytes for the caller to fill (a request) and later [`sn_free`].
#[no_mangle]
pub extern "C" fn sn_alloc(len: usize) -> *mut u8 {
    Box::into_raw(vec![0u8; len.max(1)].into_boxed_slice()) as *mut u8
}

/// Frees a buffer from [`sn_alloc`] or a response from [`sn_call`].
///
/// # Safety
/// `ptr` and `len` are a buffer this module handed out, freed once.
#[no_mangle]
pub unsafe extern "C" fn sn_free(ptr: *mut u8, len: usize) {
    // SAFETY: a boxed slice of `len.max(1)` bytes (`sn_alloc`, `respond`) is rebuilt and dropped.
    drop(unsafe { Box::from_raw(std::ptr::slice_from_raw_parts_mut(ptr, len.max(1))) });
}

/// Runs the request in `ptr[..len]` (UTF-8 JSON) and returns the response: its address in the
/// high 32 bits, its length in the low 32; the caller frees it with [`sn_free`].
///
/// # Safety
/// `ptr[..len]` is readable memory of this module (a buffer from [`sn_alloc`]).
#[no_mangle]
pub unsafe extern "C" fn sn_call(ptr: *const u8, len: usize) -> u64 {
    // SAFETY: the caller wrote the request there.
    let bytes = unsafe { std::slice::from_raw_parts(ptr, len) };
    let response = match std::str::from_utf8(bytes) {
        Ok(text) => call(text),
        Err(e) => json!({ "error": format!("the request is not UTF-8: {e}") }),
    };
    respond(response.to_string())
}

fn respond(s: String) -> u64 {
    let n = s.len();
    let p = Box::into_raw(s.into_bytes().into_boxed_slice()) as *mut u8;
    // Addresses and lengths fit 32 bits in wasm32's linear memory.
    ((p as usize as u64) << 32) | n as u64
}

/// The request's response, as JSON (the native tests call this directly).
pub fn call(request: &str) -> Value {
    let r: Request = match serde_json::from_str(request) {
        Ok(r) => r,
        Err(e) => return json!({ "error": format!("bad request: {e}") }),
    };
    let pass = SourceFile::new(PASS_NAME, r.pass);
    let common = r.common.filter(|c| !c.trim().is_empty());
    let common = common.map(|c| SourceFile::new(COMMON_NAME, c));
    match r.op.as_str() {
        "check" => check(&pass, common.as_ref()),
        "fix" => fix(&pass, common.as_ref(), r.unsafe_fixes),
        "emit" => emit(&pass, common.as_ref()),
        "webgl2" => webgl2_source(&pass, common.as_ref()),
        other => json!({
            "error": format!("no operation `{other}` (check, fix, emit, webgl2)")
        }),
    }
}

/// UTF-16 code units before byte `at` of `text`.
fn utf16(text: &str, at: usize) -> usize {
    text.get(..at.min(text.len()))
        .map_or(0, |s| s.encode_utf16().count())
}

fn check(pass: &SourceFile, common: Option<&SourceFile>) -> Value {
    let report = check_file(pass, common, &CheckOptions::default());
    let document: Value = serde_json::from_str(&crate::printer::json::render(
        std::slice::from_ref(&report),
        common,
    ))
    .expect("the printer writes JSON");
    let set = SourceSet::new(pass, common);
    let findings: Vec<Value> = report
        .diagnostics
        .iter()
        .map(|d| {
            let p = set.position(&d.span);
            let text = match d.span.origin {
                Origin::Common => common.map_or("", |c| c.text()),
                _ => pass.text(),
            };
            json!({
                "code": d.code,
                "severity": d.severity,
                "message": d.message,
                "line": p.line,
                "column": p.column,
                "end_line": p.end_line,
                "end_column": p.end_column,
                "start": utf16(text, d.span.range.start),
                "end": utf16(text, d.span.range.end),
                "in_common": d.span.origin == Origin::Common,
                "help": d.help,
                "note": d.note,
                "fix": d.applicability(),
                "explain": rules::explain(d.code),
            })
        })
        .collect();
    let error = report.error.as_ref().map(|e| {
        json!({
            "message": e.message,
            "line": e.position.map(|p| p.0),
            "column": e.position.map(|p| p.1),
        })
    });
    json!({ "report": document, "findings": findings, "error": error })
}

fn fix(pass: &SourceFile, common: Option<&SourceFile>, unsafe_fixes: bool) -> Value {
    match crate::fix::fix_file_with(pass, common, unsafe_fixes, &RuleSettings::default()) {
        Ok(out) => json!({
            "changed": out.changed(),
            "diff": crate::printer::diff::unified(PASS_NAME, pass.text(), &out.text),
            "text": out.text,
            "skipped": out.skipped.iter().map(|s| json!({
                "code": s.code, "function": s.function, "reason": s.reason,
            })).collect::<Vec<_>>(),
            "error": null,
        }),
        Err(e) => json!({ "error": e.to_string() }),
    }
}

fn emit(pass: &SourceFile, common: Option<&SourceFile>) -> Value {
    let errors = |ds: &[crate::diagnostic::Diagnostic]| {
        let set = SourceSet::new(pass, common);
        ds.iter()
            .map(|d| {
                let p = set.position(&d.span);
                json!({ "message": d.message, "line": p.line, "column": p.column })
            })
            .collect::<Vec<_>>()
    };
    let mut h = match harness::build(pass, common, &HarnessOptions::default()) {
        Ok(h) => h,
        Err(e) => return json!({ "errors": errors(&[e.diagnostic()]) }),
    };
    let compiled = match crate::emit::compile(&mut h) {
        Ok(c) => c,
        Err(e) => return json!({ "errors": errors(&e.diagnostics) }),
    };
    match crate::emit::to_wgsl(&compiled) {
        Ok(wgsl) => json!({ "wgsl": wgsl }),
        Err(e) => json!({ "errors": errors(&e.diagnostics) }),
    }
}

fn webgl2_source(pass: &SourceFile, common: Option<&SourceFile>) -> Value {
    let inputs = harness::webgl2_inputs(pass.text(), common.map(|c| c.text()), &[]);
    json!({
        "fragment": webgl2::fragment(pass.text(), common.map(|c| c.text()), &inputs),
        "vertex": webgl2::VERTEX,
        "uniforms": Uniform::ALL.iter().map(|&u| json!({
            "name": u.name(), "fn": webgl2::setter(u.ty()),
        })).collect::<Vec<_>>(),
        "channels": inputs.channels.iter().map(|(i, k)| json!({
            "index": i, "sampler": k.glsl_sampler_type(),
        })).collect::<Vec<_>>(),
        "pass_source": webgl2::PASS_SOURCE,
        "common_source": webgl2::COMMON_SOURCE,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    const FIXTURE: &str = include_str!("../fixtures/check/tetrahedron.glsl");

    fn req(op: &str, pass: &str) -> Value {
        call(&json!({ "op": op, "pass": pass }).to_string())
    }

    #[test]
    fn check_gives_each_finding_its_utf16_span_and_explain_text() {
        // A character outside the BMP before the function: two UTF-16 units, four bytes, so a
        // span counted in bytes or in chars would point elsewhere in the textarea.
        let pass = format!("// 🌊 waves\n{FIXTURE}");
        let out = req("check", &pass);
        let f = out["findings"].as_array().unwrap();
        let sn201 = f.iter().find(|f| f["code"] == "SN201").expect("SN201");
        let (start, end) = (
            sn201["start"].as_u64().unwrap() as usize,
            sn201["end"].as_u64().unwrap() as usize,
        );
        let units: Vec<u16> = pass.encode_utf16().collect();
        let spanned = String::from_utf16(&units[start..end]).unwrap();
        assert_eq!(spanned, "calcNormal", "{sn201}");
        assert_eq!(sn201["line"], 16);
        assert_eq!(sn201["in_common"], false);
        assert_eq!(sn201["fix"], "safe");
        let explain = sn201["explain"].as_str().unwrap();
        assert!(explain.starts_with("# SN201 ("), "{explain}");
        // The documented `check --format json` document rides along unchanged.
        assert_eq!(
            out["report"]["files"][0]["diagnostics"]
                .as_array()
                .unwrap()
                .len(),
            f.len()
        );
        assert!(out["error"].is_null());
    }

    #[test]
    fn a_finding_in_the_common_tab_says_so() {
        let (common, pass) = FIXTURE.split_at(FIXTURE.find("void mainImage").unwrap());
        let out = call(&json!({ "op": "check", "pass": pass, "common": common }).to_string());
        let f = out["findings"].as_array().unwrap();
        assert!(!f.is_empty(), "{out}");
        let sn201 = f.iter().find(|f| f["code"] == "SN201").expect("SN201");
        // The normal function is the Common tab's: its span counts in the Common text.
        assert_eq!(sn201["in_common"], true, "{out}");
        let (start, end) = (
            sn201["start"].as_u64().unwrap(),
            sn201["end"].as_u64().unwrap(),
        );
        assert_eq!(&common[start as usize..end as usize], "calcNormal");
    }

    #[test]
    fn a_parse_error_comes_back_at_its_line() {
        let out = req(
            "check",
            "float f() { return 1.0; }\nfloat g() { return 1.0 +; }\n",
        );
        assert_eq!(out["error"]["line"], 2, "{out}");
        assert!(out["findings"].as_array().unwrap().is_empty());
        let fixed = req("fix", "float g() { return 1.0 +; }\n");
        assert!(fixed["error"].as_str().unwrap().contains("1:"), "{fixed}");
    }

    #[test]
    fn fix_writes_the_loop_form_with_its_diff_and_emit_compiles_it() {
        let out = req("fix", FIXTURE);
        assert_eq!(out["changed"], true, "{out}");
        let text = out["text"].as_str().unwrap();
        assert!(text.contains("for( int i=ZERO; i<4; i++ )"), "{text}");
        let diff = out["diff"].as_str().unwrap();
        assert!(
            diff.contains("-    vec2 e = vec2(1.0, -1.0)*0.5773;"),
            "{diff}"
        );
        assert!(req("check", text)["findings"]
            .as_array()
            .unwrap()
            .iter()
            .all(|f| f["code"] != "SN201"));
        let wgsl = req("emit", text);
        assert!(
            wgsl["wgsl"].as_str().unwrap().contains("fn mainImage"),
            "{wgsl}"
        );
    }

    #[test]
    fn emit_reports_a_pass_without_an_entry_point() {
        let out = req("emit", "float f(float x) { return x; }\n");
        let e = out["errors"].as_array().unwrap();
        assert!(
            e[0]["message"].as_str().unwrap().contains("mainImage"),
            "{out}"
        );
    }

    #[test]
    fn webgl2_wraps_the_pass_unchanged_with_its_inputs() {
        let pass =
            "void mainImage(out vec4 o, in vec2 u) { o = texture(iChannel1, vec3(u, 1.0)); }";
        let out = req("webgl2", pass);
        let frag = out["fragment"].as_str().unwrap();
        assert!(frag.starts_with("#version 300 es\n"));
        assert!(frag.contains(&format!("#line 1 1\n{pass}\n")), "{frag}");
        // A `vec3` coordinate reads a cube map, as the harness infers it.
        assert!(frag.contains("uniform samplerCube iChannel1;"), "{frag}");
        let names: Vec<&str> = out["uniforms"]
            .as_array()
            .unwrap()
            .iter()
            .map(|u| u["name"].as_str().unwrap())
            .collect();
        assert!(
            names.contains(&"iTime") && names.contains(&"iMouse"),
            "{names:?}"
        );
        assert_eq!(out["pass_source"], 1);
    }

    #[test]
    fn a_bad_request_is_an_error_not_a_panic() {
        assert!(call("not json")["error"]
            .as_str()
            .unwrap()
            .starts_with("bad request"));
        assert!(req("measure", "")["error"]
            .as_str()
            .unwrap()
            .contains("no operation"));
    }
}
