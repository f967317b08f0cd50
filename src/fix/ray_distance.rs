//! Passing the ray distance: a normal function that takes only the point, called where the
//! caller has the ray distance (`calcNormal(ro + rd*t)`, what SN103 reports), gets a `float t`
//! parameter, and every call passes its own ray distance (`calcNormal(ro + rd*t, t)`).
//!
//! This is the signature change an adaptive `k*t` epsilon needs. `measure` measures such
//! epsilons on the pass changed this way (the camera capture then records `t`), and where it
//! recommends one, it prints these caller edits beside the function; `fix --estimator
//! --epsilon 'k*t'` makes them. Nothing else in the pass changes: the new parameter is read
//! only by the new body.

use serde::Serialize;

use crate::analysis::{Analysis, NormalFunction};
use crate::source::SourceFile;

/// One call of the normal function, before and after it is passed the ray distance.
#[derive(Debug, Clone, PartialEq, Eq, Serialize)]
pub struct CallerEdit {
    /// 1-based line of the call in the user's file.
    pub line: usize,
    pub before: String,
    pub after: String,
}

/// The insertions that pass the ray distance to one normal function.
#[derive(Debug, Clone, PartialEq, Eq, Serialize)]
pub struct Threading {
    /// The function.
    pub function: String,
    /// The new parameter's name (the first caller's ray distance, `t` as a rule).
    pub param: String,
    /// Where the parameter goes: the offset of the `)` closing the parameter list.
    pub param_at: usize,
    /// Insertions into the user's file: (byte offset, text), in file order.
    pub insertions: Vec<(usize, String)>,
    /// The calls as they read before and after.
    pub calls: Vec<CallerEdit>,
}

impl Threading {
    /// `text` (the user's file) with the insertions made.
    pub fn apply(&self, text: &str) -> String {
        let mut out = String::with_capacity(text.len() + 64);
        let mut at = 0;
        for (offset, s) in &self.insertions {
            out.push_str(&text[at..*offset]);
            out.push_str(s);
            at = *offset;
        }
        out.push_str(&text[at..]);
        out
    }

    /// An offset of the threaded text as the offset of the same byte in the user's file (one
    /// outside every insertion; inside one, its start).
    pub fn to_original(&self, offset: usize) -> usize {
        let mut shift = 0;
        for (at, s) in &self.insertions {
            let start = at + shift;
            if offset < start {
                break;
            }
            if offset < start + s.len() {
                return *at;
            }
            shift += s.len();
        }
        offset - shift
    }
}

/// How `n` would be passed the ray distance its callers have, or why it cannot: it takes a
/// float already, a call lacks the ray distance or sits outside the user's file, it has a
/// prototype, or the name is taken inside it.
pub fn plan(
    analysis: &Analysis<'_>,
    file: &SourceFile,
    n: &NormalFunction,
) -> Result<Threading, String> {
    let prog = &analysis.program;
    let composed = &prog.unit.composed;
    let text = file.text();
    let defs: Vec<_> = prog.functions.iter().filter(|f| f.name == n.name).collect();
    if defs.len() != 1 {
        return Err(format!(
            "`{}` is declared more than once (a prototype or an overload)",
            n.name
        ));
    }
    let f = defs[0];
    // A float that every call passes as one constant (a step `h` called with `0.001`), or as a
    // constant times the ray distance (`0.0002*t`), is not the ray distance, and the function
    // can take one beside it; any other float may already
    // be it, or is something a new `t` would be confused with.
    let taken = (0..f.params.len()).any(|i| {
        !matches!(
            analysis.float_param(n, i),
            None | Some(
                crate::analysis::FloatParam::Constant(_)
                    | crate::analysis::FloatParam::ScaledRayDistance(_)
            )
        )
    });
    if taken {
        return Err(format!("`{}` already takes a float", n.name));
    }
    let calls = analysis
        .scene
        .calls
        .get(&n.name)
        .filter(|c| !c.is_empty())
        .ok_or_else(|| format!("nothing calls `{}`", n.name))?;
    let param = calls[0]
        .ray_distance
        .clone()
        .ok_or_else(|| format!("a call of `{}` has no ray distance at hand", n.name))?;
    let body = composed
        .user_range(n.range.clone())
        .ok_or_else(|| format!("`{}` is not defined in this file", n.name))?;
    if crate::source::identifiers(&text[body.clone()]).any(|id| id == param) {
        return Err(format!("`{param}` is already a name inside `{}`", n.name));
    }
    let name = composed
        .user_range(n.name_range.clone())
        .ok_or_else(|| format!("`{}`'s name comes from a macro", n.name))?;
    let close = matching_paren(text, name.end)
        .ok_or_else(|| format!("`{}`'s parameter list was not found", n.name))?;
    let mut insertions = vec![(close, format!(", float {param}"))];
    let mut edits = Vec::new();
    for call in calls {
        let t = call
            .ray_distance
            .as_deref()
            .ok_or_else(|| format!("a call of `{}` has no ray distance at hand", n.name))?;
        let r = composed
            .user_range(call.range.clone())
            .ok_or_else(|| format!("a call of `{}` is in a macro or the Common tab", n.name))?;
        if !text[..r.end].ends_with(')') {
            return Err(format!(
                "a call of `{}` does not end in its argument list",
                n.name
            ));
        }
        let before = text[r.clone()].to_string();
        let after = format!("{}, {t})", &before[..before.len() - 1]);
        insertions.push((r.end - 1, format!(", {t}")));
        edits.push(CallerEdit {
            line: file.line_col(r.start).0,
            before,
            after,
        });
    }
    insertions.sort();
    insertions.dedup_by_key(|(at, _)| *at);
    Ok(Threading {
        function: n.name.clone(),
        param,
        param_at: close,
        insertions,
        calls: edits,
    })
}

/// The offset of the `)` closing the first `(` at or after `from`.
fn matching_paren(text: &str, from: usize) -> Option<usize> {
    let open = from + text[from..].find('(')?;
    let mut depth = 0usize;
    for (i, c) in text[open..].char_indices() {
        match c {
            '(' => depth += 1,
            ')' => {
                depth -= 1;
                if depth == 0 {
                    return Some(open + i);
                }
            }
            _ => {}
        }
    }
    None
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::analysis;
    use crate::parse;
    use crate::source::compose::compose;

    fn threading(src: &str) -> Result<(Threading, String), String> {
        let src = src.to_string();
        parse::with_large_stack(move || {
            let file = SourceFile::new("t.glsl", src.clone());
            let composed = compose(&file, None);
            let unit = parse::parse(composed).unwrap();
            let a = analysis::analyze(&unit);
            let t = plan(&a, &file, &a.normals[0])?;
            let out = t.apply(&src);
            Ok((t, out))
        })
    }

    const SCENE: &str = "float map(vec3 p) { return length(p) - 1.0; }
vec3 calcNormal(in vec3 pos)
{
    vec2 e = vec2(1.0, -1.0)*0.5773*0.0005;
    return normalize(e.xyy*map(pos + e.xyy) + e.yyx*map(pos + e.yyx) +
                     e.yxy*map(pos + e.yxy) + e.xxx*map(pos + e.xxx));
}
void mainImage(out vec4 o, in vec2 u)
{
    vec3 ro = vec3(0.0, 0.0, 3.0), rd = vec3(0.0, 0.0, -1.0);
    float t = 2.0;
    vec3 nor = calcNormal(ro + rd*t);
    o = vec4(nor, 1.0);
}
";

    #[test]
    fn the_function_takes_t_and_every_call_passes_it() {
        let (t, out) = threading(SCENE).unwrap();
        assert_eq!(t.param, "t");
        assert!(
            out.contains("vec3 calcNormal(in vec3 pos, float t)"),
            "{out}"
        );
        assert!(out.contains("calcNormal(ro + rd*t, t);"), "{out}");
        assert_eq!(
            t.calls,
            vec![CallerEdit {
                line: 12,
                before: "calcNormal(ro + rd*t)".into(),
                after: "calcNormal(ro + rd*t, t)".into(),
            }]
        );
        // Offsets after the insertions map back to the same bytes of the original.
        let at = out.find("o = vec4").unwrap();
        assert_eq!(&SCENE[t.to_original(at)..][..8], "o = vec4");
        let body = out.find("vec2 e").unwrap();
        assert_eq!(&SCENE[t.to_original(body)..][..6], "vec2 e");
    }

    #[test]
    fn not_where_a_caller_has_no_ray_distance() {
        let src = SCENE.replace("calcNormal(ro + rd*t)", "calcNormal(ro)");
        assert!(threading(&src).is_err());
        let src = SCENE.replace("0.5773*0.0005", "0.5773*0.0005; float t = 1.0");
        assert!(threading(&src).unwrap_err().contains("already a name"));
    }

    #[test]
    fn beside_a_step_every_call_passes_as_a_constant_but_not_beside_another_float() {
        // `h` is a step (every call passes 0.001): the function takes `t` beside it.
        let step = SCENE
            .replace(
                "calcNormal(in vec3 pos)",
                "calcNormal(in vec3 pos, float h)",
            )
            .replace("0.5773*0.0005", "0.5773*h")
            .replace("calcNormal(ro + rd*t)", "calcNormal(ro + rd*t, 0.001)");
        let (t, out) = threading(&step).unwrap();
        assert!(
            out.contains("calcNormal(in vec3 pos, float h, float t)"),
            "{out}"
        );
        assert!(out.contains("calcNormal(ro + rd*t, 0.001, t);"), "{out}");
        assert_eq!(t.param, "t");
        // A sign chosen at run time may be anything: no second float is added.
        let sign = SCENE
            .replace(
                "calcNormal(in vec3 pos)",
                "calcNormal(in vec3 pos, float s)",
            )
            .replace("return normalize(", "return s * normalize(")
            .replace(
                "calcNormal(ro + rd*t)",
                "calcNormal(ro + rd*t, iMouse.z > 0.0 ? -1.0 : 1.0)",
            );
        assert!(threading(&sign)
            .unwrap_err()
            .contains("already takes a float"));
        // Nor beside the ray distance itself.
        let passed = SCENE
            .replace(
                "calcNormal(in vec3 pos)",
                "calcNormal(in vec3 pos, float d)",
            )
            .replace("calcNormal(ro + rd*t)", "calcNormal(ro + rd*t, t)");
        assert!(threading(&passed)
            .unwrap_err()
            .contains("already takes a float"));
    }
}
