//! The terminal report.

use std::fmt::Write;

use super::cost::{FormCost, Noise, Ratio};
use super::estimators::{EpsilonChoice, FORMS};
use super::report::{short, EstimatorRow, ExtremeRow, Report};
use crate::analysis::Estimator;

fn opt(x: Option<f64>) -> String {
    x.map_or("-".to_string(), short)
}

/// A ratio to the lowest as a table cell: `1.46x` where it is a measurable difference, `~`
/// where the ranges overlap (the lowest itself included).
fn cost_cell(r: Option<Ratio>) -> String {
    match r {
        Some(r) if r.significant => format!("{:.2}x", r.ratio),
        Some(_) => "~".into(),
        None => "-".into(),
    }
}

/// Each form's pipeline (0), first frame (1) and frame (2) over the form lowest in it, with
/// the spread of both widened by the self-check's noise.
fn lowest_ratios(r: &Report) -> impl Fn(Estimator, usize) -> Option<Ratio> + '_ {
    let noise = Noise::of(r.cost_self_check.as_ref());
    let median = |c: &FormCost, k: usize| match k {
        0 => c.pipeline_ms,
        1 => c.first_frame_ms,
        _ => c.frame_ms,
    };
    move |e, k| {
        let c = r.costs.iter().find(|c| c.estimator == e)?;
        let lowest = r
            .costs
            .iter()
            .filter(|c| median(c, k).is_finite())
            .min_by(|a, b| median(a, k).total_cmp(&median(b, k)))?;
        let rs = c.ratios(lowest, noise);
        match k {
            0 => rs.pipeline,
            1 => rs.first_frame,
            _ => rs.frame,
        }
    }
}

/// The row of a form with the lowest p99 among fixed and adaptive epsilons without NaN.
pub fn best_of(rows: &[EstimatorRow], form: Estimator) -> Option<&EstimatorRow> {
    rows.iter()
        .filter(|r| r.estimator == form && r.nan == 0 && r.error_deg.p99.is_some())
        .min_by(|a, b| {
            a.error_deg
                .p99
                .unwrap_or(f64::INFINITY)
                .total_cmp(&b.error_deg.p99.unwrap_or(f64::INFINITY))
        })
}

/// Renders the report; `sweep` adds the full error-by-epsilon matrix.
pub fn render(r: &Report, sweep: bool) -> String {
    let mut o = String::new();
    let _ = writeln!(o, "measure {}", r.scene);
    let from = match r.points_source {
        super::options::PointsSource::Camera => "shaded by the scene's own render",
        super::options::PointsSource::Sphere => "hit by probe rays from a sphere of viewpoints",
    };
    let _ = writeln!(
        o,
        "  SDF {} at {} surface points {from} ({} left out: no reliable reference; {} near sharp features)",
        r.sdf, r.points, r.excluded_points, r.sharp_points
    );
    let t_from = match r.points_source {
        super::options::PointsSource::Camera => "the scene's own t",
        super::options::PointsSource::Sphere => "the probe rays' t",
    };
    if r.ray_distance.is_finite() {
        let _ = writeln!(
            o,
            "  device: {}; adaptive epsilons k*t use {t_from} (median {})",
            r.adapter,
            short(r.ray_distance)
        );
    } else {
        let _ = writeln!(o, "  device: {}", r.adapter);
    }
    let _ = writeln!(o, "  reference: {}", r.reference);
    let _ = writeln!(
        o,
        "  reference's own error (estimated per point): mean {} deg, max {} deg",
        opt(r.reference_error_deg.mean),
        opt(r.reference_error_deg.max)
    );
    if let Some(c) = &r.current {
        let measured = match (&c.error_deg, c.nan) {
            (Some(e), Some(n)) => format!(
                "mean {} deg, p99 {} deg, max {} deg, {n} NaN",
                opt(e.mean),
                opt(e.p99),
                opt(e.max)
            ),
            _ => "not measurable as written".to_string(),
        };
        let how = match c.measured.as_str() {
            "as_written" => " (its own code)",
            "as_form" => " (its form at its epsilon)",
            _ => "",
        };
        let _ = writeln!(
            o,
            "  current: {} (line {}), {}, epsilon {}, {} calls{how}: {}",
            c.function,
            c.line,
            c.estimator.as_str(),
            c.epsilon,
            c.samples,
            measured
        );
    }
    let _ = writeln!(o);
    let in_pass = r.cost_as_written.is_some();
    let _ = writeln!(
        o,
        "Best epsilon per estimator (angular error in degrees; cost: {}, cold compile, ratio to the lowest, `~` where the rounds' ranges overlap: no measurable difference{})",
        if in_pass {
            "your whole pass with the form in place of your normal function"
        } else {
            "one compute dispatch of the normal alone over 512x512 points"
        },
        if r.not_costed.is_empty() {
            ""
        } else {
            "; `not costed`: a form whose cost cannot change the recommendation, not measured (why: below)"
        }
    );
    let _ = writeln!(
        o,
        "{:<17} {:>5} {:>9} {:>9} {:>9} {:>9} {:>4} {:>7} {:>8} {:>8} {:>8}",
        "estimator",
        "calls",
        "epsilon",
        "mean",
        "p99",
        "max",
        "NaN",
        "SPIR-V",
        "pipeline",
        "1stframe",
        "frame"
    );
    let to_lowest = lowest_ratios(r);
    let mut lines: Vec<&EstimatorRow> = FORMS
        .iter()
        .filter_map(|&f| best_of(&r.estimators, f))
        .collect();
    if let Some(cur) = r.estimators.iter().find(|e| e.current) {
        if !lines.iter().any(|l| std::ptr::eq(*l, cur)) {
            lines.push(cur);
        }
    }
    for e in lines {
        let _ = writeln!(
            o,
            "{:<17} {:>5} {:>9} {:>9} {:>9} {:>9} {:>4} {:>7} {:>8} {:>8} {:>8}{}",
            e.estimator.as_str(),
            e.samples,
            e.epsilon.label(),
            opt(e.error_deg.mean),
            opt(e.error_deg.p99),
            opt(e.error_deg.max),
            e.nan,
            e.spirv_words.map_or("-".into(), |w| w.to_string()),
            cost_cell(to_lowest(e.estimator, 0)),
            cost_cell(to_lowest(e.estimator, 1)),
            cost_cell(to_lowest(e.estimator, 2)),
            if e.current {
                "  <- current"
            } else if r.not_costed.iter().any(|n| n.estimator == e.estimator) {
                "  not costed"
            } else {
                ""
            }
        );
    }
    if let (Some(w), Some(first)) = (&r.cost_as_written, r.costs.first()) {
        let _ = writeln!(
            o,
            "\nCost in your whole pass ({}x{}, each form in place of `{}`, cold shader cache, median of {} processes; ratios to your code as written)",
            super::cost::PASS_WIDTH,
            super::cost::PASS_HEIGHT,
            r.current.as_ref().map_or("the normal", |c| c.function.as_str()),
            first.rounds
        );
        let _ = writeln!(
            o,
            "  {:<17} {} SPIR-V words, pipeline {} ms, first frame {} ms (compile {} ms), frame {} ms",
            "as written",
            w.spirv_words,
            short(w.pipeline_ms),
            short(w.first_frame_ms),
            short(w.compile_ms),
            short(w.frame_ms)
        );
        let x = |v: Option<Ratio>| v.map_or("-".to_string(), |v| v.text());
        if let Some(s) = &r.cost_self_check {
            // Identical code: what it shows is the noise, which widens every range below.
            let n =
                |v: Option<Ratio>| v.map_or("-".to_string(), |v| format!("{:.2}x", v.deviation()));
            let _ = writeln!(
                o,
                "  {:<17} your pass again, identical code, apart by up to: pipeline {}, first frame {}, frame {} (the noise: every range below is widened by it)",
                "self-check",
                n(s.pipeline),
                n(s.first_frame),
                n(s.frame)
            );
        }
        for c in &r.costs {
            let v = c.vs_current;
            let _ = writeln!(
                o,
                "  {:<17} {} SPIR-V words, pipeline {}, first frame {}, frame {}",
                c.estimator.as_str(),
                c.spirv_words,
                x(v.and_then(|v| v.pipeline)),
                x(v.and_then(|v| v.first_frame)),
                x(v.and_then(|v| v.frame))
            );
            if c.measured_as_written {
                let _ = writeln!(
                    o,
                    "  {:<17} (your pass as written is this form at this epsilon: not rendered apart, its numbers are the self-check copy's)",
                    ""
                );
            }
        }
        render_not_costed(&mut o, r);
    } else if !r.costs.is_empty() {
        let _ = writeln!(
            o,
            "  absolute (median of {} cold runs): {}",
            r.costs[0].rounds,
            r.costs
                .iter()
                .map(|c| format!(
                    "{} pipeline {} ms, compile {} ms, frame {} ms",
                    c.estimator.as_str(),
                    short(c.pipeline_ms),
                    short(c.compile_ms),
                    short(c.frame_ms)
                ))
                .collect::<Vec<_>>()
                .join("; ")
        );
        render_not_costed(&mut o, r);
    }
    if sweep {
        let _ = writeln!(o);
        render_sweep(&mut o, r);
    }
    if !r.extremes.is_empty() {
        let _ = writeln!(o);
        render_extremes(&mut o, r);
    }
    let _ = writeln!(o);
    let rec = &r.recommendation;
    let _ = writeln!(
        o,
        "Recommendation (p99 <= {} deg): {} with epsilon {}{}",
        short(r.max_error_deg),
        rec.estimator.as_str(),
        rec.epsilon.label(),
        if rec.meets_bound {
            ""
        } else {
            " (does not meet the bound)"
        }
    );
    let _ = writeln!(o, "  {}", rec.reason);
    if let (Some(p), Some(c), Some(f)) = (rec.pipeline_ms, rec.compile_ms, rec.frame_ms) {
        let _ = writeln!(
            o,
            "  cost: {} SPIR-V words, pipeline {} ms, compile {} ms, frame {} ms",
            rec.spirv_words.unwrap_or(0),
            short(p),
            short(c),
            short(f)
        );
    }
    for line in rec.code.lines() {
        let _ = writeln!(o, "    {line}");
    }
    if !rec.caller_edits.is_empty() {
        let _ = writeln!(o, "  and pass it the ray distance at each call:");
        for e in &rec.caller_edits {
            let _ = writeln!(o, "    line {}: {} -> {}", e.line, e.before, e.after);
        }
    }
    if let Some(apply) = &rec.apply {
        let _ = writeln!(
            o,
            "  to apply it: {apply} {}; then `sdf-normals verify {} --against` grades the change",
            r.scene, r.scene
        );
    }
    for w in &r.warnings {
        let _ = writeln!(o, "warning: {w}");
    }
    o
}

/// The forms left out of the cost, one line each with why.
fn render_not_costed(o: &mut String, r: &Report) {
    for n in &r.not_costed {
        let _ = writeln!(o, "  {:<17} not costed: {}", n.estimator.as_str(), n.reason);
    }
}

fn render_sweep(o: &mut String, r: &Report) {
    let mut cols: Vec<EpsilonChoice> = Vec::new();
    for e in &r.estimators {
        if !e.current && !cols.contains(&e.epsilon.0) {
            cols.push(e.epsilon.0);
        }
    }
    let _ = writeln!(
        o,
        "p99 error (degrees) by epsilon; NaN: some estimates were not finite"
    );
    let _ = write!(o, "{:<17}", "estimator");
    for c in &cols {
        let _ = write!(o, " {:>8}", super::report::EpsilonField(*c).label());
    }
    let _ = writeln!(o);
    for f in FORMS {
        let _ = write!(o, "{:<17}", f.as_str());
        for c in &cols {
            let cell = r
                .estimators
                .iter()
                .find(|e| e.estimator == f && e.epsilon.0 == *c)
                .map_or("".to_string(), |e| {
                    if e.nan > 0 {
                        "NaN".to_string()
                    } else {
                        opt(e.error_deg.p99)
                    }
                });
            let _ = write!(o, " {cell:>8}");
        }
        let _ = writeln!(o);
    }
}

/// A summary of one extremes case for one estimator.
fn cell(rows: &[&ExtremeRow], bound: f64) -> String {
    let case = rows.first().map_or("", |r| r.case.as_str());
    let nan_rows = rows.iter().filter(|r| r.nan > 0).count();
    match case {
        "flat" => {
            if nan_rows == rows.len() {
                "NaN always".into()
            } else {
                format!("NaN {nan_rows}/{}", rows.len())
            }
        }
        // One epsilon's numbers: the one with the best p99, its NaN count and the epsilon
        // itself (the NaN count was the largest over all epsilons, beside another's p99).
        "union_inside" => match union_best(rows) {
            Some(r) => format!(
                "{}deg {}NaN @{}",
                r.error_deg.p99.map_or("-".into(), short),
                r.nan,
                short(r.epsilon)
            ),
            None => "-".into(),
        },
        _ => {
            let runs = passing_runs(rows, bound);
            if runs.is_empty() {
                return "none".into();
            }
            runs.iter()
                .map(PassingRun::label)
                .collect::<Vec<_>>()
                .join(", ")
        }
    }
}

/// The seam row a cell reports: the lowest p99 (the smaller epsilon on a tie), else the first.
fn union_best<'a>(rows: &[&'a ExtremeRow]) -> Option<&'a ExtremeRow> {
    rows.iter()
        .copied()
        .filter(|r| r.error_deg.p99.is_some())
        .min_by(|a, b| {
            a.error_deg
                .p99
                .unwrap()
                .total_cmp(&b.error_deg.p99.unwrap())
                .then(a.epsilon.total_cmp(&b.epsilon))
        })
        .or_else(|| rows.first().copied())
}

/// A run of consecutive steps of the epsilon sweep that all meet the bound without NaN.
#[derive(Debug, Clone, Copy, PartialEq)]
struct PassingRun {
    lo: f64,
    hi: f64,
    /// The run starts at the smallest epsilon measured.
    from_bottom: bool,
    /// The run ends at the largest epsilon measured.
    to_top: bool,
    /// One step passing alone between two failing neighbours at an offset within
    /// [`LUCK_SPACINGS`] f32 spacings of the coordinates: it passes because the offset happens
    /// to round well, not because the epsilon suits the scene.
    luck: bool,
}

/// Offsets up to this many f32 spacings of the largest coordinate round by up to an eighth of
/// themselves: a lone pass there is rounding luck (1e-3 at 1e4 is 2 spacings of 4.9e-4). A lone
/// pass further up is a narrow window between rounding and truncation, printed without a mark.
pub const LUCK_SPACINGS: f64 = 4.0;

impl PassingRun {
    /// `a..b`; `>= a` up to the largest epsilon measured, `<= b` from the smallest; `a` for one
    /// step alone, `a*` when that is rounding luck (see `luck`).
    fn label(&self) -> String {
        match (self.from_bottom, self.to_top) {
            (true, true) => "all".into(),
            (false, true) => format!(">= {}", short(self.lo)),
            (true, false) => format!("<= {}", short(self.hi)),
            _ if self.lo == self.hi && self.luck => format!("{}*", short(self.lo)),
            _ if self.lo == self.hi => short(self.lo),
            _ => format!("{}..{}", short(self.lo), short(self.hi)),
        }
    }
}

/// Every run of consecutive passing epsilons, smallest first. Passing steps are not always a
/// range: far from the origin an epsilon that happens to fit the coordinate spacing passes while
/// its neighbours fail, and a cell must say so rather than quote the longest run alone (which
/// hid `1e-3` beside `>= 0.0316` at 1e4, and `1e-5` below `1e-4..1e-3` on a box).
fn passing_runs(rows: &[&ExtremeRow], bound: f64) -> Vec<PassingRun> {
    let mut steps: Vec<(f64, bool)> = rows.iter().map(|r| (r.epsilon, passes(r, bound))).collect();
    steps.sort_by(|a, b| a.0.total_cmp(&b.0));
    steps.dedup_by(|a, b| a.0 == b.0);
    let spacing = rows.first().map_or(0.0, |r| {
        r.coordinate_spacing.iter().copied().fold(0.0, f64::max)
    });
    let mut runs = Vec::new();
    let mut start = None;
    for i in 0..=steps.len() {
        match (steps.get(i).is_some_and(|s| s.1), start) {
            (true, None) => start = Some(i),
            (false, Some(a)) => {
                let (from_bottom, to_top) = (a == 0, i == steps.len());
                runs.push(PassingRun {
                    lo: steps[a].0,
                    hi: steps[i - 1].0,
                    from_bottom,
                    to_top,
                    luck: a + 1 == i
                        && !from_bottom
                        && !to_top
                        && steps[a].0 <= LUCK_SPACINGS * spacing,
                });
                start = None;
            }
            _ => {}
        }
    }
    runs
}

/// Whether an extremes row meets the bound: p99 within it and no NaN.
pub fn passes(r: &ExtremeRow, bound: f64) -> bool {
    r.nan == 0 && r.error_deg.p99.is_some_and(|p| p <= bound)
}

/// The largest epsilon at and below which every estimator returns NaN at every point (the
/// offsets round away whatever the form), or `None` when the smallest one already works.
fn all_nan_bound(rows: &[&ExtremeRow]) -> Option<f64> {
    let mut eps: Vec<f64> = rows.iter().map(|r| r.epsilon).collect();
    eps.sort_by(f64::total_cmp);
    eps.dedup();
    eps.into_iter()
        .take_while(|&e| {
            rows.iter()
                .filter(|r| r.epsilon == e)
                .all(|r| r.nan == r.points)
        })
        .last()
}

fn render_extremes(o: &mut String, r: &Report) {
    let _ = writeln!(
        o,
        "Extremes: every epsilon of the sweep that meets p99 <= {} deg without NaN, as runs of consecutive steps (`a..b`; `>= a` to the largest measured, `<= b` from the smallest; `a*` passes alone between failing neighbours within {} f32 spacings of the coordinates: rounding luck). Seam: the best p99 over the epsilons, with the NaN count at that epsilon",
        short(r.max_error_deg),
        LUCK_SPACINGS
    );
    let mut keys: Vec<(String, f64)> = Vec::new();
    for x in &r.extremes {
        if !keys.iter().any(|(c, d)| *c == x.case && *d == x.distance) {
            keys.push((x.case.clone(), x.distance));
        }
    }
    // Cells list every passing run, so they are as wide as the widest one.
    let w = keys
        .iter()
        .flat_map(|(case, distance)| {
            FORMS.iter().map(move |&f| {
                let rows: Vec<&ExtremeRow> = r
                    .extremes
                    .iter()
                    .filter(|x| &x.case == case && x.distance == *distance && x.estimator == f)
                    .collect();
                cell(&rows, r.max_error_deg).len()
            })
        })
        .max()
        .unwrap_or(0)
        .max(16);
    let _ = write!(o, "{:<26}", "case");
    for f in FORMS {
        let _ = write!(o, " {:>w$}", f.as_str());
    }
    let _ = writeln!(o);
    for (case, distance) in keys {
        let of_case: Vec<&ExtremeRow> = r
            .extremes
            .iter()
            .filter(|x| x.case == case && x.distance == distance)
            .collect();
        let first = of_case[0];
        let label = match case.as_str() {
            "distance" => format!("distance {}", short(distance)),
            "sharp_edges" => format!("sharp edges ({} pts)", first.points),
            "flat" => "flat (zero gradient)".to_string(),
            "union_inside" => "inside a union (seam)".to_string(),
            other => other.to_string(),
        };
        let _ = write!(o, "{label:<26}");
        for f in FORMS {
            let rows: Vec<&ExtremeRow> = of_case
                .iter()
                .copied()
                .filter(|x| x.estimator == f)
                .collect();
            let _ = write!(o, " {:>w$}", cell(&rows, r.max_error_deg));
        }
        let _ = writeln!(o);
        if case == "distance" {
            // All samples equal: every estimator gives NaN at and below this offset.
            let all_nan = all_nan_bound(&of_case);
            let [sx, sy, sz] = first.coordinate_spacing.map(short);
            let _ = writeln!(
                o,
                "{:<26} |p| ~ {}, f32 spacing of x, y, z {sx}, {sy}, {sz}{}",
                "",
                short(first.median_distance),
                all_nan.map_or(String::new(), |e| format!(
                    "; every estimate NaN at epsilon <= {} (the offset rounds away)",
                    short(e)
                ))
            );
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::measure::stats::ErrorStats;

    /// A distance row: `p99` in degrees, or all NaN.
    fn row(estimator: Estimator, epsilon: f64, p99: Option<f64>) -> ExtremeRow {
        ExtremeRow {
            case: "distance".into(),
            distance: 1e4,
            median_distance: 1e4,
            float_spacing: 2f64.powi(-10),
            coordinate_spacing: [2f64.powi(-12), 2f64.powi(-11), 2f64.powi(-11)],
            estimator,
            epsilon,
            error_deg: ErrorStats {
                mean: p99,
                p99,
                max: p99,
            },
            nan: if p99.is_some() { 0 } else { 10 },
            points: 10,
        }
    }

    #[test]
    fn an_isolated_pass_is_not_the_start_of_a_range() {
        // 1e-3 passes by rounding luck; 1.1e-3 and 3.16e-3 fail; 1e-2 and up pass.
        let rows = [
            row(Estimator::Central, 1e-4, None),
            row(Estimator::Central, 1e-3, Some(0.1)),
            row(Estimator::Central, 1.1e-3, Some(3.0)),
            row(Estimator::Central, 3.16e-3, Some(2.0)),
            row(Estimator::Central, 1e-2, Some(0.2)),
            row(Estimator::Central, 3.16e-2, Some(0.3)),
        ];
        let refs: Vec<&ExtremeRow> = rows.iter().collect();
        assert_eq!(cell(&refs, 0.5), "1e-3*, >= 0.01");
        // A window that stops short of the largest epsilon is printed as a window.
        let rows = [
            row(Estimator::Central, 1e-5, Some(0.1)),
            row(Estimator::Central, 1e-4, Some(0.1)),
            row(Estimator::Central, 1e-1, Some(5.0)),
        ];
        let refs: Vec<&ExtremeRow> = rows.iter().collect();
        assert_eq!(cell(&refs, 0.5), "<= 1e-4");
        let rows = [
            row(Estimator::Central, 1e-6, Some(5.0)),
            row(Estimator::Central, 1e-5, Some(0.1)),
            row(Estimator::Central, 3.16e-5, Some(0.9)),
            row(Estimator::Central, 1e-4, Some(0.1)),
            row(Estimator::Central, 1e-3, Some(0.1)),
            row(Estimator::Central, 1e-1, Some(5.0)),
        ];
        // Issue 27's box at distance 1: `1e-4..1e-3` printed alone, though 1e-5 passes too;
        // there 1e-5 is 170 f32 spacings, a lone pass but not rounding luck.
        let near = rows.clone().map(|mut r| {
            r.coordinate_spacing = [5.96e-8, 2.98e-8, 2.98e-8];
            r
        });
        let refs: Vec<&ExtremeRow> = near.iter().collect();
        assert_eq!(cell(&refs, 0.5), "1e-5, 1e-4..1e-3");
        // The same lone pass at 1e4, where 1e-5 is below the spacing: luck, marked.
        let refs: Vec<&ExtremeRow> = rows.iter().collect();
        assert_eq!(cell(&refs, 0.5), "1e-5*, 1e-4..1e-3");
    }

    #[test]
    fn a_seam_cell_is_one_epsilons_numbers() {
        let mut a = row(Estimator::Central, 1e-3, Some(81.5));
        a.case = "union_inside".into();
        a.nan = 0;
        let mut b = row(Estimator::Central, 1e-2, Some(85.7));
        b.case = "union_inside".into();
        b.nan = 13;
        // Before: "81.5deg 13NaN", the NaN count of 1e-2 beside the p99 of 1e-3.
        assert_eq!(cell(&[&a, &b], 0.5), "81.5deg 0NaN @1e-3");
    }

    #[test]
    fn the_all_nan_bound_needs_every_estimator_all_nan() {
        // At 1e-6 only the tetrahedron is all NaN (its per-axis offset is 0.577 h): the bound
        // where every estimate is NaN is the step below.
        let mut rows = Vec::new();
        for e in [
            Estimator::Forward,
            Estimator::Central,
            Estimator::Tetrahedron,
        ] {
            rows.push(row(e, 1e-7, None));
            rows.push(row(e, 3.16e-7, None));
            let at_1e6 = if e == Estimator::Tetrahedron {
                None
            } else {
                Some(4.0)
            };
            rows.push(row(e, 1e-6, at_1e6));
            rows.push(row(e, 1e-5, Some(0.3)));
        }
        let refs: Vec<&ExtremeRow> = rows.iter().collect();
        assert_eq!(all_nan_bound(&refs), Some(3.16e-7));
        let none: Vec<&ExtremeRow> = refs.iter().copied().filter(|r| r.epsilon >= 1e-6).collect();
        assert_eq!(all_nan_bound(&none), None);
    }
}
