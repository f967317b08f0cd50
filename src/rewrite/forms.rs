//! The estimator forms, one row each: where a form samples the SDF and how it weights each
//! sample (its stencil), what it costs, the order of its error, and its GLSL. This is the one
//! printer of the forms: `fix`'s loop rewrite (SN201) writes its loop with [`TetraLoop`],
//! `fix --estimator` and `measure` (its probes and the code it recommends) write every form
//! with [`body`], through [`crate::fix::estimator`].
//!
//! A new form is a variant of [`Estimator`] (and its pattern in the analysis), a row of
//! [`FORMS`], its arm in [`body`], and nothing else: `measure` reads the rows, and
//! `every_form_reads_back_as_its_row` proves that the printed code is the row's stencil as the
//! analysis reads it.

use crate::analysis::Estimator;

/// One sample of a form: its offset in units of the step `h`, and its weight in each
/// component of the unnormalized sum.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Tap {
    pub offset: [f64; 3],
    pub weight: [f64; 3],
}

/// One estimator form.
#[derive(Debug, Clone, Copy)]
pub struct Form {
    pub estimator: Estimator,
    /// Evaluations of the SDF per normal.
    pub samples: usize,
    /// Order of the truncation error in `h` (of the normal's direction).
    pub order: u32,
    /// Where it samples and how it weights each sample, in the order the printed code calls
    /// the SDF (the loop's in its iteration order). The central edge form's seventh sample
    /// (the centre) feeds the edge value only.
    pub stencil: &'static [Tap],
    /// The gain of the unnormalized sum over the gradient times `h` (see [`gradient_gain`]),
    /// as GLSL: `None` for 1.
    pub gain: Option<&'static str>,
}

/// The tetrahedron's vertex coefficient, `1/sqrt(3)` as the forms write it.
pub const TETRA_COEF: &str = "0.5773";
const K: f64 = 0.5773;

const fn tap(offset: [f64; 3], weight: [f64; 3]) -> Tap {
    Tap { offset, weight }
}

const fn tetra(v: [f64; 3]) -> Tap {
    let k = [K * v[0], K * v[1], K * v[2]];
    tap(k, k)
}

const X: [f64; 3] = [1.0, 0.0, 0.0];
const Y: [f64; 3] = [0.0, 1.0, 0.0];
const Z: [f64; 3] = [0.0, 0.0, 1.0];
const NX: [f64; 3] = [-1.0, 0.0, 0.0];
const NY: [f64; 3] = [0.0, -1.0, 0.0];
const NZ: [f64; 3] = [0.0, 0.0, -1.0];
const O: [f64; 3] = [0.0; 3];

const CENTRAL: [Tap; 6] = [
    tap(X, X),
    tap(NX, NX),
    tap(Y, Y),
    tap(NY, NY),
    tap(Z, Z),
    tap(NZ, NZ),
];

/// The vertex order the canonical bit formula of the loop visits, `i` = 0..3.
pub const CANONICAL_ORDER: [[i8; 3]; 4] = [[1, -1, -1], [-1, -1, 1], [-1, 1, -1], [1, 1, 1]];

/// The tetrahedron's vertices in the order the loop visits them ([`CANONICAL_ORDER`]): the
/// unrolled and the loop spelling of the form sum the same stencil.
const TETRAHEDRON: [Tap; 4] = {
    const fn vertex(i: usize) -> Tap {
        let v = CANONICAL_ORDER[i];
        tetra([v[0] as f64, v[1] as f64, v[2] as f64])
    }
    [vertex(0), vertex(1), vertex(2), vertex(3)]
};

/// Every form `measure` runs and `fix --estimator` writes, in report order.
pub const FORMS: [Form; 6] = [
    Form {
        estimator: Estimator::Forward,
        samples: 4,
        order: 1,
        stencil: &[tap(O, [-1.0; 3]), tap(X, X), tap(Y, Y), tap(Z, Z)],
        gain: None,
    },
    Form {
        estimator: Estimator::ReverseForward,
        samples: 4,
        order: 1,
        stencil: &[tap(O, [1.0; 3]), tap(NX, NX), tap(NY, NY), tap(NZ, NZ)],
        gain: None,
    },
    Form {
        estimator: Estimator::Central,
        samples: 6,
        order: 2,
        stencil: &CENTRAL,
        gain: Some("2.0"),
    },
    Form {
        estimator: Estimator::Tetrahedron,
        samples: 4,
        order: 1,
        stencil: &TETRAHEDRON,
        gain: Some("4.0 * 0.5773 * 0.5773"),
    },
    Form {
        estimator: Estimator::TetrahedronLoop,
        samples: 4,
        order: 1,
        stencil: &TETRAHEDRON,
        gain: Some("4.0 * 0.5773 * 0.5773"),
    },
    Form {
        estimator: Estimator::CentralEdge,
        samples: 7,
        order: 2,
        stencil: &[
            tap(NX, NX),
            tap(X, X),
            tap(NY, NY),
            tap(Y, Y),
            tap(NZ, NZ),
            tap(Z, Z),
            tap(O, O),
        ],
        gain: Some("2.0"),
    },
];

/// The row of `e` (`None` for the forms nothing generates: heightfields, unknown).
pub fn form(e: Estimator) -> Option<&'static Form> {
    FORMS.iter().find(|f| f.estimator == e)
}

/// What the unnormalized sum of form `e` with step `h` is, in units of the gradient: the
/// divisor that makes it one (`h` for the forward forms, `2h` central, `4 * 0.5773^2 * h`
/// for the tetrahedron, whose four vertices each contribute `0.5773^2 h` per axis).
pub fn gradient_gain(e: Estimator, h: &str) -> String {
    match form(e).and_then(|f| f.gain) {
        Some(g) => format!("{g} * {h}"),
        None => h.to_string(),
    }
}

/// How far the samples of a generated form lie from the point per unit of its step `h`.
pub fn distance_per_step(e: Estimator) -> f64 {
    form(e)
        .and_then(|f| {
            f.stencil
                .iter()
                .map(|t| t.offset.iter().map(|x| x * x).sum::<f64>().sqrt())
                .find(|l| *l > 0.0)
        })
        .unwrap_or(1.0)
}

/// The statements of an estimator reading the SDF through `sdf(position)` with offset scale
/// `h`, and the expressions for its (normalized) normal and, for `central_edge`, its edge
/// value. Locals are named with the prefix `v` (`sn_` in probes keeps them clear of the
/// user's macros; pasted code uses none unless a name is taken).
pub struct Body {
    /// Each statement as its lines, the first at the body's indentation and each further
    /// one with its depth below it (a loop's braces and body).
    pub statements: Vec<Vec<(usize, String)>>,
    pub normal: String,
    pub edge: Option<String>,
}

impl Body {
    /// The statements as lines, `indent` before each and `unit` once more per depth.
    pub fn lines(&self, indent: &str, unit: &str) -> Vec<String> {
        self.statements
            .iter()
            .flatten()
            .map(|(depth, text)| format!("{indent}{}{text}", unit.repeat(*depth)))
            .collect()
    }
}

/// The locals a [`Body`] declares (before the prefix): what a prefix must keep clear of the
/// names the SDF call and the parameters use.
pub const LOCALS: [&str; 5] = ["d", "n", "e", "k", "i"];

/// The statements of form `e` at position `p` (GLSL text, the user's parameter name in pasted
/// code) with step `h`, loops starting at `zero`, locals prefixed with `v`.
pub fn body(
    e: Estimator,
    sdf: &dyn Fn(&str) -> String,
    p: &str,
    h: &str,
    zero: &str,
    v: &str,
) -> Body {
    let s = |pos: &str| sdf(pos);
    let one = |text: String| vec![(0, text)];
    match e {
        Estimator::Forward => Body {
            statements: vec![
                one(format!("float {v}d = {};", s(p))),
                one(format!(
                    "vec3 {v}n = vec3({}, {}, {}) - {v}d;",
                    s(&format!("{p} + vec3({h}, 0.0, 0.0)")),
                    s(&format!("{p} + vec3(0.0, {h}, 0.0)")),
                    s(&format!("{p} + vec3(0.0, 0.0, {h})")),
                )),
            ],
            normal: format!("normalize({v}n)"),
            edge: None,
        },
        Estimator::ReverseForward => Body {
            statements: vec![one(format!("vec2 {v}e = vec2({h}, 0.0);"))],
            normal: format!(
                "normalize({} - vec3({}, {}, {}))",
                s(p),
                s(&format!("{p} - {v}e.xyy")),
                s(&format!("{p} - {v}e.yxy")),
                s(&format!("{p} - {v}e.yyx")),
            ),
            edge: None,
        },
        Estimator::Central => Body {
            statements: vec![one(format!("vec2 {v}e = vec2({h}, 0.0);"))],
            normal: format!(
                "normalize(vec3({} - {}, {} - {}, {} - {}))",
                s(&format!("{p} + {v}e.xyy")),
                s(&format!("{p} - {v}e.xyy")),
                s(&format!("{p} + {v}e.yxy")),
                s(&format!("{p} - {v}e.yxy")),
                s(&format!("{p} + {v}e.yyx")),
                s(&format!("{p} - {v}e.yyx")),
            ),
            edge: None,
        },
        Estimator::Tetrahedron => Body {
            statements: vec![one(format!("vec2 {v}k = vec2(1.0, -1.0) * {TETRA_COEF};"))],
            normal: format!(
                "normalize({v}k.xyy * {} + {v}k.yyx * {} + {v}k.yxy * {} + {v}k.xxx * {})",
                s(&format!("{p} + {v}k.xyy * {h}")),
                s(&format!("{p} + {v}k.yyx * {h}")),
                s(&format!("{p} + {v}k.yxy * {h}")),
                s(&format!("{p} + {v}k.xxx * {h}")),
            ),
            edge: None,
        },
        Estimator::TetrahedronLoop => {
            let (acc, idx, dir) = (format!("{v}n"), format!("{v}i"), format!("{v}e"));
            let lines = TetraLoop {
                acc: &acc,
                index: &idx,
                dir: &dir,
                zero,
                masks: None,
                coef: Some(TETRA_COEF),
                sample: &|e| sdf(&format!("{p}+{e}*{h}")),
            }
            .lines();
            Body {
                statements: vec![lines],
                normal: format!("normalize({acc})"),
                edge: None,
            }
        }
        // Not measured (not in `measure`'s forms): a heightfield normal needs a heightfield
        // scene.
        Estimator::CentralEdge | Estimator::Unknown | Estimator::Heightfield => Body {
            statements: vec![
                one(format!("vec2 {v}e = vec2({h}, 0.0);")),
                one(format!(
                    "float {v}d1 = {}, {v}d2 = {};",
                    s(&format!("{p} - {v}e.xyy")),
                    s(&format!("{p} + {v}e.xyy"))
                )),
                one(format!(
                    "float {v}d3 = {}, {v}d4 = {};",
                    s(&format!("{p} - {v}e.yxy")),
                    s(&format!("{p} + {v}e.yxy"))
                )),
                one(format!(
                    "float {v}d5 = {}, {v}d6 = {};",
                    s(&format!("{p} - {v}e.yyx")),
                    s(&format!("{p} + {v}e.yyx"))
                )),
                one(format!("float {v}d = {};", s(p))),
            ],
            normal: format!("normalize(vec3({v}d2 - {v}d1, {v}d4 - {v}d3, {v}d6 - {v}d5))"),
            edge: Some(format!(
                "abs({v}d - 0.5 * ({v}d2 + {v}d1)) + abs({v}d - 0.5 * ({v}d4 + {v}d3)) + abs({v}d - 0.5 * ({v}d6 + {v}d5))"
            )),
        },
    }
}

/// The anti-inlining tetrahedron loop: the one spelling of it, which `fix` writes in place
/// of an unrolled sum (with the user's names, order and weight factor) and the generated
/// forms print:
///
/// ```text
/// vec3 n = vec3(0.0);
/// for( int i=ZERO; i<4; i++ )
/// {
///     vec3 e = 0.5773*(2.0*vec3((((i+3)>>1)&1),((i>>1)&1),(i&1))-1.0);
///     n += e*map(p+e*h);
/// }
/// ```
pub struct TetraLoop<'a> {
    /// The accumulator, the loop index and the vertex direction.
    pub acc: &'a str,
    pub index: &'a str,
    pub dir: &'a str,
    /// What the loop starts at (the runtime-zero macro).
    pub zero: &'a str,
    /// The order of the vertices: bit masks where component `c` of vertex `i` is
    /// `(masks[c] >> i) & 1` (see [`masks`]); `None` for [`CANONICAL_ORDER`].
    pub masks: Option<[u32; 3]>,
    /// The factor the direction carries besides the vertex's signs (its weight in the sum).
    pub coef: Option<&'a str>,
    /// The SDF sample written with the direction's name: `|e| format!("map(p+{e}*h)")`.
    pub sample: &'a dyn Fn(&str) -> String,
}

impl TetraLoop<'_> {
    /// The loop's lines with their depth: the accumulator's declaration, the loop and its
    /// body (the sum is then the accumulator).
    pub fn lines(&self) -> Vec<(usize, String)> {
        let (acc, idx, dir) = (self.acc, self.index, self.dir);
        let bits = match self.masks {
            None => format!("(((({idx}+3)>>1)&1),(({idx}>>1)&1),({idx}&1))"),
            Some([x, y, z]) => format!("((({x}>>{idx})&1),(({y}>>{idx})&1),(({z}>>{idx})&1))"),
        };
        let vertex = format!("2.0*vec3{bits}-1.0");
        let init = match self.coef {
            Some(c) => format!("{c}*({vertex})"),
            None => vertex,
        };
        vec![
            (0, format!("vec3 {acc} = vec3(0.0);")),
            (
                0,
                format!("for( int {idx}={}; {idx}<4; {idx}++ )", self.zero),
            ),
            (0, "{".to_string()),
            (1, format!("vec3 {dir} = {init};")),
            (1, format!("{acc} += {dir}*{};", (self.sample)(dir))),
            (0, "}".to_string()),
        ]
    }
}

/// Bit masks reproducing `order` (see [`TetraLoop::masks`]).
pub fn masks(order: &[[i8; 3]]) -> [u32; 3] {
    let mut m = [0u32; 3];
    for (i, v) in order.iter().enumerate() {
        for c in 0..3 {
            if v[c] > 0 {
                m[c] |= 1 << i;
            }
        }
    }
    m
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The vertex the canonical formula gives for index `i`, as GLSL computes it.
    fn canonical(i: i32) -> [i8; 3] {
        let b = [((i + 3) >> 1) & 1, (i >> 1) & 1, i & 1];
        b.map(|x| (2 * x - 1) as i8)
    }

    #[test]
    fn the_canonical_formula_visits_the_canonical_order() {
        for (i, v) in CANONICAL_ORDER.iter().enumerate() {
            assert_eq!(canonical(i as i32), *v);
        }
        let m = masks(&CANONICAL_ORDER);
        for (i, v) in CANONICAL_ORDER.iter().enumerate() {
            for c in 0..3 {
                assert_eq!((m[c] >> i) & 1 == 1, v[c] > 0);
            }
        }
    }

    #[test]
    fn rows_agree_with_their_costs() {
        for f in FORMS {
            assert_eq!(f.stencil.len(), f.samples, "{:?}", f.estimator);
            let b = body(f.estimator, &|q| format!("map({q})"), "p", "h", "Z", "");
            let code = b.lines("", "    ").concat() + &b.normal + b.edge.as_deref().unwrap_or("");
            let calls = code.matches("map(").count();
            let expected = if f.estimator == Estimator::TetrahedronLoop {
                1
            } else {
                f.samples
            };
            assert_eq!(calls, expected, "{:?}", f.estimator);
        }
        assert!((distance_per_step(Estimator::Tetrahedron) - 0.5773 * 3f64.sqrt()).abs() < 1e-12);
        assert_eq!(distance_per_step(Estimator::Central), 1.0);
        assert_eq!(gradient_gain(Estimator::Central, "h"), "2.0 * h");
        assert_eq!(gradient_gain(Estimator::Forward, "eps"), "eps");
    }

    /// Each row's printed code, read by the analysis, is that row's form with that row's
    /// stencil (offsets and weights up to one positive scale each, in call order): a new
    /// row whose code and stencil disagree, or that the analysis does not recognise, fails
    /// here.
    #[test]
    fn every_form_reads_back_as_its_row() {
        for f in FORMS {
            let b = body(f.estimator, &|q| format!("map({q})"), "p", "h", "ZERO", "");
            let mut src = String::from(
                "#define ZERO (min(iFrame,0))\nfloat edge;\nfloat map(vec3 p) { return length(p) - 1.0; }\nvec3 calcNormal(vec3 p) {\n    const float h = 0.001;\n",
            );
            for l in b.lines("    ", "    ") {
                src.push_str(&l);
                src.push('\n');
            }
            if let Some(e) = &b.edge {
                src.push_str(&format!("    edge = {e};\n"));
            }
            src.push_str(&format!("    return {};\n}}\n", b.normal));
            let file = crate::source::SourceFile::new("form.glsl", src.as_str());
            let unit = crate::parse::parse(crate::source::compose::compose(&file, None))
                .unwrap_or_else(|e| panic!("{e:?}\n{src}"));
            let analysis = crate::analysis::analyze(&unit);
            let [n] = analysis.normals.as_slice() else {
                panic!(
                    "{:?}: {} normals\n{src}",
                    f.estimator,
                    analysis.normals.len()
                );
            };
            assert_eq!(n.estimator, f.estimator, "{src}");
            let taps = &n.geometry.taps;
            let judged: Vec<&Tap> = f.stencil.iter().filter(|t| t.weight != [0.0; 3]).collect();
            assert_eq!(taps.len(), judged.len(), "{:?}: {taps:?}", f.estimator);
            // One positive scale for the offsets and one for the weights.
            let total = |v: &mut dyn Iterator<Item = f64>| v.map(f64::abs).sum::<f64>();
            let so = total(&mut taps.iter().flat_map(|t| t.k))
                / total(&mut judged.iter().flat_map(|t| t.offset));
            let sw = total(&mut taps.iter().flat_map(|t| t.weight))
                / total(&mut judged.iter().flat_map(|t| t.weight));
            for (t, want) in taps.iter().zip(&judged) {
                for c in 0..3 {
                    let close = |x: f64, y: f64| (x - y).abs() <= 1e-6 * y.abs().max(1.0);
                    assert!(
                        close(t.k[c], so * want.offset[c]),
                        "{:?} offset {t:?} vs {want:?}",
                        f.estimator
                    );
                    assert!(
                        close(t.weight[c], sw * want.weight[c]),
                        "{:?} weight {t:?} vs {want:?}",
                        f.estimator
                    );
                }
            }
        }
    }
}
