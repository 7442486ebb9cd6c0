#!/usr/bin/env bash
# The GPU measurements of docs/BENCHMARKS.md and docs/method.md in one call on a bare GPU node
# (docs/rendering.md, "On a GPU node"). On the development machine:
#   cmake -S . -B build-gpu -DCMAKE_BUILD_TYPE=Release -DCMAKE_CUDA_ARCHITECTURES=90 \
#         -DORILLA_WITH_CUDA=ON -DORILLA_WITH_VIDEO=OFF && cmake --build build-gpu -j2
#   scripts/gpu_bundle.sh build-gpu/bundle build-gpu/app/orilla build-gpu/tests/orilla_tests \
#         build-gpu/tests/orilla_copy_bandwidth
# then on the node, carrying build-gpu/bundle:  scripts/gpu_benchmarks.sh build-gpu/bundle "$OUT"
# Writes: gpu.txt, copy.json, tests.txt, cells_*.json, table_*.json, list_*.json, cpu_t*.json,
# bench.md (every bench's markdown rows and bytes by array, as printed), dam_1s/run.json,
# runs/*/{metrics.csv,run.json},
# runs.md (the boundary-method comparison), dam_profile/run.json (pass_ms), ncu.txt when Nsight
# Compute is there.
set -uo pipefail
bundle=${1:-build-gpu/bundle}
out=${2:-${OUT:-out/gpu}}
mkdir -p "$out/runs"
# shellcheck disable=SC1091
. "$bundle/env.sh"
export ORILLA_SOURCE_DIR=$PWD ORILLA_BINARY=$bundle/bin/orilla
nvidia-smi --query-gpu=name,driver_version,memory.total,clocks.max.sm,clocks.max.mem --format=csv \
  > "$out/gpu.txt" 2>&1
orilla_copy_bandwidth > "$out/copy.json" 2>&1

# Parity (CPU vs CUDA) and the determinism / Perea-Cordero unit tests on this machine.
orilla_tests --gtest_filter='Parity*:Determinism*:NeighbourList*:PereaCordero.*:NeighborGrid*' \
  > "$out/tests.txt" 2>&1

# Neighbour-search variants at 1M particles, support 2, three fixed PCISPH iterations.
for cells in support half_support double_support; do
  orilla bench --backend cuda --particles 1000000 --support 2 --iterations 3 --cell-size $cells \
    --steps 20 --warmup 5 --json "$out/cells_$cells.json" >> "$out/bench.md" 2>&1
done
orilla bench --backend cuda --particles 1000000 --support 2 --iterations 3 --cell-size support \
  --prune --steps 20 --warmup 5 --json "$out/cells_support_pruned.json" >> "$out/bench.md" 2>&1

# Where the 1M dam break's step goes (issue 16): the run's passes beside the bench's above.
orilla run assets/scenes/dam_break.json --backend cuda --set fluid.spacing=0.0039 --steps 300 \
  --profile --set output.snapshot_every=0 --quiet --out "$out/dam_profile" > "$out/dam_profile.log" 2>&1
rm -rf "$out/dam_profile/snapshots"

# The issue-3 table: PCISPH eta = 1 %, fixed dt, search every step, per boundary model.
for method in akinci2012 perea_cordero; do
  orilla bench --backend cuda --method $method --particles 100000,1000000,4000000 --support 2,2.4 \
    --eta 0.01 --steps 20 --warmup 10 --json "$out/table_$method.json" >> "$out/bench.md" 2>&1
done

# Issue 16's table: three fixed iterations, with the neighbour list (search.neighbour_list) and
# without (auto takes it on CUDA while it fits a quarter of the card), and 1 simulated second of the 1M dam break.
for list in off on; do
  orilla bench --backend cuda --particles 100000,1000000,4000000 --support 2,2.4 --iterations 3 \
    --steps 20 --warmup 5 --set search.neighbour_list=$list --json "$out/list_$list.json" \
    >> "$out/bench.md" 2>&1
done
orilla run assets/scenes/dam_break.json --backend cuda --set fluid.spacing=0.0039 --time 1 --profile \
  --set output.snapshot_every=0 --quiet --out "$out/dam_1s" > "$out/dam_1s.log" 2>&1
rm -rf "$out/dam_1s/snapshots"

# The CPU backend's thread scaling on this node (SPlisHSPlasH's PCISPH work: about 100k fluid,
# 28 neighbours, 3 iterations), with and without the neighbour list.
for t in $(nproc) 8 4 2 1; do
  for list in on off; do
    ORILLA_THREADS=$t orilla bench --backend cpu --particles 97336 --support 2 --iterations 3 \
      --steps 40 --warmup 3 --set search.neighbour_list=$list --json "$out/cpu_t${t}_list_$list.json" \
      >> "$out/bench.md" 2>&1
  done
done

# Boundary methods side by side on the paper's set-up (3-D) and the dam break, CUDA.
run() {  # name, scene, overrides...
  local name=$1 scene=$2
  shift 2
  local sets=()
  for s in "$@"; do sets+=(--set "$s"); done
  orilla run "$scene" --backend cuda --quiet --out "$out/runs/$name" "${sets[@]}" \
    --set output.snapshot_every=0 > "$out/runs/$name.log" 2>&1
  echo "$name exit $?" >> "$out/runs/exits.txt"
  rm -rf "$out/runs/$name/snapshots"
}
run paper_akinci_cfl assets/scenes/paper.json time.step=cfl
run paper_akinci_dt025 assets/scenes/paper.json
run paper_pc_dt025 assets/scenes/paper.json boundary.method=perea_cordero
run paper_pc_cfl assets/scenes/paper.json boundary.method=perea_cordero time.step=cfl
run paper_literal_dt025 assets/scenes/paper.json boundary.method=perea_cordero boundary.reading=paper_literal
run paper_literal_cfl assets/scenes/paper.json boundary.method=perea_cordero boundary.reading=paper_literal time.step=cfl
run dam_akinci assets/scenes/dam_break.json
run dam_pc assets/scenes/dam_break.json boundary.method=perea_cordero
run hydro3d_akinci assets/scenes/hydrostatic_3d.json
run hydro3d_pc assets/scenes/hydrostatic_3d.json boundary.method=perea_cordero
args=()
for d in "$out"/runs/*/; do n=$(basename "$d"); args+=("$n=$d"); done
python3 scripts/summarize_runs.py "${args[@]}" > "$out/runs.md" 2>&1

# Achieved DRAM bandwidth of the heaviest kernels (when Nsight Compute is installed and allowed).
if command -v ncu > /dev/null; then
  ncu --metrics dram__bytes_read.sum,dram__bytes_write.sum,gpu__time_duration.sum \
    --kernel-name regex:parallelForKernel --launch-skip 120 --launch-count 60 \
    orilla bench --backend cuda --particles 1000000 --support 2 --iterations 3 --steps 4 --warmup 4 \
    > "$out/ncu.txt" 2>&1
else
  echo "ncu: not installed" > "$out/ncu.txt"
fi
