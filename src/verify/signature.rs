//! How a normal function is called: its parameters, which one is the position, and how the
//! others are packed into the four floats a probe point carries.

use std::ops::Range;

use crate::analysis::program::{range_of, ParamMode};
use crate::analysis::value::{Scalar, Ty};
use crate::analysis::{Analysis, NormalFunction};

/// One parameter besides the position, and where it lives in the packed `vec4`.
#[derive(Debug, Clone, PartialEq)]
pub struct PackedParam {
    pub name: String,
    /// GLSL type as declared (`float`, `int`, `vec2`, `vec3`).
    pub glsl_type: &'static str,
    /// First component of the packed `vec4` it occupies.
    pub offset: usize,
    pub width: usize,
}

/// What a probe needs to know to call a normal function.
#[derive(Debug, Clone, PartialEq)]
pub struct Signature {
    pub name: String,
    /// Index of the position among the parameters.
    pub position: usize,
    /// Every parameter's declaration text, in order (`in vec3 pos`, `float t`).
    pub declarations: Vec<String>,
    pub names: Vec<String>,
    /// The non-position parameters, packed.
    pub packed: Vec<PackedParam>,
    /// Byte range of the definition's name in the user's file.
    pub name_range: Range<usize>,
    /// Byte range of the whole definition in the user's file.
    pub definition: Range<usize>,
}

/// `n`'s parameter declarations as written (`in vec3 pos`, `bool inside`), whether or not a
/// probe can carry them: what printed code keeps when it replaces the function.
pub fn declarations_of(analysis: &Analysis<'_>, n: &NormalFunction) -> Option<Vec<String>> {
    let prog = &analysis.program;
    let def = prog.function_at(&n.name, &n.range)?.def?;
    let text = prog.unit.text();
    Some(
        def.prototype
            .parameters
            .iter()
            .map(|p| text[range_of(p)].trim().to_string())
            .collect(),
    )
}

impl Signature {
    /// Reads the signature of `n` from the analysis; `Err` says why it cannot be probed.
    pub fn of(analysis: &Analysis<'_>, n: &NormalFunction) -> Result<Signature, String> {
        let prog = &analysis.program;
        let composed = &prog.unit.composed;
        let f = prog
            .function_at(&n.name, &n.range)
            .ok_or("its definition was not found")?;
        f.def.ok_or("it has no body")?;
        let position = f
            .params
            .iter()
            .position(|p| p.name == n.position_param)
            .ok_or_else(|| {
                n.local_position_reason()
                    .unwrap_or_else(|| "its position parameter was not found".into())
            })?;
        let mut packed = Vec::new();
        let mut offset = 0;
        for (i, p) in f.params.iter().enumerate() {
            if p.mode != ParamMode::In {
                return Err(format!("parameter `{}` is an out parameter", p.name));
            }
            if i == position {
                continue;
            }
            let (glsl_type, width) = match p.ty {
                Ty::Scalar(Scalar::Float) => ("float", 1),
                Ty::Scalar(Scalar::Int) => ("int", 1),
                Ty::Vector(Scalar::Float, 2) => ("vec2", 2),
                Ty::Vector(Scalar::Float, 3) => ("vec3", 3),
                ref other => {
                    return Err(format!(
                        "parameter `{}` has type {other:?}, which a probe cannot carry",
                        p.name
                    ))
                }
            };
            packed.push(PackedParam {
                name: p.name.clone(),
                glsl_type,
                offset,
                width,
            });
            offset += width;
        }
        if offset > 4 {
            return Err("its parameters besides the position need more than four floats".into());
        }
        let declarations = declarations_of(analysis, n).ok_or("its definition was not found")?;
        let name_range = composed
            .user_range(f.name_range.clone())
            .ok_or("its name comes from a macro or another file")?;
        let definition = composed
            .user_range(f.range.clone())
            .ok_or("it is defined in a macro or another file")?;
        Ok(Signature {
            name: n.name.clone(),
            position,
            declarations,
            names: f.params.iter().map(|p| p.name.clone()).collect(),
            packed,
            name_range,
            definition,
        })
    }

    /// `vec4(...)` packing the non-position arguments (named as the parameters).
    pub fn pack_expression(&self) -> String {
        let mut comps: Vec<String> = Vec::new();
        for p in &self.packed {
            match p.width {
                1 => comps.push(format!("float({})", p.name)),
                w => comps.extend((0..w).map(|c| format!("{}.{}", p.name, ["x", "y", "z"][c]))),
            }
        }
        while comps.len() < 4 {
            comps.push("0.0".into());
        }
        format!("vec4({})", comps.join(", "))
    }

    /// A call of the function at `pos` with arguments unpacked from the `vec4` named `args`.
    pub fn call(&self, function: &str, pos: &str, args: &str) -> String {
        let mut out = Vec::new();
        let mut packed = self.packed.iter();
        for i in 0..self.names.len() {
            if i == self.position {
                out.push(pos.to_string());
                continue;
            }
            let p = packed.next().expect("one packed entry per other parameter");
            let c = |k: usize| format!("{args}.{}", ["x", "y", "z", "w"][k]);
            out.push(match p.glsl_type {
                "float" => c(p.offset),
                "int" => format!("int({})", c(p.offset)),
                "vec2" => format!("vec2({}, {})", c(p.offset), c(p.offset + 1)),
                _ => format!(
                    "vec3({}, {}, {})",
                    c(p.offset),
                    c(p.offset + 1),
                    c(p.offset + 2)
                ),
            });
        }
        format!("{function}({})", out.join(", "))
    }
}
