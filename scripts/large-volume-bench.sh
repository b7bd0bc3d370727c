#!/usr/bin/env bash
# The large-volume benchmark (not CI): forward projections of N^3 volumes
# larger than one 32-bit pipeline call, and past memory, through the built-in
# variants in z-slabs (docs/large-volumes.md). For each N: the cylinder
# phantom written as .raw slab by slab (gjp phantom), then `gjp project` on
# S<N>'s geometry with 1 and 36 views, its wall time and peak memory
# (/usr/bin/time), and the rate per ray sample against S256's. With
# RECONSTRUCT=1, then `gjp reconstruct` from the 36 views: FDK in memory and
# within --memory-limit 2G (its .raw volume written slab by slab), and one
# SIRT iteration (its iterates whole, the pipeline calls in blocks: needs
# --memory-limit 20G at 1024^3).
#   scripts/large-volume-bench.sh BUILD_DIR WORK_DIR [N ...]   (default N: 256 1024 2048)
# VIEWS="1 36 360" sets the view counts (default: 1 36); the 36-view run is
# the one RECONSTRUCT=1 reconstructs from.
# Needs about 4.3 GB of disk per 1024^3 and 34 GB per 2048^3 volume.
set -euo pipefail
build=${1:?build dir}
work=${2:?work dir}
shift 2
sizes=("$@")
[ $# -eq 0 ] && sizes=(256 1024 2048)
gjp=$(realpath "$build/tools/gjp")
mkdir -p "$work" && cd "$work"
echo "| volume | views | wall s | per view s | peak memory GiB | slabs | ray samples per ns |"
echo "|---|---|---|---|---|---|---|"
for n in "${sizes[@]}"; do
  [ -s "v$n.raw" ] || "$gjp" phantom --shape "$n" --kind cylinder --supersample 1 --out "v$n.raw" > /dev/null 2>&1
  for views in ${VIEWS:-1 36}; do
    /usr/bin/time -f "%e %M" -o time.txt "$gjp" project --scene "S$n" --views "$views" --volume "v$n.raw" \
      --volume-shape "$n,$n,$n" --out "p$n-$views.raw" 2> log.txt
    read -r wall kib < time.txt
    slabs=$(grep -Eo 'slab [0-9]+ of [0-9]+' log.txt | tail -1 | awk '{print $4}' || true)
    # Samples: every ray of the N x N detector meets about N sampling planes.
    python3 -c "
n, v, wall, kib = $n, $views, $wall, $kib
print(f'| {n}^3 | {v} | {wall:.1f} | {wall / v:.2f} | {kib / 2**20:.2f} | ${slabs:-1} | {n * n * n * v / wall / 1e9:.2f} |')"
    [ "$views" = 36 ] && [ "${RECONSTRUCT:-0}" = 1 ] && continue  # kept for the reconstructions below
    rm -f "p$n-$views.raw"
  done
  [ "${RECONSTRUCT:-0}" = 1 ] || continue
  for run in "fdk" "fdk --memory-limit 2G" "sirt --iterations 1 --memory-limit 20G"; do
    read -r -a args <<<"$run"
    /usr/bin/time -f "%e %M" -o time.txt "$gjp" reconstruct --scene "S$n" --views 36 --projections "p$n-36.raw" \
      --algorithm "${args[@]}" --backend cpu --out "r$n.raw" 2> log.txt
    read -r wall kib < time.txt
    how=$(grep -Eo 'written slab by slab|in [0-9]+ blocks|slab [0-9]+ of [0-9]+' log.txt | tail -1 || true)
    echo "| reconstruct $run | $n^3 x 36 | $wall s | $(python3 -c "print(f'{$kib / 2**20:.2f}')") GiB | ${how:-one call} |"
    rm -f "r$n.raw"
  done
  rm -f "p$n-36.raw"
done
