//! Errors in the user's terms: naga's spans mapped to the user's file (or the Common file),
//! rendered like `check` renders; naga panics reported as internal errors, never a crash.

mod support;

use std::path::Path;

use sdf_normals::diagnostic::SourceSet;
use sdf_normals::emit::{self, EmitError};
use sdf_normals::harness::{self, HarnessOptions};
use sdf_normals::printer::human;
use sdf_normals::source::{Origin, SourceFile};
use support::*;

fn errors_dir() -> String {
    format!("{FIXTURES}/errors")
}

fn compile_err(user: &SourceFile, common: Option<&SourceFile>) -> EmitError {
    let mut h = harness::build(user, common, &HarnessOptions::default()).unwrap();
    emit::compile(&mut h).expect_err("should not compile")
}

fn render(e: &EmitError, user: &SourceFile, common: Option<&SourceFile>) -> String {
    let files = SourceSet::new(user, common);
    e.diagnostics
        .iter()
        .map(|d| human::render(d, &files))
        .collect()
}

#[test]
fn type_error_points_at_the_users_line_and_column() {
    let user = load(&Path::new(&errors_dir()).join("type_error.glsl"));
    let e = compile_err(&user, None);
    let d = &e.diagnostics[0];
    assert_eq!(d.code, "naga");
    assert_eq!(d.span.origin, Origin::User);
    assert_eq!(user.line_col(d.span.range.start), (6, 15));
    let out = render(&e, &user, None);
    assert!(out.contains("type_error.glsl:6:15"), "{out}");
    assert!(out.contains("float d = p * 2.0;"), "{out}");
    assert!(!e.is_internal());
}

#[test]
fn error_in_the_common_tab_points_into_the_common_file() {
    let dir = errors_dir();
    let user = load(&Path::new(&dir).join("common_error.glsl"));
    let common = load(&Path::new(&dir).join("common_error.common.glsl"));
    let e = compile_err(&user, Some(&common));
    let d = &e.diagnostics[0];
    assert_eq!(d.span.origin, Origin::Common);
    assert_eq!(common.line_col(d.span.range.start), (4, 20));
    let out = render(&e, &user, Some(&common));
    assert!(out.contains("common_error.common.glsl:4:20"), "{out}");
    assert!(out.contains("undeclaredThing"), "{out}");
}

#[test]
fn errors_after_a_pass_still_map_to_the_user_file() {
    // `const in` needs a pass; the undeclared name then fails in naga on line 3.
    let user = SourceFile::new(
        "after_pass.glsl",
        "float f(const in vec3 p) { return p.x; }\nvoid mainImage(out vec4 c, in vec2 g) {\n    c = vec4(f(vec3(g, 1.0)) * missing);\n}\n",
    );
    let mut h = harness::build(&user, None, &HarnessOptions::default()).unwrap();
    assert_eq!(h.passes, vec!["const_params"]);
    let e = emit::compile(&mut h).unwrap_err();
    let d = &e.diagnostics[0];
    assert_eq!(user.line_col(d.span.range.start), (3, 32));
    assert_eq!(&user.text()[d.span.range.clone()], "missing");
}

#[test]
fn a_naga_panic_is_an_internal_error_naming_the_file() {
    let path = Path::new(&errors_dir()).join("naga_panic.glsl");
    let user = load(&path);
    let e = compile_err(&user, None);
    assert!(e.is_internal(), "{e}");
    let d = &e.diagnostics[0];
    assert_eq!(d.code, "internal");
    assert!(d.message.contains("naga_panic.glsl"), "{}", d.message);
    assert!(d.message.contains("panicked"), "{}", d.message);
    // The run goes on: the next file compiles in the same process.
    let (_, c) = compile(&Path::new(SCENES).join("forward_spheres.glsl"));
    assert!(emit::to_spirv(&c).is_ok());
}

#[test]
fn a_component_pointer_left_over_is_named_at_the_users_line() {
    let user = load(&Path::new(&errors_dir()).join("component_in_macro.glsl"));
    let mut h = harness::build(&user, None, &HarnessOptions::default()).unwrap();
    let c = emit::compile(&mut h).expect("naga validates it; only its back ends fail");
    // SPIR-V: naga's writer panics; the internal error names the construct and the place.
    let e = emit::to_spirv(&c).unwrap_err();
    assert!(e.is_internal(), "{e}");
    let d = &e.diagnostics[0];
    assert!(d.message.contains("panicked"), "{}", d.message);
    assert!(d.message.contains("gap passes applied"), "{}", d.message);
    assert!(
        d.message.contains("passed to an out/inout parameter"),
        "{}",
        d.message
    );
    assert_eq!(d.span.origin, Origin::User);
    assert_eq!(user.line_col(d.span.range.start).0, 4, "{d:?}");
    // WGSL: refused with the same construct, instead of `&v.y` that WebGPU rejects.
    let e = emit::to_wgsl(&c).unwrap_err();
    assert!(!e.is_internal());
    let d = &e.diagnostics[0];
    assert!(
        d.message.contains("passed to an out/inout parameter"),
        "{}",
        d.message
    );
    assert_eq!(user.line_col(d.span.range.start).0, 4, "{d:?}");
}

#[test]
fn a_front_end_panic_lists_the_passes_applied() {
    let user = load(&Path::new(&errors_dir()).join("naga_panic.glsl"));
    let e = compile_err(&user, None);
    assert!(
        e.diagnostics[0].message.contains("(gap passes applied: "),
        "{}",
        e.diagnostics[0].message
    );
}

#[test]
fn a_file_without_an_entry_point_is_a_harness_error() {
    let user = load(&Path::new(&errors_dir()).join("no_entry.glsl"));
    let err = harness::build(&user, None, &HarnessOptions::default()).unwrap_err();
    assert!(matches!(err, harness::HarnessError::NoEntryPoint { .. }));
    assert!(err.to_string().contains("no_entry.glsl"));
}

#[test]
fn generated_code_errors_point_at_main_image_with_a_note() {
    // mainImage with the wrong signature: the error is in the harness's call to it.
    let user = SourceFile::new(
        "bad_signature.glsl",
        "// one comment line\nvoid mainImage(out vec3 c, in vec2 f) { c = vec3(f, 0.0); }\n",
    );
    let e = compile_err(&user, None);
    let d = &e.diagnostics[0];
    assert_eq!(&user.text()[d.span.range.clone()], "mainImage");
    assert!(
        d.note.as_deref().unwrap_or("").contains("--harness"),
        "{d:?}"
    );
}

/// A gap pass that finds its construct and cannot repair it says so with naga's error: here
/// `function_order` would have to move a definition out of an `#ifdef` branch.
#[test]
fn a_pass_that_declines_says_why_at_the_users_line() {
    let user = load(&Path::new(&errors_dir()).join("order_across_else.glsl"));
    let e = compile_err(&user, None);
    let d = &e.diagnostics[0];
    assert!(
        d.message.contains("has not been processed yet"),
        "{}",
        d.message
    );
    let note = d.note.as_deref().unwrap_or("");
    assert!(
        note.contains("gap pass `function_order`: `glow` calls a function defined after it, and is not moved below `ridge`: it would cross this `#endif`"),
        "{note}"
    );
    let (span, label) = d
        .secondary
        .iter()
        .find(|(_, l)| l.contains("function_order"))
        .unwrap_or_else(|| panic!("{:?}", d.secondary));
    assert_eq!(span.origin, Origin::User);
    assert_eq!(user.line_col(span.range.start).0, 9, "{label}");
    let out = render(&e, &user, None);
    assert!(out.contains("`function_order` stops here"), "{out}");
}
