//! Every line true (issue 27.3): one measurement rendered as the terminal text and as the JSON,
//! and every number the text states about the extremes, the costs and the recommendation is
//! checked against the JSON of the same run. The bad cases the issue found each fail here on
//! the old output: the extremes cells held the longest passing run only (`>= 0.0316` for central
//! at 1e4 though 1e-3 passes; `1e-4..1e-3` for the tetrahedron on the box though 1e-5 passes),
//! under a header saying "the smallest"; a one-step pass was not marked as rounding luck; a seam
//! cell paired the best p99 with the largest NaN count of any epsilon; a cost ratio was printed
//! bare whatever its spread.

mod measure_support;

use measure_support::*;
use sdf_normals::measure::{measure, table, MeasureOptions, NoProgress, Runners};
use serde_json::Value;

/// Equal to 3 significant digits, as `short` prints them.
fn close(a: f64, b: f64) -> bool {
    (a - b).abs() <= 6e-3 * a.abs().max(b.abs()) || (a - b).abs() < 1e-12
}

fn num(s: &str) -> f64 {
    s.trim()
        .parse()
        .unwrap_or_else(|_| panic!("not a number: `{s}`"))
}

/// The cells of a table line, cut at the right edges of the header's column names.
fn cells(header: &str, names: &[&str], line: &str) -> Vec<String> {
    let mut ends = Vec::new();
    let mut from = 26;
    for n in names {
        let at = from + header[from..].find(n).unwrap() + n.len();
        ends.push(at);
        from = at;
    }
    let mut out = Vec::new();
    let mut start = 26;
    for &e in &ends {
        out.push(line.get(start..e).unwrap_or("").trim().to_string());
        start = e;
    }
    out
}

fn forms(j: &Value) -> Vec<String> {
    let mut f: Vec<String> = Vec::new();
    for r in j["estimators"].as_array().unwrap() {
        let e = r["estimator"].as_str().unwrap().to_string();
        if !f.contains(&e) {
            f.push(e);
        }
    }
    f
}

/// The extremes section: every distance and sharp-edge cell states exactly the passing set of
/// the JSON rows, `*` exactly on steps that pass alone; every seam cell is one row's numbers.
fn check_extremes(text: &str, j: &Value) -> usize {
    let bound = j["max_error_deg"].as_f64().unwrap();
    let lines: Vec<&str> = text.lines().collect();
    let start = lines
        .iter()
        .position(|l| l.starts_with("Extremes:"))
        .expect("an extremes section");
    assert!(
        lines[start].contains("every epsilon of the sweep that meets")
            && !lines[start].contains("distance: the smallest"),
        "the header says what the cells hold: {}",
        lines[start]
    );
    let header = lines[start + 1];
    let names = forms(j);
    let names: Vec<&str> = names.iter().map(String::as_str).collect();
    let rows = j["extremes"].as_array().unwrap();
    let mut checked = 0;
    for line in &lines[start + 2..] {
        if line.is_empty() {
            break;
        }
        let label = line[..26].trim();
        let (case, distance) = if let Some(d) = label.strip_prefix("distance ") {
            ("distance", Some(num(d)))
        } else if label.starts_with("sharp edges") {
            ("sharp_edges", None)
        } else if label.starts_with("inside a union") {
            ("union_inside", None)
        } else {
            continue;
        };
        for (form, cell) in names.iter().zip(cells(header, &names, line)) {
            let of: Vec<&Value> = rows
                .iter()
                .filter(|r| {
                    r["case"] == case
                        && r["estimator"] == *form
                        && distance.is_none_or(|d| close(r["distance"].as_f64().unwrap(), d))
                })
                .collect();
            assert!(!of.is_empty(), "{case} {form}: no JSON rows");
            if case == "union_inside" {
                // `81.5deg 13NaN @1e-3`: the row at that epsilon has that p99 and NaN count,
                // and no row has a lower p99.
                let (p99, rest) = cell.split_once("deg ").expect(&cell);
                let (nan, eps) = rest.split_once("NaN @").expect(&cell);
                let row = of
                    .iter()
                    .find(|r| close(r["epsilon"].as_f64().unwrap(), num(eps)))
                    .unwrap_or_else(|| panic!("{form}: no seam row at {eps}"));
                assert!(
                    close(row["error_deg"]["p99"].as_f64().unwrap(), num(p99)),
                    "{cell}"
                );
                assert_eq!(
                    row["nan"].as_u64().unwrap(),
                    num(nan) as u64,
                    "{form}: {cell}"
                );
                let best = of
                    .iter()
                    .filter_map(|r| r["error_deg"]["p99"].as_f64())
                    .fold(f64::INFINITY, f64::min);
                assert!(
                    close(best, num(p99)),
                    "{form}: {cell} is not the best p99 {best}"
                );
                checked += 1;
                continue;
            }
            let mut steps: Vec<(f64, bool)> = of
                .iter()
                .map(|r| {
                    let pass =
                        r["nan"] == 0 && r["error_deg"]["p99"].as_f64().is_some_and(|p| p <= bound);
                    (r["epsilon"].as_f64().unwrap(), pass)
                })
                .collect();
            steps.sort_by(|a, b| a.0.total_cmp(&b.0));
            let index = |s: &str| {
                steps
                    .iter()
                    .position(|(e, _)| close(*e, num(s)))
                    .unwrap_or_else(|| panic!("{case} {form}: `{s}` is not a step of the sweep"))
            };
            let mut stated = vec![false; steps.len()];
            // A lone step without a mark is a plain number.
            let plain = |p: &str| p.parse::<f64>().is_ok();
            let mut lucky = vec![false; steps.len()];
            if cell != "none" {
                for part in cell.split(", ") {
                    let range = if part == "all" {
                        0..steps.len()
                    } else if let Some(lo) = part.strip_prefix(">= ") {
                        index(lo)..steps.len()
                    } else if let Some(hi) = part.strip_prefix("<= ") {
                        0..index(hi) + 1
                    } else if let Some(one) = part.strip_suffix('*') {
                        let i = index(one);
                        lucky[i] = true;
                        i..i + 1
                    } else if plain(part) {
                        let i = index(part);
                        i..i + 1
                    } else {
                        let (lo, hi) = part.split_once("..").expect(part);
                        index(lo)..index(hi) + 1
                    };
                    for i in range {
                        stated[i] = true;
                    }
                }
            }
            for (i, (e, pass)) in steps.iter().enumerate() {
                assert_eq!(
                    stated[i],
                    *pass,
                    "{case} {distance:?} {form}: `{cell}` says {e} {}",
                    if stated[i] { "passes" } else { "fails" }
                );
                // Luck: alone between failing neighbours, within 4 f32 spacings of the
                // largest coordinate (`table::LUCK_SPACINGS`).
                let spacing = of[0]["coordinate_spacing"]
                    .as_array()
                    .unwrap()
                    .iter()
                    .map(|x| x.as_f64().unwrap())
                    .fold(0.0, f64::max);
                let alone = *pass
                    && i > 0
                    && i + 1 < steps.len()
                    && !steps[i - 1].1
                    && !steps[i + 1].1
                    && *e <= table::LUCK_SPACINGS * spacing;
                assert_eq!(
                    lucky[i], alone,
                    "{case} {distance:?} {form}: `{cell}`: {e} passes alone (luck) or not"
                );
            }
            checked += 1;
        }
    }
    checked
}

/// `no measurable difference (0.93-1.08x)` or `0.61x (0.55-0.66x)` against a JSON ratio.
fn check_ratio(phrase: &str, r: &Value, what: &str) {
    let (head, range) = phrase
        .trim()
        .strip_suffix("x)")
        .and_then(|p| p.split_once(" ("))
        .unwrap_or_else(|| panic!("{what}: `{phrase}` states no range"));
    let (lo, hi) = range.split_once('-').unwrap();
    let at2 = |a: f64, b: f64| (a - b).abs() <= 0.0051;
    assert!(
        at2(num(lo), r["range"][0].as_f64().unwrap()),
        "{what}: {phrase} vs {r}"
    );
    assert!(
        at2(num(hi), r["range"][1].as_f64().unwrap()),
        "{what}: {phrase} vs {r}"
    );
    if head == "no measurable difference" {
        assert_eq!(r["significant"], false, "{what}: {phrase} vs {r}");
    } else {
        assert_eq!(r["significant"], true, "{what}: {phrase} vs {r}");
        let x = num(head.strip_suffix('x').unwrap());
        assert!(
            at2(x, r["ratio"].as_f64().unwrap()),
            "{what}: {phrase} vs {r}"
        );
    }
}

/// The cost section's lines, each ratio with its range, against `costs[].vs_current`.
fn check_costs(text: &str, j: &Value) -> usize {
    let mut checked = 0;
    for c in j["costs"].as_array().unwrap() {
        let form = c["estimator"].as_str().unwrap();
        let line = text
            .lines()
            .find(|l| {
                l.trim_start().starts_with(&format!("{form} ")) && l.contains("SPIR-V words,")
            })
            .unwrap_or_else(|| panic!("no cost line for {form}"));
        let rest = line.split_once("SPIR-V words, ").unwrap().1;
        let (p, rest) = rest
            .strip_prefix("pipeline ")
            .unwrap()
            .split_once(", first frame ")
            .unwrap();
        let (f, fr) = rest.split_once(", frame ").unwrap();
        check_ratio(p, &c["vs_current"]["pipeline"], &format!("{form} pipeline"));
        check_ratio(
            f,
            &c["vs_current"]["first_frame"],
            &format!("{form} first frame"),
        );
        check_ratio(fr, &c["vs_current"]["frame"], &format!("{form} frame"));
        checked += 3;
    }
    // The reason repeats the recommended form's ratios: the same phrases.
    let rec = &j["recommendation"];
    let reason = rec["reason"].as_str().unwrap();
    assert!(
        !reason.contains("frame time 0.") && !reason.contains("compile time"),
        "no bare ratio in the reason: {reason}"
    );
    if let Some(c) = j["costs"]
        .as_array()
        .unwrap()
        .iter()
        .find(|c| c["estimator"] == rec["estimator"])
    {
        let part = reason
            .split_once("widened by the self-check): ")
            .expect(reason)
            .1;
        let (p, rest) = part
            .strip_prefix("pipeline ")
            .unwrap()
            .split_once(", first frame ")
            .unwrap();
        let (f, rest) = rest.split_once(", frame ").unwrap();
        let fr = rest.split(';').next().unwrap();
        check_ratio(p, &c["vs_current"]["pipeline"], "reason pipeline");
        check_ratio(f, &c["vs_current"]["first_frame"], "reason first frame");
        check_ratio(fr, &c["vs_current"]["frame"], "reason frame");
        checked += 3;
    }
    checked
}

/// The forms left out of the cost: each of `not_costed` is in the text with its reason, its
/// table row says `not costed` and has no cost cells, its JSON rows have no cost fields, it is
/// not among `costs`, and the table header says what `not costed` means. Returns how many.
fn check_not_costed(text: &str, j: &Value) -> usize {
    let skipped = j["not_costed"].as_array().expect("not_costed is an array");
    if !skipped.is_empty() {
        let header = text
            .lines()
            .find(|l| l.starts_with("Best epsilon per estimator"))
            .unwrap();
        assert!(
            header.contains("`not costed`: a form whose cost cannot change the recommendation"),
            "{header}"
        );
    }
    for n in skipped {
        let form = n["estimator"].as_str().unwrap();
        let reason = n["reason"].as_str().unwrap();
        assert!(!reason.is_empty(), "{n}");
        let line = format!("{form:<17} not costed: {reason}");
        assert!(text.contains(&line), "no `{line}` in\n{text}");
        assert!(
            j["costs"]
                .as_array()
                .unwrap()
                .iter()
                .all(|c| c["estimator"] != form),
            "{form} is costed and not"
        );
        for r in j["estimators"].as_array().unwrap() {
            if r["estimator"] == form {
                for field in ["spirv_words", "pipeline_ms", "frame_ms", "frame_ms_range"] {
                    assert!(r[field].is_null(), "{form} {field}: {r}");
                }
            }
        }
        let row = text
            .lines()
            .find(|l| l.starts_with(&format!("{form} ")) && l.ends_with("  not costed"))
            .unwrap_or_else(|| panic!("no table row for {form} saying so\n{text}"));
        let w: Vec<&str> = row.split_whitespace().collect();
        assert_eq!(&w[7..11], ["-", "-", "-", "-"], "{row}");
    }
    // The forms costed have their numbers in the table.
    for c in j["costs"].as_array().unwrap() {
        let form = c["estimator"].as_str().unwrap();
        assert!(
            text.lines()
                .filter(|l| l.starts_with(&format!("{form} ")))
                .all(|l| !l.ends_with("not costed")),
            "{form}"
        );
    }
    skipped.len()
}

/// The best-epsilon table: each row's numbers are its JSON row's, and it is its form's best p99.
fn check_table(text: &str, j: &Value) -> usize {
    let rows = j["estimators"].as_array().unwrap();
    let mut checked = 0;
    let lines: Vec<&str> = text.lines().collect();
    let start = lines
        .iter()
        .position(|l| l.starts_with("estimator "))
        .unwrap();
    for line in &lines[start + 1..] {
        if line.is_empty() {
            break;
        }
        let w: Vec<&str> = line.split_whitespace().collect();
        let (form, eps) = (w[0], w[2]);
        let matches_eps = |r: &&Value| match eps.strip_suffix("*t") {
            Some(k) => {
                r["epsilon"] == "adaptive" && close(r["adaptive_k"].as_f64().unwrap(), num(k))
            }
            None => r["epsilon"].as_f64().is_some_and(|e| close(e, num(eps))),
        };
        let current = line.ends_with("<- current");
        let row = rows
            .iter()
            .filter(|r| r["estimator"] == form && r["current"] == current)
            .find(matches_eps)
            .unwrap_or_else(|| panic!("no JSON row for `{line}`"));
        for (k, field) in [(3, "mean"), (4, "p99"), (5, "max")] {
            assert!(
                close(num(w[k]), row["error_deg"][field].as_f64().unwrap()),
                "{line}: {field}"
            );
        }
        assert_eq!(num(w[6]) as u64, row["nan"].as_u64().unwrap(), "{line}");
        if !current {
            let best = rows
                .iter()
                .filter(|r| r["estimator"] == form && r["nan"] == 0)
                .filter_map(|r| r["error_deg"]["p99"].as_f64())
                .fold(f64::INFINITY, f64::min);
            assert!(
                close(best, num(w[4])),
                "{line}: not {form}'s best p99 ({best})"
            );
        }
        checked += 1;
    }
    // The recommendation's header and its p99.
    let rec = &j["recommendation"];
    let head = lines
        .iter()
        .find(|l| l.starts_with("Recommendation ("))
        .unwrap();
    assert!(
        head.contains(&format!(
            ": {} with epsilon ",
            rec["estimator"].as_str().unwrap()
        )),
        "{head}"
    );
    let reason = rec["reason"].as_str().unwrap();
    let p99 = reason
        .split_once(": p99 ")
        .unwrap()
        .1
        .split(' ')
        .next()
        .unwrap();
    assert!(
        close(num(p99), rec["error_deg"].as_f64().unwrap()),
        "{reason}"
    );
    checked + 1
}

fn run(path: &str, cost: bool) -> (String, Value) {
    let scene = scene(path);
    let (w, cold) = (worker(), cold_worker());
    let opts = MeasureOptions {
        points: 128,
        cost,
        extremes: true,
        ..MeasureOptions::default()
    };
    let r = measure(
        &scene,
        &opts,
        Runners {
            eval: &w,
            cold: &cold,
        },
        &NoProgress,
    )
    .unwrap_or_else(|e| panic!("{path}: {e}"));
    let text = table::render(&r, false);
    let json: Value = serde_json::from_str(&r.to_json()).unwrap();
    (text, json)
}

#[test]
fn the_text_states_what_the_json_of_the_same_run_holds() {
    // The unit sphere far away (1e-3 passes alone at 1e4 beside central's `>= 0.0316`), with
    // its costs; the rotated box (an isolated 1e-5 below the tetrahedron's run at distance 1).
    for (path, cost) in [
        ("fixtures/measure/sphere.glsl", true),
        ("fixtures/measure/box.glsl", false),
    ] {
        let (text, json) = run(path, cost);
        let n = check_extremes(&text, &json);
        assert!(n >= 18, "{path}: only {n} extremes cells checked\n{text}");
        let t = check_table(&text, &json);
        assert!(t >= 6, "{path}: {t} table rows\n{text}");
        if cost {
            let c = check_costs(&text, &json);
            let costed = json["costs"].as_array().unwrap().len();
            assert!(costed >= 2, "{path}: {costed} forms costed\n{text}");
            assert!(c >= 3 * costed, "{path}: {c} cost ratios\n{text}");
            let n = check_not_costed(&text, &json);
            // On the sphere four-call forms meet 0.5 deg: the edge form, with seven calls,
            // cannot be recommended and is not costed. Central, with six, is the scene's own
            // form at its own epsilon: costed, as the pass as written (the self-check copy's
            // renders), and the text says so.
            assert!(n >= 1, "{path}: {n} forms not costed\n{text}");
            let own = json["costs"]
                .as_array()
                .unwrap()
                .iter()
                .find(|c| c["estimator"] == "central")
                .unwrap_or_else(|| panic!("the scene's own form is costed\n{text}"));
            assert_eq!(own["measured_as_written"], true, "{own}");
            assert!(
                text.contains("(your pass as written is this form at this epsilon: not rendered apart, its numbers are the self-check copy's)"),
                "{text}"
            );
            let ratio = |k: &str| own["vs_current"][k]["ratio"].as_f64().unwrap();
            // Its ratios to the pass as written are the self-check's.
            for k in ["pipeline", "first_frame", "frame"] {
                let sc = json["cost_self_check"][k]["ratio"].as_f64().unwrap();
                assert!((ratio(k) - sc).abs() < 1e-9, "{k}: {own}");
            }
            // The self-check's noise is stated, and the JSON has it.
            assert!(text.contains("self-check"), "{text}");
            assert!(json["cost_self_check"]["first_frame"]["range"].is_array());
        }
    }
}
