#!/usr/bin/env bash
# gjp compile + gjp project --library end to end: a library compiled for the
# tiny example scene runs there and agrees with the built-in generic variant
# (the tool prints the agreement and exits 0), and is refused, with a message
# and no output file, on a scene it was not compiled for.
#   tests/cli/library.sh path/to/gjp source-dir work-dir
set -u
gjp=$1
source=$2
work=$3
rm -rf "$work" && mkdir -p "$work" && cd "$work" || exit 1
failures=0
fail() { echo "FAIL: $*"; failures=$((failures + 1)); }

"$gjp" compile "$source/examples/scenes/tiny.json" -o lib || fail "gjp compile exited $?"
grep -q '"driving_axes": "xy"' lib/manifest.json || fail "manifest lacks driving_axes xy: $(cat lib/manifest.json)"
grep -q '"column_shared": "true"' lib/manifest.json || fail "manifest lacks column_shared"
"$gjp" phantom --shape 16,14,12 --voxel-size 1,1.1,0.9 --supersample 2 --out phantom.raw > /dev/null || fail "gjp phantom"

out=$("$gjp" project --scene-file "$source/examples/scenes/tiny.json" --volume phantom.raw --library lib \
      --out proj.raw 2>&1); status=$?
[ "$status" -eq 0 ] || fail "gjp project --library exited $status: $out"
grep -Eq "vs built-in gjp_lin_cone_cpu(_avx512)?: rel l2 [0-9.e+-]+, .*PASS" <<<"$out" || fail "no passing agreement in: $out"
[ -s proj.raw ] || fail "no projections written"
# A check that cannot run (no memory left for the built-in's slabs) is
# reported; it does not turn the library's good result into a failed exit.
rm -f proj_nocheck.raw
out=$("$gjp" project --scene-file "$source/examples/scenes/tiny.json" --volume phantom.raw --library lib \
      --out proj_nocheck.raw --memory-limit 2K 2>&1); status=$?
[ "$status" -eq 0 ] || fail "a check that cannot run made gjp project exit $status: $out"
grep -q "check against the built-in variant could not run: .*too small for one slab" <<<"$out" ||
  fail "the check that could not run is not reported: $out"
cmp -s proj.raw proj_nocheck.raw || fail "the library's projections differ when the check cannot run"

# A scene past 2 GiB compiles with 64-bit indexing for both instruction sets
# (large_buffers: the column-shared form in blocks of planes, whose reads
# need no 32-bit gather instructions); compiled only, not run.
python3 -c 'import json, sys; s = json.load(open(sys.argv[1])); s["volume"]["shape"] = [1100, 1100, 1100]
json.dump(s, open("big.json", "w"))' "$source/examples/scenes/tiny.json" || fail "big.json from tiny.json"
"$gjp" compile big.json -o libbig --targets avx2,avx512 > big.log 2>&1 || fail "gjp compile of a large scene: $(cat big.log)"
for isa in avx2 avx512; do
  grep -q '"large_buffers": true' "libbig/$isa/manifest.json" 2> /dev/null || fail "libbig/$isa: not large_buffers"
done

# Named instruction sets (--targets): one library each, for that ISA whichever
# machine compiles it. The AVX2 one runs on every CPU the project targets; the
# AVX-512 one runs where the CPU has AVX-512 and is refused, naming it, elsewhere.
"$gjp" compile "$source/examples/scenes/tiny.json" -o libisa --targets avx2,avx512 || fail "gjp compile --targets exited $?"
out=$("$gjp" project --scene-file "$source/examples/scenes/tiny.json" --volume phantom.raw --library libisa/avx2 \
      --out proj_avx2.raw 2>&1); status=$?
[ "$status" -eq 0 ] || fail "gjp project --library libisa/avx2 exited $status: $out"
grep -Eq "target x86-64-linux-avx-avx2-f16c-fma-sse41( |$)" <<<"$out" || fail "the avx2 library is not built for AVX2: $out"
grep -Eq "PASS" <<<"$out" || fail "the avx2 library disagrees: $out"
out=$("$gjp" project --scene-file "$source/examples/scenes/tiny.json" --volume phantom.raw --library libisa/avx512 \
      --out proj_avx512.raw 2>&1); status=$?
if grep -q avx512 /proc/cpuinfo; then
  [ "$status" -eq 0 ] && grep -q "PASS" <<<"$out" || fail "the avx512 library on an AVX-512 CPU: $out"
else
  [ "$status" -eq 1 ] && grep -q "avx512" <<<"$out" || fail "the avx512 library on a CPU without AVX-512: $out"
fi
err=$("$gjp" compile "$source/examples/scenes/tiny.json" -o libnone --targets avx3 2>&1)
[ $? -eq 1 ] && grep -q "'avx3' is none of host, host-opencl, sse41, avx2, avx512, opencl" <<<"$err" || fail "--targets avx3: $err"

# The tiny scene's matched backprojector, compiled from the same scene with
# directions ["backward"], runs on its projections and agrees with the built-in
# transpose (in the column-shared form: the scene is a circular scan).
sed 's/"model": "gjp-lin",/"model": "gjp-lin", "directions": ["backward"],/' "$source/examples/scenes/tiny.json" > tiny_back.json
"$gjp" compile tiny_back.json -o libback || fail "gjp compile (backward) exited $?"
grep -q '"direction": "backward"' libback/manifest.json || fail "backward manifest lacks its direction"
grep -q '"form": "column_shared"' libback/manifest.json || fail "the circular scene's backprojector is not in the column-shared form"
out=$("$gjp" backproject --scene-file tiny_back.json --projections proj.raw --library libback --out bp.raw 2>&1)
status=$?
[ "$status" -eq 0 ] || fail "gjp backproject --library exited $status: $out"
grep -Eq "vs built-in gjp_lin_cone_cpu_backward(_avx512)?: rel l2 [0-9.e+-]+, .*PASS" <<<"$out" || fail "no passing backward agreement in: $out"
[ -s bp.raw ] || fail "no backprojection written"
# A backprojector library is not a forward projector.
err=$("$gjp" project --scene-file tiny_back.json --volume phantom.raw --library libback --out never.raw 2>&1)
[ $? -eq 1 ] && grep -q "is a backward projector, not a forward one" <<<"$err" || fail "backward library as projector: $err"
[ -e never.raw ] && fail "backward library as projector: an output file was written"

# The tiny scene's cone-beam library on a parallel-beam scene: refused.
rm -f wrong.raw
err=$("$gjp" project --scene P16 --volume-shape 16,16,16 --volume phantom.raw --library lib --out wrong.raw 2>&1)
status=$?
[ "$status" -eq 1 ] || fail "wrong beam: exit status $status"
grep -q "does not fit this scene: variant gjp_tiny_cpu projects cone_vec geometry but the scene is parallel3d_vec" \
  <<<"$err" || fail "wrong beam: message: $err"
[ -e wrong.raw ] && fail "wrong beam: an output file was written"

if [ "$failures" -ne 0 ]; then echo "$failures failure(s)"; exit 1; fi
echo "gjp compile + gjp project --library: all checks passed"
