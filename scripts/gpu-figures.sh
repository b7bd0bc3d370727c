#!/usr/bin/env bash
# GPU figures, where a machine with a CUDA GPU is lent (never run by CI):
# builds gjp with the host-cuda variants (GJP_WITH_CUDA) unless a build is
# given, then runs `gjp bench` on S256 and S512 for the GPU variants (CUDA and
# OpenCL) and the generic CPU variants, and writes the reports to OUT_DIR.
# The paper's Table 1 reference: S512 forward projection 5.69 ms per projection
# on a GTX 970.
#   scripts/gpu-figures.sh [OUT_DIR] [BUILD_DIR]   (defaults: ${OUT:-gpu-figures}, build-cuda)
set -euo pipefail
here=$(cd "$(dirname "$0")/.." && pwd)
out=${1:-${OUT:-gpu-figures}}
build=${2:-$here/build-cuda}
mkdir -p "$out"
{
  echo "# gpu-figures $(date -u +%FT%TZ) on $(hostname)"
  nvidia-smi --query-gpu=name,driver_version,memory.total --format=csv 2>&1 || echo "nvidia-smi: not found"
} | tee "$out/device.txt"

if [ ! -x "$build/tools/gjp" ]; then
  echo "building gjp with GJP_WITH_CUDA=ON in $build ..."
  cmake -S "$here" -B "$build" -G Ninja -DGJP_WITH_CUDA=ON -DGJP_BUILD_TESTS=OFF > "$out/configure.log" 2>&1 ||
    { echo "configure failed: $out/configure.log (needs the Debian packages of scripts/install-deps.sh)"; exit 1; }
  cmake --build "$build" -j"$(nproc)" --target gjp > "$out/build.log" 2>&1 ||
    { echo "build failed: $out/build.log"; exit 1; }
fi
gjp=$build/tools/gjp
"$gjp" info | tee "$out/info.txt"
export POCL_CACHE_DIR=${POCL_CACHE_DIR:-$out/pocl-cache}
# S256 with every variant on every backend (all 360 views; RTK if installed),
# S512 with the GPU variants and the CPU column-shared ones (36 views).
"$gjp" bench --scene S256 --views all --out-dir "$out/S256" 2>&1 | tee "$out/S256.log"
"$gjp" bench --scene S512 --views 36 --no-rtk --only cone_c --out-dir "$out/S512" 2>&1 | tee "$out/S512-cuda-cpu.log"
"$gjp" bench --scene S512 --views 36 --no-rtk --only opencl --out-dir "$out/S512-opencl" 2>&1 | tee "$out/S512-opencl.log"
echo
echo "S512, paper (GTX 970): 5.69 ms per projection; here:"
grep -E '\| (gjp_lin_cone_cuda|gjp_lin_cone_opencl|gjp_lin_cone_cpu_columns) \|' "$out"/S512*/bench.md || true
