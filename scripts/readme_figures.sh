#!/usr/bin/env bash
# Regenerates the README's Rerun screenshots and trajectory figure (docs/images/).
# Needs a fitted model (MODEL, default runs/cf/default), Xvfb, Mesa's Vulkan driver and xdotool
# (Debian: apt-get install xvfb mesa-vulkan-drivers imagemagick xdotool).
set -euo pipefail
cd "$(dirname "$0")/.."
MODEL=${MODEL:-runs/cf/default}
BIN=.venv/bin
TMP=$(mktemp -d)
export XDG_RUNTIME_DIR=$TMP
$BIN/cfdata record --count 20 --seed 11 --out "$TMP/heldout.mcap"
$BIN/cfmodels viz "$TMP/heldout.mcap" --model "$MODEL" --out "$TMP/pred.rrd" --limit 20 \
  --png "$TMP/trajectories.png"
$BIN/cfdata view "$TMP/heldout.mcap" --out "$TMP/view.rrd"
$BIN/cfdata record --count 3 --seed 11 --out "$TMP/scene.mcap"   # opened by Rerun's MCAP importer
# the screen is larger than the (HiDPI-scaled) window, so the pointer rests outside it
Xvfb :97 -screen 0 3400x2000x24 & XVFB=$!
trap 'kill $XVFB; rm -rf "$TMP"' EXIT
sleep 2
DISPLAY=:97 xdotool mousemove 3390 1990
export ROS_PACKAGE_PATH
ROS_PACKAGE_PATH=$($BIN/python -c "from cfdata.data.urdf import assets_dir; print(assets_dir())")
for name in pred view mcap; do
  file="$TMP/$name.rrd"; [ "$name" = mcap ] && file="$TMP/scene.mcap"
  DISPLAY=:97 timeout 120 $BIN/rerun "$file" --port 9897 --window-size 1600x900 \
    --screenshot-to "$TMP/$name-shot.png" >/dev/null 2>&1
done
mkdir -p docs/images
convert "$TMP/pred-shot.png" -resize 1200x -colors 96 -strip PNG8:docs/images/viz-rerun.png
convert "$TMP/view-shot.png" -resize 1200x -colors 96 -strip PNG8:docs/images/view-rerun.png
convert "$TMP/mcap-shot.png" -resize 1200x -colors 96 -strip PNG8:docs/images/mcap-rerun.png
convert "$TMP/trajectories.png" -resize 900x -colors 64 -strip PNG8:docs/images/viz-trajectories.png
