#!/usr/bin/env bash
# gjp reconstruct end to end on S32 from `gjp analytic` projections: every
# algorithm runs, prints its residuals (iterative ones), writes the volume
# and the two slice PNGs, and FDK's error in the field of view is small; a
# run short of memory for its column sums names the limit that keeps them.
#   tests/cli/reconstruct.sh path/to/gjp work-dir
set -u
gjp=$1
work=$2
rm -rf "$work" && mkdir -p "$work" && cd "$work" || exit 1
failures=0
"$gjp" analytic --scene S32 --subpixels 2 --out s32.raw || exit 1
for algorithm in sirt sart os-sart cgls fdk; do
  subsets=()
  [ "$algorithm" = os-sart ] && subsets=(--subsets 6)
  out=$("$gjp" reconstruct --scene S32 --projections s32.raw --algorithm "$algorithm" --iterations 2 \
        "${subsets[@]}" --backend cpu --out "$algorithm.tif" --reference shepp-logan 2>&1)
  status=$?
  if [ "$status" -ne 0 ]; then
    echo "FAIL: $algorithm exited $status: $out"; failures=$((failures + 1)); continue
  fi
  for f in "$algorithm.tif" "${algorithm}_axial.png" "${algorithm}_sagittal.png"; do
    if [ ! -s "$f" ]; then echo "FAIL: $algorithm wrote no $f"; failures=$((failures + 1)); fi
  done
  if [ "$algorithm" != fdk ] && [ "$(grep -c '^iteration [12]: residual' <<<"$out")" -ne 2 ]; then
    echo "FAIL: $algorithm printed no residual per iteration: $out"; failures=$((failures + 1))
  fi
  error=$(sed -n 's/^relative l2 error in the field of view: //p' <<<"$out")
  echo "$algorithm: relative l2 error in the field of view $error"
  # FDK on S32 (ram-lak): the edges of the phantom's rasterisation dominate;
  # a wrong scale or orientation gives errors near or above 1.
  if [ "$algorithm" = fdk ] && ! awk -v e="$error" 'BEGIN { exit !(e < 0.35) }'; then
    echo "FAIL: fdk error $error"; failures=$((failures + 1))
  fi
done
# Bad input: a clear message, exit status 1, no output.
if "$gjp" reconstruct --scene S32 --projections s32.raw --algorithm art --out bad.raw 2>err.txt; then
  echo "FAIL: --algorithm art accepted"; failures=$((failures + 1))
elif ! grep -q "algorithm must be" err.txt || [ -e bad.raw ]; then
  echo "FAIL: --algorithm art: $(cat err.txt)"; failures=$((failures + 1))
fi
# Column sums remade for want of memory: the limit the run names keeps them
# in bfloat16, and it is the least whole MiB that does (S32, 360 views: the
# iterates take about 7 MiB, the sums 22.5 MiB in bfloat16).
sums_run() {
  "$gjp" reconstruct --scene S32 --projections s32.raw --algorithm sart --iterations 3 --memory-limit "$1" \
    --backend cpu --out sums.raw 2>&1
}
hint=$(sums_run 10M | sed -n 's/.*--memory-limit \([0-9]*\)M keeps them.*/\1/p')
if [ -z "$hint" ]; then
  echo "FAIL: no --memory-limit named for the column sums under 10M"; failures=$((failures + 1))
else
  kept=$(sums_run "${hint}M" | sed -n 's/^column sums kept as //p')
  short=$(sums_run "$((hint - 1))M" | sed -n 's/^column sums kept as //p')
  echo "column sums: --memory-limit ${hint}M keeps them as $kept, $((hint - 1))M as $short"
  if [ "$kept" != bfloat16 ] || [ "$short" != recomputed ]; then
    echo "FAIL: the named limit ${hint}M is not the least that keeps the sums"; failures=$((failures + 1))
  fi
fi
[ "$failures" -eq 0 ] && echo "all gjp reconstruct checks passed"
exit "$failures"
