//! Channel kinds from types: `texture(iChannelN, coord)` with a three-component coordinate reads
//! a cubemap, `texelFetch(iChannelN, ivec3, ...)` a volume, and a channel passed to a
//! `samplerCube` parameter is a cubemap. Decides what the token-level guess could not.

use std::collections::HashMap;

use glsl_lang::ast::{self, ExprData};

use super::syntax;
use super::types::{self, Dim, Env, Ty, Visit};
use crate::glsl::builtins::{self, Coordinate};
use crate::glsl::shadertoy::{channel_index, ChannelKind};

/// The channel an expression names: `iChannelN` in a pass, or what the harness macro expands it
/// to in a whole harness text, `samplerXX(iChannelN_tex, iChannelN_smp)`.
pub fn channel_of(e: &ast::Expr) -> Option<u8> {
    let ExprData::FunCall(f, args) = &e.content else {
        return match &e.content {
            ExprData::Variable(v) => channel_index(v.0.as_str()),
            _ => None,
        };
    };
    syntax::constructor_type(f)?;
    let ExprData::Variable(tex) = &args.first()?.content else {
        return None;
    };
    channel_index(tex.0.as_str().strip_suffix("_tex")?)
}

#[derive(Default)]
struct Infer {
    kinds: HashMap<u8, ChannelKind>,
}

impl Infer {
    fn note(&mut self, ch: u8, kind: ChannelKind) {
        let e = self.kinds.entry(ch).or_insert(kind);
        if *e == ChannelKind::Texture2D {
            *e = kind;
        }
    }
}

impl Visit for Infer {
    fn expr(&mut self, e: &ast::Expr, env: &Env) {
        let ExprData::FunCall(f, args) = &e.content else {
            return;
        };
        let Some(name) = syntax::call_name(f) else {
            return;
        };
        if let Some(sigs) = (!env.functions(name).is_empty()).then(|| env.functions(name)) {
            for (i, a) in args.iter().enumerate() {
                let Some(ch) = channel_of(a) else { continue };
                let dims: Vec<Dim> = sigs
                    .iter()
                    .filter(|s| s.params.len() == args.len())
                    .filter_map(|s| match s.params[i] {
                        Some(Ty::Sampler(d)) => Some(d),
                        _ => None,
                    })
                    .collect();
                if let [d] = dims.as_slice() {
                    if let Some(kind) = ChannelKind::of_dim(*d) {
                        self.note(ch, kind);
                    }
                }
            }
            return;
        }
        let (Some(ch), Some(coord)) = (args.first().and_then(channel_of), args.get(1)) else {
            return;
        };
        let Some(size) = env.type_of(coord).and_then(|t| t.size()) else {
            return;
        };
        match (builtins::coordinate(name), size) {
            (Some(Coordinate::Texel), 3) => self.note(ch, ChannelKind::Texture3D),
            (Some(Coordinate::Texel), 2) => self.note(ch, ChannelKind::Texture2D),
            (Some(Coordinate::Sampled), 3) => self.note(ch, ChannelKind::Cube),
            (Some(Coordinate::Sampled), 2) => self.note(ch, ChannelKind::Texture2D),
            _ => {}
        }
    }
}

/// Kinds of the channels whose use tells.
pub fn infer(ast: &syntax::Ast) -> HashMap<u8, ChannelKind> {
    let mut v = Infer::default();
    types::walk(ast, &mut v);
    v.kinds
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn infers_from_coordinates_and_parameters() {
        let src = "#version 450
layout(set=0,binding=1) uniform texture2D iChannel0_tex; layout(set=0,binding=2) uniform sampler iChannel0_smp;
#define iChannel0 sampler2D(iChannel0_tex, iChannel0_smp)
layout(set=0,binding=3) uniform texture2D iChannel1_tex; layout(set=0,binding=4) uniform sampler iChannel1_smp;
#define iChannel1 sampler2D(iChannel1_tex, iChannel1_smp)
layout(set=0,binding=5) uniform texture2D iChannel2_tex; layout(set=0,binding=6) uniform sampler iChannel2_smp;
#define iChannel2 sampler2D(iChannel2_tex, iChannel2_smp)
struct Ray { vec3 d; };
vec3 env(samplerCube s, vec3 d) { return vec3(0.0); }
void main() {
    Ray r; r.d = vec3(1.0);
    vec4 a = texture(iChannel0, r.d * 2.0);
    vec3 b = env(iChannel1, r.d);
    vec4 c = texture(iChannel2, r.d.xy);
}";
        let ast = syntax::Ast::parse(src, crate::parse::Dialect::Vulkan, &[]).unwrap();
        let k = infer(&ast);
        assert_eq!(k.get(&0), Some(&ChannelKind::Cube));
        assert_eq!(k.get(&1), Some(&ChannelKind::Cube));
        assert_eq!(k.get(&2), Some(&ChannelKind::Texture2D));
    }

    /// In the pass as the user wrote it, `iChannelN` is a name the harness declares.
    #[test]
    fn infers_from_the_pass_as_written() {
        let src = "vec3 env(samplerCube s, vec3 d) { return vec3(0.0); }
void mainImage(out vec4 c, in vec2 u) {
    vec3 d = vec3(u, 1.0);
    c = texture(iChannel0, d) + vec4(env(iChannel1, d), 1.0) + texture(iChannel2, u);
}";
        let ast = syntax::Ast::parse(src, crate::parse::Dialect::Shadertoy, &[]).unwrap();
        let k = infer(&ast);
        assert_eq!(k.get(&0), Some(&ChannelKind::Cube));
        assert_eq!(k.get(&1), Some(&ChannelKind::Cube));
        assert_eq!(k.get(&2), Some(&ChannelKind::Texture2D));
    }
}
