//! Whether a module takes a derivative where WGSL's uniformity analysis would forbid it: the
//! one question behind `diagnostic(off, derivative_uniformity);` in the WGSL `emit` writes.
//!
//! WGSL requires implicit-LOD sampling (`textureSample`, `textureSampleBias`, ...) and the
//! derivative builtins (`dpdx`, `fwidth`, ...) to run in uniform control flow, and every WebGPU
//! compiler enforces it (Tint, in Chrome, rejects the module). naga's own validator carries the
//! analysis but has the fragment-stage requirements switched off, so it cannot answer. This is
//! that analysis, on naga's IR, shaped like the WGSL specification's: each value is uniform,
//! non-uniform, or depends on some of its function's parameters; control flow is non-uniform
//! inside a branch or loop whose condition is, and after a `return`, `break` or `continue`
//! taken in non-uniform control flow (up to where the invocations meet again); and each
//! function is summed up for its callers (does it take a derivative, under what condition on
//! its parameters; what its result and its pointer parameters' contents depend on).
//!
//! The sources of non-uniformity are WGSL's: the entry point's inputs (the pixel position),
//! module-scope `private` variables (the GLSL front end keeps `gl_FragCoord` and every global
//! GLSL variable there), read-write storage, and the results of implicit-LOD sampling,
//! derivatives and atomics. Uniform blocks, constants, textures and samplers are uniform.
//! Local variables follow what is stored in them, flow-sensitively (a store in non-uniform
//! control flow makes the variable non-uniform), as the specification's do.
//!
//! Where the analysis cannot follow something it takes the non-uniform side, so an error it
//! misses is one Tint would miss too: the question is asked to decide whether the module may
//! go without the directive, and a needless directive costs nothing but its line.

use naga::{
    AddressSpace, Block, Expression, Function, Handle, Module, SampleLevel, Span, Statement,
};

/// What a value or the control flow depends on: bit 0 is "non-uniform", bit `i + 1` is
/// "whatever parameter `i` of the function is".
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
struct Taint(u64);

const UNIFORM: Taint = Taint(0);
const NON_UNIFORM: Taint = Taint(1);

impl Taint {
    fn param(i: usize) -> Taint {
        if i < 63 {
            Taint(1 << (i + 1))
        } else {
            NON_UNIFORM
        }
    }

    fn non_uniform(self) -> bool {
        self.0 & 1 != 0
    }

    fn params(self) -> impl Iterator<Item = usize> {
        (0..63).filter(move |i| self.0 & (1 << (i + 1)) != 0)
    }
}

impl std::ops::BitOr for Taint {
    type Output = Taint;
    fn bitor(self, o: Taint) -> Taint {
        Taint(self.0 | o.0)
    }
}

impl std::ops::BitOrAssign for Taint {
    fn bitor_assign(&mut self, o: Taint) {
        self.0 |= o.0;
    }
}

/// A function as its callers see it.
#[derive(Debug, Clone, Default)]
struct Summary {
    /// It takes a derivative in control flow that depends only on these parameters (the call
    /// site must be uniform, and so must they); `None` when it takes none that way.
    requires: Option<Taint>,
    /// The derivative behind `requires`: the function that takes it, and what it does.
    origin: Option<(String, String)>,
    /// What its result depends on.
    result: Taint,
    /// For each parameter (pointers only matter): what the pointee holds when it returns.
    pointees: Vec<Taint>,
}

/// Where a walk may leave a block early, by kind: the control flow's taint at each.
#[derive(Debug, Clone, Copy, Default)]
struct Exits {
    returns: Taint,
    breaks: Taint,
    continues: Taint,
}

impl Exits {
    fn all(&self) -> Taint {
        self.returns | self.breaks | self.continues
    }
}

impl std::ops::BitOrAssign for Exits {
    fn bitor_assign(&mut self, o: Exits) {
        self.returns |= o.returns;
        self.breaks |= o.breaks;
        self.continues |= o.continues;
    }
}

/// What the contents of the function's variables and pointer arguments depend on.
#[derive(Debug, Clone, PartialEq, Eq)]
struct Cells {
    locals: Vec<Taint>,
    args: Vec<Taint>,
}

impl Cells {
    fn join(&mut self, o: &Cells) {
        for (a, b) in self.locals.iter_mut().zip(&o.locals) {
            *a |= *b;
        }
        for (a, b) in self.args.iter_mut().zip(&o.args) {
            *a |= *b;
        }
    }
}

/// The place a pointer expression points into.
#[derive(Debug, Clone, Copy)]
enum Root {
    Local(usize),
    Arg(usize),
    /// A module-scope variable, uniform when read or not.
    Global(bool),
    Unknown,
}

/// A derivative taken in control flow WGSL cannot prove uniform.
#[derive(Debug, Clone, PartialEq)]
pub struct Found {
    /// The function that takes it, as naga names it.
    pub function: String,
    /// What it does there, in GLSL's terms: "samples a texture with implicit derivatives".
    pub what: String,
    /// Where control flow is first known not to be uniform for it, in naga's input: the
    /// derivative itself, or a call that leads to it.
    pub span: Span,
}

struct Walk<'a> {
    module: &'a Module,
    f: &'a Function,
    summaries: &'a [Summary],
    entry: bool,
    /// Taints of the expressions emitted so far.
    values: Vec<Option<Taint>>,
    cells: Cells,
    summary: Summary,
    /// The first derivative taken in non-uniform control flow.
    found: Option<Found>,
}

impl<'a> Walk<'a> {
    fn new(module: &'a Module, f: &'a Function, summaries: &'a [Summary], entry: bool) -> Self {
        let args = (0..f.arguments.len()).map(Taint::param).collect();
        Walk {
            module,
            f,
            summaries,
            entry,
            values: vec![None; f.expressions.len()],
            cells: Cells {
                locals: vec![UNIFORM; f.local_variables.len()],
                args,
            },
            summary: Summary {
                requires: None,
                origin: None,
                result: UNIFORM,
                pointees: vec![UNIFORM; f.arguments.len()],
            },
            found: None,
        }
    }

    fn is_pointer(&self, ty: Handle<naga::Type>) -> bool {
        matches!(
            self.module.types[ty].inner,
            naga::TypeInner::Pointer { .. } | naga::TypeInner::ValuePointer { .. }
        )
    }

    /// A derivative taken where the control flow is `t`: here (`origin` is `None`), or in a
    /// callee, where `origin` names the function that takes it and what it does.
    fn require(
        &mut self,
        t: Taint,
        span: Span,
        origin: Option<(String, String)>,
        what: impl FnOnce() -> String,
    ) {
        let origin = origin.unwrap_or_else(|| (self.f.name.clone().unwrap_or_default(), what()));
        if t.non_uniform() {
            if self.found.is_none() {
                self.found = Some(Found {
                    function: origin.0,
                    what: origin.1,
                    span,
                });
            }
        } else {
            let r = self.summary.requires.get_or_insert(UNIFORM);
            *r |= t;
            self.summary.origin.get_or_insert(origin);
        }
    }

    /// The place `pointer` points into, what the choice of element depends on, and whether it
    /// is the whole place.
    fn root(&mut self, pointer: Handle<Expression>) -> (Root, Taint, bool) {
        let f = self.f;
        match f.expressions[pointer] {
            Expression::LocalVariable(l) => (Root::Local(l.index()), UNIFORM, true),
            Expression::FunctionArgument(i) => (Root::Arg(i as usize), UNIFORM, true),
            Expression::GlobalVariable(g) => {
                let uniform = match self.module.global_variables[g].space {
                    AddressSpace::Uniform | AddressSpace::Handle | AddressSpace::Immediate => true,
                    AddressSpace::Storage { access } => {
                        !access.contains(naga::StorageAccess::STORE)
                    }
                    _ => false,
                };
                (Root::Global(uniform), UNIFORM, true)
            }
            Expression::Access { base, index } => {
                let (r, t, _) = self.root(base);
                (r, t | self.value(index), false)
            }
            Expression::AccessIndex { base, .. } => {
                let (r, t, _) = self.root(base);
                (r, t, false)
            }
            _ => (Root::Unknown, self.value(pointer), false),
        }
    }

    /// What the contents `pointer` points at depend on.
    fn load(&mut self, pointer: Handle<Expression>) -> Taint {
        let (root, at, _) = self.root(pointer);
        at | match root {
            Root::Local(l) => self.cells.locals[l],
            Root::Arg(i) => self.cells.args[i],
            Root::Global(true) => UNIFORM,
            Root::Global(false) | Root::Unknown => NON_UNIFORM,
        }
    }

    fn store(&mut self, pointer: Handle<Expression>, value: Taint) {
        let (root, at, whole) = self.root(pointer);
        let v = value | at;
        let cell = match root {
            Root::Local(l) => &mut self.cells.locals[l],
            Root::Arg(i) => &mut self.cells.args[i],
            // Reads of writable globals are non-uniform whatever is stored.
            Root::Global(_) => return,
            Root::Unknown => {
                for c in self
                    .cells
                    .locals
                    .iter_mut()
                    .chain(self.cells.args.iter_mut())
                {
                    *c |= v;
                }
                return;
            }
        };
        if whole {
            *cell = v;
        } else {
            *cell |= v;
        }
    }

    /// The taint of expression `h`: as emitted, or worked out from its operands.
    fn value(&mut self, h: Handle<Expression>) -> Taint {
        if let Some(t) = self.values[h.index()] {
            return t;
        }
        self.eval(h, UNIFORM)
    }

    fn any(&mut self, hs: impl IntoIterator<Item = Handle<Expression>>) -> Taint {
        let mut t = UNIFORM;
        for h in hs {
            t |= self.value(h);
        }
        t
    }

    /// Evaluates `h` where the control flow is `cf` (which only derivatives read).
    fn eval(&mut self, h: Handle<Expression>, cf: Taint) -> Taint {
        use Expression as E;
        let f = self.f;
        let span = f.expressions.get_span(h);
        match f.expressions[h] {
            E::Literal(_) | E::Constant(_) | E::Override(_) | E::ZeroValue(_) => UNIFORM,
            // Pointers: what they point at is read by `Load`.
            E::GlobalVariable(_) | E::LocalVariable(_) => UNIFORM,
            E::FunctionArgument(i) => {
                if self.entry {
                    NON_UNIFORM
                } else if self.is_pointer(f.arguments[i as usize].ty) {
                    UNIFORM
                } else {
                    Taint::param(i as usize)
                }
            }
            E::Compose { ref components, .. } => self.any(components.iter().copied()),
            E::Access { base, index } => self.any([base, index]),
            E::AccessIndex { base, .. } => self.value(base),
            E::Splat { value, .. } => self.value(value),
            E::Swizzle { vector, .. } => self.value(vector),
            E::Load { pointer } => self.load(pointer),
            E::ImageSample {
                image,
                sampler,
                coordinate,
                array_index,
                offset,
                level,
                depth_ref,
                ..
            } => {
                if matches!(level, SampleLevel::Auto | SampleLevel::Bias(_)) {
                    // Implicit derivatives: the call needs uniform control flow, and its
                    // result differs between invocations.
                    self.require(cf, span, None, || {
                        "samples a texture with implicit derivatives".to_string()
                    });
                    NON_UNIFORM
                } else {
                    let levels = match level {
                        SampleLevel::Exact(x) => vec![x],
                        SampleLevel::Gradient { x, y } => vec![x, y],
                        _ => Vec::new(),
                    };
                    let mut t = self.any([image, sampler, coordinate]);
                    t |= self.any(array_index.into_iter().chain(offset).chain(depth_ref));
                    t | self.any(levels)
                }
            }
            E::ImageLoad {
                image,
                coordinate,
                array_index,
                sample,
                level,
            } => {
                let t = self.any([image, coordinate]);
                t | self.any(array_index.into_iter().chain(sample).chain(level))
            }
            E::ImageQuery { image, query } => {
                let t = self.value(image);
                match query {
                    naga::ImageQuery::Size { level: Some(l) } => t | self.value(l),
                    _ => t,
                }
            }
            E::Unary { expr, .. } => self.value(expr),
            E::Binary { left, right, .. } => self.any([left, right]),
            E::Select {
                condition,
                accept,
                reject,
            } => self.any([condition, accept, reject]),
            E::Derivative { .. } => {
                self.require(cf, span, None, || {
                    "takes a derivative (`dFdx`, `dFdy`, `fwidth`)".to_string()
                });
                NON_UNIFORM
            }
            E::Relational { argument, .. } => self.value(argument),
            E::Math {
                arg,
                arg1,
                arg2,
                arg3,
                ..
            } => self.any(std::iter::once(arg).chain(arg1).chain(arg2).chain(arg3)),
            E::As { expr, .. } => self.value(expr),
            E::ArrayLength(e) => self.value(e),
            // Set by the `Call` statement; read before it only in a module naga would refuse.
            E::CallResult(_) => NON_UNIFORM,
            // Atomics, subgroup operations, ray queries, workgroup loads: results that may
            // differ between invocations, or that the analysis does not follow.
            _ => NON_UNIFORM,
        }
    }
}

/// Maps a callee's taint over its parameters to the caller's, at a call with `args`.
fn map(t: Taint, args: &[Taint]) -> Taint {
    let mut out = if t.non_uniform() {
        NON_UNIFORM
    } else {
        UNIFORM
    };
    for i in t.params() {
        out |= args.get(i).copied().unwrap_or(NON_UNIFORM);
    }
    out
}

impl Walk<'_> {
    fn call(
        &mut self,
        function: Handle<Function>,
        arguments: &[Handle<Expression>],
        result: Option<Handle<Expression>>,
        cf: Taint,
        span: Span,
    ) {
        let module = self.module;
        let callee = &module.functions[function];
        let name = callee.name.clone().unwrap_or_default();
        let what = || format!("calls `{name}`, which samples a texture or takes a derivative");
        let summary = self.summaries.get(function.index()).cloned();
        let Some(summary) = summary else {
            // A callee not summed up yet (naga orders callees first): assume the worst.
            self.require(cf | NON_UNIFORM, span, None, what);
            return;
        };
        let pointers: Vec<bool> = callee
            .arguments
            .iter()
            .map(|a| self.is_pointer(a.ty))
            .collect();
        let args: Vec<Taint> = arguments
            .iter()
            .zip(&pointers)
            .map(|(&a, &p)| if p { self.load(a) } else { self.value(a) })
            .collect();
        if let Some(req) = summary.requires {
            let t = cf | map(req, &args);
            self.require(t, span, summary.origin.clone(), what);
        }
        if let Some(r) = result {
            self.values[r.index()] = Some(map(summary.result, &args));
        }
        for (i, (&a, &p)) in arguments.iter().zip(&pointers).enumerate() {
            if p {
                let t = map(summary.pointees[i], &args) | cf;
                self.store(a, t);
            }
        }
    }

    fn block(&mut self, b: &Block, mut cf: Taint) -> Exits {
        let mut exits = Exits::default();
        for (s, span) in b.span_iter() {
            let e = self.statement(s, *span, cf);
            cf |= e.all();
            exits |= e;
        }
        exits
    }

    fn statement(&mut self, s: &Statement, span: Span, cf: Taint) -> Exits {
        use Statement as S;
        match *s {
            S::Emit(ref range) => {
                for h in range.clone() {
                    let t = self.eval(h, cf);
                    self.values[h.index()] = Some(t);
                }
                Exits::default()
            }
            S::Block(ref b) => self.block(b, cf),
            S::If {
                condition,
                ref accept,
                ref reject,
            } => {
                let t = cf | self.value(condition);
                let before = self.cells.clone();
                let mut exits = self.block(accept, t);
                let after_accept = std::mem::replace(&mut self.cells, before);
                exits |= self.block(reject, t);
                self.cells.join(&after_accept);
                exits
            }
            S::Switch {
                selector,
                ref cases,
            } => {
                let t = cf | self.value(selector);
                let before = self.cells.clone();
                let mut joined = before.clone();
                let mut exits = Exits::default();
                for case in cases {
                    self.cells = before.clone();
                    let mut e = self.block(&case.body, t);
                    joined.join(&self.cells);
                    // `break` leaves the switch, where the cases meet again.
                    e.breaks = UNIFORM;
                    exits |= e;
                }
                self.cells = joined;
                exits
            }
            S::Loop {
                ref body,
                ref continuing,
                break_if,
            } => {
                let mut head = cf;
                let mut returns = UNIFORM;
                // Until the state at the loop's head holds still (taints only grow).
                for _ in 0..64 {
                    let entry = self.cells.clone();
                    let b = self.block(body, head);
                    let after_body = head | b.all();
                    let c = self.block(continuing, after_body);
                    let mut next = after_body | c.all();
                    if let Some(x) = break_if {
                        next |= self.value(x);
                    }
                    returns |= b.returns | c.returns;
                    self.cells.join(&entry);
                    if self.cells == entry && next == head {
                        break;
                    }
                    head = next;
                }
                // Invocations that left by `break` meet the others after the loop; those
                // that returned do not.
                Exits {
                    returns,
                    ..Exits::default()
                }
            }
            S::Break => Exits {
                breaks: cf,
                ..Exits::default()
            },
            S::Continue => Exits {
                continues: cf,
                ..Exits::default()
            },
            S::Return { value } => {
                let v = value.map_or(UNIFORM, |v| self.value(v));
                self.summary.result |= cf | v;
                self.note_pointees();
                Exits {
                    returns: cf,
                    ..Exits::default()
                }
            }
            // WGSL's `discard` demotes the invocation to a helper: derivatives still work.
            S::Kill => Exits::default(),
            S::Store { pointer, value } => {
                let v = self.value(value) | cf;
                self.store(pointer, v);
                Exits::default()
            }
            S::Call {
                function,
                ref arguments,
                result,
            } => {
                self.call(function, arguments, result, cf, span);
                Exits::default()
            }
            S::Atomic { result, .. } => {
                if let Some(r) = result {
                    self.values[r.index()] = Some(NON_UNIFORM);
                }
                Exits::default()
            }
            _ => Exits::default(),
        }
    }

    fn note_pointees(&mut self) {
        for (i, c) in self.cells.args.iter().enumerate() {
            self.summary.pointees[i] |= *c;
        }
    }

    fn run(mut self) -> (Summary, Option<Found>) {
        let f = self.f;
        for (h, l) in f.local_variables.iter() {
            if let Some(init) = l.init {
                self.cells.locals[h.index()] = self.value(init);
            }
        }
        self.block(&f.body, UNIFORM);
        // Falling off the end returns too.
        self.note_pointees();
        (self.summary, self.found)
    }
}

/// Where the module first takes a derivative (implicit-LOD sampling, `dFdx`, `fwidth`, ...)
/// in control flow WGSL's uniformity analysis cannot prove uniform, or `None` when every
/// derivative is in uniform control flow. Only a fragment module can take one.
pub fn nonuniform_derivative(module: &Module) -> Option<Found> {
    let mut summaries: Vec<Summary> = Vec::with_capacity(module.functions.len());
    let mut first = None;
    // naga orders functions callee first, so each call finds its callee summed up.
    for (_, f) in module.functions.iter() {
        let (s, found) = Walk::new(module, f, &summaries, false).run();
        first = first.or(found);
        summaries.push(s);
    }
    for e in &module.entry_points {
        let (_, found) = Walk::new(module, &e.function, &summaries, true).run();
        first = first.or(found);
    }
    first
}

#[cfg(test)]
mod tests {
    use super::*;

    fn module(src: &str) -> Module {
        naga::front::wgsl::parse_str(src).unwrap_or_else(|e| panic!("{}", e.emit_to_string(src)))
    }

    const HEAD: &str = "@group(0) @binding(0) var<uniform> u: vec4<f32>;\n@group(0) @binding(1) var t: texture_2d<f32>;\n@group(0) @binding(2) var s: sampler;\nvar<private> g: f32;\n";

    fn verdict(body: &str) -> bool {
        let src = format!("{HEAD}{body}");
        nonuniform_derivative(&module(&src)).is_some()
    }

    fn frag(body: &str) -> bool {
        verdict(&format!(
            "@fragment fn main(@builtin(position) p: vec4<f32>) -> @location(0) vec4<f32> {{\n var c = vec4<f32>(0.0);\n{body}\n return c;\n}}\n"
        ))
    }

    #[test]
    fn branches_on_uniform_and_non_uniform_values() {
        assert!(!frag("if (u.x > 0.5) { c = textureSample(t, s, p.xy); }"));
        assert!(frag("if (p.x > 0.5) { c = textureSample(t, s, p.xy); }"));
        assert!(frag("if (g > 0.5) { c = textureSample(t, s, p.xy); }"));
        assert!(frag("var x = 1.0; if (p.x > 2.0) { x = 2.0; } if (x > 1.5) { c = textureSample(t, s, p.xy); }"));
        assert!(!frag(
            "var x = p.x; x = u.y; if (x > 1.5) { c = textureSample(t, s, p.xy); }"
        ));
        assert!(frag(
            "let q = textureSample(t, s, p.xy); if (q.x > 0.5) { c.y = dpdx(p.x); }"
        ));
        assert!(!frag("let q = textureSampleLevel(t, s, vec2(0.5), 0.0); if (q.x > 0.5) { c = textureSample(t, s, p.xy); }"));
        // `discard` keeps the invocation as a helper; a non-uniform `return` does not.
        assert!(!frag(
            "if (p.x > 0.5) { discard; } c = textureSample(t, s, p.xy);"
        ));
        assert!(frag(
            "if (p.x > 0.5) { return c; } c = textureSample(t, s, p.xy);"
        ));
    }

    #[test]
    fn loops_meet_again_after_a_non_uniform_break() {
        let lp = "var i = 0; var d = 0.0; loop { if !(i < 8) { break; } d += p.x; if (d > 3.0) { break; } BODY continuing { i = i + 1; } }";
        assert!(!frag(&format!(
            "{} c = textureSample(t, s, p.xy);",
            lp.replace("BODY", "")
        )));
        assert!(frag(&lp.replace("BODY", "c += textureSample(t, s, p.xy);")));
        let uniform = "var i = 0; loop { if !(i < i32(u.x)) { break; } c += textureSample(t, s, vec2(f32(i))); continuing { i = i + 1; } }";
        assert!(!frag(uniform));
    }

    #[test]
    fn calls_carry_requirements_results_and_pointers() {
        let f = "fn f(x: f32) -> vec4<f32> { var r = vec4<f32>(0.0); if (x > 0.0) { r = textureSample(t, s, vec2(0.5)); } return r; }\nfn put(q: ptr<function, f32>) { *q = 2.0; }\nfn keep(q: ptr<function, f32>) { *q = *q + 1.0; }\nfn pick(x: f32) -> f32 { if (x > 0.0) { return 1.0; } return 2.0; }\n";
        let main = |body: &str| {
            verdict(&format!(
                "{f}@fragment fn main(@builtin(position) p: vec4<f32>) -> @location(0) vec4<f32> {{\n{body}\n}}\n"
            ))
        };
        assert!(!main("return f(u.x);"));
        assert!(main("return f(p.x);"));
        assert!(!main("var a = p.x; put(&a); return f(a);"));
        assert!(main("var a = p.x; keep(&a); return f(a);"));
        assert!(main("let k = pick(p.y); return f(k);"));
        assert!(!main("let k = pick(u.y); return f(k);"));
        assert!(main(
            "var c = vec4(0.0); if (p.x > 0.5) { c = f(u.x); } return c;"
        ));
        // The function named is the one that samples, not the caller that makes it diverge.
        let src = format!(
            "{HEAD}{f}@fragment fn main(@builtin(position) p: vec4<f32>) -> @location(0) vec4<f32> {{ return f(p.x); }}\n"
        );
        let found = nonuniform_derivative(&module(&src)).unwrap();
        assert_eq!(found.function, "f");
        assert_eq!(found.what, "samples a texture with implicit derivatives");
    }
}
