#!/usr/bin/env bash
# Seeds corpus/check_fix/ and corpus/emit/ (the same inputs) from the fixtures: every shader
# as it is, and every shader with a Common tab also as one input, Common tab first, then the
# `//@@image` marker line, then the Image pass (the split the targets make, see
# tests/pipeline/mod.rs). The hand-written edge cases of `fix` in seeds/ (ZERO taken or
# `#define ZERO 0`, `#if` blocks, overloads, one-line files, CRLF, BOM, `#version`, the normal
# in the Common tab) and the committed crash repros in regressions/ are added too. The copies
# are not committed (corpus/ is git-ignored); run this again after the fixtures change.
set -euo pipefail
cd "$(dirname "$0")"
out=corpus/check_fix
mkdir -p "$out"
n=0
for f in ../fixtures/*/*.glsl ../fixtures/*/*.frag; do
  [ -e "$f" ] || continue
  name=$(basename "$f")
  dir=$(basename "$(dirname "$f")")
  case "$name" in
    *.common.glsl) continue ;;
  esac
  cp "$f" "$out/${dir}_${name}"
  n=$((n + 1))
  common=""
  if [ -e "${f%.glsl}.common.glsl" ]; then
    common="${f%.glsl}.common.glsl"
  elif [ "$name" != common.glsl ] && [ -e "$(dirname "$f")/common.glsl" ]; then
    common="$(dirname "$f")/common.glsl"
  fi
  if [ -n "$common" ]; then
    { cat "$common"; printf '\n//@@image\n'; cat "$f"; } > "$out/${dir}_${name%.*}_with_common.glsl"
    n=$((n + 1))
  fi
done
for f in seeds/*; do
  [ -e "$f" ] || continue
  cp "$f" "$out/seed_$(basename "$f")"
  n=$((n + 1))
done
for f in regressions/*; do
  [ -e "$f" ] || continue
  cp "$f" "$out/regression_$(basename "$f")"
  n=$((n + 1))
done
mkdir -p corpus/emit
cp "$out"/* corpus/emit/
mkdir -p corpus/export
cp ../fixtures/multipass/*.json corpus/export/
echo "seeded $n inputs into fuzz/$out and fuzz/corpus/emit, and the fixture exports into fuzz/corpus/export"
