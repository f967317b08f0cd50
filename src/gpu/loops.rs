//! lavapipe's loop limit, made visible: a render or dispatch that asks for it counts the loop
//! iterations of every invocation and finds out whether the driver cut its loops short.
//!
//! llvmpipe (Mesa 22.3, lavapipe's rasterizer) gives each SIMD group of invocations (8 lanes
//! with 256-bit vectors: a 4x2 block of pixels) one budget of 65,535 loop iterations for all
//! its loops together (`LP_MAX_TGSI_LOOP_ITERATIONS`). Once it is spent, every loop still to run
//! leaves after its first iteration, so a long scene renders something else, and the original
//! and the loop form are cut at different points (the loop form spends 4 iterations per
//! normal). Two things are added to the module, at the naga IR level so that every loop counts,
//! whatever GLSL spelled it, the gap passes' polyfills included:
//!
//! - a private counter, incremented at the top of every loop body: the invocation's own
//!   iterations counted as the driver counts them, every entry of a loop's body (the one that
//!   finds the condition false and leaves included: a `for` of 96 steps counts 97). The
//!   driver does not count loops it unrolls, so this may be more than its count, never less;
//! - at the end of the entry point, a *sentinel* loop that wants 2 iterations (its bound is not
//!   known to the compiler, so it cannot be unrolled or folded). It runs 2 unless the group's
//!   budget is spent, when the driver stops it after 1. That is exact for the group, whatever the
//!   lanes did: the counter alone cannot see a group whose lanes spent the budget in
//!   different loops.
//!
//! A fragment shader writes both, per pixel, to a storage buffer read back after every frame; a
//! compute shader folds them into three atomics (most iterations, invocations whose budget was
//! spent, invocations counted).

use naga::{
    AddressSpace, ArraySize, AtomicFunction, BinaryOperator, Binding, Block, BuiltIn, Expression,
    Function, FunctionArgument, GlobalVariable, Handle, Literal, LocalVariable, Module,
    ResourceBinding, Scalar, ScalarKind, ShaderStage, Span, Statement, StorageAccess, Type,
    TypeInner, VectorSize,
};

/// Loop iterations llvmpipe allows one SIMD group of invocations, all loops together.
pub const LOOP_LIMIT: u32 = 65_535;

/// Iterations the sentinel loop asks for; fewer means the budget was spent.
const SENTINEL_TRIPS: u32 = 2;

/// Set in a pixel's second word when its invocation wrote the record (a discarded pixel
/// writes nothing and counts as not cut short).
const WRITTEN: u32 = 0x8000_0000;

/// Bytes per pixel of a fragment shader's record: the iterations, then the sentinel's word.
pub(crate) const PIXEL_BYTES: usize = 8;

/// Words of a compute shader's record.
pub(crate) const COMPUTE_WORDS: usize = 3;

/// Loop iterations of one rendered frame, per pixel.
#[derive(Debug, Clone, PartialEq, Eq, Default)]
pub struct LoopCounts {
    pub width: u32,
    pub height: u32,
    /// Row-major, row 0 at the top (as the images): the loop iterations of the pixel's
    /// invocation, counted in the shader's own loops.
    pub iterations: Vec<u32>,
    /// Per pixel: the driver's budget of its SIMD group was spent, so its loops may have been
    /// cut short (exact for the group, within the sentinel's 2 iterations).
    pub limited: Vec<bool>,
}

impl LoopCounts {
    /// Decodes a fragment shader's record of `width` x `height` pixels.
    pub(crate) fn from_bytes(width: u32, height: u32, bytes: &[u8]) -> LoopCounts {
        let n = width as usize * height as usize;
        let mut iterations = Vec::with_capacity(n);
        let mut limited = Vec::with_capacity(n);
        for px in bytes.chunks_exact(PIXEL_BYTES).take(n) {
            let count = u32::from_le_bytes([px[0], px[1], px[2], px[3]]);
            let sentinel = u32::from_le_bytes([px[4], px[5], px[6], px[7]]);
            iterations.push(count);
            limited.push(sentinel & WRITTEN != 0 && sentinel & !WRITTEN < SENTINEL_TRIPS);
        }
        iterations.resize(n, 0);
        limited.resize(n, false);
        LoopCounts {
            width,
            height,
            iterations,
            limited,
        }
    }

    /// The record [`from_bytes`](LoopCounts::from_bytes) reads (for the worker's answer).
    pub(crate) fn to_bytes(&self) -> Vec<u8> {
        let mut out = Vec::with_capacity(self.iterations.len() * PIXEL_BYTES);
        for (&count, &limited) in self.iterations.iter().zip(&self.limited) {
            out.extend(count.to_le_bytes());
            let word = WRITTEN | if limited { 1 } else { SENTINEL_TRIPS };
            out.extend(word.to_le_bytes());
        }
        out
    }

    /// The most iterations any pixel's invocation ran.
    pub fn max_iterations(&self) -> u32 {
        self.iterations.iter().copied().max().unwrap_or(0)
    }

    /// Pixels whose loops the driver may have cut short.
    pub fn limited_pixels(&self) -> usize {
        self.limited.iter().filter(|&&l| l).count()
    }
}

/// Loop iterations of a compute job's invocations (over all its dispatches).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, serde::Serialize, serde::Deserialize)]
pub struct LoopSummary {
    /// The most iterations one invocation ran, counted in the shader's own loops.
    pub max_iterations: u32,
    /// Invocations whose SIMD group spent the driver's budget (loops possibly cut short).
    pub limited_invocations: u32,
    /// Invocations that ran to the end of the entry point.
    pub invocations: u32,
}

impl LoopSummary {
    pub(crate) fn from_bytes(bytes: &[u8]) -> LoopSummary {
        let word = |i: usize| {
            bytes
                .get(4 * i..4 * i + 4)
                .map_or(0, |b| u32::from_le_bytes([b[0], b[1], b[2], b[3]]))
        };
        LoopSummary {
            max_iterations: word(0),
            limited_invocations: word(1),
            invocations: word(2),
        }
    }
}

/// Where the record goes: a free binding of group 0 (after every binding the module uses).
pub(crate) fn free_binding(module: &Module) -> u32 {
    module
        .global_variables
        .iter()
        .filter_map(|(_, g)| g.binding.as_ref())
        .filter(|b| b.group == 0)
        .map(|b| b.binding + 1)
        .max()
        .unwrap_or(0)
}

/// The module with loop counting added (see the module docs): for a fragment entry point `main`
/// a record of [`PIXEL_BYTES`] per pixel of a `width`-pixel-wide target at `binding`; for a
/// compute one, [`COMPUTE_WORDS`] atomics there. `Err` says why it cannot be added (the caller
/// renders without counts).
pub(crate) fn instrument(
    module: &Module,
    stage: ShaderStage,
    binding: u32,
    width: u32,
) -> Result<Module, String> {
    let mut m = module.clone();
    let u32_ty = m.types.insert(
        Type {
            name: None,
            inner: TypeInner::Scalar(Scalar::U32),
        },
        Span::UNDEFINED,
    );
    let zero = m
        .global_expressions
        .append(Expression::Literal(Literal::U32(0)), Span::UNDEFINED);
    let counter = m.global_variables.append(
        GlobalVariable {
            name: Some("sn_loop_iterations".into()),
            space: AddressSpace::Private,
            binding: None,
            ty: u32_ty,
            init: Some(zero),
            memory_decorations: Default::default(),
        },
        Span::UNDEFINED,
    );
    let record_ty = match stage {
        ShaderStage::Fragment => m.types.insert(
            Type {
                name: None,
                inner: TypeInner::Array {
                    base: u32_ty,
                    size: ArraySize::Dynamic,
                    stride: 4,
                },
            },
            Span::UNDEFINED,
        ),
        ShaderStage::Compute => {
            let atomic = m.types.insert(
                Type {
                    name: None,
                    inner: TypeInner::Atomic(Scalar::U32),
                },
                Span::UNDEFINED,
            );
            m.types.insert(
                Type {
                    name: None,
                    inner: TypeInner::Array {
                        base: atomic,
                        size: ArraySize::Constant(
                            std::num::NonZeroU32::new(COMPUTE_WORDS as u32).expect("nonzero"),
                        ),
                        stride: 4,
                    },
                },
                Span::UNDEFINED,
            )
        }
        other => return Err(format!("loop counts are not kept for {other:?} shaders")),
    };
    // Read-write, as wgpu binds every storage buffer (atomics need no more than that).
    let access = StorageAccess::LOAD | StorageAccess::STORE;
    let record = m.global_variables.append(
        GlobalVariable {
            name: Some("sn_loop_record".into()),
            space: AddressSpace::Storage { access },
            binding: Some(ResourceBinding { group: 0, binding }),
            ty: record_ty,
            init: None,
            memory_decorations: Default::default(),
        },
        Span::UNDEFINED,
    );

    for (_, f) in m.functions.iter_mut() {
        count_loops(f, counter);
    }
    let vec4_ty = m.types.insert(
        Type {
            name: None,
            inner: TypeInner::Vector {
                size: VectorSize::Quad,
                scalar: Scalar::F32,
            },
        },
        Span::UNDEFINED,
    );
    let entry = m
        .entry_points
        .iter_mut()
        .find(|e| e.name == "main" && e.stage == stage)
        .ok_or_else(|| format!("no {stage:?} entry point `main`"))?;
    count_loops(&mut entry.function, counter);
    let epilogue = Epilogue {
        counter,
        record,
        u32_ty,
        stage,
        width,
    };
    epilogue.add(&mut entry.function, vec4_ty)?;

    naga::valid::Validator::new(
        naga::valid::ValidationFlags::all(),
        naga::valid::Capabilities::all(),
    )
    .validate(&m)
    .map_err(|e| format!("the loop-counting build does not validate: {e}"))?;
    Ok(m)
}

/// Appends expressions to a function and collects statements, wrapping the expressions that
/// need it in `Emit` ranges (literals and variables must stay outside them).
struct Builder<'a> {
    exprs: &'a mut naga::Arena<Expression>,
    block: Block,
    pending: Option<usize>,
}

impl<'a> Builder<'a> {
    fn new(exprs: &'a mut naga::Arena<Expression>) -> Builder<'a> {
        Builder {
            exprs,
            block: Block::new(),
            pending: None,
        }
    }

    fn flush(&mut self) {
        if let Some(start) = self.pending.take() {
            let range = self.exprs.range_from(start);
            self.block.push(Statement::Emit(range), Span::UNDEFINED);
        }
    }

    /// An expression that is never emitted (literal, variable, argument).
    fn fixed(&mut self, e: Expression) -> Handle<Expression> {
        self.flush();
        self.exprs.append(e, Span::UNDEFINED)
    }

    fn emit(&mut self, e: Expression) -> Handle<Expression> {
        if self.pending.is_none() {
            self.pending = Some(self.exprs.len());
        }
        self.exprs.append(e, Span::UNDEFINED)
    }

    fn binary(
        &mut self,
        op: BinaryOperator,
        left: Handle<Expression>,
        right: Handle<Expression>,
    ) -> Handle<Expression> {
        self.emit(Expression::Binary { op, left, right })
    }

    fn stmt(&mut self, s: Statement) {
        self.flush();
        self.block.push(s, Span::UNDEFINED);
    }

    fn finish(mut self) -> Block {
        self.flush();
        self.block
    }
}

/// Increments `counter` at the top of every loop body in `f`.
fn count_loops(f: &mut Function, counter: Handle<GlobalVariable>) {
    let (ptr, one) = {
        let e = &mut f.expressions;
        (
            e.append(Expression::GlobalVariable(counter), Span::UNDEFINED),
            e.append(Expression::Literal(Literal::U32(1)), Span::UNDEFINED),
        )
    };
    walk(&mut f.body, &mut f.expressions, ptr, one);
}

fn walk(
    block: &mut Block,
    exprs: &mut naga::Arena<Expression>,
    ptr: Handle<Expression>,
    one: Handle<Expression>,
) {
    for s in block.iter_mut() {
        match s {
            Statement::Block(b) => walk(b, exprs, ptr, one),
            Statement::If { accept, reject, .. } => {
                walk(accept, exprs, ptr, one);
                walk(reject, exprs, ptr, one);
            }
            Statement::Switch { cases, .. } => {
                for c in cases {
                    walk(&mut c.body, exprs, ptr, one);
                }
            }
            Statement::Loop {
                body, continuing, ..
            } => {
                walk(body, exprs, ptr, one);
                walk(continuing, exprs, ptr, one);
                let mut b = Builder::new(exprs);
                let old = b.emit(Expression::Load { pointer: ptr });
                let new = b.binary(BinaryOperator::Add, old, one);
                b.stmt(Statement::Store {
                    pointer: ptr,
                    value: new,
                });
                body.splice(0..0, b.finish());
            }
            _ => {}
        }
    }
}

/// What the entry point does last: the sentinel loop and the record.
struct Epilogue {
    counter: Handle<GlobalVariable>,
    record: Handle<GlobalVariable>,
    u32_ty: Handle<Type>,
    stage: ShaderStage,
    width: u32,
}

impl Epilogue {
    /// Puts the epilogue before every `return` of the entry point's body, and at its end when
    /// it does not end in one.
    fn add(&self, f: &mut Function, vec4_ty: Handle<Type>) -> Result<(), String> {
        let position = match self.stage {
            ShaderStage::Fragment => Some(position_argument(f, vec4_ty)),
            _ => None,
        };
        let returns: Vec<usize> = f
            .body
            .iter()
            .enumerate()
            .filter(|(_, s)| matches!(s, Statement::Return { .. }))
            .map(|(i, _)| i)
            .collect();
        let ends_in_return = matches!(f.body.last(), Some(Statement::Return { .. }));
        let mut at: Vec<usize> = returns;
        if !ends_in_return {
            at.push(f.body.len());
        }
        // From the back, so earlier indices stay valid.
        for &i in at.iter().rev() {
            let sentinel = f.local_variables.append(
                LocalVariable {
                    name: Some("sn_sentinel".into()),
                    ty: self.u32_ty,
                    init: None,
                },
                Span::UNDEFINED,
            );
            let block = self.block(&mut f.expressions, sentinel, position);
            f.body.splice(i..i, block);
        }
        Ok(())
    }

    fn block(
        &self,
        exprs: &mut naga::Arena<Expression>,
        sentinel: Handle<LocalVariable>,
        position: Option<u32>,
    ) -> Block {
        let mut b = Builder::new(exprs);
        let lit = |b: &mut Builder, v: u32| b.fixed(Expression::Literal(Literal::U32(v)));
        let counter = b.fixed(Expression::GlobalVariable(self.counter));
        let record = b.fixed(Expression::GlobalVariable(self.record));
        let k = b.fixed(Expression::LocalVariable(sentinel));
        let (zero, one, trips, shift) = (
            lit(&mut b, 0),
            lit(&mut b, 1),
            lit(&mut b, SENTINEL_TRIPS),
            lit(&mut b, 31),
        );
        let count = b.emit(Expression::Load { pointer: counter });
        // Always SENTINEL_TRIPS (no invocation counts 2^31 iterations), but not to the compiler.
        let high = b.binary(BinaryOperator::ShiftRight, count, shift);
        let bound = b.binary(BinaryOperator::Add, high, trips);
        b.stmt(Statement::Store {
            pointer: k,
            value: zero,
        });

        let body = {
            let mut l = Builder::new(b.exprs);
            let now = l.emit(Expression::Load { pointer: k });
            let done = l.binary(BinaryOperator::GreaterEqual, now, bound);
            let mut brk = Block::new();
            brk.push(Statement::Break, Span::UNDEFINED);
            l.stmt(Statement::If {
                condition: done,
                accept: brk,
                reject: Block::new(),
            });
            let again = l.emit(Expression::Load { pointer: k });
            let next = l.binary(BinaryOperator::Add, again, one);
            l.stmt(Statement::Store {
                pointer: k,
                value: next,
            });
            l.finish()
        };
        b.stmt(Statement::Loop {
            body,
            continuing: Block::new(),
            break_if: None,
        });
        let trips_run = b.emit(Expression::Load { pointer: k });

        match (self.stage, position) {
            (ShaderStage::Fragment, Some(arg)) => {
                let pos = b.fixed(Expression::FunctionArgument(arg));
                let width = lit(&mut b, self.width);
                let words = lit(&mut b, (PIXEL_BYTES / 4) as u32);
                let written = lit(&mut b, WRITTEN);
                let x = b.emit(Expression::AccessIndex {
                    base: pos,
                    index: 0,
                });
                let y = b.emit(Expression::AccessIndex {
                    base: pos,
                    index: 1,
                });
                let as_u32 = |b: &mut Builder, e| {
                    b.emit(Expression::As {
                        expr: e,
                        kind: ScalarKind::Uint,
                        convert: Some(4),
                    })
                };
                let (xu, yu) = (as_u32(&mut b, x), as_u32(&mut b, y));
                let row = b.binary(BinaryOperator::Multiply, yu, width);
                let pixel = b.binary(BinaryOperator::Add, row, xu);
                let first = b.binary(BinaryOperator::Multiply, pixel, words);
                let second = b.binary(BinaryOperator::Add, first, one);
                let flag = b.binary(BinaryOperator::InclusiveOr, trips_run, written);
                let p0 = b.emit(Expression::Access {
                    base: record,
                    index: first,
                });
                let p1 = b.emit(Expression::Access {
                    base: record,
                    index: second,
                });
                b.stmt(Statement::Store {
                    pointer: p0,
                    value: count,
                });
                b.stmt(Statement::Store {
                    pointer: p1,
                    value: flag,
                });
            }
            _ => {
                let p = |b: &mut Builder, i: u32| {
                    b.emit(Expression::AccessIndex {
                        base: record,
                        index: i,
                    })
                };
                let (p0, p1, p2) = (p(&mut b, 0), p(&mut b, 1), p(&mut b, 2));
                let cut = b.binary(BinaryOperator::Less, trips_run, trips);
                let as_u32 = b.emit(Expression::As {
                    expr: cut,
                    kind: ScalarKind::Uint,
                    convert: Some(4),
                });
                for (pointer, fun, value) in [
                    (p0, AtomicFunction::Max, count),
                    (p1, AtomicFunction::Add, as_u32),
                    (p2, AtomicFunction::Add, one),
                ] {
                    b.stmt(Statement::Atomic {
                        pointer,
                        fun,
                        value,
                        result: None,
                    });
                }
            }
        }
        b.finish()
    }
}

/// The index of the entry point's `@builtin(position)` argument, added when it has none.
fn position_argument(f: &mut Function, vec4_ty: Handle<Type>) -> u32 {
    let found = f
        .arguments
        .iter()
        .position(|a| matches!(a.binding, Some(Binding::BuiltIn(BuiltIn::Position { .. }))));
    match found {
        Some(i) => i as u32,
        None => {
            f.arguments.push(FunctionArgument {
                name: Some("sn_frag_coord".into()),
                ty: vec4_ty,
                binding: Some(Binding::BuiltIn(BuiltIn::Position { invariant: false })),
            });
            (f.arguments.len() - 1) as u32
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn records_decode_per_pixel() {
        let mut bytes = Vec::new();
        for (count, word) in [
            (12u32, WRITTEN | 2),
            (65_535, WRITTEN | 1),
            (0, 0),
            (7, WRITTEN),
        ] {
            bytes.extend(count.to_le_bytes());
            bytes.extend(word.to_le_bytes());
        }
        let c = LoopCounts::from_bytes(2, 2, &bytes);
        assert_eq!(c.iterations, vec![12, 65_535, 0, 7]);
        // A pixel nothing wrote (discarded) is not cut short; a sentinel that ran 0 or 1
        // times is.
        assert_eq!(c.limited, vec![false, true, false, true]);
        assert_eq!((c.max_iterations(), c.limited_pixels()), (65_535, 2));
        // What the worker sends back decodes to the same counts (the unwritten pixel aside,
        // which decodes as written and not cut short: the same verdict).
        assert_eq!(LoopCounts::from_bytes(2, 2, &c.to_bytes()), c);
    }

    #[test]
    fn the_binding_is_after_every_used_one() {
        let mut m = Module::default();
        assert_eq!(free_binding(&m), 0);
        let ty = m.types.insert(
            Type {
                name: None,
                inner: TypeInner::Scalar(Scalar::U32),
            },
            Span::UNDEFINED,
        );
        for binding in [3, 17, 5] {
            m.global_variables.append(
                GlobalVariable {
                    name: None,
                    space: AddressSpace::Uniform,
                    binding: Some(ResourceBinding { group: 0, binding }),
                    ty,
                    init: None,
                    memory_decorations: Default::default(),
                },
                Span::UNDEFINED,
            );
        }
        assert_eq!(free_binding(&m), 18);
    }
}
