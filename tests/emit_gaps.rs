//! Every repro of naga's GLSL gaps (`fixtures/gaps/`, one construct a file) fails in
//! naga as written and compiles after the harness passes, to SPIR-V `spirv-val` accepts and to
//! WGSL naga reads back.

mod support;

use std::path::Path;

use sdf_normals::harness::Mode;
use sdf_normals::{emit, naga_front};
use support::*;

/// The pass each repro needs.
const EXPECTED: &[(&str, &str)] = &[
    ("arr_unsized", "unsized_array_sizes"),
    ("const_intbits", "const_builtin_init"),
    ("constin", "const_params"),
    ("constmix", "const_builtin_init"),
    ("deadcall", "unreachable_calls"),
    ("decl_list_array", "split_array_declarators"),
    ("inconst", "const_params"),
    ("mat2_from_vec4", "mat2_from_vec4"),
    ("matrixcompmult", "matrix_comp_mult"),
    ("missing_return", "implicit_return"),
    ("modf", "modf_helper"),
    ("proto_chain", "function_order"),
    ("proto_main", "function_order"),
    ("sampler2d_param", "sampler_params"),
    ("struct_name_shadow", "struct_shadow"),
    ("switch_empty_default", "switch_empty_tail"),
    ("switch_return_break", "switch_case_terminators"),
    ("uint_negate", "uint_negate"),
    ("unsized_array_global", "unsized_array_sizes"),
    ("vec_from_bool", "bool_vector_ctor"),
    ("outer_product", "outer_product"),
    ("component_out_args", "component_out_args"),
    ("int_vector_mod", "int_vector_mod"),
    ("keyword_idents", "keyword_idents"),
    ("local_const_array_size", "local_const_array_size"),
    ("loose_uniforms", "loose_uniforms"),
    ("matrix_column_store", "matrix_column_store"),
    ("nested_macro_mat2", "mat2_from_vec4"),
    ("param_precision", "param_precision"),
    ("prototype_overloads", "function_order"),
    ("prototype_param_names", "prototype_param_names"),
    ("scalar_dot", "scalar_dot"),
    ("unsized_array_sized_init", "unsized_array_sizes"),
    ("for_condition_parens", "for_condition_parens"),
    ("nan_inf_helpers", "nan_inf_helpers"),
    ("switch_fallthrough", "switch_fallthrough"),
    ("global_init_runtime", "const_builtin_init"),
    ("const_math_domain", "const_math_domain"),
    ("struct_matrix_columns", "struct_matrix_columns"),
    ("proto_across_body_if", "function_order"),
    ("mat2_from_vec4_redefined", "mat2_from_vec4"),
    (
        "local_const_array_size_from_global",
        "local_const_array_size",
    ),
    ("bvec_truncating_ctor", "bool_vector_ctor"),
    ("struct_equality", "struct_equality"),
    ("struct_array_members", "struct_array_members"),
    ("switch_fallthrough_last_case", "switch_fallthrough"),
];

fn repros() -> Vec<std::path::PathBuf> {
    files(GAPS, ".frag")
}

fn stem(p: &Path) -> &str {
    p.file_stem().and_then(|s| s.to_str()).unwrap()
}

/// naga alone: front end, validation and both back ends.
fn bare_naga(text: &str) -> Result<(), String> {
    let module = naga::front::glsl::Frontend::default()
        .parse(
            &naga::front::glsl::Options::from(naga::ShaderStage::Fragment),
            text,
        )
        .map_err(|e| e.emit_to_string(text))?;
    let info = naga::valid::Validator::new(
        naga::valid::ValidationFlags::all(),
        naga_front::capabilities(),
    )
    .validate(&module)
    .map_err(|e| e.emit_to_string(text))?;
    naga::back::wgsl::write_string(&module, &info, naga::back::wgsl::WriterFlags::empty())
        .map_err(|e| e.to_string())?;
    // Some gaps only show in the SPIR-V writer, as a panic.
    naga_front::guard::catch(|| {
        naga::back::spv::write_vec(&module, &info, &emit::spirv_options(), None)
            .map_err(|e| e.to_string())
    })
    .map_err(|panic| format!("SPIR-V writer panicked: {panic}"))??;
    Ok(())
}

#[test]
fn every_repro_fails_in_bare_naga() {
    for p in repros() {
        let text = std::fs::read_to_string(&p).unwrap();
        assert!(
            bare_naga(&text).is_err(),
            "{} compiles in naga as written: not a gap (any more?)",
            p.display()
        );
    }
}

#[test]
fn every_repro_compiles_and_validates_after_the_passes() {
    for p in repros() {
        let (h, c) = compile(&p);
        assert_eq!(
            h.mode,
            Mode::Vulkan,
            "{}: a plain Vulkan shader, not wrapped",
            p.display()
        );
        check_outputs(&c, &p.display().to_string());
    }
}

#[test]
fn each_repro_is_closed_by_its_pass() {
    let all = repros();
    for (name, pass) in EXPECTED {
        let p = all
            .iter()
            .find(|p| stem(p) == *name)
            .unwrap_or_else(|| panic!("repro {name} is missing"));
        let (_, c) = compile(p);
        assert!(
            c.passes.contains(pass),
            "{name}: expected pass {pass}, applied {:?}",
            c.passes
        );
    }
    for p in &all {
        assert!(
            EXPECTED.iter().any(|(n, _)| *n == stem(p)),
            "{} has no expected pass listed here",
            p.display()
        );
    }
}

#[test]
fn matrix_column_store_fixture_needs_both_column_passes() {
    let all = repros();
    let p = all
        .iter()
        .find(|p| stem(p) == "matrix_column_store")
        .expect("fixture");
    let (_, c) = compile(p);
    for pass in ["matrix_column_store", "component_out_args"] {
        assert!(c.passes.contains(&pass), "{pass}: {:?}", c.passes);
    }
}

#[test]
fn naga_compatible_shaders_stay_byte_identical() {
    let text = "#version 450\nlayout(location=0) out vec4 o;\nfloat f(in vec3 p) { return p.x; }\nvoid main() { o = vec4(f(gl_FragCoord.xyz)); }\n";
    let user = sdf_normals::source::SourceFile::new("plain.frag", text);
    let h = sdf_normals::harness::build(&user, None, &Default::default()).unwrap();
    assert_eq!(h.text.text(), text);
    assert!(h.passes.is_empty());
}

#[test]
fn out_of_domain_global_becomes_glslangs_nan_at_the_start_of_main() {
    let (h, c) = compile(Path::new(&format!("{GAPS}/const_math_domain.frag")));
    let text = h.text.text();
    // glslang folds `acos(-2.0)` to a NaN: the global gets exactly that bit pattern, computed
    // before any read, and no call to `acos` is left for a GPU to evaluate its own way.
    let main = text.find("void main()").expect("main");
    let store = text
        .find("FAR = sdfn_float_bits(0x7FC00000u);")
        .unwrap_or_else(|| panic!("{text}"));
    assert!(store > main, "{text}");
    assert!(!text.contains("acos("), "{text}");
    assert!(c.passes.contains(&"const_builtin_init"), "{:?}", c.passes);
    let wgsl = emit::to_wgsl(&c).unwrap();
    assert!(wgsl.contains("bitcast<f32>"), "{wgsl}");
}

#[test]
fn struct_matrix_members_are_columns_and_every_use_follows() {
    let (h, _) = compile(Path::new(&format!("{GAPS}/struct_matrix_columns.frag")));
    let text = h.text.text();
    for want in [
        "vec2 spin_c0, spin_c1;",
        "Frame f = sdfn_make_Frame(mat2(c, -s, s, c), vec2(0.5));",
        "f.spin_c1.x *= 0.5;",
        "return sdfn_get_Frame_spin(f) * p + f.shift;",
        "f.spin_c0.y",
    ] {
        assert!(text.contains(want), "{want}\n{text}");
    }
    assert!(!text.contains("f.spin["), "{text}");
}

#[test]
fn a_two_row_matrix_in_a_uniform_block_is_still_reported_at_the_users_line() {
    let text = "#version 450\nlayout(location=0) out vec4 o;\nstruct S { mat2 m; };\nlayout(set=0, binding=0) uniform U { S s; };\nvoid main() { o = vec4(s.m[0], 0.0, 1.0); }\n";
    let user = sdf_normals::source::SourceFile::new("ubo.frag", text);
    let mut h = sdf_normals::harness::build(&user, None, &Default::default()).unwrap();
    assert!(
        !h.passes.contains(&"struct_matrix_columns"),
        "{:?}",
        h.passes
    );
    let e = emit::compile(&mut h).expect_err("a std140 mat2 naga cannot lay out");
    let d = &e.diagnostics[0];
    assert!(d.message.contains("std140"), "{}", d.message);
    assert_eq!(user.line_col(d.span.range.start).0, 3);
}

#[test]
fn an_out_of_domain_call_left_over_points_at_the_call() {
    // `-K` is not a literal, so the pass leaves it; the error still names the line of the call.
    let text = "const float K = 2.0;\nvoid mainImage(out vec4 c, in vec2 u) {\n    float k = acos(-K);\n    c = vec4(k);\n}\n";
    let user = sdf_normals::source::SourceFile::new("k.glsl", text);
    let mut h = sdf_normals::harness::build(&user, None, &Default::default()).unwrap();
    let e = emit::compile(&mut h).expect_err("naga refuses acos(-2.0)");
    let d = &e.diagnostics[0];
    assert!(d.message.contains("acos"), "{}", d.message);
    assert_eq!(user.line_col(d.span.range.start), (3, 15));
    assert!(d.note.is_none(), "{:?}", d.note);
}
