# Hooks for https://pre-commit.com. pre-commit builds sdf-normals from this repository with
# `cargo install` (language: rust) and runs the entry with the staged shader files as
# arguments. Configuration (`sdf-normals.toml`) is found above each file as on the command
# line; its `exclude` applies to the files pre-commit names too.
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
