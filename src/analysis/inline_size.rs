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
    defined: Vec<&'p str>,
}

impl<'p> InlineSizes<'p> {
    pub fn new(prog: &'p Program<'_>) -> InlineSizes<'p> {
        let mut callees: HashMap<&str, Vec<&str>> = HashMap::new();
        for (callee, sites) in &prog.calls {
            for site in sites {
                callees
                    .entry(site.caller.as_str())
                    .or_default()
                    .push(callee.as_str());
            }
        }
        let defined = prog
            .functions
            .iter()
            .filter(|f| f.def.is_some())
            .map(|f| f.name.as_str())
            .collect();
        InlineSizes { callees, defined }
    }

    /// Calls in `function` once every user function it reaches is inlined (0 for a function
    /// that is not defined). Overloads share a name and are counted as the sum of their bodies,
    /// which over-counts only files that overload a function the SDF calls.
    pub fn of(&self, function: &str) -> usize {
        let mut memo = HashMap::new();
        self.size(function, &mut memo, 0)
    }

    fn size<'a>(&'a self, f: &'a str, memo: &mut HashMap<&'a str, usize>, depth: usize) -> usize {
        if let Some(&n) = memo.get(f) {
            return n;
        }
        // GLSL forbids recursion; a file that has it anyway (it will not compile) must not hang.
        if depth > 64 {
            return 0;
        }
        let n = self.callees.get(f).map_or(0, |calls| {
            calls
                .iter()
                .map(|&c| {
                    1 + if c != f && self.defined.contains(&c) {
                        self.size(c, memo, depth + 1)
                    } else {
                        0
                    }
                })
                .sum()
        });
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
}
