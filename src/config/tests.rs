use std::path::{Path, PathBuf};
use std::sync::Arc;

use super::*;
use crate::diagnostic::Severity;

fn parse(text: &str) -> Result<Config, ConfigError> {
    Config::parse(text, Path::new("sdf-normals.toml"), Path::new("/repo"))
}

#[test]
fn reads_every_setting() {
    let c = parse(
        r#"
select = ["SN0", "SN1"]
ignore = ["SN103"]
fail-on = "error"
include = ["*.frag"]
exclude = ["vendor/"]

[severity]
SN101 = "error"
not-normalized = "hint"

[epsilon]
min = 1e-6
max = 0.1
"#,
    )
    .unwrap();
    assert_eq!(c.rules.select, ["SN0", "SN1"]);
    assert!(c.rules.enabled("SN101"));
    assert!(!c.rules.enabled("SN103"));
    assert!(!c.rules.enabled("SN201"));
    assert_eq!(c.fail_on, Some(Severity::Error));
    assert_eq!(c.rules.severity.get("SN101"), Some(&Severity::Error));
    assert_eq!(c.rules.severity.get("SN301"), Some(&Severity::Hint));
    assert_eq!(c.rules.epsilon.min, 1e-6);
    assert_eq!(c.rules.epsilon.max, 0.1);
    assert!(c.includes(Path::new("/repo/a/b.frag"), false));
    assert!(!c.includes(Path::new("/repo/a/b.glsl"), true));
    assert!(c.excludes(Path::new("/repo/vendor"), true));
    assert!(c.excludes(Path::new("/repo/vendor/x.glsl"), false));
    assert!(!c.excludes(Path::new("/elsewhere/vendor/x.glsl"), false));
}

#[test]
fn an_empty_file_is_the_defaults() {
    let c = parse("").unwrap();
    assert_eq!(c.rules, crate::rules::RuleSettings::default());
    assert_eq!(c.fail_on, None);
    assert!(!c.includes(Path::new("/repo/x.txt"), false));
    assert!(c.includes(Path::new("/repo/x.glsl"), true));
}

#[test]
fn errors_point_at_the_value() {
    let cases = [
        ("select = [\"SN1\", \"E501\"]\n", (1, 18), "matches no rule"),
        ("fail-on = \"loud\"\n", (1, 11), "not a severity"),
        ("[severity]\nSN1 = \"error\"\n", (2, 1), "one rule each"),
        ("[severity]\nSN101 = \"off\"\n", (2, 9), "not a severity"),
        ("colour = true\n", (1, 1), "unknown field"),
        ("select = \"SN1\"\n", (1, 10), "expected a sequence"),
        ("[epsilon]\nmin = -1.0\n", (2, 7), "positive"),
        ("exclude = [\"a[\"]\n", (1, 12), "bad pattern"),
        ("select = [\n", (2, 1), ""),
    ];
    for (text, pos, needle) in cases {
        let e = parse(text).expect_err(text);
        assert_eq!(e.position, Some(pos), "{text:?}: {e}");
        assert!(e.message.contains(needle), "{text:?}: {e}");
        assert!(e.to_string().starts_with("sdf-normals.toml:"), "{e}");
    }
    let e = parse("[epsilon]\nmin = 0.1\nmax = 0.01\n").unwrap_err();
    assert!(e.message.contains("must be below"), "{e}");
}

#[test]
fn discovery_finds_the_nearest_file_upwards() {
    let d = tempfile::tempdir().unwrap();
    let root = d.path();
    std::fs::create_dir_all(root.join("a/b/c")).unwrap();
    std::fs::create_dir_all(root.join("x")).unwrap();
    std::fs::write(root.join("sdf-normals.toml"), "ignore = [\"SN1\"]\n").unwrap();
    std::fs::write(root.join("a/b/.sdf-normals.toml"), "fail-on = \"hint\"\n").unwrap();
    let mut r = Resolver::discover(root);
    let deep = r.for_path(&root.join("a/b/c/s.glsl"), false).unwrap();
    assert_eq!(deep.fail_on, Some(Severity::Hint));
    assert!(deep.rules.enabled("SN101"), "the nearest file wins whole");
    assert_eq!(
        deep.path.as_deref(),
        Some(root.join("a/b/.sdf-normals.toml").as_path())
    );
    let top = r.for_path(&root.join("x/s.glsl"), false).unwrap();
    assert!(!top.rules.enabled("SN101"));
    let again = r.for_path(&root.join("a/b/c/t.glsl"), false).unwrap();
    assert!(Arc::ptr_eq(&deep, &again), "cached per directory");
}

#[test]
fn a_broken_file_is_an_error_for_the_files_below_it() {
    let d = tempfile::tempdir().unwrap();
    std::fs::write(d.path().join("sdf-normals.toml"), "select = 3\n").unwrap();
    let mut r = Resolver::discover(d.path());
    let e = r.for_path(&d.path().join("s.glsl"), false).unwrap_err();
    assert_eq!(e.position, Some((1, 10)));
}

#[test]
fn per_file_ignores_add_to_ignore_for_matching_files_only() {
    let c = parse(
        r#"
ignore = ["SN401"]

[per-file-ignores]
"legacy/**" = ["SN201", "fixed-epsilon"]
"*.frag" = ["SN3"]
"#,
    )
    .unwrap();
    let legacy = c.rules_for(Path::new("/repo/legacy/old/a.glsl"));
    assert!(!legacy.enabled("SN201") && !legacy.enabled("SN103"));
    assert!(!legacy.enabled("SN401") && legacy.enabled("SN301"));
    let frag = c.rules_for(Path::new("/repo/src/b.frag"));
    assert!(!frag.enabled("SN301") && frag.enabled("SN201"));
    let other = c.rules_for(Path::new("/repo/src/a.glsl"));
    assert!(other.enabled("SN201") && other.enabled("SN301") && !other.enabled("SN401"));
    // Outside the configuration's directory nothing matches.
    assert!(c
        .rules_for(Path::new("/elsewhere/legacy/a.glsl"))
        .enabled("SN201"));
}

#[test]
fn per_file_ignores_errors_point_at_the_bad_entry() {
    let e = parse("[per-file-ignores]\n\"a/**\" = [\"SN999\"]\n").unwrap_err();
    assert_eq!(e.position.map(|p| p.0), Some(2), "{e}");
    let e = parse("[per-file-ignores]\n\"a/**\" = \"SN201\"\n").unwrap_err();
    assert_eq!(e.position.map(|p| p.0), Some(2), "{e}");
}

/// A temporary repository with empty files at `names`, and its configuration from `text`.
fn repo(text: &str, names: &[&str]) -> (tempfile::TempDir, Config) {
    let d = tempfile::tempdir().unwrap();
    for n in names {
        let p = d.path().join(n);
        std::fs::create_dir_all(p.parent().unwrap()).unwrap();
        std::fs::write(p, "// x\n").unwrap();
    }
    let path = d.path().join("sdf-normals.toml");
    std::fs::write(&path, text).unwrap();
    let c = Config::load(&path).unwrap();
    (d, c)
}

fn tab_of(c: &Config, path: &Path) -> Option<PathBuf> {
    c.common_for(path).unwrap().map(|t| t.path)
}

#[test]
fn common_mapping_names_a_file_relative_to_the_configuration() {
    let (d, c) = repo(
        "[common]\n\"passes/*\" = \"lib/scene.glsl\"\n",
        &["passes/a.glsl", "lib/scene.glsl", "other/b.glsl"],
    );
    let root = d.path();
    let tab = c.common_for(&root.join("passes/a.glsl")).unwrap().unwrap();
    assert_eq!(tab.path, root.join("lib/scene.glsl"));
    // Where a Common file that cannot be read is reported: the value, line 2 column 14.
    assert_eq!(tab.named_at, Some((root.join("sdf-normals.toml"), (2, 14))));
    assert_eq!(tab.load().unwrap().text(), "// x\n");
    assert_eq!(
        tab_of(&c, &root.join("other/b.glsl")),
        None,
        "no match, no convention file"
    );
    // The Common file is matched by nothing that would make it its own tab.
    let (d, c) = repo(
        "[common]\n\"*.glsl\" = \"lib.glsl\"\n",
        &["a.glsl", "lib.glsl"],
    );
    assert_eq!(
        tab_of(&c, &d.path().join("a.glsl")),
        Some(d.path().join("lib.glsl"))
    );
    assert_eq!(tab_of(&c, &d.path().join("lib.glsl")), None);
}

#[test]
fn common_convention_and_its_precedence() {
    let (d, c) = repo(
        "[common]\n\"mapped/*\" = \"lib.glsl\"\n\"solo/*\" = false\n",
        &[
            "lib.glsl",
            "plain/common.glsl",
            "plain/a.glsl",
            "plain/b.glsl",
            "plain/b.common.glsl",
            "mapped/common.glsl",
            "mapped/a.glsl",
            "solo/common.glsl",
            "solo/a.glsl",
        ],
    );
    let r = d.path();
    // `common.EXT` beside the pass...
    assert_eq!(
        tab_of(&c, &r.join("plain/a.glsl")),
        Some(r.join("plain/common.glsl"))
    );
    // ... unless `NAME.common.EXT` is there too.
    assert_eq!(
        tab_of(&c, &r.join("plain/b.glsl")),
        Some(r.join("plain/b.common.glsl"))
    );
    // A Common tab has none of its own.
    assert_eq!(tab_of(&c, &r.join("plain/common.glsl")), None);
    assert_eq!(tab_of(&c, &r.join("plain/b.common.glsl")), None);
    // The configuration wins over the convention, `false` included.
    assert_eq!(
        tab_of(&c, &r.join("mapped/a.glsl")),
        Some(r.join("lib.glsl"))
    );
    assert_eq!(tab_of(&c, &r.join("solo/a.glsl")), None);
    // Which files are Common tabs rather than passes.
    assert!(c.is_common_tab(&r.join("lib.glsl")), "mapped");
    assert!(c.is_common_tab(&r.join("plain/common.glsl")));
    assert!(c.is_common_tab(&r.join("plain/b.common.glsl")));
    assert!(!c.is_common_tab(&r.join("plain/a.glsl")));
    // The defaults (no configuration) apply the convention.
    let defaults = Config::defaults(r);
    assert_eq!(
        defaults
            .common_for(&r.join("solo/a.glsl"))
            .unwrap()
            .map(|t| t.path),
        Some(r.join("solo/common.glsl"))
    );
}

#[test]
fn bad_common_entries_are_positioned_errors() {
    for (text, pos, needle) in [
        ("[common]\n\"*\" = true\n", (2, 7), "not a Common tab"),
        ("[common]\n\"*\" = \"\"\n", (2, 7), "empty"),
        ("[common]\n\"*\" = 3\n", (2, 7), ""),
        ("[common]\n\"a[\" = \"c.glsl\"\n", (2, 1), "bad pattern"),
    ] {
        let e = parse(text).expect_err(text);
        assert_eq!(e.position, Some(pos), "{text:?}: {e}");
        assert!(e.message.contains(needle), "{text:?}: {e}");
    }
    // A missing Common file: the error is at the value that names it.
    let (d, c) = repo("[common]\n\"*.glsl\" = \"lib/nope.glsl\"\n", &["a.glsl"]);
    let tab = c.common_for(&d.path().join("a.glsl")).unwrap().unwrap();
    let e = tab.load().unwrap_err();
    assert_eq!(e.path, d.path().join("sdf-normals.toml"));
    assert_eq!(e.position, Some((2, 12)));
    assert!(
        e.message.contains("cannot be read") && e.message.contains("nope.glsl"),
        "{e}"
    );
    // Two patterns that match one file and disagree: an error naming both.
    let (d, c) = repo(
        "[common]\n\"*.glsl\" = \"x.glsl\"\n\"sub/*\" = false\n",
        &["sub/a.glsl", "x.glsl"],
    );
    let e = c.common_for(&d.path().join("sub/a.glsl")).unwrap_err();
    assert!(
        e.message.contains("`*.glsl`") && e.message.contains("`sub/*`"),
        "{e}"
    );
    assert_eq!(e.position, Some((3, 11)));
    // Agreeing patterns are fine.
    let (d, c) = repo(
        "[common]\n\"*.glsl\" = \"x.glsl\"\n\"sub/*\" = \"x.glsl\"\n",
        &["sub/a.glsl", "x.glsl"],
    );
    assert_eq!(
        tab_of(&c, &d.path().join("sub/a.glsl")),
        Some(d.path().join("x.glsl"))
    );
}

/// The folder `dir` read with the bindings `c`'s `[shaders]` gives it.
fn read_bound(c: &Config, dir: &Path) -> Result<crate::multipass::Shader, String> {
    let entry = c.shader_folder(dir).expect("an entry names the folder");
    crate::multipass::folder::read(dir, Some(entry.bound()))
        .map(|f| f.shader)
        .map_err(|e| {
            assert_eq!(
                e.file,
                c.path.clone().unwrap(),
                "the error is in the configuration"
            );
            e.describe()
        })
}

#[test]
fn shaders_bind_a_folder_the_way_its_manifest_would() {
    use crate::multipass::Source;
    let text = r#"
[shaders."scenes/ocean"]
image.iChannel0 = "buffer_a"
buffer_a.iChannel0 = "buffer_a"
buffer_a.iChannel1 = "keyboard"

[shaders."scenes/sky".image]
iChannel2 = "cubemap"
"#;
    let (d, c) = repo(
        text,
        &[
            "scenes/ocean/image.glsl",
            "scenes/ocean/buffer_a.glsl",
            "scenes/sky/image.glsl",
            "scenes/plain/image.glsl",
        ],
    );
    let root = d.path();
    let ocean = read_bound(&c, &root.join("scenes/ocean")).unwrap();
    let bound: Vec<Vec<(u8, Source)>> = ocean
        .passes
        .iter()
        .map(|p| {
            p.channels
                .iter()
                .map(|c| (c.channel, c.source.clone()))
                .collect()
        })
        .collect();
    assert_eq!(
        bound,
        [
            vec![(0, Source::Pass(1))],
            vec![(0, Source::Pass(1)), (1, Source::Input("keyboard".into()))]
        ]
    );
    // The table form, and the folder however its path is spelt.
    let sky = read_bound(&c, &root.join("scenes/./sky/")).unwrap();
    assert_eq!(sky.passes[0].channels[0].channel, 2);
    assert_eq!(
        sky.passes[0].channels[0].source,
        Source::Input("cubemap".into())
    );
    assert!(c.shader_folder(&root.join("scenes/plain")).is_none());
    assert!(c.shader_folder(&root.join("scenes")).is_none());
}

#[test]
fn shaders_errors_are_at_their_place_in_the_configuration() {
    // Errors of the bindings, found when the folder is read: the same words as a
    // shadertoy.toml's, at the line and column in sdf-normals.toml.
    for (entry, message) in [
        (
            "image.iChannel0 = \"buffer_c\"\n",
            "2:19: Image: iChannel0 reads buffer_c, but there is no buffer_c.glsl",
        ),
        (
            "image.iChannel4 = \"buffer_a\"\n",
            "2:7: Image: `iChannel4` is not a channel: expected iChannel0 to iChannel3",
        ),
        (
            "imag.iChannel0 = \"buffer_a\"\n",
            "2:1: `[imag]` is not a pass: expected image, buffer_a to buffer_d",
        ),
        (
            "\n[shaders.s.buffer_b]\niChannel0 = \"buffer_a\"\n",
            "3:12: `[buffer_b]` binds channels of Buffer B, but there is no buffer_b.glsl",
        ),
        (
            "buffer_a.iChannel0 = \"keybord\"\n",
            "2:22: Buffer A: iChannel0 = `keybord`: expected buffer_a to buffer_d or one of texture, cubemap, volume, keyboard, webcam, video, music, musicstream, mic",
        ),
    ] {
        let text = format!("[shaders.s]\n{entry}");
        let (d, c) = repo(&text, &["s/image.glsl", "s/buffer_a.glsl"]);
        let e = read_bound(&c, &d.path().join("s")).unwrap_err();
        assert_eq!(
            e,
            format!("{}: {message}", d.path().join("sdf-normals.toml").display()),
            "{text}"
        );
    }
    // Errors of the file itself, found when it is parsed or loaded.
    for (text, pos, needle) in [
        (
            "[shaders.s]\nimage = \"buffer_a\"\n",
            (2, 9),
            "expected a map",
        ),
        (
            "[shaders.s]\nimage.iChannel0 = 0\n",
            (2, 19),
            "expected a string",
        ),
        (
            "[shaders.\"\"]\nimage.iChannel0 = \"buffer_a\"\n",
            (1, 10),
            "empty",
        ),
        ("[shaders.\"/abs\"]\n", (1, 10), "absolute"),
    ] {
        let e = parse(text).expect_err(text);
        assert_eq!(e.position, Some(pos), "{text:?}: {e}");
        assert!(e.message.contains(needle), "{text:?}: {e}");
    }
    let d = tempfile::tempdir().unwrap();
    std::fs::create_dir(d.path().join("s")).unwrap();
    std::fs::write(d.path().join("f.glsl"), "").unwrap();
    for (text, pos, needle) in [
        ("[shaders.nope]\n", (1, 10), "`nope` is not a folder"),
        (
            "[shaders.\"f.glsl\"]\n",
            (1, 10),
            "`f.glsl` is not a folder",
        ),
        (
            "[shaders.s]\n[shaders.\"./s/\"]\n",
            (2, 10),
            "keys `s` and `./s/` name the same folder",
        ),
    ] {
        let path = d.path().join("sdf-normals.toml");
        std::fs::write(&path, text).unwrap();
        let e = Config::load(&path).expect_err(text);
        assert_eq!(e.position, Some(pos), "{text:?}: {e}");
        assert!(e.message.contains(needle), "{text:?}: {e}");
    }
}
