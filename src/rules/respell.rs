//! Typo-class findings in the author's own terms: which sample is wrong, as written
//! (`map(p - e.yxx)`), and what it should be (`map(p - e.yxy)`).
//!
//! Not a rule: SN001, SN002 and SN003 call it when one sample's offset is off by a swizzle or
//! a sign. The respelling works on the sample's text and the offsets the analysis proved: the
//! sign of the offset flipped, or the swizzle letters chosen for the wanted components (each
//! letter stands for the value it gives where it is used). When the text says neither, the
//! rule names the offset instead (`+y`, `(+,+,+)`).

use super::Context;
use crate::analysis::NormalFunction;
use crate::source::collapse_whitespace;
use crate::source::lex::{self, TokKind};

/// The sample as written and as it should be: `(map(p - e.yxx), map(p - e.yxy))`.
pub(crate) struct Respelled {
    pub written: String,
    pub meant: String,
}

/// Sample `sample` of `n` (an index into the interpretation) respelled so that its offset is
/// `want`, in the units of the geometry's taps.
pub(crate) fn respelled(
    ctx: &Context<'_>,
    n: &NormalFunction,
    sample: usize,
    want: [f64; 3],
) -> Option<Respelled> {
    let have = n.geometry.taps.iter().find(|t| t.sample == sample)?.k;
    let s = n.interpretation.samples.get(sample)?;
    let prog = &ctx.analysis.program;
    if let (Some(second), Some(axes)) = (s.second_coordinate, s.coordinate_axes) {
        return coordinates(ctx, s, [s.arg_index, second], axes, &have, &want);
    }
    let arg_range = s.arg_ranges.get(s.arg_index)?.clone();
    let read = s.as_read();
    if arg_range.start < read.start || arg_range.end > read.end {
        return None;
    }
    let arg = prog.text(arg_range.clone());
    // A `vec2` of the plane (`h(p.xz + e.xy)`) is respelled in the plane's two components.
    let (have, want): (Vec<f64>, Vec<f64>) = match s.coordinate_axes {
        Some(axes) => (
            axes.map(|a| have[a]).to_vec(),
            axes.map(|a| want[a]).to_vec(),
        ),
        None => (have.to_vec(), want.to_vec()),
    };
    let meant_arg =
        flipped(arg, &have, &want).or_else(|| swizzled(arg, &have, &want, &n.position_param))?;
    let whole = prog.text(read.clone());
    let at = arg_range.start - read.start;
    let meant = format!("{}{meant_arg}{}", &whole[..at], &whole[at + arg.len()..]);
    Some(Respelled {
        written: collapse_whitespace(whole),
        meant: collapse_whitespace(&meant),
    })
}

/// A sample whose position is two float arguments (`hf(p.x - e, p.z + e)`), respelled one
/// coordinate at a time: kept, its one sign flipped, or its offset dropped (`p.z + e` as
/// `p.z`). An offset to add is not written: its text is not known.
fn coordinates(
    ctx: &Context<'_>,
    s: &crate::analysis::eval::Sample,
    args: [usize; 2],
    axes: [usize; 2],
    have: &[f64; 3],
    want: &[f64; 3],
) -> Option<Respelled> {
    let prog = &ctx.analysis.program;
    let read = s.as_read();
    let whole = prog.text(read.clone());
    let mut edits: Vec<(std::ops::Range<usize>, String)> = Vec::new();
    for (&j, &axis) in args.iter().zip(&axes) {
        let range = s.arg_ranges.get(j)?.clone();
        if range.start < read.start || range.end > read.end {
            return None;
        }
        let arg = prog.text(range.clone());
        let (h, w) = (have[axis], want[axis]);
        let meant = if close(h, w) {
            continue;
        } else if w == 0.0 {
            without_offset(arg)?
        } else if close(h, -w) {
            flipped(arg, &[h, 0.0, 0.0], &[w, 0.0, 0.0])?
        } else {
            return None;
        };
        edits.push((range.start - read.start..range.end - read.start, meant));
    }
    let mut meant = whole.to_string();
    for (r, text) in edits.iter().rev() {
        meant.replace_range(r.clone(), text);
    }
    Some(Respelled {
        written: collapse_whitespace(whole),
        meant: collapse_whitespace(&meant),
    })
}

/// `p.z + e` as `p.z`: a coordinate (a name and one component letter) and one offset added or
/// subtracted at the top level.
fn without_offset(arg: &str) -> Option<String> {
    let toks = lex::tokenize(arg);
    let texts: Vec<&str> = toks.iter().map(|t| t.text(arg)).collect();
    match texts.as_slice() {
        [name, ".", c, "+" | "-", rest @ ..]
            if toks[0].kind == TokKind::Ident
                && crate::glsl::swizzle::component(c).is_some_and(|i| i < 3)
                && !rest.is_empty()
                && !rest.iter().any(|t| matches!(*t, "+" | "-" | "?" | ",")) =>
        {
            Some(format!("{name}.{c}"))
        }
        _ => None,
    }
}

fn close(a: f64, b: f64) -> bool {
    (a - b).abs() <= 1e-6 * a.abs().max(b.abs()).max(1e-12)
}

/// `p + e.yyx` as `p - e.yyx` when the wanted offset is the mirror of the one written and the
/// argument has one sign at its top level.
fn flipped(arg: &str, have: &[f64], want: &[f64]) -> Option<String> {
    if !have.iter().zip(want).all(|(h, w)| close(*h, -*w)) {
        return None;
    }
    let toks = lex::tokenize(arg);
    let mut depth = 0i32;
    let mut signs = Vec::new();
    for (i, t) in toks.iter().enumerate() {
        match t.text(arg) {
            "(" | "[" => depth += 1,
            ")" | "]" => depth -= 1,
            "+" | "-" if depth == 0 && i > 0 => signs.push(*t),
            _ => {}
        }
    }
    let [sign] = signs.as_slice() else {
        return None;
    };
    let other = if sign.is(arg, "+") { "-" } else { "+" };
    Some(format!("{}{other}{}", &arg[..sign.start], &arg[sign.end..]))
}

/// `e.yxx` as `e.yxy`: the argument's one swizzle of as many letters as components (three,
/// or two for a `vec2` of the plane: `e.xx` as `e.yx`) with each letter chosen for the wanted
/// component, every letter standing for the value it has where the sample uses it. A swizzle
/// of the position itself (`p.xz`, with `position` its name) is not the offset's.
fn swizzled(arg: &str, have: &[f64], want: &[f64], position: &str) -> Option<String> {
    let toks = lex::tokenize(arg);
    let swizzles: Vec<usize> = (1..toks.len())
        .filter(|&i| {
            !(i >= 2 && toks[i - 2].is(arg, position))
                && toks[i - 1].is(arg, ".")
                && toks[i].kind == TokKind::Ident
                && toks[i].text(arg).len() == have.len()
                && toks[i].text(arg).chars().all(|c| "xyzw".contains(c))
        })
        .collect();
    let [at] = swizzles.as_slice() else {
        return None;
    };
    let letters: Vec<char> = toks[*at].text(arg).chars().collect();
    let mut value: Vec<(char, f64)> = Vec::new();
    for (c, &l) in letters.iter().enumerate() {
        match value.iter().find(|(m, _)| *m == l) {
            Some((_, v)) if !close(*v, have[c]) => return None,
            Some(_) => {}
            None => value.push((l, have[c])),
        }
    }
    let meant: Option<String> = want
        .iter()
        .map(|w| value.iter().find(|(_, v)| close(*v, *w)).map(|(l, _)| *l))
        .collect();
    let meant = meant?;
    let t = toks[*at];
    Some(format!("{}{meant}{}", &arg[..t.start], &arg[t.end..]))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_swizzle_is_respelled_by_the_values_of_its_letters() {
        // `p - e.yxx` with e = (h, 0): offsets (0, -h, -h); wanted (0, -h, 0).
        let have = [0.0, -1.0, -1.0];
        assert_eq!(
            swizzled("p - e.yxx", &have, &[0.0, -1.0, 0.0], "p").as_deref(),
            Some("p - e.yxy")
        );
        // A plane's offset, beside the position's own swizzle.
        assert_eq!(
            swizzled("p.xz + e.xy", &[1.0, 0.0], &[0.0, 1.0], "p").as_deref(),
            Some("p.xz + e.yx")
        );
        // A value no letter has cannot be spelled.
        assert_eq!(swizzled("p - e.yxx", &have, &[1.0, 0.0, 0.0], "p"), None);
        // A letter that means two values is not a plain swizzle of constants.
        assert_eq!(
            swizzled("p + e.xxy", &[1.0, 0.5, 0.0], &[0.0, 0.0, 1.0], "p"),
            None
        );
    }

    #[test]
    fn a_coordinate_loses_its_offset_only_when_it_is_one_term() {
        assert_eq!(without_offset("p.z + e").as_deref(), Some("p.z"));
        assert_eq!(without_offset("pos.x-EPS*0.5").as_deref(), Some("pos.x"));
        assert_eq!(without_offset("p.z + e - q"), None);
        assert_eq!(without_offset("e + p.z"), None);
        assert_eq!(without_offset("p.z"), None);
    }

    #[test]
    fn a_mirrored_offset_flips_the_one_sign() {
        let have = [0.0, 0.0, 1.0];
        assert_eq!(
            flipped("p + e.yyx", &have, &[0.0, 0.0, -1.0]).as_deref(),
            Some("p - e.yyx")
        );
        assert_eq!(flipped("p + e.yyx", &have, &[1.0, 0.0, 0.0]), None);
        // Two signs at the top level: which one is meant is not certain.
        assert_eq!(flipped("p + e.yyx - q", &have, &[0.0, 0.0, -1.0]), None);
        assert_eq!(
            flipped(
                "p + vec3(0.0, 0.0, -h)",
                &[0.0, 0.0, -1.0],
                &[0.0, 0.0, 1.0]
            )
            .as_deref(),
            Some("p - vec3(0.0, 0.0, -h)")
        );
    }
}
