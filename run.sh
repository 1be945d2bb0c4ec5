#!/usr/bin/env bash
# Installs what is missing, builds hexconform into build/, and meshes the default sample (or the
# STL given) into out/: an Abaqus deck for CalculiX, a VTU for ParaView, and the JSON report.
#   ./run.sh [SURFACE.stl] [extra `hexconform mesh` options]
set -euo pipefail
cd "$(dirname "$0")"
scripts/setup.sh build
sample=${1:-samples/pillow_block_prt2.stl}
shift || true
name=$(basename "$sample" .stl)
mkdir -p out
build/hexconform mesh "$sample" -o "out/$name.inp" -o "out/$name.vtu" --report "out/$name.json" "$@"
echo
echo "== outputs"
echo "  Abaqus/CalculiX deck  out/$name.inp"
echo "  VTU (ParaView)        out/$name.vtu"
echo "  report (JSON)         out/$name.json"
