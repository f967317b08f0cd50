//! How big a function becomes once the shader compiler has inlined everything it calls, in
//! calls: each call site counts one, and a call of a user function also counts that function's
//! own inlined size. GPU compilers inline every user function, so this is a size of the code
//! the driver compiles that can be read from the source alone (loops are counted once, as
//! written: a compiler that does not unroll them compiles their body once).
//!
//! SN201 and `measure` read it for the SDF: an unrolled tetrahedron holds four inlined copies
//! of it, the loop form one, and whether that difference shows in compile time depends on how
//! big one copy is (see `rules::unrolled_tetrahedron`).

use std::collections::HashMap;

use super::Program;

/// Inlined call counts of user functions, computed once per program.
pub struct InlineSizes<'p> {
    /// Per caller, the names of the functions each of its call sites calls.
    callees: HashMap<&'p str, Vec<&'p str>>,
    prog: &'p Program<'p>,
}

impl<'p> InlineSizes<'p> {
    pub fn new(prog: &'p Program<'p>) -> InlineSizes<'p> {
        let mut callees: HashMap<&str, Vec<&str>> = HashMap::new();
        for (callee, sites) in &prog.calls {
            for site in sites {
                callees
                    .entry(site.caller.as_str())
                    .or_default()
                    .push(callee.as_str());
            }
        }
        InlineSizes { callees, prog }
    }

    /// Calls in `function` once every user function it reaches is inlined (0 for a function
    /// that is not defined). Overloads share a name and are counted as the sum of their bodies,
    /// which over-counts only files that overload a function the SDF calls.
    pub fn of(&self, function: &str) -> usize {
        let mut memo = HashMap::new();
        let mut stack = Vec::new();
        self.size(function, &mut memo, &mut stack)
    }

    /// Each function is sized once (`memo`). GLSL forbids recursion; a file that has it anyway
    /// (it will not compile) counts a call back into a function being sized as one call, so
    /// the walk stays linear and the sum cannot overflow.
    fn size<'a>(
        &'a self,
        f: &'a str,
        memo: &mut HashMap<&'a str, usize>,
        stack: &mut Vec<&'a str>,
    ) -> usize {
        if let Some(&n) = memo.get(f) {
            return n;
        }
        stack.push(f);
        let n = self.callees.get(f).map_or(0, |calls| {
            calls.iter().fold(0usize, |sum, &c| {
                // A prototype without a body also counts as a user function here; it has no
                // call sites of its own, so it adds nothing past its call.
                let inlined = if self.prog.is_user_function(c) && !stack.contains(&c) {
                    self.size(c, memo, stack)
                } else {
                    0
                };
                sum.saturating_add(1).saturating_add(inlined)
            })
        });
        stack.pop();
        memo.insert(f, n);
        n
    }
}

#[cfg(test)]
mod tests {
    use super::InlineSizes;
    use crate::analysis::Program;
    use crate::parse;
    use crate::source::{compose::compose, SourceFile};

    fn sizes(text: &str, f: &str) -> usize {
        let file = SourceFile::new("t.glsl", text);
        let unit = parse::parse(compose(&file, None)).unwrap();
        let prog = Program::new(&unit);
        InlineSizes::new(&prog).of(f)
    }

    #[test]
    fn a_call_of_a_user_function_counts_its_body() {
        let text = "float sdBox(vec3 p, vec3 b) { vec3 q = abs(p) - b; return length(max(q, 0.0)) + min(max(q.x, max(q.y, q.z)), 0.0); }\n\
                    float map(vec3 p) { return min(sdBox(p, vec3(1.0)), sdBox(p - 2.0, vec3(0.5))); }\n";
        // sdBox: abs, length, max, min, max, max = 6 calls.
        assert_eq!(sizes(text, "sdBox"), 6);
        // map: min + 2 x (1 + 6).
        assert_eq!(sizes(text, "map"), 15);
        assert_eq!(sizes(text, "nothere"), 0);
    }

    #[test]
    fn a_prototype_adds_its_definition_or_nothing() {
        // Declared ahead and defined later: the call counts the later body.
        let ahead = "float f(vec3 p);\nfloat map(vec3 p) { return f(p); }\n\
                     float f(vec3 p) { return length(p); }\n";
        assert_eq!(sizes(ahead, "map"), 2);
        // Declared and never defined (it will not link): the call alone.
        let never = "float f(vec3 p);\nfloat map(vec3 p) { return f(p) + sin(p.x); }\n";
        assert_eq!(sizes(never, "map"), 2);
        assert_eq!(sizes(never, "f"), 0);
    }

    #[test]
    fn recursion_and_doubling_chains_neither_hang_nor_overflow() {
        // Each of 80 functions calls the next twice (2^80 calls once inlined: the count
        // saturates) and the last calls the first (recursion, not GLSL). This panicked with
        // "attempt to add with overflow" in a mutated fixture.
        let mut text = String::new();
        for i in 0..80 {
            let next = (i + 1) % 80;
            text.push_str(&format!(
                "float f{i}(vec3 p) {{ return f{next}(p) + f{next}(p * 2.0); }}\n"
            ));
        }
        assert_eq!(sizes(&text, "f0"), usize::MAX);
        // Without the doubling, the cycle back to f0 counts as one call.
        let ring: String = (0..3)
            .map(|i| format!("float g{i}(vec3 p) {{ return g{}(p); }}\n", (i + 1) % 3))
            .collect();
        assert_eq!(sizes(&ring, "g0"), 3);
    }
}
