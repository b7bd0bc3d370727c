#!/usr/bin/env bash
# Volumes past 2 GiB and past a memory limit through gjp project and gjp
# backproject, with the built-in variants (no compile step):
# - a 1040 x 1040 x 520 volume (2.1 GiB of float32, 2.2 GiB with its border:
#   more than a 32-bit pipeline indexes in one call), zero but for a block of
#   ones across a slab boundary, projects in z-slabs to what the block's own
#   60 x 60 x 40 crop (the same voxel centres) projects to in one call, and
#   its central ray reads the block's 40 mm;
# - --memory-limit forces slabs on a small volume: forward and backward (a
#   .raw output written through a memory map) equal the one-call results
#   (to the rounding tests/test_slabs.cpp explains);
# - a .tif volume larger than the limit is read page by page, to the same
#   projections;
# - gjp reconstruct: FDK of the 2.2 GiB volume (z-slabs) equals FDK of the
#   crop on the crop's voxels; FDK past its memory limit writes its .raw
#   volume slab by slab, as in memory; SIRT, CGLS and SART on the crop cut into
#   blocks (--slab-planes) equal the one-call runs; SIRT past its memory
#   limit goes slab by slab through its .raw output, to the one-call run;
#   a limit too small for the other methods' volumes is refused;
# - a limit too small for one plane, and one that is not a byte count, are
#   errors that name the problem and leave no output file.
#   tests/cli/large_volume.sh path/to/gjp work-dir
set -u
gjp=$1
work=$2
source "$(dirname "$0")/checks.sh"
rm -rf "$work" && mkdir -p "$work" && cd "$work" || exit 1

# One view along +y; detector rows along z, 0.5 mm pixels.
echo "0 -1500 235  0 500 235  0.5 0 0  0 0 0.5" > view.txt
scene=(--geometry view.txt --geometry-type cone_vec --detector-shape 128,128)
python3 - <<'PY' || fail "making the volumes"
import struct
nx, ny, nz = 1040, 1040, 520
row = struct.pack("<40f", *([1.0] * 40))
with open("big.raw", "wb") as f:
    f.truncate(nx * ny * nz * 4)  # sparse: the zeros take no disk
    for z in range(485, 506):
        for y in range(500, 540):
            f.seek(((z * ny + y) * nx + 500) * 4)
            f.write(row)
# The crop x, y 490..549, z 475..514: its centre is at (0, 0, 235) mm.
cx, cy, cz = 60, 60, 40
crop = bytearray(cx * cy * cz * 4)
for z in range(485 - 475, 506 - 475):
    for y in range(500 - 490, 540 - 490):
        o = ((z * cy + y) * cx + 10) * 4
        crop[o:o + 160] = row
open("crop.raw", "wb").write(crop)
PY

out=$("$gjp" project "${scene[@]}" --volume-shape 1040,1040,520 --volume big.raw --out big_proj.raw 2>&1)
status=$?
[ "$status" -eq 0 ] || fail "gjp project on the 2.2 GiB volume exited $status: $out"
grep -q "in z-slabs" <<<"$out" || fail "the 2.2 GiB volume did not run in z-slabs: $out"
grep -Eq "slab 2 of [2-9]" <<<"$out" || fail "no progress per slab: $out"
"$gjp" project "${scene[@]}" --volume-shape 60,60,40 --volume-offset 0,0,235 --volume crop.raw --out crop_proj.raw \
  > /dev/null 2>&1 || fail "gjp project on the crop"
if [ -s big_proj.raw ] && [ -s crop_proj.raw ]; then
  d=$(rel_l2 crop_proj.raw big_proj.raw)
  below "$d" 1e-5 || fail "the slabbed 2.2 GiB volume against its crop in one call: rel l2 $d"
  centre=$(python3 -c 'import struct; d = open("big_proj.raw", "rb").read(); print(struct.unpack_from("<f", d, (64 * 128 + 64) * 4)[0])')
  below 39.9 "$centre" && below "$centre" 40.2 || fail "the central ray reads $centre, not the block's 40 mm"
fi

# FDK of the 2.2 GiB volume, in z-slabs: every voxel a gather of its own, so
# the crop's voxels get what FDK of the crop gives them. (To float rounding
# of detector coordinates some 500 voxels from the grid's origin against 30:
# measured 7e-5 on the AMD EPYC Zen 4 VM.)
out=$("$gjp" reconstruct "${scene[@]}" --volume-shape 1040,1040,520 --projections big_proj.raw --algorithm fdk \
      --backend cpu --out big_fdk.raw 2>&1) || fail "FDK of the 2.2 GiB volume: $out"
"$gjp" reconstruct "${scene[@]}" --volume-shape 60,60,40 --volume-offset 0,0,235 --projections big_proj.raw \
  --algorithm fdk --backend cpu --out crop_fdk.raw > /dev/null 2>&1 || fail "FDK of the crop"
if [ -s big_fdk.raw ] && [ -s crop_fdk.raw ]; then
  d=$(python3 - <<'PY'
import math, struct
nx, ny, cx, cy, cz = 1040, 1040, 60, 60, 40
crop = struct.unpack("<%df" % (cx * cy * cz), open("crop_fdk.raw", "rb").read())
num = den = 0.0
with open("big_fdk.raw", "rb") as f:
    for z in range(cz):
        for y in range(cy):
            f.seek((((z + 475) * ny + y + 490) * nx + 490) * 4)
            row = struct.unpack("<%df" % cx, f.read(4 * cx))
            for x in range(cx):
                a = crop[(z * cy + y) * cx + x]
                num += (a - row[x]) ** 2
                den += a * a
print(math.sqrt(num / den) if den > 0 else "nan")
PY
)
  below "$d" 2e-4 || fail "FDK of the 2.2 GiB volume against FDK of its crop: rel l2 $d"
fi
rm -f big_fdk.raw big_fdk_*.png
# FDK past its memory limit: the .raw volume written slab by slab through a
# memory map, equal to the run in memory; a .tif output the same way through
# its scratch .raw, then plane by plane, equal to the .raw.
out=$("$gjp" reconstruct "${scene[@]}" --volume-shape 60,60,40 --volume-offset 0,0,235 --projections big_proj.raw \
      --algorithm fdk --backend cpu --memory-limit 900K --out crop_fdk_slabs.raw 2>&1) || fail "FDK within 900K: $out"
grep -q "written slab by slab" <<<"$out" || fail "FDK within 900K was not written slab by slab: $out"
grep -Eq "fdk: slab 2 of [2-9]" <<<"$out" || fail "FDK within 900K: no progress per slab: $out"
[ -s crop_fdk_slabs.raw ] && { d=$(rel_l2 crop_fdk.raw crop_fdk_slabs.raw); below "$d" 1e-6 || fail "FDK by slabs: rel l2 $d"; }
[ -s crop_fdk_slabs_axial.png ] || fail "FDK by slabs wrote no slice PNG"
out=$("$gjp" reconstruct "${scene[@]}" --volume-shape 60,60,40 --volume-offset 0,0,235 --projections big_proj.raw \
      --algorithm fdk --backend cpu --memory-limit 900K --out crop_fdk_slabs.tif 2>&1) || fail "FDK within 900K to .tif: $out"
grep -q "written slab by slab" <<<"$out" || fail "FDK within 900K to .tif was not written slab by slab: $out"
"$gjp" compare --reference crop_fdk_slabs.raw --test crop_fdk_slabs.tif --shape 40,60,60 --tolerance 1e-7 > /dev/null ||
  fail "FDK by slabs: the .tif differs from the .raw"
[ -n "$(ls ./*.tmp-* 2> /dev/null)" ] && fail "FDK by slabs to .tif left a temporary file: $(ls ./*.tmp-*)"

# Iterative methods on the crop in blocks of 7 planes (--slab-planes) against
# the one-call runs (test_blocked_pair.cpp's tolerance for two iterations).
crop_scene=("${scene[@]}" --volume-shape 60,60,40 --volume-offset 0,0,235 --backend cpu)
for algorithm in sirt cgls sart; do
  "$gjp" reconstruct "${crop_scene[@]}" --projections crop_proj.raw --algorithm "$algorithm" --iterations 2 \
    --out "crop_$algorithm.raw" > /dev/null 2>&1 || fail "$algorithm on the crop in one call"
  out=$("$gjp" reconstruct "${crop_scene[@]}" --projections crop_proj.raw --algorithm "$algorithm" --iterations 2 \
        --slab-planes 7 --out "crop_${algorithm}_blocks.raw" 2>&1) || fail "$algorithm in blocks: $out"
  grep -q "the volume in 9 blocks of at most 7 planes" <<<"$out" || fail "$algorithm did not run in 9 blocks: $out"
  [ -s "crop_${algorithm}_blocks.raw" ] && {
    d=$(rel_l2 "crop_$algorithm.raw" "crop_${algorithm}_blocks.raw")
    below "$d" 1e-5 || fail "$algorithm in blocks against one call: rel l2 $d"
  }
done
# SIRT past its memory limit: the .raw output holds the iterate, slab by
# slab in every pass (3+ slabs), to the one-call run: within 1e-5 with its
# column sums kept in float32 (3M), within 2e-3 in bfloat16 (2M, the slabs
# in the rest), and to a .tif through its scratch .raw, equal to the .raw.
for limit_sums_tolerance in 3M,float32,1e-5 2M,bfloat16,2e-3; do
  IFS=, read -r limit sums tolerance <<<"$limit_sums_tolerance"
  out=$("$gjp" reconstruct "${crop_scene[@]}" --projections crop_proj.raw --algorithm sirt --iterations 2 \
        --memory-limit "$limit" --out "crop_sirt_$limit.raw" 2>&1) || fail "sirt within $limit: $out"
  grep -Eq "iteration 2: backprojections and update" <<<"$out" && grep -Eq "sirt: slab 3 of [3-9]" <<<"$out" ||
    fail "sirt within $limit did not go through 3+ slabs per pass: $out"
  grep -q "column sums kept as $sums" <<<"$out" || fail "sirt within $limit: column sums not kept as $sums: $out"
  [ -s "crop_sirt_$limit.raw" ] && {
    d=$(rel_l2 crop_sirt.raw "crop_sirt_$limit.raw")
    below "$d" "$tolerance" || fail "sirt past memory within $limit against one call: rel l2 $d"
  }
  [ -s "crop_sirt_${limit}_axial.png" ] || fail "sirt past memory within $limit wrote no slice PNG"
done
# CGLS past its memory limit: the iterate in the .raw output, its two
# directions in scratch .raw files beside it, slab by slab in every pass, to
# the one-call run; SART is refused with the reason and leaves no file.
out=$("$gjp" reconstruct "${crop_scene[@]}" --projections crop_proj.raw --algorithm cgls --iterations 2 \
      --memory-limit 2M --slab-planes 13 --out crop_cgls_2M.raw 2>&1) || fail "cgls within 2M: $out"
grep -q "past memory" <<<"$out" && grep -Eq "cgls: slab 3 of [3-9]" <<<"$out" ||
  fail "cgls within 2M did not go through 3+ slabs per pass: $out"
[ -s crop_cgls_2M.raw ] && {
  d=$(rel_l2 crop_cgls.raw crop_cgls_2M.raw)
  below "$d" 1e-5 || fail "cgls past memory within 2M against one call: rel l2 $d"
}
[ -n "$(ls ./*.tmp-* 2> /dev/null)" ] && fail "cgls past memory left a temporary file: $(ls ./*.tmp-*)"
out=$("$gjp" reconstruct "${crop_scene[@]}" --projections crop_proj.raw --algorithm sart --memory-limit 2M \
      --out none.raw 2>&1)
status=$?
[ "$status" -eq 1 ] && grep -q "holds its volumes and projections whole.*only --algorithm sirt and cgls run" <<<"$out" ||
  fail "sart within 2M (status $status): $out"
[ -e none.raw ] && fail "a refused run left its output"
out=$("$gjp" reconstruct "${crop_scene[@]}" --projections crop_proj.raw --algorithm sirt --iterations 2 \
      --memory-limit 3M --out crop_sirt_3M.tif 2>&1) || fail "sirt within 3M to .tif: $out"
grep -q "scratch .raw" <<<"$out" && grep -Eq "sirt: slab 3 of [3-9]" <<<"$out" ||
  fail "sirt within 3M to .tif did not go slab by slab through its scratch .raw: $out"
"$gjp" compare --reference crop_sirt_3M.raw --test crop_sirt_3M.tif --shape 40,60,60 --tolerance 1e-7 > /dev/null ||
  fail "sirt past memory: the .tif differs from the .raw"
[ -n "$(ls ./*.tmp-* 2> /dev/null)" ] && fail "sirt past memory to .tif left a temporary file: $(ls ./*.tmp-*)"

# Forced slabs on the crop (--memory-limit): forward, then backward through a
# mapped .raw output, each against the one call.
out=$("$gjp" project "${scene[@]}" --volume-shape 60,60,40 --volume-offset 0,0,235 --volume crop.raw \
      --out crop_slabs.raw --memory-limit 560K 2>&1) || fail "gjp project --memory-limit 560K: $out"
grep -q "in z-slabs" <<<"$out" || fail "--memory-limit 560K did not slab: $out"
[ -s crop_slabs.raw ] && { d=$(rel_l2 crop_proj.raw crop_slabs.raw); below "$d" 1e-6 || fail "forced forward slabs: rel l2 $d"; }
"$gjp" backproject "${scene[@]}" --volume-shape 60,60,40 --volume-offset 0,0,235 --projections crop_proj.raw \
  --out back_whole.raw > /dev/null 2>&1 || fail "gjp backproject in one call"
out=$("$gjp" backproject "${scene[@]}" --volume-shape 60,60,40 --volume-offset 0,0,235 --projections crop_proj.raw \
      --out back_slabs.raw --memory-limit 1M 2>&1) || fail "gjp backproject --memory-limit 1M: $out"
grep -q "in z-slabs" <<<"$out" || fail "backproject --memory-limit 1M did not slab: $out"
[ -s back_slabs.raw ] && { d=$(rel_l2 back_whole.raw back_slabs.raw); below "$d" 4e-6 || fail "forced backward slabs: rel l2 $d"; }
ls ./*.tmp-* > /dev/null 2>&1 && fail "a temporary file stayed: $(ls ./*.tmp-*)"

# A .tif volume larger than the limit allows whole is read page by page, a
# slab's planes at a time, to the .raw volume's projections.
"$gjp" phantom --shape 48 --supersample 1 --out ph48.raw > /dev/null 2>&1 || fail "gjp phantom .raw"
# (The .tif past its memory limit: slab by slab through its scratch .raw,
# then plane by plane; the same floats as the .raw.)
out=$("$gjp" phantom --shape 48 --supersample 1 --out ph48.tif --memory-limit 100K 2>&1) || fail "gjp phantom .tif: $out"
grep -q "phantom: planes 0 .. " <<<"$out" || fail "gjp phantom .tif within 100K was not written slab by slab: $out"
"$gjp" compare --reference ph48.raw --test ph48.tif --shape 48,48,48 --tolerance 0 > /dev/null ||
  fail "gjp phantom .tif slab by slab differs from the .raw"
s48=(--scene S48 --views 6 --backend cpu)
"$gjp" project "${s48[@]}" --volume ph48.raw --out ph48_whole.raw > /dev/null 2>&1 || fail "project S48 in one call"
out=$("$gjp" project "${s48[@]}" --volume ph48.tif --out ph48_pages.raw --memory-limit 900K 2>&1) ||
  fail "project a .tif volume by pages: $out"
grep -q "read page by page" <<<"$out" || fail "the .tif volume was not read by pages: $out"
grep -Eq "slab 3 of [3-9]" <<<"$out" || fail "the .tif volume took fewer than 3 slabs: $out"
[ -s ph48_pages.raw ] && { d=$(rel_l2 ph48_whole.raw ph48_pages.raw); below "$d" 1e-6 || fail ".tif by pages: rel l2 $d"; }

# Bad limits: a clear error, exit 1, no output.
out=$("$gjp" project "${scene[@]}" --volume-shape 60,60,40 --volume crop.raw --out none.raw --memory-limit 70K 2>&1)
status=$?
[ "$status" -eq 1 ] && grep -q "too small for one slab" <<<"$out" || fail "a 70K limit (status $status): $out"
out=$("$gjp" project "${scene[@]}" --volume-shape 60,60,40 --volume crop.raw --out none.raw --memory-limit lots 2>&1)
status=$?
[ "$status" -eq 1 ] && grep -q "not a positive byte count" <<<"$out" || fail "--memory-limit lots (status $status): $out"
[ -e none.raw ] && fail "a refused run wrote none.raw"

rm -f big.raw big_proj.raw
[ "$failures" -eq 0 ] && echo "large volumes: all checks passed"
exit "$failures"
