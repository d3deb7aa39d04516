#!/usr/bin/env bash
# Recordings of every mode (counterfactual with sampled, sampled-all and canonical starts;
# paper; plain; two picking shards and their manifest), a Parquet export and a recovery, made by
# the commit REF and by the working tree, then compared byte for byte: a refactoring changes
# no recorded byte (or, for an MCAP file, no decoded message: reported as such). Usage: scripts/same_bytes.sh [REF] (default HEAD). About 20 s.
set -euo pipefail
cd "$(dirname "$0")/.."
REF=${1:-HEAD}
PY=${PY:-.venv/bin/python}
[[ $PY = /* ]] || PY=$PWD/$PY  # absolute, the venv's own (not resolved to the base python)
WORK=$(mktemp -d)
trap 'git worktree remove --force "$WORK/ref" >/dev/null 2>&1 || true; rm -rf "$WORK"' EXIT
git worktree add --detach "$WORK/ref" "$REF" >/dev/null 2>&1

make_all() {  # CODE OUT: every recording made with the code in CODE, into OUT
  # -P: the current folder is not put before PYTHONPATH, so CODE's cfdata is the one run
  local out=$WORK/out tool=(env PYTHONPATH="$1" "$PY" -P -m cfdata)
  local t=(--horizon 20 --start-time 1700000000 --force)
  rm -rf "$out" && mkdir -p "$out"
  "${tool[@]}" record --factual sampled --count 6 --seed 3 --out "$out/cf-sampled.mcap" "${t[@]}"
  "${tool[@]}" record --factual sampled-all --count 6 --seed 4 --out "$out/cf-all.mcap" "${t[@]}"
  "${tool[@]}" record --factual canonical --count 6 --seed 5 --out "$out/cf-canonical.mcap" \
    --confounder-range block_mass=0.015:0.2,floor_friction=0.3:1.2 "${t[@]}"
  "${tool[@]}" record --mode paper --count 4 --seed 6 --out "$out/paper.mcap" "${t[@]}"
  "${tool[@]}" record --mode plain --intervene none --count 3 --episode-steps 40 --seed 7 \
    --out "$out/plain.mcap" "${t[@]}"
  "${tool[@]}" record --mode plain --intervene none --count 1 --episode-steps 200 --seed 9 \
    --out "$out/plain-long.mcap" "${t[@]}"  # long episodes: runs of hundreds of messages
  "${tool[@]}" record --task picking --count 4 --seed 8 --workers 2 --out "$out/pick.mcap" "${t[@]}"
  "${tool[@]}" export "$out/cf-sampled.mcap" --out "$out/export"
  "${tool[@]}" recover "$out/plain.mcap" --out "$out/recovered.mcap"
  mv "$out" "$2"
}

make_all "$WORK/ref" "$WORK/before" >/dev/null 2>&1
make_all "$PWD" "$WORK/after" >/dev/null 2>&1
differ=0
for f in $(cd "$WORK/before" && find . -type f | sort); do
  if cmp -s "$WORK/before/$f" "$WORK/after/$f"; then
    echo "same    $f"
  elif [[ $f = *.mcap ]] && "$PY" scripts/same_messages.py "$WORK/before/$f" "$WORK/after/$f"; then
    echo "same messages, other bytes $f"  # every message decodes the same (scripts/same_messages.py)
  else
    echo "DIFFERS $f"
    differ=1
  fi
done
exit $differ
