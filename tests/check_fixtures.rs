//! Every `fixtures/check` shader: its classification asserted explicitly, and the human and
//! JSON output snapshotted.

use sdf_normals::analysis::Estimator::{self, *};
use sdf_normals::check::{check_file, CheckOptions, FileReport};
use sdf_normals::diagnostic::SourceSet;
use sdf_normals::printer;
use sdf_normals::source::SourceFile;

/// (fixture, [(function, estimator, samples, epsilon expr, consistent)], codes in order).
type Expected = (
    &'static str,
    &'static [(&'static str, Estimator, usize, &'static str, bool)],
    &'static [&'static str],
);

const EXPECTED: &[Expected] = &[
    (
        "adaptive_vec2.glsl",
        &[("calcNormal", Tetrahedron, 4, "0.001*t", true)],
        &["SN201"],
    ),
    (
        "central.glsl",
        &[("getNormal", Central, 6, "0.0005*t", true)],
        &["SN401"],
    ),
    (
        "central_edge.glsl",
        &[("normal", CentralEdge, 7, "0.001", true)],
        &["SN103"],
    ),
    (
        "crlf_bom.glsl",
        &[("calcNormal", Tetrahedron, 4, "0.0005", true)],
        &["SN103", "SN201"],
    ),
    (
        "extra_args.glsl",
        &[("calcNormal", Tetrahedron, 4, "0.0005*t", true)],
        &["SN201"],
    ),
    (
        "forward.glsl",
        &[("getNormal", Forward, 4, "0.001", true)],
        &["SN103"],
    ),
    (
        "if0_alternative.glsl",
        &[("calcNormal", Tetrahedron, 4, "0.0005*t", true)],
        &["SN201"],
    ),
    (
        "macros.glsl",
        &[("calcNormal", Tetrahedron, 4, "0.0005", true)],
        &["SN103", "SN201"],
    ),
    (
        "reverse_forward.glsl",
        &[("normal", ReverseForward, 4, "0.001*t", true)],
        &[],
    ),
    (
        "rounding.glsl",
        &[("getNormal", Tetrahedron, 4, "0.026", true)],
        &["SN201"],
    ),
    (
        "sn001_duplicated_vertex.glsl",
        &[("calcNormal", Tetrahedron, 4, "0.0005", false)],
        &["SN103", "SN001"],
    ),
    (
        "sn001_flipped_vertex.glsl",
        &[("calcNormal", Tetrahedron, 4, "0.0005", false)],
        &["SN103", "SN001"],
    ),
    (
        "sn001_missing_vertex.glsl",
        &[("calcNormal", Tetrahedron, 3, "0.0005", false)],
        &["SN001", "SN103"],
    ),
    (
        "sn001_wrong_weight.glsl",
        &[("calcNormal", Tetrahedron, 4, "0.0005", false)],
        &["SN103", "SN001"],
    ),
    (
        "sn002_central_asymmetric.glsl",
        &[("getNormal", Central, 6, "0.0005*t", false)],
        &["SN002"],
    ),
    (
        "sn002_mismatched_offsets.glsl",
        &[("getNormal", Central, 6, "0.0005*t", false)],
        &["SN002"],
    ),
    (
        "sn003_mismatched_axis.glsl",
        &[("getNormal", Forward, 4, "0.001*t", false)],
        &["SN003"],
    ),
    (
        "sn005_unused_centre.glsl",
        &[("getNormal", Forward, 4, "0.001*t", false)],
        &["SN005"],
    ),
    (
        "sn004_inward.glsl",
        &[("getNormal", Central, 6, "0.0005*t", false)],
        &["SN004"],
    ),
    (
        "inward_callers.glsl",
        &[
            ("innerNormal", Central, 6, "0.001", false),
            ("spareNormal", Central, 6, "0.001", false),
            ("backNormal", ReverseForward, 4, "0.001", false),
            ("rayNormal", Forward, 4, "0.001", false),
        ],
        &["SN103", "SN004", "SN103", "SN004", "SN103"],
    ),
    (
        "sn101_far_scene.glsl",
        &[("calcNormal", TetrahedronLoop, 4, "0.0001", true)],
        &["SN101", "SN103"],
    ),
    (
        "sn101_tiny_epsilon.glsl",
        &[("calcNormal", TetrahedronLoop, 4, "1e-7", true)],
        &["SN101", "SN103"],
    ),
    (
        "sn102_large_epsilon.glsl",
        &[("getNormal", Forward, 4, "0.2", true)],
        &["SN102", "SN103"],
    ),
    (
        "sn103_fixed_epsilon.glsl",
        &[("calcNormal", TetrahedronLoop, 4, "0.0005", true)],
        &["SN103"],
    ),
    (
        "sn202_literal_loop.glsl",
        &[("calcNormal", TetrahedronLoop, 4, "0.0005*t", true)],
        &["SN202"],
    ),
    (
        "sn203_zero_constant.glsl",
        &[("calcNormal", TetrahedronLoop, 4, "0.0005*t", true)],
        &["SN203"],
    ),
    (
        "sn301_not_normalized.glsl",
        &[("getNormal", Central, 6, "0.0005*t", true)],
        &["SN301", "SN401"],
    ),
    (
        "sn302_normalized_twice.glsl",
        &[("calcNormal", TetrahedronLoop, 4, "0.0005*t", true)],
        &["SN302"],
    ),
    (
        "tetrahedron.glsl",
        &[("calcNormal", Tetrahedron, 4, "0.0005", true)],
        &["SN103", "SN201"],
    ),
    (
        "tetrahedron_const_k.glsl",
        &[("calcNormal", Tetrahedron, 4, "1.73*h", true)],
        &["SN201"],
    ),
    (
        "tetrahedron_flipped_set.glsl",
        &[("calcNormal", Tetrahedron, 4, "0.0005*t", true)],
        &["SN201"],
    ),
    (
        "sn501_clean.glsl",
        &[("calcNormal", Tetrahedron, 4, "0.000866", true)],
        &["SN103", "SN201"],
    ),
    (
        "sn501_no_offset.glsl",
        &[("calcNormal", Tetrahedron, 4, "0.000866", true)],
        &["SN103", "SN201", "SN501"],
    ),
    (
        "sn501_small_offset.glsl",
        &[("calcNormal", Tetrahedron, 4, "0.000866", true)],
        &["SN103", "SN201", "SN501", "SN501"],
    ),
    (
        "sn502_clean.glsl",
        &[
            ("calcNormal", Central, 6, "0.001", true),
            ("gradient", Central, 6, "0.001", true),
        ],
        &["SN103", "SN301", "SN401", "SN103", "SN301", "SN401"],
    ),
    (
        "sn502_raw_normal.glsl",
        &[("calcNormal", Central, 6, "0.001", true)],
        &["SN103", "SN301", "SN401", "SN502", "SN502"],
    ),
    (
        "sn503_bump_unnormalized.glsl",
        &[("calcNormal", Tetrahedron, 4, "0.000866", true)],
        &["SN103", "SN201", "SN503", "SN503"],
    ),
    (
        "sn503_clean.glsl",
        &[("calcNormal", Tetrahedron, 4, "0.000866", true)],
        &["SN103", "SN201"],
    ),
    (
        "sn504_clean.glsl",
        &[("calcNormal", Tetrahedron, 4, "0.000866", true)],
        &["SN103", "SN201"],
    ),
    (
        "sn504_triplanar_weights.glsl",
        &[("calcNormal", Tetrahedron, 4, "0.000866", true)],
        &["SN103", "SN201", "SN504", "SN504"],
    ),
    (
        "sn505_clean.glsl",
        &[("calcNormal", Tetrahedron, 4, "0.000866", true)],
        &["SN103", "SN201"],
    ),
    (
        "sn505_fresnel_view_ray.glsl",
        &[("calcNormal", Tetrahedron, 4, "0.000866", true)],
        &["SN103", "SN201", "SN505", "SN505", "SN505"],
    ),
    (
        "sn506_clean.glsl",
        &[("calcNormal", Central, 6, "0.001", true)],
        &["SN103", "SN401"],
    ),
    (
        "sn506_redundant_sampling.glsl",
        &[("calcNormal", Central, 6, "0.001", true)],
        &["SN103", "SN401", "SN506"],
    ),
    (
        "sn506_tetrahedron_edge.glsl",
        &[("calcNormal", Tetrahedron, 4, "0.00121", true)],
        &["SN103", "SN201", "SN506"],
    ),
    (
        "sn901_unused_suppression.glsl",
        &[("calcNormal", TetrahedronLoop, 4, "0.001", true)],
        &["SN901", "SN901"],
    ),
    (
        "tetrahedron_loop.glsl",
        &[("calcNormal", TetrahedronLoop, 4, "0.001*t", true)],
        &[],
    ),
    (
        "tetrahedron_loop_inline.glsl",
        &[("calcNormal", TetrahedronLoop, 4, "0.0005*t", true)],
        &[],
    ),
    (
        "unknown_estimator.glsl",
        &[("oddNormal", Unknown, 4, "0.00141", false)],
        &["SN103"],
    ),
    (
        "two_normals.glsl",
        &[
            ("coarseNormal", Forward, 4, "0.01", true),
            ("calcNormal", Tetrahedron, 4, "0.0005*t", true),
        ],
        &["SN201"],
    ),
    // The shapes that drew false findings over the whole population (issue 26): the centre
    // passed in, functions that sample around a point and are no normals, bumps, uses of the
    // normal that look like SN501/SN504 findings; and the forms normals are written in that
    // were missed.
    (
        "centre_passed_in.glsl",
        &[
            ("rimNormal", ReverseForward, 3, "0.002", true),
            ("facetNormal", Forward, 3, "0.002", true),
        ],
        &["SN103", "SN103"],
    ),
    (
        "not_normals.glsl",
        &[("calcNormal", Central, 6, "0.0007", true)],
        &["SN103", "SN401"],
    ),
    (
        "bumps_not_normals.glsl",
        &[("surfaceNormal", Tetrahedron, 4, "0.000866", true)],
        &["SN103", "SN201"],
    ),
    (
        "usage_not_bugs.glsl",
        &[("calcNormal", Tetrahedron, 4, "0.000866", true)],
        &["SN103", "SN201"],
    ),
    (
        "recall_forms.glsl",
        &[
            ("breakNormal", TetrahedronLoop, 4, "0.0005", true),
            ("structNormal", Central, 6, "0.001", true),
            ("startNormal", TetrahedronLoop, 4, "0.0005", true),
            ("indexNormal", TetrahedronLoop, 4, "0.0005", true),
            ("wrapNormal", Tetrahedron, 4, "0.000866", true),
            ("stepNormal", Forward, 4, "(stepFor(d))", true),
            ("mirrorNormal", ReverseForward, 3, "0.004", false),
            ("grainNormal", Central, 6, "0.001", true),
        ],
        &[
            "SN103", "SN202", "SN103", "SN401", "SN103", "SN103", "SN202", "SN103", "SN201",
            "SN005", "SN103", "SN103", "SN401",
        ],
    ),
    (
        "recall_wrapped.glsl",
        &[
            ("flipNormal", Central, 6, "0.001", true),
            ("guardNormal", Forward, 4, "0.002", true),
            ("fallbackNormal", Forward, 4, "0.002", true),
            ("helperNormal", Central, 6, "0.0015", true),
            ("clampNormal", Central, 6, "0.001", true),
            ("pickNormal", Central, 6, "0.001", true),
            ("axisNormal", Central, 6, "0.001", true),
            ("lengthNormal", Central, 6, "0.001", true),
            ("facingNormal", Tetrahedron, 4, "0.00346", false),
            ("pairNormal", Central, 6, "0.001", true),
        ],
        &[
            "SN103", "SN401", "SN103", "SN103", "SN103", "SN401", "SN103", "SN401", "SN103",
            "SN401", "SN103", "SN401", "SN103", "SN401", "SN103", "SN103", "SN401",
        ],
    ),
    // The shapes that drew false errors at scale (issue 14), and normals that were missed.
    (
        "two_epsilons_edge.glsl",
        &[("shadeNormal", CentralEdge, 9, "0.0025", true)],
        &[],
    ),
    (
        "heightfield_central.glsl",
        &[("terrainNormal", Heightfield, 4, "0.002", true)],
        &[],
    ),
    (
        "heightfield_cross.glsl",
        &[("hillNormal", Heightfield, 4, "0.005", true)],
        &[],
    ),
    (
        "heightfield_ocean.glsl",
        &[("seaNormal", Heightfield, 3, "0.001", true)],
        &[],
    ),
    (
        // The position as two floats (`h(p.x - e, p.z)`): found by what the two arguments
        // are, not by a vec2 argument.
        "heightfield_two_floats.glsl",
        &[("terrainNormal", Heightfield, 4, "0.02", true)],
        &[],
    ),
    (
        "heightfield_vec2.glsl",
        &[("groundNormal", Heightfield, 4, "0.01", true)],
        &[],
    ),
    (
        "heightfield_zup.glsl",
        &[
            ("terrainNormal", Heightfield, 4, "0.01", true),
            ("slopeNormal", Heightfield, 3, "0.02", true),
        ],
        &[],
    ),
    // Heightfield signs (issue 26): x and z differenced opposite ways, both reversed for the
    // surface the march reads, and the forms that stay silent.
    (
        // One sample on both axes of the plane: a heightfield still, and SN003 names the
        // sample in the two coordinates it is called with.
        "sn003_heightfield_stray.glsl",
        &[("mesaNormal", Heightfield, 4, "0.015", false)],
        &["SN003"],
    ),
    (
        // The position a local the function computes from the struct it is given.
        "recall_local_position.glsl",
        &[("shadeNormal", Central, 6, "0.001", true)],
        &["SN401"],
    ),
    (
        "sn006_heightfield_mixed.glsl",
        &[
            ("duneNormal", Heightfield, 4, "0.01", false),
            ("ridgeNormal", Heightfield, 3, "0.005", false),
        ],
        &["SN006", "SN006", "SN103"],
    ),
    (
        "sn006_heightfield_reversed.glsl",
        &[
            ("hillNormal", Heightfield, 4, "0.002", true),
            ("pitNormal", Heightfield, 4, "0.004", true),
        ],
        &["SN006", "SN103", "SN006", "SN103"],
    ),
    (
        "sn006_clean.glsl",
        &[
            ("meadowNormal", Heightfield, 4, "0.003", true),
            ("craterNormal", Heightfield, 4, "0.003", true),
            ("duneNormal", Heightfield, 4, "0.01", true),
            ("screeNormal", Heightfield, 4, "0.003", true),
            ("cliffNormal", Heightfield, 4, "0.003", false),
        ],
        &["SN103", "SN103", "SN103", "SN103"],
    ),
    (
        "other_frame.glsl",
        &[
            ("flippedNormal", Central, 6, "0.001", false),
            ("turnedNormal", Central, 6, "0.01", false),
            ("swappedNormal", Forward, 4, "0.002", false),
        ],
        &["SN002", "SN002", "SN003"],
    ),
    (
        "helpers_not_normals.glsl",
        &[("calcNormal", Tetrahedron, 4, "0.000866", true)],
        &["SN201"],
    ),
    (
        "sdf_vec3_not_normal.glsl",
        &[("calcNormal", Central, 6, "0.001", true)],
        &["SN401"],
    ),
    (
        "uniform_step.glsl",
        &[
            ("pixelNormal", Central, 6, "0.5/iResolution.y", true),
            (
                "softNormal",
                Central,
                6,
                "1/(mix(400., iResolution.y, .5))",
                true,
            ),
        ],
        &["SN401", "SN401"],
    ),
    (
        "sn005_skip_centre.glsl",
        &[("nf", Forward, 3, "0.005", false)],
        &["SN005", "SN103"],
    ),
    (
        "tetrahedron_edge.glsl",
        &[("calcNormal", Tetrahedron, 9, "0.000866", true)],
        &[],
    ),
    (
        "loop_early_return.glsl",
        &[("calcNormal", TetrahedronLoop, 4, "0.0005", true)],
        &[],
    ),
    (
        "vector_epsilon_param.glsl",
        &[("norm", Central, 6, "0.001", true)],
        &["SN401"],
    ),
    (
        "sn902_undefined_zero.glsl",
        &[("coarseNormal", Forward, 4, "0.01", true)],
        &["SN902"],
    ),
    (
        "vector_epsilon_differs.glsl",
        &[("norm", Central, 6, "0.001", true)],
        &["SN401"],
    ),
    (
        "sn001_same_offset.glsl",
        &[("calcNormal", Tetrahedron, 4, "0.000866", false)],
        &["SN001"],
    ),
    (
        "inward_sign_insensitive.glsl",
        &[
            ("colourNormal", Central, 6, "0.001", false),
            ("squaredNormal", Central, 6, "0.001", false),
            ("litNormal", Central, 6, "0.001", false),
        ],
        &["SN004"],
    ),
    (
        "central_guard.glsl",
        &[("guardedNormal", Central, 7, "0.0005", true)],
        &["SN401"],
    ),
    (
        "forward_matrix.glsl",
        &[("nrm", ReverseForward, 4, "0.01", true)],
        &[],
    ),
    (
        "written_step.glsl",
        &[("calcNormal", Tetrahedron, 4, "0.0693", true)],
        &["SN102", "SN103", "SN201"],
    ),
];

fn report(name: &str) -> (SourceFile, FileReport) {
    let path = format!("fixtures/check/{name}");
    let file = SourceFile::load(std::path::Path::new(&path)).expect("fixture loads");
    let r = check_file(&file, None, &CheckOptions::default());
    (file, r)
}

#[test]
fn every_fixture_is_listed() {
    let mut on_disk: Vec<String> = std::fs::read_dir("fixtures/check")
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .filter(|n| n.ends_with(".glsl") && !n.ends_with(".common.glsl"))
        .collect();
    on_disk.sort();
    let mut listed: Vec<String> = EXPECTED.iter().map(|e| e.0.to_string()).collect();
    listed.sort();
    assert_eq!(on_disk, listed);
}

#[test]
fn classification_of_every_fixture() {
    for (name, normals, codes) in EXPECTED {
        let (_, r) = report(name);
        assert!(r.error.is_none(), "{name}: {:?}", r.error);
        let got: Vec<(&str, Estimator, usize, &str, bool)> = r
            .normals
            .iter()
            .map(|n| {
                (
                    n.function.as_str(),
                    n.estimator,
                    n.samples,
                    n.epsilon.expr.as_str(),
                    n.consistent,
                )
            })
            .collect();
        assert_eq!(&got, normals, "{name}: normal functions");
        let got_codes: Vec<&str> = r.diagnostics.iter().map(|d| d.code).collect();
        assert_eq!(&got_codes, codes, "{name}: diagnostics");
    }
}

#[test]
fn each_rule_has_a_triggering_fixture() {
    for rule in sdf_normals::rules::ALL {
        let triggered = EXPECTED
            .iter()
            .any(|(_, _, codes)| codes.contains(&rule.code()));
        assert!(triggered, "no fixture triggers {}", rule.code());
    }
}

#[test]
fn snapshots_of_human_and_json_output() {
    for (name, _, _) in EXPECTED {
        let (file, r) = report(name);
        let set = SourceSet::new(&file, None);
        let human: String = r
            .diagnostics
            .iter()
            .map(|d| printer::human::render(d, &set))
            .collect();
        let json = printer::json::render(std::slice::from_ref(&r), None);
        let stem = name.trim_end_matches(".glsl");
        insta::assert_snapshot!(format!("human_{stem}"), human);
        insta::assert_snapshot!(format!("json_{stem}"), json);
    }
}

#[test]
fn a_pass_whose_normal_lives_in_a_common_tab_says_so() {
    // No normal function at all: the undefined callee is named, at its call.
    let src =
        "void mainImage(out vec4 o, in vec2 u) { o = vec4(calcNormal(vec3(u, 1.0)), 1.0); }\n";
    let file = SourceFile::new("pass.glsl", src);
    let opts = CheckOptions {
        allow_no_normals: true,
        ..CheckOptions::default()
    };
    let r = check_file(&file, None, &opts);
    assert!(r.normals.is_empty() && r.error.is_none());
    let codes: Vec<&str> = r.diagnostics.iter().map(|d| d.code).collect();
    assert_eq!(codes, ["SN902"]);
    assert_eq!(
        r.diagnostics[0].message,
        "`calcNormal` is not defined here; is it in a Common tab?"
    );
    assert_eq!(
        &src[r.diagnostics[0].span.range.clone()],
        "calcNormal(vec3(u, 1.0))"
    );
    // With the Common tab the same pass has no such finding.
    let common = SourceFile::new(
        "common.glsl",
        "float map(vec3 p) { return length(p) - 1.0; }\n\
         vec3 calcNormal(vec3 p) { vec2 e = vec2(0.001, 0.0);\n\
         return normalize(vec3(map(p + e.xyy) - map(p - e.xyy), map(p + e.yxy) - map(p - e.yxy), map(p + e.yyx) - map(p - e.yyx))); }\n",
    );
    let r = check_file(&file, Some(&common), &opts);
    assert!(
        !r.diagnostics.iter().any(|d| d.code == "SN902"),
        "{:?}",
        r.diagnostics
    );
}

#[test]
fn a_normal_function_in_the_common_tab_is_checked_with_the_pass() {
    let load = |p: &str| SourceFile::load(std::path::Path::new(p)).expect("fixture loads");
    let pass = load("fixtures/check/common/inward.glsl");
    let common = load("fixtures/check/common/inward.common.glsl");
    let r = check_file(&pass, Some(&common), &CheckOptions::default());
    assert!(r.error.is_none(), "{:?}", r.error);
    assert_eq!(r.normals.len(), 1);
    let n = &r.normals[0];
    assert_eq!((n.function.as_str(), n.estimator), ("calcNormal", Central));
    assert!(n.common);
    assert_eq!(n.line, 5, "the line is the Common file's");
    let d: Vec<_> = r.diagnostics.iter().filter(|d| d.code == "SN004").collect();
    assert_eq!(d.len(), 1, "{:?}", r.diagnostics);
    assert_eq!(d[0].span.origin, sdf_normals::source::Origin::Common);
    assert_eq!(&common.text()[d[0].span.range.clone()], "calcNormal");
    assert!(d[0].fix.is_none());
    assert!(d[0].note.as_deref().unwrap().contains("Common tab"));
    // In the JSON the entry says where it lives; the pass's own normals do not carry it.
    let json = sdf_normals::printer::json::render(std::slice::from_ref(&r), Some(&common));
    assert!(json.contains("\"common\": true"), "{json}");
    let (_, own) = report("central.glsl");
    let json = sdf_normals::printer::json::render(std::slice::from_ref(&own), None);
    assert!(!json.contains("\"common\""), "{json}");
}

#[test]
fn an_epsilon_argument_is_reported_per_call_when_the_calls_differ() {
    let (_, r) = report("vector_epsilon_differs.glsl");
    let sites: Vec<(usize, Option<f64>)> = r.normals[0]
        .call_sites
        .iter()
        .map(|c| (c.line, c.epsilon.value))
        .collect();
    assert_eq!(sites, [(10, Some(0.001)), (11, Some(0.02))]);
    // One constant for every call: no per-call list.
    let (_, r) = report("vector_epsilon_param.glsl");
    assert!(r.normals[0].call_sites.is_empty());
}

#[test]
fn loop_bounds_are_reported() {
    use sdf_normals::analysis::LoopBound;
    let cases = [
        ("tetrahedron_loop.glsl", Some(LoopBound::ZeroMacro)),
        ("tetrahedron_loop_inline.glsl", Some(LoopBound::InlineMin)),
        ("sn202_literal_loop.glsl", Some(LoopBound::Literal)),
        ("tetrahedron.glsl", None),
    ];
    for (name, bound) in cases {
        assert_eq!(report(name).1.normals[0].loop_bound, bound, "{name}");
    }
}

#[test]
fn vec2_map_reports_its_accessor_and_extra_args() {
    let (_, r) = report("adaptive_vec2.glsl");
    assert_eq!(r.normals[0].accessor.as_deref(), Some("x"));
    assert!(r.normals[0].epsilon.adaptive);
    let (_, r) = report("extra_args.glsl");
    assert_eq!(r.normals[0].sdf, "scene");
    assert_eq!(
        r.normals[0].sdf_args,
        vec!["iTime".to_string(), "1".to_string()]
    );
}

#[test]
fn rounding_idiom_is_recognised_not_flagged() {
    let (_, r) = report("rounding.glsl");
    assert!(r.normals[0].rounding);
    assert!(!r.diagnostics.iter().any(|d| d.code == "SN102"));
}

#[test]
fn positions_point_at_the_users_bytes_with_bom_and_crlf() {
    let (file, r) = report("crlf_bom.glsl");
    let d = r.diagnostics.iter().find(|d| d.code == "SN201").unwrap();
    let set = SourceSet::new(&file, None);
    let p = set.position(&d.span);
    let line = file.text().lines().nth(p.line - 1).unwrap();
    assert!(line.contains("calcNormal"), "{line}");
    assert_eq!(&file.text()[d.span.range.clone()], "calcNormal");
}

/// SN501 is reported per shadow call, outside any normal function: its suppression comment
/// still works on the call's line, and counts as used.
#[test]
fn shadow_ray_start_honours_its_suppression_comment() {
    let text = std::fs::read_to_string("fixtures/check/sn501_no_offset.glsl").unwrap();
    let codes = |src: String| -> Vec<&'static str> {
        let file = SourceFile::new("t.glsl", &src);
        let r = check_file(&file, None, &CheckOptions::default());
        r.diagnostics.iter().map(|d| d.code).collect()
    };
    assert_eq!(codes(text.clone()), ["SN103", "SN201", "SN501"]);
    let allowed = text.replace(
        "softShadow(pos, lig);",
        "softShadow(pos, lig); // sdf-normals: allow(shadow-ray-start)",
    );
    assert_ne!(allowed, text);
    assert_eq!(codes(allowed), ["SN103", "SN201"]);
}
