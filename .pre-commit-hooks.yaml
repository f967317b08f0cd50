# Hooks for https://pre-commit.com (docs/pre-commit.md shows the configuration to use).
#
# `sdf-normals-check` and `sdf-normals-fix` are `language: rust`: pre-commit builds sdf-normals
# from this repository with `cargo install` the first time (several minutes on 2 cores; once
# per pinned commit and machine) and runs the entry with the staged shader files as arguments.
# The `-system` variants run the `sdf-normals` already on PATH (`cargo install --locked --path
# .`), so a fresh clone or a CI runner that has the binary builds nothing; the entries are the
# same. Configuration (`sdf-normals.toml`) is found above each file as on the command line;
# its `exclude` applies to the files pre-commit names too.
- id: sdf-normals-check
  name: sdf-normals check
  description: Lint the SDF normal estimators of GLSL raymarching shaders.
  entry: sdf-normals check --allow-no-normals --quiet
  language: rust
  files: '\.(glsl|frag|fs|fsh|shader)$'
  types: [text]
  require_serial: false
- id: sdf-normals-fix
  name: sdf-normals fix
  description: Rewrite unrolled tetrahedron normals into the anti-inlining loop form (safe fixes only).
  entry: sdf-normals fix --quiet
  language: rust
  files: '\.(glsl|frag|fs|fsh|shader)$'
  types: [text]
  require_serial: false
- id: sdf-normals-check-system
  name: sdf-normals check
  description: As sdf-normals-check, with the sdf-normals installed on PATH.
  entry: sdf-normals check --allow-no-normals --quiet
  language: system
  files: '\.(glsl|frag|fs|fsh|shader)$'
  types: [text]
  require_serial: false
- id: sdf-normals-fix-system
  name: sdf-normals fix
  description: As sdf-normals-fix, with the sdf-normals installed on PATH.
  entry: sdf-normals fix --quiet
  language: system
  files: '\.(glsl|frag|fs|fsh|shader)$'
  types: [text]
  require_serial: false
