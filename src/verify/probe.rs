//! The normal probe: the points where a scene evaluates its normal function, and the shaders
//! that evaluate a normal function at given points.
//!
//! Points come from the scene itself: a *capture* render wraps the normal function so that each
//! pixel records the position (and the other arguments) of its first normal evaluation. Both
//! the original and the rewritten normal function are then evaluated at exactly those points in
//! compute shaders, so the comparison covers the visible surface and nothing else. A fallback
//! traces rays from a sphere of viewpoints with the scene's own SDF.

use super::signature::Signature;
use crate::analysis::NormalFunction;
use crate::rewrite::tetra_loop::Wrap;

/// Suffix given to the renamed original in a capture render.
const IMPL_SUFFIX: &str = "__sn_probe";
/// Invocations per workgroup of the probe shaders (the GPU layer's 2D split assumes `(X,1,1)`).
pub const LOCAL_SIZE: u32 = 64;

/// Storage binding of capture buffer `k` (after the harness's own bindings).
pub fn capture_binding(first_free: u32, k: usize) -> u32 {
    first_free + k as u32
}

/// The user's text with each normal function wrapped so that a render records, per pixel, two
/// `vec4`s: `(position, 1)` and the packed other arguments. `width` is the render width.
pub fn instrument(user_text: &str, sigs: &[Signature], width: u32, first_free: u32) -> String {
    let mut edits: Vec<(std::ops::Range<usize>, String)> = Vec::new();
    for (k, s) in sigs.iter().enumerate() {
        edits.push((s.name_range.clone(), format!("{}{IMPL_SUFFIX}", s.name)));
        let pos = &s.names[s.position];
        let wrapper = format!(
            "\nlayout(std430, set=0, binding={b}) buffer SnCapture{k} {{ vec4 sn_capture{k}[]; }};\n\
             vec3 {name}({decls})\n{{\n\
             \x20   uint sn_i = 2u*(uint(gl_FragCoord.y)*{width}u + uint(gl_FragCoord.x));\n\
             \x20   if (sn_capture{k}[sn_i].w == 0.0)\n    {{\n\
             \x20       sn_capture{k}[sn_i] = vec4({pos}, 1.0);\n\
             \x20       sn_capture{k}[sn_i + 1u] = {pack};\n    }}\n\
             \x20   return {name}{IMPL_SUFFIX}({args});\n}}\n",
            b = capture_binding(first_free, k),
            name = s.name,
            decls = s.declarations.join(", "),
            pack = s.pack_expression(),
            args = s.names.join(", "),
        );
        let end = s.definition.end;
        edits.push((end..end, wrapper));
    }
    edits.sort_by_key(|e| e.0.start);
    let mut out = String::with_capacity(user_text.len() + 1024);
    let mut at = 0;
    for (range, text) in edits {
        out.push_str(&user_text[at..range.start]);
        out.push_str(&text);
        at = range.end;
    }
    out.push_str(&user_text[at..]);
    out
}

/// The renamed original's suffix in a WebGL2 capture: GLSL ES reserves names with `__`.
const ES_IMPL_SUFFIX: &str = "_sn_probe";

/// The globals [`instrument_globals`] stores a call's position and packed arguments in.
pub const CAPTURE_GLOBALS: (&str, &str) = ("sn_capture_p", "sn_capture_a");

/// The user's text with the normal function `sig` wrapped so that its first call in a pixel
/// stores `(position, 1)` and the packed other arguments in two globals
/// ([`CAPTURE_GLOBALS`]), for a `main` that writes them out: WebGL2 has no storage buffers,
/// but a fragment's globals are its own.
pub fn instrument_globals(user_text: &str, sig: &Signature) -> String {
    let (p, a) = CAPTURE_GLOBALS;
    let pos = &sig.names[sig.position];
    let wrapper = format!(
        "\nvec4 {p} = vec4(0.0);\nvec4 {a} = vec4(0.0);\n\
         vec3 {name}({decls})\n{{\n\
         \x20   if ({p}.w == 0.0)\n    {{\n\
         \x20       {p} = vec4({pos}, 1.0);\n\
         \x20       {a} = {pack};\n    }}\n\
         \x20   return {name}{ES_IMPL_SUFFIX}({args});\n}}\n",
        name = sig.name,
        decls = sig.declarations.join(", "),
        pack = sig.pack_expression(),
        args = sig.names.join(", "),
    );
    let (name, def) = (sig.name_range.clone(), sig.definition.end);
    format!(
        "{}{}{ES_IMPL_SUFFIX}{}{wrapper}{}",
        &user_text[..name.start],
        sig.name,
        &user_text[name.end..def],
        &user_text[def..]
    )
}

/// Binding of the probe points buffer (two `vec4` per point) and of the result buffer.
pub fn eval_bindings(first_free: u32) -> (u32, u32) {
    (first_free, first_free + 1)
}

/// Compute entry: evaluates `function` (with signature `sig`) at every point.
pub fn eval_entry(sig: &Signature, function: &str, first_free: u32) -> (String, String) {
    let (points, normals) = eval_bindings(first_free);
    let declarations = format!(
        "layout(std430, set=0, binding={points}) buffer SnPoints {{ vec4 sn_points[]; }};\n\
         layout(std430, set=0, binding={normals}) buffer SnNormals {{ vec4 sn_normals[]; }};\n"
    );
    let call = sig.call(function, "sn_p.xyz", "sn_a");
    let body = format!(
        "    uint sn_i = gl_GlobalInvocationID.x + gl_GlobalInvocationID.y * gl_NumWorkGroups.x * {LOCAL_SIZE}u;\n\
         \x20   if (sn_i >= uint(sn_normals.length())) return;\n\
         \x20   vec4 sn_p = sn_points[2u*sn_i];\n\
         \x20   vec4 sn_a = sn_points[2u*sn_i + 1u];\n\
         \x20   if (sn_p.w == 0.0) {{ sn_normals[sn_i] = vec4(0.0); return; }}\n\
         \x20   sn_normals[sn_i] = vec4({call}, 1.0);\n"
    );
    (declarations, body)
}

/// Where the sphere of viewpoints is and how many rays it casts.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Sphere {
    pub radius: f32,
    pub rays: u32,
}

/// Compute entry tracing rays from a Fibonacci sphere of viewpoints towards the origin with the
/// scene's SDF; writes points in the capture layout. `Err` when the SDF call or the normal's
/// other parameters cannot be formed outside the scene's own code.
pub fn trace_entry(
    n: &NormalFunction,
    sig: &Signature,
    wrap: Option<&Wrap>,
    sphere: Sphere,
    first_free: u32,
    is_global: impl Fn(&str) -> bool,
) -> Result<(String, String), String> {
    for a in &n.sdf.extra_args {
        let local = crate::source::identifiers(a).find(|id| !is_global(id));
        if let Some(id) = local {
            return Err(format!(
                "the SDF call takes `{a}`, and `{id}` has no value on a probe ray"
            ));
        }
    }
    // What a wrapper holds beside the point (`vec4(<pos>, iTime)`) needs a value on the ray
    // as the extra arguments do.
    if let Some(w) = wrap {
        // A constructor (`vec4`, the struct's name) and a builtin (`sin(iTime)`) are not values.
        let local = crate::source::identifiers(&w.before)
            .chain(crate::source::identifiers(&w.after))
            .find(|id| {
                !is_global(id)
                    && !crate::glsl::ty::is_value_type_name(id)
                    && !crate::glsl::builtins::is_builtin(id)
            });
        if let Some(id) = local {
            return Err(format!(
                "the SDF call takes its point inside `{}`, and `{id}` has no value on a probe ray",
                w.around(&n.position_param)
            ));
        }
    }
    let mut args = Vec::new();
    for p in &sig.packed {
        if p.glsl_type == "float" && crate::analysis::scene::is_distance_name(&p.name) {
            args.push(p.offset);
        } else {
            return Err(format!(
                "parameter `{}` of `{}` has no value on a probe ray",
                p.name, sig.name
            ));
        }
    }
    let mut call_args: Vec<String> = n.sdf.extra_args.clone();
    let point = wrap.map_or_else(|| "sn_q".to_string(), |w| w.around("sn_q"));
    call_args.insert(n.sdf.position_arg.min(call_args.len()), point);
    let accessor = n
        .sdf
        .accessor
        .as_ref()
        .map(|a| format!(".{a}"))
        .unwrap_or_default();
    let sdf = format!("{}({}){accessor}", n.sdf.callee, call_args.join(", "));
    let mut pack = ["0.0"; 4].map(String::from);
    for off in args {
        pack[off] = "sn_t".into();
    }
    let (points, _) = eval_bindings(first_free);
    let declarations = format!(
        "layout(std430, set=0, binding={points}) buffer SnPoints {{ vec4 sn_points[]; }};\n"
    );
    let body = format!(
        "    uint sn_i = gl_GlobalInvocationID.x + gl_GlobalInvocationID.y * gl_NumWorkGroups.x * {LOCAL_SIZE}u;\n\
         \x20   if (sn_i >= {rays}u) return;\n\
         \x20   float sn_f = float(sn_i) + 0.5;\n\
         \x20   float sn_z = 1.0 - 2.0*sn_f/{rays}.0;\n\
         \x20   float sn_r = sqrt(max(0.0, 1.0 - sn_z*sn_z));\n\
         \x20   float sn_phi = 2.39996323*sn_f;\n\
         \x20   vec3 sn_ro = {radius:?}*vec3(sn_r*cos(sn_phi), sn_z, sn_r*sin(sn_phi));\n\
         \x20   vec3 sn_jit = fract(sin(vec3(12.9898, 78.233, 37.719)*sn_f)*43758.5453) - 0.5;\n\
         \x20   vec3 sn_rd = normalize(0.6*{radius:?}*sn_jit - sn_ro);\n\
         \x20   float sn_t = 0.0;\n\
         \x20   vec4 sn_hit = vec4(0.0);\n\
         \x20   for (int sn_s = 0; sn_s < 256; sn_s++)\n    {{\n\
         \x20       vec3 sn_q = sn_ro + sn_rd*sn_t;\n\
         \x20       float sn_h = {sdf};\n\
         \x20       if (abs(sn_h) < 1e-4*max(sn_t, 1.0)) {{ sn_hit = vec4(sn_q, 1.0); break; }}\n\
         \x20       sn_t += sn_h;\n\
         \x20       if (sn_t > {far:?}) break;\n    }}\n\
         \x20   sn_points[2u*sn_i] = sn_hit;\n\
         \x20   sn_points[2u*sn_i + 1u] = vec4({pack});\n",
        rays = sphere.rays,
        radius = sphere.radius,
        far = 3.0 * sphere.radius,
        pack = pack.join(", "),
    );
    Ok((declarations, body))
}

/// The points of a capture or trace buffer that hold a hit, as two `vec4` each.
pub fn hits(buffer: &[u8]) -> Vec<[f32; 8]> {
    let floats: Vec<f32> = buffer
        .chunks_exact(4)
        .map(|b| f32::from_le_bytes([b[0], b[1], b[2], b[3]]))
        .collect();
    floats
        .chunks_exact(8)
        .filter(|c| c[3] != 0.0)
        .map(|c| {
            let mut p = [0.0; 8];
            p.copy_from_slice(c);
            p
        })
        .collect()
}

/// The points as the bytes of a probe points buffer.
pub fn points_bytes(points: &[[f32; 8]]) -> Vec<u8> {
    points
        .iter()
        .flatten()
        .flat_map(|f| f.to_le_bytes())
        .collect()
}

/// The normals written by an evaluation (`None` where the point was not a hit).
pub fn normals(buffer: &[u8]) -> Vec<[f32; 3]> {
    buffer
        .chunks_exact(16)
        .map(|c| {
            let f =
                |i: usize| f32::from_le_bytes([c[4 * i], c[4 * i + 1], c[4 * i + 2], c[4 * i + 3]]);
            [f(0), f(1), f(2)]
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sig() -> Signature {
        Signature {
            name: "calcNormal".into(),
            position: 0,
            declarations: vec!["in vec3 pos".into(), "float t".into()],
            names: vec!["pos".into(), "t".into()],
            packed: vec![super::super::signature::PackedParam {
                name: "t".into(),
                glsl_type: "float",
                offset: 0,
                width: 1,
            }],
            name_range: 5..15,
            definition: 0..40,
        }
    }

    #[test]
    fn instrumentation_renames_and_wraps() {
        let text = "vec3 calcNormal(in vec3 pos, float t) { return pos; }\nvoid x(){}";
        let mut s = sig();
        s.definition = 0..text.find('\n').unwrap();
        let out = instrument(text, &[s], 320, 16);
        assert!(out.starts_with("vec3 calcNormal__sn_probe(in vec3 pos, float t) { return pos; }\nlayout(std430, set=0, binding=16) buffer SnCapture0"));
        assert!(out.contains("uint(gl_FragCoord.y)*320u"));
        assert!(out.contains("sn_capture0[sn_i + 1u] = vec4(float(t), 0.0, 0.0, 0.0);"));
        assert!(out.contains("return calcNormal__sn_probe(pos, t);"));
        assert!(out.ends_with("}\n\nvoid x(){}"));
    }

    #[test]
    fn global_instrumentation_stores_the_first_call() {
        let text = "vec3 calcNormal(in vec3 pos, float t) { return pos; }\nvoid x(){}";
        let mut s = sig();
        s.definition = 0..text.find('\n').unwrap();
        let out = instrument_globals(text, &s);
        assert!(out.starts_with("vec3 calcNormal_sn_probe(in vec3 pos, float t) { return pos; }\nvec4 sn_capture_p = vec4(0.0);"), "{out}");
        assert!(out.contains("if (sn_capture_p.w == 0.0)"), "{out}");
        assert!(
            out.contains("sn_capture_a = vec4(float(t), 0.0, 0.0, 0.0);"),
            "{out}"
        );
        assert!(out.contains("return calcNormal_sn_probe(pos, t);"), "{out}");
        assert!(out.ends_with("}\n\nvoid x(){}"), "{out}");
    }

    #[test]
    fn evaluation_calls_with_unpacked_arguments() {
        let (_, body) = eval_entry(&sig(), "calcNormal", 16);
        assert!(
            body.contains("vec4(calcNormal(sn_p.xyz, sn_a.x), 1.0)"),
            "{body}"
        );
    }

    #[test]
    fn buffers_round_trip() {
        let pts = vec![[1.0, 2.0, 3.0, 1.0, 0.5, 0.0, 0.0, 0.0], [0.0; 8]];
        let bytes = points_bytes(&pts);
        assert_eq!(hits(&bytes), vec![pts[0]]);
    }
}
