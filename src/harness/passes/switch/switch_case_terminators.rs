//! `switch_case_terminators` (IR pass): a switch case that ends in `return`, `discard` or
//! `continue` no longer counts as falling through.
//!
//! naga's GLSL front end marks every case whose first jump is not `break` as falling through
//! into the next one, even `case 0: return 1.0; break;`. SPIR-V is fine with that, but the WGSL
//! back end cannot write a fall-through case with statements ("fall-through switch case
//! block"). When the case body always leaves the switch some other way, control never reaches
//! the next case, so clearing the flag changes no path through the program. Runs on every
//! module, right after the front end.

use naga::{Block, Statement};

pub const NAME: &str = "switch_case_terminators";

/// Whether control never reaches the end of `block`.
fn always_exits(block: &Block) -> bool {
    match block.last() {
        Some(
            Statement::Return { .. } | Statement::Kill | Statement::Continue | Statement::Break,
        ) => true,
        Some(Statement::Block(b)) => always_exits(b),
        Some(Statement::If { accept, reject, .. }) => always_exits(accept) && always_exits(reject),
        _ => false,
    }
}

fn fix_block(block: &mut Block) -> bool {
    let mut changed = false;
    for s in block.iter_mut() {
        match s {
            Statement::Switch { cases, .. } => {
                for case in cases.iter_mut() {
                    changed |= fix_block(&mut case.body);
                    if case.fall_through && !case.body.is_empty() && always_exits(&case.body) {
                        case.fall_through = false;
                        changed = true;
                    }
                }
            }
            Statement::Block(b) => changed |= fix_block(b),
            Statement::If { accept, reject, .. } => {
                changed |= fix_block(accept);
                changed |= fix_block(reject);
            }
            Statement::Loop {
                body, continuing, ..
            } => {
                changed |= fix_block(body);
                changed |= fix_block(continuing);
            }
            _ => {}
        }
    }
    changed
}

/// Applies the pass to every function; `true` when something changed.
pub fn apply(module: &mut naga::Module) -> bool {
    let mut changed = false;
    for (_, f) in module.functions.iter_mut() {
        changed |= fix_block(&mut f.body);
    }
    for ep in module.entry_points.iter_mut() {
        changed |= fix_block(&mut ep.function.body);
    }
    changed
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::harness::passes::testing::{naga, repro};

    #[test]
    fn closes_switch_return_break_for_wgsl() {
        let src = repro("switch_return_break");
        let mut module = naga::front::glsl::Frontend::default()
            .parse(
                &naga::front::glsl::Options::from(naga::ShaderStage::Fragment),
                &src,
            )
            .unwrap();
        let info = naga::valid::Validator::new(
            naga::valid::ValidationFlags::all(),
            naga::valid::Capabilities::default(),
        )
        .validate(&module)
        .unwrap();
        let before =
            naga::back::wgsl::write_string(&module, &info, naga::back::wgsl::WriterFlags::empty());
        assert!(
            before.unwrap_err().to_string().contains("fall-through"),
            "naga's WGSL back end accepts the repro without the pass"
        );
        assert!(apply(&mut module));
        // The whole path (front end, this pass, validation, both back ends).
        naga(&src).unwrap();
    }

    #[test]
    fn real_fall_through_stays() {
        let src = "#version 450\nlayout(location=0) out vec4 o;\nvoid main(){ float r = 0.0; switch (int(gl_FragCoord.x) % 3) { case 0: r = 1.0; case 1: r += 2.0; break; default: r = 3.0; } o = vec4(r); }\n";
        let mut module = naga::front::glsl::Frontend::default()
            .parse(
                &naga::front::glsl::Options::from(naga::ShaderStage::Fragment),
                src,
            )
            .unwrap();
        assert!(!apply(&mut module));
    }
}
