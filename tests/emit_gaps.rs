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
