//! Robustness of `check` and `fix` on damaged shaders: every fixture with bytes deleted, a
//! range duplicated or two ranges swapped goes through the same steps as the CLI
//! ([`pipeline`]). Bytes that are no longer UTF-8 end in a load error, never a panic; `check`
//! always returns a report whose spans lie in the file and render; and whenever `fix` rewrites
//! something, its output parses again and a second `fix` changes nothing.
//!
//! `PROPTEST_CASES` overrides the case count (64 by default, sized for CI's two cores).

mod pipeline;

use std::ops::Range;
use std::path::PathBuf;

use proptest::prelude::*;
use proptest::sample::Index;

use sdf_normals::parse::with_large_stack;
use sdf_normals::source::SourceFile;

const FIXTURES: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/fixtures");
const SEEDS: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/fuzz/seeds");

/// A fixture and the Common tab it is checked with.
struct Fixture {
    name: String,
    user: Vec<u8>,
    common: Option<Vec<u8>>,
}

/// Every shader under `fixtures/` (`.glsl`, `.frag`), each with its Common tab when it has one
/// (`NAME.common.glsl` beside it; `fixtures/common/image.glsl` with `common.glsl`), then the
/// fuzzer's seeds.
fn fixtures() -> Vec<Fixture> {
    let mut paths: Vec<PathBuf> = Vec::new();
    for dir in std::fs::read_dir(FIXTURES).expect("fixtures/") {
        let dir = dir.expect("entry").path();
        if !dir.is_dir() {
            continue;
        }
        for f in std::fs::read_dir(&dir).expect("fixture dir") {
            let p = f.expect("entry").path();
            let name = p.file_name().and_then(|n| n.to_str()).unwrap_or("");
            let shader = name.ends_with(".glsl") || name.ends_with(".frag");
            if shader && !name.ends_with(".common.glsl") && name != "common.glsl" {
                paths.push(p);
            }
        }
    }
    paths.sort();
    assert!(
        paths.len() > 50,
        "expected the fixtures, found {}",
        paths.len()
    );
    let mut out: Vec<Fixture> = paths
        .into_iter()
        .map(|p| {
            let beside = p.with_extension("common.glsl");
            let shared = p.with_file_name("common.glsl");
            let common = [beside, shared]
                .into_iter()
                .find(|c| c.exists())
                .map(|c| std::fs::read(c).expect("read common"));
            Fixture {
                name: p.strip_prefix(FIXTURES).unwrap().display().to_string(),
                user: std::fs::read(&p).expect("read fixture"),
                common,
            }
        })
        .collect();
    // The fuzzer's hand-written seeds: `fix`'s edge cases, some with a Common tab in front.
    let mut seeds: Vec<PathBuf> = std::fs::read_dir(SEEDS)
        .expect("fuzz/seeds/")
        .map(|e| e.expect("entry").path())
        .collect();
    seeds.sort();
    for p in seeds {
        let bytes = std::fs::read(&p).expect("read seed");
        let (common, user) = pipeline::split(&bytes);
        out.push(Fixture {
            name: format!("seeds/{}", p.file_name().unwrap().to_string_lossy()),
            user: user.to_vec(),
            common: common.map(<[u8]>::to_vec),
        });
    }
    out
}

/// What a mutation counts in: bytes (may split a UTF-8 character), GLSL-ish tokens (runs of
/// word characters, of spaces, or one punctuation byte), or lines. Whole tokens and lines keep
/// many mutants parseable, so the analysis and `fix` see them, not only the parser's errors.
#[derive(Debug, Clone, Copy)]
enum Unit {
    Byte,
    Token,
    Line,
}

/// One change to a byte string, in `unit`s. Positions are fractions of the number of units
/// (`u32::MAX` is the end), so one mutation means something for every fixture and shrinking
/// moves it to the start.
#[derive(Debug, Clone)]
enum Mutation {
    Delete {
        at: u32,
        len: usize,
    },
    /// A copy of `len` units from `from`, inserted at `to`.
    Duplicate {
        from: u32,
        len: usize,
        to: u32,
    },
    /// Two ranges exchange places (clipped so they do not overlap).
    Swap {
        a: u32,
        a_len: usize,
        b: u32,
        b_len: usize,
    },
    /// Two words (identifiers, swizzles, numbers) exchange places, whatever `unit` is: the
    /// mutant often still parses and means something else.
    SwapWords {
        a: u32,
        b: u32,
    },
}

/// The unit boundary `frac` names among `n + 1` boundaries (`0..=n`).
fn pos(frac: u32, n: usize) -> usize {
    ((n as u128 * u128::from(frac)) / u128::from(u32::MAX)) as usize
}

/// Byte offsets of the boundaries between units, first 0 and last `bytes.len()`.
fn boundaries(bytes: &[u8], unit: Unit) -> Vec<usize> {
    let n = bytes.len();
    let mut out = vec![0];
    out.extend((1..n).filter(|&i| match unit {
        Unit::Byte => true,
        Unit::Line => bytes[i - 1] == b'\n',
        Unit::Token => {
            let (c0, c1) = (class(bytes[i - 1]), class(bytes[i]));
            c0 != c1 || c1 == 2
        }
    }));
    if n > 0 {
        out.push(n);
    }
    out
}

/// 0: word bytes, 1: white space, 2: punctuation (each byte a token of its own).
fn class(b: u8) -> u8 {
    match b {
        b if b.is_ascii_alphanumeric() || b == b'_' || b == b'.' || b >= 0x80 => 0,
        b' ' | b'\t' | b'\r' | b'\n' => 1,
        _ => 2,
    }
}

/// Byte ranges of the words (runs of word bytes).
fn words(bytes: &[u8]) -> Vec<Range<usize>> {
    let cuts = boundaries(bytes, Unit::Token);
    cuts.windows(2)
        .filter(|w| class(bytes[w[0]]) == 0)
        .map(|w| w[0]..w[1])
        .collect()
}

fn mutation() -> impl Strategy<Value = (Unit, Mutation)> {
    let unit = prop_oneof![Just(Unit::Byte), Just(Unit::Token), Just(Unit::Line)];
    let len = || prop_oneof![6 => 1usize..4, 3 => 4usize..32, 1 => 32usize..1024];
    let m = prop_oneof![
        2 => (any::<u32>(), len()).prop_map(|(at, len)| Mutation::Delete { at, len }),
        2 => (any::<u32>(), len(), any::<u32>())
            .prop_map(|(from, len, to)| Mutation::Duplicate { from, len, to }),
        2 => (any::<u32>(), len(), any::<u32>(), len()).prop_map(|(a, a_len, b, b_len)| {
            Mutation::Swap {
                a,
                a_len,
                b,
                b_len,
            }
        }),
        2 => (any::<u32>(), any::<u32>()).prop_map(|(a, b)| Mutation::SwapWords { a, b }),
    ];
    (unit, m)
}

fn apply(bytes: &mut Vec<u8>, unit: Unit, m: &Mutation) {
    let cuts = boundaries(bytes, unit);
    let last = cuts.len() - 1;
    // `len` units on from boundary `frac`, as a byte range.
    let range = |frac: u32, len: usize| {
        let i = pos(frac, last);
        cuts[i]..cuts[(i + len).min(last)]
    };
    match *m {
        Mutation::Delete { at, len } => {
            bytes.drain(range(at, len));
        }
        Mutation::Duplicate { from, len, to } => {
            let copy = bytes[range(from, len)].to_vec();
            let to = cuts[pos(to, last)];
            bytes.splice(to..to, copy);
        }
        Mutation::SwapWords { a, b } => {
            let words = words(bytes);
            if words.len() > 1 {
                let last = words.len() - 1;
                let (a, b) = (&words[pos(a, last)], &words[pos(b, last)]);
                swap(bytes, a.clone(), b.clone());
            }
        }
        Mutation::Swap { a, a_len, b, b_len } => swap(bytes, range(a, a_len), range(b, b_len)),
    }
}

/// Exchanges two byte ranges; the earlier is clipped where the later starts.
fn swap(bytes: &mut Vec<u8>, mut a: Range<usize>, mut b: Range<usize>) {
    if b.start < a.start {
        std::mem::swap(&mut a, &mut b);
    }
    a.end = a.end.min(b.start);
    let mut out = Vec::with_capacity(bytes.len());
    out.extend_from_slice(&bytes[..a.start]);
    out.extend_from_slice(&bytes[b.clone()]);
    out.extend_from_slice(&bytes[a.end..b.start]);
    out.extend_from_slice(&bytes[a]);
    out.extend_from_slice(&bytes[b.end..]);
    *bytes = out;
}

fn cases() -> u32 {
    std::env::var("PROPTEST_CASES")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(64)
}

#[test]
fn every_fixture_checks_and_its_fix_is_a_fixed_point() {
    let mut changed = Vec::new();
    for f in fixtures() {
        let user = SourceFile::new(f.name.clone(), String::from_utf8(f.user).unwrap());
        let common = f
            .common
            .map(|c| SourceFile::new("common.glsl", String::from_utf8(c).unwrap()));
        let name = f.name.clone();
        let fixed = with_large_stack(move || {
            pipeline::check(&user, common.as_ref());
            [false, true].map(|unsafe_fixes| {
                pipeline::fix_round_trip(&user, common.as_ref(), unsafe_fixes).0
            })
        });
        for (unsafe_fixes, _) in [false, true].into_iter().zip(fixed).filter(|f| f.1) {
            changed.push((name.clone(), unsafe_fixes));
        }
    }
    // The property is only worth something if fixes happen.
    assert!(changed.len() >= 10, "only {changed:?} changed");
}

proptest! {
    #![proptest_config(ProptestConfig { cases: cases(), ..ProptestConfig::default() })]

    #[test]
    fn mutated_fixtures_never_break_check_or_fix(
        which in any::<Index>(),
        mutations in prop::collection::vec(mutation(), 1..3),
        mutate_common in prop::bool::weighted(0.2),
    ) {
        let all = fixtures();
        let f = which.get(&all);
        let (mut user, mut common) = (f.user.clone(), f.common.clone());
        let target = match common.as_mut() {
            Some(c) if mutate_common => c,
            _ => &mut user,
        };
        for (unit, m) in &mutations {
            apply(target, *unit, m);
        }
        let name = f.name.clone();
        with_large_stack(move || {
            let Some(user) = pipeline::load(&name, user) else { return };
            let common = match common.map(|c| pipeline::load("common.glsl", c)) {
                Some(None) => return,
                Some(Some(c)) => Some(c),
                None => None,
            };
            pipeline::check_and_fix(&user, common.as_ref());
        });
    }
}

#[test]
fn mutations_delete_copy_and_swap_units() {
    let at = |i: u32, of: u32| (u64::from(u32::MAX) * u64::from(i)).div_ceil(u64::from(of)) as u32;
    assert_eq!(pos(at(10, 10), 10), 10);
    assert_eq!(pos(at(3, 10), 10), 3);
    let base: Vec<u8> = b"0123456789".to_vec();
    let mut b = base.clone();
    apply(
        &mut b,
        Unit::Byte,
        &Mutation::Delete {
            at: at(2, 10),
            len: 3,
        },
    );
    assert_eq!(b, b"0156789");
    let mut b = base.clone();
    let dup = Mutation::Duplicate {
        from: 0,
        len: 2,
        to: u32::MAX,
    };
    apply(&mut b, Unit::Byte, &dup);
    assert_eq!(b, b"012345678901");
    let mut b = base.clone();
    let swap = Mutation::Swap {
        a: at(7, 10),
        a_len: 2,
        b: at(1, 10),
        b_len: 2,
    };
    apply(&mut b, Unit::Byte, &swap);
    assert_eq!(b, b"0783456129");
    // Overlapping ranges are clipped: the first ends where the second starts.
    let mut b = base.clone();
    let overlap = Mutation::Swap {
        a: at(1, 10),
        a_len: 4,
        b: at(3, 10),
        b_len: 1,
    };
    apply(&mut b, Unit::Byte, &overlap);
    assert_eq!(b, b"0312456789");

    let text = b"vec2 e = vec2(1.0,-1.0);\nreturn e.xyy;\n".to_vec();
    let tokens = boundaries(&text, Unit::Token);
    let words: Vec<&str> = tokens
        .windows(2)
        .map(|w| std::str::from_utf8(&text[w[0]..w[1]]).unwrap())
        .collect();
    assert_eq!(
        words,
        [
            "vec2", " ", "e", " ", "=", " ", "vec2", "(", "1.0", ",", "-", "1.0", ")", ";", "\n",
            "return", " ", "e.xyy", ";", "\n"
        ]
    );
    assert_eq!(boundaries(&text, Unit::Line), [0, 25, 39]);
    let mut b = text.clone();
    apply(&mut b, Unit::Line, &Mutation::Delete { at: 0, len: 1 });
    assert_eq!(b, b"return e.xyy;\n");
    let mut b = text.clone();
    apply(
        &mut b,
        Unit::Byte,
        &Mutation::SwapWords { a: 0, b: u32::MAX },
    );
    assert_eq!(b, b"e.xyy e = vec2(1.0,-1.0);\nreturn vec2;\n");
    assert_eq!(boundaries(b"", Unit::Token), [0]);
    let mut empty = Vec::new();
    apply(&mut empty, Unit::Token, &dup);
    assert!(empty.is_empty());
}
