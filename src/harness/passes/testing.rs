//! Test support for the passes: run one pass alone on a repro and check naga before and after.

use super::{run_round, Ctx, Frame, Pass};
use crate::parse::Dialect;
use crate::source::{compose::compose, SourceFile};

/// The repro `name.frag` from `fixtures/gaps/`.
pub fn repro(name: &str) -> String {
    let path = format!("{}/fixtures/gaps/{name}.frag", env!("CARGO_MANIFEST_DIR"));
    std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("cannot read repro {path}: {e}"))
}

/// naga's verdict on a complete fragment shader, WGSL output included.
pub fn naga(text: &str) -> Result<(), String> {
    let stage = if text.contains("local_size_x") {
        naga::ShaderStage::Compute
    } else {
        naga::ShaderStage::Fragment
    };
    let c = crate::harness::validate(text, stage).map_err(|e| format!("{e:?}"))?;
    naga::back::wgsl::write_string(&c.module, &c.info, naga::back::wgsl::WriterFlags::empty())
        .map_err(|e| format!("WGSL: {e}"))?;
    naga::back::spv::write_vec(&c.module, &c.info, &Default::default(), None)
        .map_err(|e| format!("SPIR-V: {e}"))?;
    Ok(())
}

/// Runs `pass` alone until it has nothing left to do; the resulting text.
pub fn run_alone(pass: &Pass, src: &str) -> String {
    let mut text = compose(&SourceFile::new("t.frag", src), None);
    for _ in 0..4 {
        let t = text.text().to_string();
        let edits = std::thread::scope(|s| {
            std::thread::Builder::new()
                .stack_size(64 << 20)
                .spawn_scoped(s, || {
                    let ast = Frame::alone(Dialect::Vulkan)
                        .parse(&t)
                        .unwrap_or_else(|e| panic!("glsl-lang: {e:?}\n{t}"));
                    let ctx = Ctx::new(&t, &ast);
                    run_round(&[pass], &ctx).pop().flatten().unwrap_or_default()
                })
                .expect("test thread")
                .join()
                .unwrap_or_else(|e| std::panic::resume_unwind(e))
        });
        if edits.is_empty() {
            break;
        }
        assert!(
            edits.is_consistent(),
            "{} made overlapping edits",
            pass.name
        );
        text = edits.apply(&text);
    }
    text.text().to_string()
}

/// Asserts that naga rejects `src`, and accepts it after `pass` alone. Returns the new text.
pub fn assert_closes(pass: &Pass, src: &str) -> String {
    assert!(
        naga(src).is_err(),
        "naga already accepts the input of {}",
        pass.name
    );
    let out = run_alone(pass, src);
    if let Err(e) = naga(&out) {
        panic!("{} did not close the gap: {e}\n--- text:\n{out}", pass.name);
    }
    out
}

/// Asserts that `pass` leaves `src` byte for byte as it is.
pub fn assert_untouched(pass: &Pass, src: &str) {
    assert_eq!(
        run_alone(pass, src),
        src,
        "{} changed code it had no reason to",
        pass.name
    );
}
