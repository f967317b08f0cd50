//! Polynomials over symbolic atoms: the values of the symbolic interpreter.
//!
//! A normal estimator is linear in its SDF samples and its offsets are a scalar epsilon times
//! constant vectors; exact polynomials over atoms (position components, samples, parameters)
//! make both facts checkable without guessing at source patterns. Exponents may be negative so
//! that dividing by an epsilon stays exact.

use std::collections::BTreeMap;

/// Index of an atom in an [`Atoms`] table.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub struct AtomId(pub u32);

/// What an atom stands for.
#[derive(Debug, Clone, PartialEq)]
pub enum Atom {
    /// Component `comp` of vector parameter `param` (the candidate evaluation positions).
    Position { param: usize, comp: u8 },
    /// The distance read from SDF sample `index`.
    Sample(usize),
    /// A scalar (or a component of a vector) parameter of the function: `t`, `eps`, `n.x`.
    Param(String),
    /// A uniform or a global variable that code can change: `iTime`, `gEps`.
    Global(String),
    /// Anything the interpreter does not model (a non-linear built-in of a symbolic value, a
    /// user function call that is not a sample), named by its source text.
    Opaque {
        text: String,
        uses_position: bool,
        uses_samples: bool,
    },
}

/// The atoms of one function's interpretation.
#[derive(Debug, Default, Clone)]
pub struct Atoms {
    atoms: Vec<Atom>,
}

impl Atoms {
    pub fn intern(&mut self, atom: Atom) -> AtomId {
        if let Some(i) = self.atoms.iter().position(|a| *a == atom) {
            return AtomId(i as u32);
        }
        self.atoms.push(atom);
        AtomId(self.atoms.len() as u32 - 1)
    }

    /// How many atoms there are: every atom interned later has an id at least this.
    pub fn len(&self) -> usize {
        self.atoms.len()
    }

    pub fn is_empty(&self) -> bool {
        self.atoms.is_empty()
    }

    pub fn find(&self, atom: &Atom) -> Option<AtomId> {
        self.atoms
            .iter()
            .position(|a| a == atom)
            .map(|i| AtomId(i as u32))
    }

    pub fn get(&self, id: AtomId) -> &Atom {
        &self.atoms[id.0 as usize]
    }

    pub fn is_sample(&self, id: AtomId) -> Option<usize> {
        match self.get(id) {
            Atom::Sample(i) => Some(*i),
            _ => None,
        }
    }

    pub fn uses_position(&self, id: AtomId) -> bool {
        match self.get(id) {
            Atom::Position { .. } => true,
            Atom::Opaque { uses_position, .. } => *uses_position,
            _ => false,
        }
    }

    pub fn uses_samples(&self, id: AtomId) -> bool {
        match self.get(id) {
            Atom::Sample(_) => true,
            Atom::Opaque { uses_samples, .. } => *uses_samples,
            _ => false,
        }
    }

    /// How an atom reads in an expression the tool prints.
    pub fn name(&self, id: AtomId) -> String {
        match self.get(id) {
            Atom::Position { param, comp } => {
                format!("p{param}.{}", ["x", "y", "z", "w"][*comp as usize])
            }
            Atom::Sample(i) => format!("s{i}"),
            Atom::Param(n) | Atom::Global(n) => n.clone(),
            Atom::Opaque { text, .. } => {
                if text
                    .chars()
                    .all(|c| c.is_alphanumeric() || c == '_' || c == '.')
                {
                    text.clone()
                } else {
                    format!("({text})")
                }
            }
        }
    }
}

/// A product of atoms with integer exponents, sorted by atom.
#[derive(Debug, Clone, PartialEq, Eq, PartialOrd, Ord, Hash, Default)]
pub struct Monomial(pub Vec<(AtomId, i32)>);

impl Monomial {
    pub fn one() -> Monomial {
        Monomial(Vec::new())
    }

    pub fn atom(id: AtomId) -> Monomial {
        Monomial(vec![(id, 1)])
    }

    pub fn is_one(&self) -> bool {
        self.0.is_empty()
    }

    fn mul(&self, other: &Monomial) -> Monomial {
        let mut map: BTreeMap<AtomId, i32> = self.0.iter().copied().collect();
        for &(a, e) in &other.0 {
            *map.entry(a).or_insert(0) += e;
        }
        Monomial(map.into_iter().filter(|&(_, e)| e != 0).collect())
    }

    fn inverse(&self) -> Monomial {
        Monomial(self.0.iter().map(|&(a, e)| (a, -e)).collect())
    }

    pub fn atoms(&self) -> impl Iterator<Item = AtomId> + '_ {
        self.0.iter().map(|&(a, _)| a)
    }
}

/// Beyond this many terms a value is not an estimator's arithmetic; the interpreter gives up on
/// it (makes it opaque) rather than growing without bound.
pub const MAX_TERMS: usize = 64;

/// A polynomial: a sum of coefficient × monomial, with no zero coefficients.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Poly {
    terms: Vec<(Monomial, f64)>,
}

impl Poly {
    pub fn zero() -> Poly {
        Poly::default()
    }

    pub fn constant(c: f64) -> Poly {
        if c == 0.0 {
            Poly::zero()
        } else {
            Poly {
                terms: vec![(Monomial::one(), c)],
            }
        }
    }

    pub fn from_term(m: Monomial, c: f64) -> Poly {
        if c == 0.0 {
            Poly::zero()
        } else {
            Poly {
                terms: vec![(m, c)],
            }
        }
    }

    pub fn atom(id: AtomId) -> Poly {
        Poly {
            terms: vec![(Monomial::atom(id), 1.0)],
        }
    }

    pub fn terms(&self) -> &[(Monomial, f64)] {
        &self.terms
    }

    pub fn is_zero(&self) -> bool {
        self.terms.is_empty()
    }

    /// The value when the polynomial has no atoms.
    pub fn as_const(&self) -> Option<f64> {
        match self.terms.as_slice() {
            [] => Some(0.0),
            [(m, c)] if m.is_one() => Some(*c),
            _ => None,
        }
    }

    /// The atom when the polynomial is exactly one atom (coefficient 1, power 1).
    pub fn single_atom(&self) -> Option<AtomId> {
        match self.terms.as_slice() {
            [(m, c)] if *c == 1.0 => match m.0.as_slice() {
                [(a, 1)] => Some(*a),
                _ => None,
            },
            _ => None,
        }
    }

    pub fn single_term(&self) -> Option<(&Monomial, f64)> {
        match self.terms.as_slice() {
            [(m, c)] => Some((m, *c)),
            _ => None,
        }
    }

    fn from_map(map: BTreeMap<Monomial, f64>) -> Option<Poly> {
        let terms: Vec<_> = map.into_iter().filter(|(_, c)| *c != 0.0).collect();
        (terms.len() <= MAX_TERMS).then_some(Poly { terms })
    }

    pub fn add(&self, other: &Poly) -> Option<Poly> {
        let mut map: BTreeMap<Monomial, f64> = self.terms.iter().cloned().collect();
        for (m, c) in &other.terms {
            *map.entry(m.clone()).or_insert(0.0) += c;
        }
        Poly::from_map(map)
    }

    pub fn scale(&self, k: f64) -> Poly {
        if k == 0.0 {
            return Poly::zero();
        }
        Poly {
            terms: self.terms.iter().map(|(m, c)| (m.clone(), c * k)).collect(),
        }
    }

    pub fn neg(&self) -> Poly {
        self.scale(-1.0)
    }

    pub fn sub(&self, other: &Poly) -> Option<Poly> {
        self.add(&other.neg())
    }

    pub fn mul(&self, other: &Poly) -> Option<Poly> {
        if self.terms.len() * other.terms.len() > MAX_TERMS * 4 {
            return None;
        }
        let mut map: BTreeMap<Monomial, f64> = BTreeMap::new();
        for (ma, ca) in &self.terms {
            for (mb, cb) in &other.terms {
                *map.entry(ma.mul(mb)).or_insert(0.0) += ca * cb;
            }
        }
        Poly::from_map(map)
    }

    /// Exact division when the divisor is a single term; `None` otherwise.
    pub fn div(&self, other: &Poly) -> Option<Poly> {
        let (m, c) = other.single_term()?;
        if c == 0.0 {
            return None;
        }
        let inv = Poly {
            terms: vec![(m.inverse(), 1.0 / c)],
        };
        self.mul(&inv)
    }

    pub fn atoms(&self) -> impl Iterator<Item = AtomId> + '_ {
        self.terms.iter().flat_map(|(m, _)| m.atoms())
    }

    pub fn any_atom(&self, pred: impl Fn(AtomId) -> bool) -> bool {
        self.atoms().any(pred)
    }

    /// `Some(k)` when `self == k * other` exactly (up to rounding), for non-zero `other`.
    pub fn ratio_to(&self, other: &Poly) -> Option<f64> {
        if other.is_zero() {
            return None;
        }
        if self.is_zero() {
            return Some(0.0);
        }
        if self.terms.len() != other.terms.len() {
            return None;
        }
        let k = self.terms[0].1 / other.terms[0].1;
        for ((ma, ca), (mb, cb)) in self.terms.iter().zip(&other.terms) {
            if ma != mb || !approx_eq(*ca, k * cb) {
                return None;
            }
        }
        Some(k)
    }

    /// Value with every atom replaced by `value_of(atom)`.
    pub fn eval(&self, value_of: &impl Fn(AtomId) -> f64) -> f64 {
        self.terms
            .iter()
            .map(|(m, c)| {
                c * m
                    .0
                    .iter()
                    .map(|&(a, e)| value_of(a).powi(e))
                    .product::<f64>()
            })
            .sum()
    }

    /// Readable rendering: `0.001*t`, `eps`, `0.5*(a+b)`.
    pub fn render(&self, atoms: &Atoms) -> String {
        if self.terms.is_empty() {
            return "0".into();
        }
        let mut out = String::new();
        for (i, (m, c)) in self.terms.iter().enumerate() {
            let (sign, mag) = if *c < 0.0 { ("-", -c) } else { ("+", *c) };
            if i > 0 || sign == "-" {
                out.push_str(sign);
            }
            let mut factors = Vec::new();
            if m.is_one() || !approx_eq(mag, 1.0) {
                factors.push(format_number(mag));
            }
            for &(a, e) in &m.0 {
                let name = atoms.name(a);
                match e {
                    1 => factors.push(name),
                    -1 => {
                        let last = factors.pop().unwrap_or_else(|| "1".into());
                        factors.push(format!("{last}/{name}"));
                    }
                    e => factors.push(format!("pow({name},{e})")),
                }
            }
            out.push_str(&factors.join("*"));
        }
        out
    }
}

pub fn approx_eq(a: f64, b: f64) -> bool {
    (a - b).abs() <= 1e-9 * a.abs().max(b.abs()).max(1e-30)
}

/// A number as messages and the written GLSL show it (the one writer, [`crate::glsl::float`]).
pub use crate::glsl::float::number as format_number;

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn polynomial_arithmetic_is_exact() {
        let mut atoms = Atoms::default();
        let t = Poly::atom(atoms.intern(Atom::Param("t".into())));
        let h = t.scale(0.001);
        let e = h.mul(&Poly::constant(0.5773)).unwrap();
        assert_eq!(e.ratio_to(&t), Some(0.001 * 0.5773));
        let back = e.div(&h).unwrap();
        assert!(approx_eq(back.as_const().unwrap(), 0.5773));
        assert_eq!(h.render(&atoms), "0.001*t");
        let sum = t.add(&t.neg()).unwrap();
        assert!(sum.is_zero());
    }

    #[test]
    fn division_by_a_sum_is_refused() {
        let mut atoms = Atoms::default();
        let a = Poly::atom(atoms.intern(Atom::Param("a".into())));
        let b = Poly::constant(1.0).add(&a).unwrap();
        assert!(a.div(&b).is_none());
    }
}
