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
    // A position passed as two coordinates has no one argument to respell.
    if s.second_coordinate.is_some() {
        return None;
    }
    let prog = &ctx.analysis.program;
    let arg_range = s.arg_ranges.get(s.arg_index)?.clone();
    let read = s.read_range.clone().unwrap_or(s.call_range.clone());
    if arg_range.start < read.start || arg_range.end > read.end {
        return None;
    }
    let arg = prog.text(arg_range.clone());
    let meant_arg = flipped(arg, &have, &want).or_else(|| swizzled(arg, &have, &want))?;
    let whole = prog.text(read.clone());
    let at = arg_range.start - read.start;
    let meant = format!("{}{meant_arg}{}", &whole[..at], &whole[at + arg.len()..]);
    let tidy = |s: &str| s.split_whitespace().collect::<Vec<_>>().join(" ");
    Some(Respelled {
        written: tidy(whole),
        meant: tidy(&meant),
    })
}

fn close(a: f64, b: f64) -> bool {
    (a - b).abs() <= 1e-6 * a.abs().max(b.abs()).max(1e-12)
}

/// `p + e.yyx` as `p - e.yyx` when the wanted offset is the mirror of the one written and the
/// argument has one sign at its top level.
fn flipped(arg: &str, have: &[f64; 3], want: &[f64; 3]) -> Option<String> {
    if !(0..3).all(|c| close(have[c], -want[c])) {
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

/// `e.yxx` as `e.yxy`: the argument's one three-letter swizzle with each letter chosen for the
/// wanted component, every letter standing for the value it has where the sample uses it.
fn swizzled(arg: &str, have: &[f64; 3], want: &[f64; 3]) -> Option<String> {
    let toks = lex::tokenize(arg);
    let swizzles: Vec<usize> = (1..toks.len())
        .filter(|&i| {
            toks[i - 1].is(arg, ".")
                && toks[i].kind == TokKind::Ident
                && toks[i].text(arg).len() == 3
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
            swizzled("p - e.yxx", &have, &[0.0, -1.0, 0.0]).as_deref(),
            Some("p - e.yxy")
        );
        // A value no letter has cannot be spelled.
        assert_eq!(swizzled("p - e.yxx", &have, &[1.0, 0.0, 0.0]), None);
        // A letter that means two values is not a plain swizzle of constants.
        assert_eq!(
            swizzled("p + e.xxy", &[1.0, 0.5, 0.0], &[0.0, 0.0, 1.0]),
            None
        );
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
