#!/usr/bin/env bash
# `gjp project` on a benchmark scene, every model and backend, against the
# independent double-precision Algorithm 1 (tests/reference).
#   scripts/check-against-reference.sh S128 [build-dir] [work-dir]
set -euo pipefail
scene=${1:-S128}
build=${2:-build}
work=${3:-$build/reference-check/$scene}
n=${scene#[SP]}
mkdir -p "$work"
"$build/tools/gjp" phantom --shape "$n" --kind shepp-logan --out "$work/phantom.tif"
backends="cpu"
if ! "$build/tools/gjp" info | grep -q "OpenCL devices: none"; then backends="cpu opencl"; fi
status=0
for model in gjp-lin gjp-spl; do
  "$build/tests/gjp_reference_project" --scene "$scene" --volume "$work/phantom.tif" \
      --model "$model" --out "$work/ref-$model.tif"
  for backend in $backends; do
    "$build/tools/gjp" project --scene "$scene" --volume "$work/phantom.tif" \
        --projector "$model" --backend "$backend" --out "$work/$model-$backend.tif"
    "$build/tools/gjp" compare --reference "$work/ref-$model.tif" \
        --test "$work/$model-$backend.tif" --tolerance 1e-5 || status=1
  done
done
exit $status
