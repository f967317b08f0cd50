//! Values of the f64 interpreter. Floats are carried as `f64` whatever their declared width:
//! that is the point of the interpreter (the scene's function without f32 rounding). Integers
//! keep their 32-bit wrapping semantics, since hashes and loop counters depend on them.

use super::InterpError;

#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Scalar {
    F(f64),
    I(i32),
    U(u32),
    B(bool),
}

impl Scalar {
    pub fn as_f64(self) -> f64 {
        match self {
            Scalar::F(x) => x,
            Scalar::I(i) => i as f64,
            Scalar::U(u) => u as f64,
            Scalar::B(b) => b as u8 as f64,
        }
    }

    pub fn zero_like(self) -> Scalar {
        match self {
            Scalar::F(_) => Scalar::F(0.0),
            Scalar::I(_) => Scalar::I(0),
            Scalar::U(_) => Scalar::U(0),
            Scalar::B(_) => Scalar::B(false),
        }
    }
}

/// Up to four components, stored inline so that vector arithmetic allocates nothing.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Vector {
    pub len: u8,
    pub c: [Scalar; 4],
}

impl Vector {
    pub fn new(items: &[Scalar]) -> Vector {
        let mut c = [Scalar::F(0.0); 4];
        c[..items.len()].copy_from_slice(items);
        Vector {
            len: items.len() as u8,
            c,
        }
    }

    pub fn items(&self) -> &[Scalar] {
        &self.c[..self.len as usize]
    }
}

/// Where a pointer points: a variable, then a path of indices into it.
#[derive(Debug, Clone, PartialEq)]
pub struct Pointer {
    pub root: Root,
    pub path: Vec<u32>,
}

#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Root {
    /// A local variable of the call `frame` levels deep.
    Local {
        frame: usize,
        var: usize,
    },
    Global(usize),
}

#[derive(Debug, Clone, PartialEq)]
pub enum Value {
    Scalar(Scalar),
    Vector(Vector),
    /// Matrix columns, array elements or struct members.
    Composite(Vec<Value>),
    Pointer(Pointer),
    /// A texture or sampler binding: present, but the interpreter cannot sample it.
    Opaque,
}

impl Value {
    pub fn f(x: f64) -> Value {
        Value::Scalar(Scalar::F(x))
    }

    pub fn vec3(v: [f64; 3]) -> Value {
        Value::Vector(Vector::new(&[
            Scalar::F(v[0]),
            Scalar::F(v[1]),
            Scalar::F(v[2]),
        ]))
    }

    pub fn scalar(&self) -> Result<Scalar, InterpError> {
        match self {
            Value::Scalar(s) => Ok(*s),
            other => Err(InterpError::internal(format!(
                "expected a scalar, got {other:?}"
            ))),
        }
    }

    pub fn as_f64(&self) -> Result<f64, InterpError> {
        Ok(self.scalar()?.as_f64())
    }

    pub fn as_bool(&self) -> Result<bool, InterpError> {
        match self.scalar()? {
            Scalar::B(b) => Ok(b),
            s => Err(InterpError::internal(format!("expected a bool, got {s:?}"))),
        }
    }

    /// Component `i` of a vector, matrix, array or struct value.
    pub fn index(&self, i: usize) -> Result<Value, InterpError> {
        match self {
            Value::Vector(v) if i < v.len as usize => Ok(Value::Scalar(v.c[i])),
            Value::Composite(items) if i < items.len() => Ok(items[i].clone()),
            // Out-of-range indices read zero, as robust buffer access does on GPUs.
            Value::Vector(v) => Ok(Value::Scalar(v.c[0].zero_like())),
            Value::Composite(items) if !items.is_empty() => Ok(zero_like(&items[0])),
            other => Err(InterpError::internal(format!("cannot index {other:?}"))),
        }
    }

    /// Follows a path of indices.
    pub fn at_path(&self, path: &[u32]) -> Result<Value, InterpError> {
        match path.split_first() {
            None => Ok(self.clone()),
            Some((&i, rest)) => match self {
                Value::Composite(items) if (i as usize) < items.len() => {
                    items[i as usize].at_path(rest)
                }
                _ => self.index(i as usize)?.at_path(rest),
            },
        }
    }

    /// Replaces the part at `path` with `new`.
    pub fn set_path(&mut self, path: &[u32], new: Value) -> Result<(), InterpError> {
        let Some((&first, rest)) = path.split_first() else {
            *self = new;
            return Ok(());
        };
        let i = first as usize;
        match self {
            Value::Composite(items) => match items.get_mut(i) {
                Some(item) => item.set_path(rest, new),
                None => Ok(()),
            },
            Value::Vector(v) if rest.is_empty() => {
                if i < v.len as usize {
                    v.c[i] = new.scalar()?;
                }
                Ok(())
            }
            other => Err(InterpError::internal(format!(
                "cannot store into {other:?} at {path:?}"
            ))),
        }
    }
}

/// A zero of the same shape.
pub fn zero_like(v: &Value) -> Value {
    match v {
        Value::Scalar(s) => Value::Scalar(s.zero_like()),
        Value::Vector(v) => {
            let mut z = *v;
            for c in &mut z.c {
                *c = c.zero_like();
            }
            Value::Vector(z)
        }
        Value::Composite(items) => Value::Composite(items.iter().map(zero_like).collect()),
        other => other.clone(),
    }
}

pub fn scalar_zero(kind: naga::ScalarKind) -> Result<Scalar, InterpError> {
    use naga::ScalarKind as K;
    Ok(match kind {
        K::Float | K::AbstractFloat => Scalar::F(0.0),
        K::Sint | K::AbstractInt => Scalar::I(0),
        K::Uint => Scalar::U(0),
        K::Bool => Scalar::B(false),
    })
}

/// The zero value of a type (GLSL leaves uninitialised variables undefined; zero is what
/// drivers give in practice and what WGSL prescribes).
pub fn zero_of(module: &naga::Module, ty: naga::Handle<naga::Type>) -> Result<Value, InterpError> {
    use naga::TypeInner as T;
    Ok(match &module.types[ty].inner {
        T::Scalar(s) => Value::Scalar(scalar_zero(s.kind)?),
        T::Vector { size, scalar } => {
            let z = scalar_zero(scalar.kind)?;
            Value::Vector(Vector::new(&[z; 4][..*size as usize]))
        }
        T::Matrix { columns, rows, .. } => {
            let col = Value::Vector(Vector::new(&[Scalar::F(0.0); 4][..*rows as usize]));
            Value::Composite(vec![col; *columns as usize])
        }
        T::Array { base, size, .. } => {
            let n = match size {
                naga::ArraySize::Constant(n) => n.get() as usize,
                naga::ArraySize::Dynamic => 0,
                naga::ArraySize::Pending(_) => {
                    return Err(InterpError::unsupported("an override-sized array"))
                }
            };
            let elem = zero_of(module, *base)?;
            Value::Composite(vec![elem; n])
        }
        T::Struct { members, .. } => Value::Composite(
            members
                .iter()
                .map(|m| zero_of(module, m.ty))
                .collect::<Result<_, _>>()?,
        ),
        T::Image { .. } | T::Sampler { .. } => Value::Opaque,
        T::Atomic(s) => Value::Scalar(scalar_zero(s.kind)?),
        other => {
            return Err(InterpError::unsupported(format!(
                "values of type {other:?}"
            )))
        }
    })
}
