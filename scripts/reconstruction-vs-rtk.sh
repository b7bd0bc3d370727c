#!/usr/bin/env bash
# gjp's FDK and SART against RTK's own (itk-rtk, Joseph forward and back
# projection for SART) on one circular scan, in one run on the same cores:
# the table of docs/results/reconstruction.md ("against RTK").
#
#   scripts/reconstruction-vs-rtk.sh [BUILD] [OUT]      (defaults: build, rtk-recon)
#   N=128 RUNS=3 ITERATIONS=1 THREADS=2 scripts/reconstruction-vs-rtk.sh
#
# The scan is S<N>'s (distances, detector, 360 views) in RTK's convention,
# rotation about y (scripts/make-rtk-circular-geometry.py asks RTK for the
# rows): RTK's FDK weights assume that axis, and gjp takes any. Projections:
# gjp analytic (exact line integrals of the modified Shepp-Logan phantom, 2x2
# rays per pixel); both codes reconstruct the same file. Error: relative l2
# against the phantom rasterised on the grid, in the field of view (gjp
# compare). Times: the reconstruction alone (no file reading or writing),
# median of RUNS. Needs scripts/install-rtk.sh.
set -euo pipefail
here=$(cd "$(dirname "$0")/.." && pwd)
build=$(cd "${1:-build}" && pwd)
out=${2:-rtk-recon}
N=${N:-128}
RUNS=${RUNS:-3}
ITERATIONS=${ITERATIONS:-1}
THREADS=${THREADS:-2}
py=${GJP_RTK_PYTHON:-$here/.venv-rtk/bin/python}
gjp=$build/tools/gjp
[ -x "$py" ] || { echo "no RTK python at $py: run scripts/install-rtk.sh (or set GJP_RTK_PYTHON)" >&2; exit 1; }
[ -x "$gjp" ] || { echo "no gjp at $gjp: build first" >&2; exit 1; }
mkdir -p "$out"
cd "$out"

rows=rows_y$N.txt
"$py" "$here/scripts/make-rtk-circular-geometry.py" --n "$N" --rows "$N" --cols "$N" --offset-x 0 --offset-y 0 \
    --out-of-plane 0 --in-plane 0 --out "$rows" >/dev/null
scene=(--geometry "$rows" --geometry-type cone_vec --detector-shape "$N,$N" --volume-shape "$N,$N,$N")
rtk_scene=(--shape "$N" --geometry "$rows" --detector "$N,$N" --threads "$THREADS")
[ -f projections.raw ] || "$gjp" analytic "${scene[@]}" --subpixels 2 --out projections.raw
export OMP_NUM_THREADS=$THREADS HL_NUM_THREADS=$THREADS

median() { sort -g | awk '{a[NR] = $1} END {print a[int((NR + 1) / 2)]}'; }
error_of() { "$gjp" compare "${scene[@]}" --reference shepp-logan --test "$1" | awk '{print $NF}'; }

# One method: "gjp" or "rtk", "fdk" or "sart"; prints "median_seconds error".
run() {
    local code=$1 method=$2 times=()
    for ((k = 1; k <= RUNS; k++)); do
        if [ "$code" = gjp ]; then
            "$gjp" reconstruct "${scene[@]}" --projections projections.raw --algorithm "$method" \
                --iterations "$ITERATIONS" --backend cpu --out "gjp_$method.raw" >"gjp_$method.log" 2>&1
            times+=("$(sed -n 's/.* in \([0-9.]*\) s -> .*/\1/p' "gjp_$method.log")")
        else
            "$py" "$here/tools/rtk_reconstruct.py" "${rtk_scene[@]}" --projections projections.raw \
                --algorithm "$method" --iterations "$ITERATIONS" --out "rtk_$method.raw" >"rtk_$method.log" 2>&1
            times+=("$(awk '/^seconds/ {print $2}' "rtk_$method.log")")
        fi
        echo "  $code $method run $k: ${times[-1]} s" >&2
    done
    echo "$(printf '%s\n' "${times[@]}" | median) $(error_of "${code}_$method.raw")"
}

{
    echo "| S$N about y, 360 views, $THREADS threads | gjp (s) | RTK (s) | ratio | gjp error | RTK error |"
    echo "|---|---|---|---|---|---|"
    for method in fdk sart; do
        read -r gt ge < <(run gjp $method)
        read -r rt re < <(run rtk $method)
        label=$method
        [ "$method" = sart ] && label="sart, $ITERATIONS iteration(s)"
        awk -v m="$label" -v gt="$gt" -v rt="$rt" -v ge="$ge" -v re="$re" \
            'BEGIN {printf "| %s | %.2f | %.2f | %.1fx | %.4f | %.4f |\n", m, gt, rt, rt / gt, ge, re}'
    done
} | tee table.md
