#!/usr/bin/env bash
# Dittmann 2016, Fig. 8 on this machine: SART (10 iterations) from analytic
# projections of the modified Shepp-Logan phantom with each forward model in
# the loop, plus FDK; the relative l2 error against the rasterised phantom
# inside the field of view, as a Markdown table, and PNGs of the central
# axial and sagittal slices (grey window [0.16, 0.32]), each model's and
# all side by side (fig8_SCENE_{axial,sagittal}.png).
#   scripts/fig8.sh [BUILD_DIR] [OUT_DIR]
# Environment: SCENE (S128), ITERATIONS (10), ALGORITHMS (iterative methods,
# each with each model: sart, or any of sirt sart os-sart cgls), SUBSETS
# (os-sart's subsets, 10; sart takes one view per update), MODELS (every
# forward model the gjp build lists), SUBPIXELS (rays per pixel side for the
# analytic projections, 4), BACKEND (cpu), FILTER (FDK's window, ram-lak).
set -euo pipefail
build=${1:-build}
out=${2:-fig8-out}
gjp=$(cd "$build" && pwd)/tools/gjp
scene=${SCENE:-S128}
iterations=${ITERATIONS:-10}
algorithms=${ALGORITHMS:-sart}
subpixels=${SUBPIXELS:-4}
backend=${BACKEND:-cpu}
filter=${FILTER:-ram-lak}
# Every forward model compiled for cone beams on the CPU (gjp info's table).
models=${MODELS:-$("$gjp" info 2>/dev/null | awk '$3 == "cone_vec" && $4 == "cpu" && !seen[$2]++ { printf "%s ", $2 }')}
[ -n "$models" ] || models="gjp-lin gjp-spl"
mkdir -p "$out"
cd "$out"
if [ ! -s "analytic_$scene.raw" ]; then
  "$gjp" analytic --scene "$scene" --subpixels "$subpixels" --out "analytic_$scene.raw"
fi
table="| method | forward model in the loop | relative l2 error in the FOV | time (s) |
| --- | --- | --- | --- |"
for algorithm in $algorithms; do
  subset_args=()
  label="${algorithm^^}, $iterations iterations"
  if [ "$algorithm" = os-sart ]; then
    subset_args=(--subsets "${SUBSETS:-10}")
    label="OS-SART (${SUBSETS:-10} subsets), $iterations iterations"
  fi
  for model in $models; do
    name="${algorithm}_${model}_$scene"
    start=$(date +%s.%N)
    "$gjp" reconstruct --scene "$scene" --projections "analytic_$scene.raw" --algorithm "$algorithm" \
      --iterations "$iterations" "${subset_args[@]}" --projector "$model" --backend "$backend" \
      --out "$name.tif" --reference shepp-logan 2>&1 | tee "$name.log"
    seconds=$(echo "$(date +%s.%N) - $start" | bc)
    error=$(sed -n 's/^relative l2 error in the field of view: //p' "$name.log")
    table+="
| $label | $model | $error | $(printf %.0f "$seconds") |"
  done
done
log="fdk_$scene.log"
start=$(date +%s.%N)
"$gjp" reconstruct --scene "$scene" --projections "analytic_$scene.raw" --algorithm fdk --filter "$filter" \
  --backend "$backend" --out "fdk_$scene.tif" --reference shepp-logan 2>&1 | tee "$log"
seconds=$(echo "$(date +%s.%N) - $start" | bc)
error=$(sed -n 's/^relative l2 error in the field of view: //p' "$log")
table+="
| FDK ($filter) | (voxel-driven backprojection) | $error | $(printf %.0f "$seconds") |"
echo "$table" | tee "fig8_$scene.md"
# The paper's figure: the models' central slices side by side (FDK last).
for plane in axial sagittal; do
  slices=()
  for algorithm in $algorithms; do
    for model in $models; do slices+=("${algorithm}_${model}_${scene}_$plane.png"); done
  done
  slices+=("fdk_${scene}_$plane.png")
  oiiotool "${slices[@]}" --mosaic "${#slices[@]}x1" -o "fig8_${scene}_$plane.png"
done
