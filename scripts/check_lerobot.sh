#!/usr/bin/env bash
# The LeRobot export (`cfdata export --format lerobot`) read back by LeRobot's own tools, in a
# venv of their own (LeRobot's pins clash with this project's): lerobot-dataset 0.4.4 (LeRobot
# 0.4.4's loader, packaged with relaxed pins) with torch 2.13.0, lerobot-doctor 0.2.0 and Hugging
# Face datasets. Needs the package index the first time. Usage:
# scripts/check_lerobot.sh [OUT.txt]; LEROBOT_VENV (default .venv-lerobot) is kept for reruns.
set -euo pipefail
cd "$(dirname "$0")/.."
PY=${PY:-.venv/bin/python}
VENV=${LEROBOT_VENV:-.venv-lerobot}
WORK=$(mktemp -d)
trap 'rm -rf "$WORK"' EXIT
if [[ ! -x $VENV/bin/lerobot-doctor ]] || ! "$VENV/bin/python" -c "import torchvision" 2>/dev/null; then
  python3 -m venv "$VENV"
  # The loader imports torchvision, whose PyPI wheel links PyPI's (CUDA) torch: this venv holds
  # that build of torch 2.13.0 (about 3 GB with its libraries; it runs on the CPU here), not the
  # CPU build this project uses. --isolated: the package index, not a local wheel folder.
  pip=("$VENV/bin/pip" install -q --isolated --index-url "${PIP_INDEX:-https://pypi.org/simple}")
  "${pip[@]}" --upgrade pip
  "${pip[@]}" torch==2.13.0 torchvision==0.28.0 lerobot-dataset==0.4.4 lerobot-doctor==0.2.0
fi
{
  "$PY" -m cfdata record --count 4 --horizon 100 --seed 3 --out "$WORK/cf.mcap" >/dev/null
  "$PY" -m cfdata export "$WORK/cf.mcap" --format lerobot --out "$WORK/lerobot"
  "$PY" -m cfdata export "$WORK/cf.mcap" --out "$WORK/parquet"
  "$PY" scripts/check_lerobot.py reference "$WORK/cf.mcap" "$WORK/reference.npz"
  "$VENV/bin/python" scripts/check_lerobot.py read "$WORK/lerobot" "$WORK/reference.npz" "$WORK/parquet"
  "$(dirname "$PY")/rerun" "$WORK/lerobot" --save "$WORK/lerobot.rrd" 2>&1 | grep -i "warn" || true
  "$PY" scripts/check_lerobot.py rerun "$WORK/lerobot.rrd" "$WORK/reference.npz"
  echo "lerobot-doctor $("$VENV/bin/lerobot-doctor" --version | awk '{print $2}'):"
  "$VENV/bin/lerobot-doctor" check "$WORK/lerobot" --ci --fail-on fail >"$WORK/doctor.json"
  "$PY" scripts/check_lerobot.py doctor "$WORK/doctor.json"
} 2>&1 | sed -e "s|$WORK|WORK|g" -e "s/\x1b\[[0-9;]*m//g" | grep -v "Generating train split" | tee "${1:-/dev/null}"
