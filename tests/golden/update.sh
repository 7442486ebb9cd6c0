#!/usr/bin/env bash
# Re-renders the golden frames from their stored snapshots (explicit, never automatic: review the
# new images before committing them). The snapshots themselves stay: a physics change does not
# touch the goldens. To make a new snapshot: orilla run SCENE --time T --out DIR, then copy
# DIR/params.json to scene.json and the last DIR/snapshots/step_*.bin here. A folder's `args` file
# holds its extra render options (dam_break_surface: --surface).
#   tests/golden/update.sh [build/app/orilla]
set -euo pipefail
cd "$(dirname "$0")"
orilla=${1:-../../build/app/orilla}
for dir in */; do
  dir=${dir%/}
  tmp=$(mktemp -d)
  args=()
  [ -f "$dir/args" ] && read -r -a args < "$dir/args"
  "$orilla" render "$dir/scene.json" --resume "$dir" --frames 1 --size 320x180 --backend cpu \
    --out "$tmp" --quiet --compare "$dir" --update-golden "${args[@]}"
  rm -rf "$tmp"
  echo "updated $dir"
done
