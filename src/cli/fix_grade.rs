//! `fix --estimator --verify`: the change is rendered against the original and graded, not
//! judged for equivalence (another estimator is meant to change the picture a little).

use sdf_normals::fix::FixOutcome;
use sdf_normals::gpu::Worker;
use sdf_normals::source::SourceFile;
use sdf_normals::verify::VerifyOptions;

/// Renders `outcome` against `file` (as `verify` does, default settings) and returns the
/// grade's terminal lines and JSON. `Err` holds the file back: verify could not run, or the
/// new estimator gives NaN or Inf normals where the old one did not (a step below the
/// precision of the scene), which no trade of accuracy for speed asks for.
pub fn graded(
    file: &SourceFile,
    common: Option<&SourceFile>,
    outcome: &FixOutcome,
    worker: &Worker,
) -> Result<(String, serde_json::Value), String> {
    let report = verify_rewrite(file, common, outcome, "rewritten", worker)?;
    let broken: Vec<String> = report
        .normals
        .iter()
        .filter_map(|p| {
            let s = p.stats.as_ref()?;
            (s.new_nonfinite > 0).then(|| {
                format!(
                    "the new normals of `{}` are NaN or Inf at {} of {} points where the old ones are not",
                    p.function, s.new_nonfinite, s.points
                )
            })
        })
        .collect();
    if !broken.is_empty() {
        return Err(broken.join("; "));
    }
    let json = serde_json::to_value(&report.grade).expect("the grade serializes");
    Ok((report.grade.human(true), json))
}

/// Renders the file as it was and as `outcome` rewrote it (labelled `(label)`), comparing the
/// functions the edits touched: what `fix --verify` and `fix --estimator --verify` judge.
pub fn verify_rewrite(
    file: &SourceFile,
    common: Option<&SourceFile>,
    outcome: &FixOutcome,
    label: &str,
    worker: &Worker,
) -> Result<sdf_normals::verify::VerifyReport, String> {
    sdf_normals::verify::verify_outcome(
        file,
        common,
        outcome,
        label,
        &VerifyOptions::default(),
        worker,
    )
    .map_err(|e| format!("verify could not run: {e}"))
}
