//! A Shadertoy Common tab: its structs, functions and macros are visible to the pass, and
//! every position reported stays in the pass's own file.

use sdf_normals::analysis::Estimator;
use sdf_normals::check::{check_file, CheckOptions};
use sdf_normals::diagnostic::SourceSet;
use sdf_normals::source::SourceFile;

fn load(p: &str) -> SourceFile {
    SourceFile::load(std::path::Path::new(p)).unwrap()
}

#[test]
fn struct_map_and_macros_from_common() {
    let pass = load("fixtures/common/image.glsl");
    let common = load("fixtures/common/common.glsl");
    let r = check_file(&pass, Some(&common), &CheckOptions::default());
    assert!(r.error.is_none(), "{:?}", r.error);
    assert_eq!(r.normals.len(), 1);
    let n = &r.normals[0];
    assert_eq!(
        (n.function.as_str(), n.estimator, n.sdf.as_str()),
        ("calcNormal", Estimator::Tetrahedron, "map")
    );
    assert_eq!(
        n.accessor.as_deref(),
        Some("d"),
        "distance read from the struct returned by map()"
    );
    assert_eq!(
        n.epsilon.expr, "0.0005*t",
        "epsilon macro comes from the Common tab"
    );
    // Line numbers are the pass's own.
    assert_eq!(
        pass.text()
            .lines()
            .nth(n.line - 1)
            .map(|l| l.contains("calcNormal")),
        Some(true)
    );
    let set = SourceSet::new(&pass, Some(&common));
    for d in &r.diagnostics {
        assert_eq!(d.span.origin, sdf_normals::source::Origin::User);
        let p = set.position(&d.span);
        assert!(p.line <= pass.line_count());
    }
}

#[test]
fn without_the_common_tab_the_struct_is_assumed_and_still_parses() {
    let pass = load("fixtures/common/image.glsl");
    let r = check_file(&pass, None, &CheckOptions::default());
    // The struct type is unknown but the parse recovers; the SDF itself lives in Common, so
    // no normal function can be confirmed without it.
    assert!(
        r.error
            .as_ref()
            .is_some_and(|e| e.message.starts_with("no normal function")),
        "{:?}",
        r.error
    );
}
