#!/usr/bin/env bash
# The CF model on stacking2 and pick_and_place, as docs/cf-model.md reports it: a training
# recording (seed 1) and a fresh one (seed 2) per task, the default and paper presets fitted on
# the first (one thread each, two fits at a time) and evaluated on the second; the default
# preset again at fit seeds 1 and 2 (split, initialisation and batch order). Resumable: a
# step whose output exists is skipped. Usage: scripts/cf_tasks.sh [OUT] (default runs/tasks).
set -euo pipefail
out=${1:-runs/tasks}
mkdir -p "$out"
export OMP_NUM_THREADS=1 MKL_NUM_THREADS=1
for task in stacking2 pick_and_place; do
  for seed in 1 2; do
    count=$([ "$seed" = 1 ] && echo 6000 || echo 1000)
    f="$out/$task-seed$seed.manifest.json"
    [ -e "$f" ] || cfdata record --task "$task" --count "$count" --workers 2 --seed "$seed" \
      --out "$out/$task-seed$seed.mcap"
  done
done
fit() {  # task preset [fit seed]
  local seed=${3:-0}
  local dir="$out/fit-$1-$2$([ "$seed" = 0 ] || echo "-seed$seed")"
  [ -e "$dir/metrics.json" ] || cfmodels fit "$out/$1-seed1"-*.mcap --preset "$2" --seed "$seed" \
    --out "$dir" $([ -d "$dir" ] && echo --resume) > "$dir.log" 2>&1
  [ -e "$dir/eval-seed2.json" ] || cfmodels eval --model "$dir" "$out/$1-seed2"-*.mcap --json \
    > "$dir/eval-seed2.json"
}
for preset in default paper; do
  fit stacking2 "$preset" &
  fit pick_and_place "$preset" &
  wait
done
for task in stacking2 pick_and_place; do  # the default preset at two more fit seeds
  fit "$task" default 1 &
  fit "$task" default 2 &
  wait
done
