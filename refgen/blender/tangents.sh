#!/usr/bin/env bash
# Regenerates fixtures/tangents/blender.json: Blender's MikkTSpace tangents (Mesh.calc_tangents)
# on the glbs kiln bakes (the example crate and the generated cases of
# cli/tests/support/tangent_cases.rs), which cli/tests/tangents_blender.rs compares kiln's
# TANGENT with.
#
# usage: refgen/blender/tangents.sh [PYTHON]   (PYTHON: an interpreter with bpy 5.0.1 and numpy;
#                                              default /work/venv-bpy/bin/python)
set -euo pipefail
cd "$(dirname "$0")/../.."
PY=${1:-/work/venv-bpy/bin/python}
WORK=$(mktemp -d)
trap 'rm -rf "$WORK"' EXIT
cargo build --release -q -p kiln-cli
KILN=target/release/kiln
cargo run --release -q -p kiln-cli --example make_tangent_cases "$WORK/cases" >/dev/null
"$KILN" bake fixtures/crate --out "$WORK/out" --force --quiet
args=(crate="$WORK/out/crate/crate.glb")
for config in "$WORK"/cases/*.bake.toml; do
    name=$(basename "$config" .bake.toml)
    "$KILN" bake "$config" --out "$WORK/out" --force --quiet
    args+=("$name=$WORK/out/$name/$name.glb")
done
mkdir -p fixtures/tangents
"$PY" refgen/blender/tangents.py fixtures/tangents/blender.json "${args[@]}"
