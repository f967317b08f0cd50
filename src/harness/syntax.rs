//! The gap passes' view of a pass: the front end's syntax tree with byte spans, plus what is
//! needed to edit the text without breaking macros, and what the harness declares around it.
//!
//! glsl-lang expands macros while parsing and gives every token of an expansion (body and
//! arguments alike) the span of the whole invocation, `rot(0.3)`. So a node whose span is
//! exactly an invocation may be the whole expansion or any piece of it: passes do not edit at
//! such a span. To change a token that comes from a macro body (`mat2` in
//! `#define rot(a) mat2(...)`), a pass asks [`Ast::macro_token`] for that token in the body,
//! which changes every expansion alike.

use std::collections::HashSet;
use std::ops::Range;

use glsl_lang::ast;

use super::lex::{self, TokKind};
use crate::glsl::ty::Ty;
use crate::parse::{Dialect, ParseFailure};
use crate::source::edit::{Edit, Edits, Piece};

/// A text the gap passes work on (the pass, or a whole Vulkan shader), as the front end parsed
/// it, with what the wrapping declares around it.
#[derive(Debug)]
pub struct Ast {
    pub unit: ast::TranslationUnit,
    /// Ranges of `#define` lines.
    pub defines: Vec<Range<usize>>,
    /// Macro invocations in the code (not in directives): the range, and the index in
    /// `macros` of the macro.
    pub invocations: Vec<(Range<usize>, usize)>,
    /// Macros by definition order: name and body range.
    pub macros: Vec<(String, Range<usize>)>,
    /// Every identifier spelled in the text and in the harness around it, to make fresh names.
    pub idents: HashSet<String>,
    /// The variables the harness declares around the pass (Shadertoy uniforms, `iChannelN`),
    /// with their types: the text reads them without declaring them.
    pub around: Vec<(String, Ty)>,
    /// Ranges where the text reads a macro the harness predefines (`HW_PERFORMANCE`): the
    /// tree holds its value there, not the name.
    predefined_uses: Vec<Range<usize>>,
}

/// Why glsl-lang rejected the text (the front end's failure, at an offset into the text).
pub type SyntaxError = ParseFailure;

impl Ast {
    /// Parses `text` with the front end ([`crate::parse::parse_text`]). Run on a thread with a
    /// large stack (the tree of a long expression is as deep as it is long).
    pub fn parse(
        text: &str,
        dialect: Dialect,
        predefined: &[(&str, i64)],
    ) -> Result<Ast, SyntaxError> {
        let parsed = crate::parse::parse_text(text, dialect, predefined)?;
        Ok(Ast::from_unit(text, parsed.unit, predefined))
    }

    /// The passes' view of a tree the front end made of `text`.
    pub fn from_unit(text: &str, unit: ast::TranslationUnit, predefined: &[(&str, i64)]) -> Ast {
        let toks = lex::tokenize(text);
        let mut defines = Vec::new();
        let mut macros: Vec<(String, Range<usize>)> = Vec::new();
        let mut function_like: Vec<bool> = Vec::new();
        let mut invocations = Vec::new();
        let mut idents = HashSet::new();
        let mut predefined_uses = Vec::new();
        for (i, t) in toks.iter().enumerate() {
            match t.kind {
                TokKind::Directive => {
                    if let Some(def) = lex::parse_define(text, t) {
                        defines.push(t.range());
                        macros.push((def.name.to_string(), def.body.clone()));
                        function_like.push(def.params.is_some());
                        for bt in lex::tokenize(&text[def.body.clone()]) {
                            if bt.kind == TokKind::Ident {
                                idents.insert(bt.text(&text[def.body.clone()]).to_string());
                            }
                        }
                    }
                }
                TokKind::Ident => {
                    let name = t.text(text);
                    idents.insert(name.to_string());
                    let Some(m) = macros.iter().rposition(|(n, _)| n == name) else {
                        if predefined.iter().any(|(n, _)| *n == name) {
                            predefined_uses.push(t.range());
                        }
                        continue;
                    };
                    if !function_like[m] {
                        invocations.push((t.range(), m));
                    } else if toks.get(i + 1).is_some_and(|n| n.is(text, "(")) {
                        if let Some(close) = lex::matching_close(text, &toks, i + 1) {
                            invocations.push((t.start..toks[close].end, m));
                        }
                    }
                }
                _ => {}
            }
        }
        Ast {
            unit,
            defines,
            invocations,
            macros,
            idents,
            around: Vec::new(),
            predefined_uses,
        }
    }

    /// Tells the view what the harness around the text declares (`around`) and spells
    /// (`names`, kept from fresh names).
    pub fn surround(&mut self, around: Vec<(String, Ty)>, names: impl IntoIterator<Item = String>) {
        self.idents.extend(names);
        self.idents.extend(around.iter().map(|(n, _)| n.clone()));
        self.around = around;
    }

    /// The type the harness gives a name it declares around the text.
    pub fn around(&self, name: &str) -> Option<&Ty> {
        self.around.iter().find(|(n, _)| n == name).map(|(_, t)| t)
    }
}

/// Byte range of a node's span.
pub fn span<T>(node: &lang_util::node::Node<T>) -> Option<Range<usize>>
where
    T: lang_util::NodeContent,
{
    node.span
        .map(|s| usize::from(s.start().offset)..usize::from(s.end().offset))
}

impl Ast {
    /// The `#define` line containing `offset`, if any.
    fn define_at(&self, offset: usize) -> Option<usize> {
        self.defines
            .iter()
            .position(|r| r.start <= offset && offset < r.end)
    }

    /// Whether a node's span is its own text, safe to edit at: not a macro invocation (whose
    /// span every token of the expansion shares), not inside a `#define` line.
    pub fn editable(&self, range: &Range<usize>) -> bool {
        range.start <= range.end
            && self.define_at(range.start).is_none()
            && !self.from_macro(range)
            && !self.predefined_uses.contains(range)
    }

    /// Whether the span is a macro invocation: the node came out of a macro expansion.
    pub fn from_macro(&self, range: &Range<usize>) -> bool {
        self.invocations.iter().any(|(r, _)| r == range)
    }

    /// Whether `range` lies inside a `#define` line (an edit there changes every expansion).
    pub fn in_macro(&self, range: &Range<usize>) -> bool {
        self.define_at(range.start).is_some()
    }

    /// For a node that came out of the macro invoked at `range`, the range of the one token
    /// spelled `token` in that macro's body, if there is exactly one.
    pub fn macro_token(
        &self,
        text: &str,
        range: &Range<usize>,
        token: &str,
    ) -> Option<Range<usize>> {
        let &(_, m) = self.invocations.iter().find(|(r, _)| r == range)?;
        // The token may come from a macro that this one's body invokes (`#define SPIN(q, a)
        // q *= ROT(a)` with `mat2` in `ROT`): those bodies are searched too, and the token must
        // still be the only one of its spelling in all of them.
        let mut hits = Vec::new();
        let mut todo = vec![m];
        let mut seen = vec![m];
        while let Some(m) = todo.pop() {
            let body = self.macros[m].1.clone();
            let src = &text[body.clone()];
            for t in lex::tokenize(src) {
                let word = t.text(src);
                if word == token {
                    hits.push(body.start + t.start..body.start + t.end);
                } else if t.kind == TokKind::Ident {
                    // The definition in force at the invocation, where the preprocessor
                    // expands the inner macro.
                    let inner = self
                        .macros
                        .iter()
                        .zip(&self.defines)
                        .rposition(|((n, _), d)| n == word && d.start < range.start);
                    if let Some(inner) = inner {
                        if !seen.contains(&inner) && seen.len() < 16 {
                            seen.push(inner);
                            todo.push(inner);
                        }
                    }
                }
            }
        }
        match hits.as_slice() {
            [one] => Some(one.clone()),
            _ => None,
        }
    }

    /// The same edits again in every word-for-word redefinition of a macro whose body `edits`
    /// change. GLSL lets a macro be defined again with an identical body, and naga refuses a
    /// redefinition that differs ("DefineRedefined"), so an edit in one copy of the body (a
    /// pass edits the definition the invocation it saw expands) must be made in each. A copy
    /// that `edits` already change is left to them.
    pub fn mirror_in_redefinitions(&self, text: &str, edits: &Edits) -> Edits {
        let mut out = Edits::new();
        let inside = |r: &Range<usize>, d: &Range<usize>| d.start <= r.start && r.end <= d.end;
        for (i, (name, body)) in self.macros.iter().enumerate() {
            let mine: Vec<&Edit> = edits.iter().filter(|e| inside(&e.range, body)).collect();
            if mine.is_empty() {
                continue;
            }
            let def = &self.defines[i];
            for (j, (other, _)) in self.macros.iter().enumerate() {
                let copy = &self.defines[j];
                if j == i
                    || other != name
                    || text.get(copy.clone()) != text.get(def.clone())
                    || edits.iter().any(|e| inside(&e.range, copy))
                {
                    continue;
                }
                let shift = |r: &Range<usize>| {
                    r.start - def.start + copy.start..r.end - def.start + copy.start
                };
                for e in &mine {
                    out.push(Edit {
                        range: shift(&e.range),
                        pieces: e
                            .pieces
                            .iter()
                            .map(|p| match p {
                                Piece::Copy(r) if inside(r, def) => Piece::Copy(shift(r)),
                                other => other.clone(),
                            })
                            .collect(),
                    });
                }
            }
        }
        out
    }

    /// A name based on `base` that the text does not use, remembered so that two passes in the
    /// same round do not pick the same one.
    pub fn fresh_name(&self, base: &str, taken: &mut HashSet<String>) -> String {
        let mut name = base.to_string();
        let mut n = 1;
        while self.idents.contains(&name) || taken.contains(&name) {
            n += 1;
            name = format!("{base}{n}");
        }
        taken.insert(name.clone());
        name
    }
}

/// The function name of a call like `f(x)`, if it is a plain identifier.
pub fn call_name(f: &ast::FunIdentifier) -> Option<&str> {
    f.as_ident().map(|i| i.0.as_str())
}

/// The type name of a constructor call like `vec4(x)` (without array brackets).
pub fn constructor_type(f: &ast::FunIdentifier) -> Option<&ast::TypeSpecifier> {
    match &f.content {
        ast::FunIdentifierData::TypeSpecifier(t) => Some(t),
        ast::FunIdentifierData::Expr(_) => None,
    }
}

/// Every function defined or declared in the unit, with the names of the user-defined ones.
pub fn user_functions(unit: &ast::TranslationUnit) -> HashSet<String> {
    unit.0
        .iter()
        .filter_map(|d| match &d.content {
            ast::ExternalDeclarationData::FunctionDefinition(f) => {
                Some(f.prototype.name.0.to_string())
            }
            ast::ExternalDeclarationData::Declaration(decl) => match &decl.content {
                ast::DeclarationData::FunctionPrototype(p) => Some(p.name.0.to_string()),
                _ => None,
            },
            _ => None,
        })
        .collect()
}

/// The range of the token at `offset` in `text`, when one starts there.
pub fn token_at(text: &str, offset: usize) -> Option<Range<usize>> {
    let rest = text.get(offset..)?;
    let t = lex::tokenize(rest.get(..rest.len().min(64))?)
        .into_iter()
        .next()?;
    (t.start == 0).then(|| offset..offset + t.end)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parses_vulkan_types_and_flags_macro_spans() {
        let text = "#version 450\nlayout(set=0,binding=1) uniform texture2D t;\nlayout(set=0,binding=2) uniform sampler s;\n#define C sampler2D(t, s)\nvec4 f(vec2 p) { return texture(C, p); }\n";
        let ast = Ast::parse(text, Dialect::Vulkan, &[]).unwrap();
        assert_eq!(ast.defines.len(), 1);
        let def = ast.defines[0].clone();
        assert!(ast.in_macro(&(def.start + 10..def.start + 12)));
        let c = text.rfind("C, p").unwrap();
        assert!(ast.from_macro(&(c..c + 1)));
        assert!(!ast.editable(&(c..c + 1)));
        assert!(ast.editable(&(c..c + 4)));
        assert_eq!(
            ast.macro_token(text, &(c..c + 1), "sampler2D"),
            Some(def.start + 10..def.start + 19)
        );
        assert!(ast.idents.contains("texture2D"));
    }

    #[test]
    fn an_edit_in_a_macro_body_is_made_in_its_identical_redefinitions() {
        let def = "#define R(a) mat2(cos(a))\n";
        let text = format!("{def}float f() {{ return 1.0; }}\n{def}#define R(a) mat2(a)\n");
        let ast = Ast::parse(&text, Dialect::Vulkan, &[]).unwrap();
        let at = def.find("mat2").unwrap();
        let mut edits = Edits::new();
        edits.replace(at..at + 4, "h");
        let mirrored = ast.mirror_in_redefinitions(&text, &edits);
        edits.extend(mirrored);
        let out = edits.apply_to_str(&text);
        assert_eq!(out.matches("#define R(a) h(cos(a))").count(), 2, "{out}");
        // A redefinition with another body is a different macro.
        assert!(out.contains("#define R(a) mat2(a)\n"), "{out}");
    }

    #[test]
    fn reports_syntax_errors_with_a_range() {
        let err = Ast::parse("void main() { float x = ; }", Dialect::Shadertoy, &[]).unwrap_err();
        assert!(err.range.start > 0, "{err:?}");
    }

    #[test]
    fn fresh_names_avoid_the_text_and_each_other() {
        let ast = Ast::parse("float sam_tex; void main() {}", Dialect::Shadertoy, &[]).unwrap();
        let mut taken = HashSet::new();
        assert_eq!(ast.fresh_name("sam_tex", &mut taken), "sam_tex2");
        assert_eq!(ast.fresh_name("sam_tex", &mut taken), "sam_tex3");
        assert_eq!(token_at("ab + c", 0), Some(0..2));
    }
}
