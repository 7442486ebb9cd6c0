#!/usr/bin/env bash
# The GPU measurements of docs/BENCHMARKS.md and docs/method.md in one call on a bare GPU node
# (docs/rendering.md, "On a GPU node"). On the development machine:
#   cmake -S . -B build-gpu -DCMAKE_BUILD_TYPE=Release -DCMAKE_CUDA_ARCHITECTURES=90 \
#         -DORILLA_WITH_CUDA=ON -DORILLA_WITH_VIDEO=OFF && cmake --build build-gpu -j2
#   scripts/gpu_bundle.sh build-gpu/bundle build-gpu/app/orilla build-gpu/tests/orilla_tests \
#         build-gpu/tests/orilla_copy_bandwidth
# then on the node, carrying build-gpu/bundle:  scripts/gpu_benchmarks.sh build-gpu/bundle "$OUT"
# Optional after the two: the sections to run, in that order (default: all, in the order below):
#   info tests cells profile table3 table16 dam cpu runs ncu bcells
# so that a call with a time limit runs first the ones that matter most to it; each section's
# start and end go to sections.txt.
# Writes: gpu.txt, copy.json (info); tests.txt; cells_*.json; dam_profile/run.json (pass_ms);
# table_*.json (table3); the issue-16 table's {akinci2012,perea_cordero}_{list_off,list_on,lean}.json
# (table16); bcells_*.json and bcells_dam_*/run.json (bcells); dam_1s/run.json (dam); cpu_t*.json (cpu); bench.md (every bench's markdown rows and
# bytes by array, as printed); runs/*/{metrics.csv,run.json} and runs.md, the boundary-method
# comparison (runs); and where Nsight Compute is there ncu_*.csv with ncu_*.md (per pass: time,
# DRAM, issue, occupancy, the floor).
set -uo pipefail
bundle=${1:-build-gpu/bundle}
out=${2:-${OUT:-out/gpu}}
shift 2 2> /dev/null || shift $#
sections=("$@")
[ ${#sections[@]} -gt 0 ] || sections=(info tests cells profile table3 table16 dam cpu runs ncu bcells)
mkdir -p "$out/runs"
# shellcheck disable=SC1091
. "$bundle/env.sh"
export ORILLA_SOURCE_DIR=$PWD ORILLA_BINARY=$bundle/bin/orilla

section_info() {
  nvidia-smi --query-gpu=name,driver_version,memory.total,clocks.max.sm,clocks.max.mem --format=csv \
    > "$out/gpu.txt" 2>&1
  orilla_copy_bandwidth > "$out/copy.json" 2>&1
}

# Parity (CPU vs CUDA) and the determinism / boundary-model unit tests on this machine.
section_tests() {
  orilla_tests --gtest_filter='Parity*:Determinism*:NeighbourList*:PereaCordero.*:NeighborGrid*:GhostFluid*:WallSelection*:Lanes*:WallLanes*' \
    > "$out/tests.txt" 2>&1
}

# Neighbour-search variants at 1M particles, support 2, three fixed PCISPH iterations.
section_cells() {
  for cells in support half_support double_support; do
    orilla bench --backend cuda --particles 1000000 --support 2 --iterations 3 --cell-size $cells \
      --steps 20 --warmup 5 --json "$out/cells_$cells.json" >> "$out/bench.md" 2>&1
  done
  orilla bench --backend cuda --particles 1000000 --support 2 --iterations 3 --cell-size support \
    --prune --steps 20 --warmup 5 --json "$out/cells_support_pruned.json" >> "$out/bench.md" 2>&1
}

# Where the 1M dam break's step goes (issue 16): the run's passes beside the bench's.
section_profile() {
  orilla run assets/scenes/dam_break.json --backend cuda --set fluid.spacing=0.0039 --steps 300 \
    --profile --set output.snapshot_every=0 --quiet --out "$out/dam_profile" > "$out/dam_profile.log" 2>&1
  rm -rf "$out/dam_profile/snapshots"
}

# The issue-3 table: PCISPH eta = 1 %, fixed dt, search every step, per boundary model.
section_table3() {
  for method in akinci2012 perea_cordero; do
    orilla bench --backend cuda --method $method --particles 100000,1000000,4000000 --support 2,2.4 \
      --eta 0.01 --steps 20 --warmup 10 --json "$out/table_$method.json" >> "$out/bench.md" 2>&1
  done
}

# Issue 16's table: three fixed iterations, both boundary models, with the neighbour list and
# without (auto takes it on CUDA while it fits a quarter of the card's free memory), and the lean
# memory configuration (no list, output.acceleration=false).
section_table16() {
  for method in akinci2012 perea_cordero; do
    for list in on off; do
      orilla bench --backend cuda --method $method --particles 100000,1000000,4000000 --support 2,2.4 \
        --iterations 3 --steps 20 --warmup 5 --set search.neighbour_list=$list \
        --json "$out/${method}_list_$list.json" >> "$out/bench.md" 2>&1
    done
    orilla bench --backend cuda --method $method --particles 100000,1000000,4000000 --support 2,2.4 \
      --iterations 3 --steps 20 --warmup 5 --set search.neighbour_list=off --set output.acceleration=false \
      --json "$out/${method}_lean.json" >> "$out/bench.md" 2>&1
  done
}

# The boundary samples' grid at half-support cells (the fluid's) against cells of the support
# (search.boundary_cell_size's auto since 2026-12-25), in the same binary, alternated twice: the bench with the
# list, and lean for the memory; then 600 steps of the 1M dam break from its state at t = 1 s,
# where a fifth of the particles have a wall term.
section_bcells() {
  for round in 1 2; do
    for cells in half_support support; do
      for method in akinci2012 perea_cordero; do
        orilla bench --backend cuda --method $method --particles 100000,1000000,4000000 --support 2,2.4 \
          --iterations 3 --steps 20 --warmup 5 --set search.boundary_cell_size=$cells \
          --json "$out/bcells_${method}_${cells}_$round.json" >> "$out/bench.md" 2>&1
        [ "$round" = 1 ] && orilla bench --backend cuda --method $method --particles 100000,1000000,4000000 \
          --support 2,2.4 --iterations 3 --steps 5 --warmup 2 --set search.boundary_cell_size=$cells \
          --set search.neighbour_list=off --set output.acceleration=false \
          --json "$out/bcells_${method}_${cells}_lean.json" >> "$out/bench.md" 2>&1
      done
    done
  done
  local dam="assets/scenes/dam_break.json --backend cuda --set fluid.spacing=0.0039 --quiet"
  orilla run $dam --time 1 --set output.snapshot_every=1 --out /tmp/bcells_dam > "$out/bcells_dam.log" 2>&1
  local steps
  steps=$(python3 -c "import json; print(json.load(open('/tmp/bcells_dam/run.json'))['steps'] + 600)")
  for round in 1 2; do
    for cells in half_support support; do
      local tag=bcells_dam_${cells}_$round
      rm -rf "/tmp/$tag" && cp -r /tmp/bcells_dam "/tmp/$tag"
      orilla run $dam --set output.snapshot_every=1 --set search.boundary_cell_size=$cells --profile \
        --resume "/tmp/$tag" --steps "$steps" >> "$out/bcells_dam.log" 2>&1
      mkdir -p "$out/$tag" && cp "/tmp/$tag/run.json" "$out/$tag/" && rm -rf "/tmp/$tag"
    done
  done
}

# 1 simulated second of the 1M dam break.
section_dam() {
  orilla run assets/scenes/dam_break.json --backend cuda --set fluid.spacing=0.0039 --time 1 --profile \
    --set output.snapshot_every=0 --quiet --out "$out/dam_1s" > "$out/dam_1s.log" 2>&1
  rm -rf "$out/dam_1s/snapshots"
}

# The CPU backend's thread scaling on this node (SPlisHSPlasH's PCISPH work: about 100k fluid,
# 28 neighbours, 3 iterations), with and without the neighbour list.
section_cpu() {
  for t in $(nproc) 8 4 2 1; do
    for list in on off; do
      ORILLA_THREADS=$t orilla bench --backend cpu --particles 97336 --support 2 --iterations 3 \
        --steps 40 --warmup 3 --set search.neighbour_list=$list --json "$out/cpu_t${t}_list_$list.json" \
        >> "$out/bench.md" 2>&1
    done
  done
}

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
section_runs() {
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
  local args=()
  for d in "$out"/runs/*/; do args+=("$(basename "$d")=$d"); done
  python3 scripts/summarize_runs.py "${args[@]}" > "$out/runs.md" 2>&1
}

# Where the limit is, per pass (when Nsight Compute is installed and allowed): every kernel of one
# step at 1M particles, support 2 — time, DRAM bytes, warp instructions, issue-slot use,
# occupancy, registers — and scripts/ncu_passes.py's floor model beside the measured time.
section_ncu() {
  local ncu_bin
  ncu_bin=$(command -v ncu || ls /usr/local/cuda*/bin/ncu /opt/nvidia/nsight-compute/*/ncu 2> /dev/null | head -1)
  if [ -z "$ncu_bin" ]; then
    echo "ncu: not installed" > "$out/ncu.txt"
    return
  fi
  local metrics=gpu__time_duration.sum,dram__bytes_read.sum,dram__bytes_write.sum,smsp__inst_executed.sum
  metrics+=,sm__inst_issued.avg.pct_of_peak_sustained_active,sm__warps_active.avg.pct_of_peak_sustained_active
  metrics+=,launch__registers_per_thread,sm__cycles_elapsed.avg.per_second,device__attribute_multiprocessor_count
  local copy
  copy=$(python3 -c "import json,sys; print(json.load(open(sys.argv[1]))['copy_kernel_GBps'])" "$out/copy.json" 2> /dev/null || echo 0)
  for cfg in "akinci2012 on" "perea_cordero on" "akinci2012 off"; do
    set -- $cfg
    "$ncu_bin" --csv --metrics "$metrics" orilla bench --backend cuda --method "$1" --particles 1000000 \
      --support 2 --iterations 3 --steps 1 --warmup 1 --set search.neighbour_list="$2" \
      > "$out/ncu_$1_list_$2.csv" 2> "$out/ncu_$1_list_$2.err"
    python3 scripts/ncu_passes.py "$out/ncu_$1_list_$2.csv" "$copy" > "$out/ncu_$1_list_$2.md" 2>&1
  done
}

for section in "${sections[@]}"; do
  if ! declare -F "section_$section" > /dev/null; then
    echo "gpu_benchmarks.sh: unknown section '$section' (info tests cells profile table3 table16 dam cpu runs ncu bcells)" >&2
    exit 2
  fi
  echo "$section start $(date -u +%T)" >> "$out/sections.txt"
  "section_$section"
  echo "$section end $(date -u +%T)" >> "$out/sections.txt"
done
