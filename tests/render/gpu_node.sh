#!/usr/bin/env bash
# The renderer on a bare GPU node, in one call: run from the repository root after bundling on the
# development machine (docs/rendering.md, "On a GPU node"):
#   cmake -S . -B build-gpu -DCMAKE_BUILD_TYPE=Release -DCMAKE_CUDA_ARCHITECTURES=90 \
#         -DORILLA_WITH_CUDA=ON -DORILLA_WITH_VIDEO=OFF && cmake --build build-gpu -j2
#   scripts/gpu_bundle.sh build-gpu/bundle build-gpu/app/orilla build-gpu/tests/orilla_tests
# then on the node (carrying build-gpu/bundle):  tests/render/gpu_node.sh build-gpu/bundle "$OUT"
# It runs the renderer and parity tests on the NVIDIA EGL device, renders the dam break through
# CUDA-GL interop (spheres with the overlay, and the surface mode) and times the impostor pass at
# 1M particles, 1920x1080, and the interop map/unmap. Keeps only a few frames (OUT stays small).
set -uo pipefail
bundle=${1:-build-gpu/bundle}
out=${2:-${OUT:-out/gpu}}
mkdir -p "$out"
# shellcheck disable=SC1091
. "$bundle/env.sh"
export ORILLA_SOURCE_DIR=$PWD ORILLA_BINARY=$bundle/bin/orilla
{
  nvidia-smi --query-gpu=name,driver_version --format=csv,noheader
  echo "== tests (renderer on the NVIDIA EGL device, CPU/CUDA parity)"
  orilla_tests --gtest_filter='Render*:RenderCli*:Parity*' 2>&1 | tail -25
  echo "== dam break, spheres + overlay, through interop"
  orilla render assets/scenes/dam_break.json --backend cuda --time 0.5 --fps 30 --size 1920x1080 \
    --overlay --supersample 2 --timing --quiet --out "$out/dam_spheres"
  echo "== dam break, screen-space surface"
  orilla render assets/scenes/dam_break.json --backend cuda --time 0.5 --fps 30 --size 1920x1080 \
    --surface --supersample 2 --timing --quiet --out "$out/dam_surface"
  echo "== 1M particles, 1920x1080 (about one step per 10 frames: the timings are the renderer's)"
  orilla render assets/scenes/dam_break.json --backend cuda --set fluid.spacing=0.0039 --frames 20 \
    --fps 10000 --size 1920x1080 --timing --quiet --out "$out/bench_1m"
} 2>&1 | tee "$out/gpu_node.log"
# Keep the last frame of each render and the render.json files; drop snapshots and the rest.
for d in "$out"/dam_spheres "$out"/dam_surface "$out"/bench_1m; do
  [ -d "$d/frames" ] || continue
  last=$(ls "$d"/frames/frame_*.png 2>/dev/null | tail -1)
  [ -n "$last" ] && cp "$last" "$d/last_frame.png"
  rm -rf "$d/frames" "$d/snapshots" "$d/probes" "$d/metrics.csv"
done
