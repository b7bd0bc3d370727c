#!/usr/bin/env bash
# gjp check (the GPU kit's run, docs/gpu.md) end to end on the CPU: every CPU
# variant of S16 against its generic twin, forward and backward, with its
# report files; a variant named that cannot take the scene is an ERROR row and
# exit status 2 while the others still run; a wrong name or backend is an
# error naming it. (CUDA rows without a device: tests/kit/env_i_check.sh.)
#   tests/cli/check.sh path/to/gjp work-dir
set -u
gjp=$1
work=$2
rm -rf "$work" && mkdir -p "$work" && cd "$work" || exit 1
failures=0
fail() { echo "FAIL: $*"; failures=$((failures + 1)); }

"$gjp" check --scene S16 --views 3 --runs 1 --backend cpu --out-dir out --rows-out rows.txt \
       --volume-out vol.raw --projections-out proj.raw > table.md 2> progress.txt ||
  fail "gjp check --backend cpu exited $?: $(tail -3 progress.txt)"
for f in out/check.md out/check.json rows.txt vol.raw proj.raw; do [ -s "$f" ] || fail "$f missing"; done
# Each model's generic variant is the reference; every other row agrees.
grep -q '| gjp_lin_cone_cpu[_a-z0-9]* | forward | gjp-lin | cpu | reference |' table.md ||
  fail "no gjp-lin reference row: $(head -8 table.md)"
grep -q '| backward | gjp-lin | cpu | PASS |' table.md || fail "no passing gjp-lin backprojector row"
if grep -E '\| (FAIL|ERROR|UNCHECKED) \|' table.md; then fail "rows that did not pass"; fi
[ "$(grep -c '^[^#]' rows.txt)" -eq 3 ] || fail "rows.txt: expected 3 geometry rows: $(cat rows.txt)"
[ "$(stat -c %s vol.raw)" -eq $((16 * 16 * 16 * 4)) ] || fail "vol.raw: wrong size"
[ "$(stat -c %s proj.raw)" -eq $((3 * 16 * 16 * 4)) ] || fail "proj.raw: wrong size"

# A named variant of the other beam: its ERROR row, exit 2, the rest still run.
"$gjp" check --scene S16 --views 2 --runs 1 --variant gjp_lin_parallel_cpu --variant gjp_lin_cone_cpu \
       > unfit.md 2> unfit.txt
status=$?
[ "$status" -eq 2 ] || fail "a named variant that cannot run the scene: exit $status, expected 2"
grep -q '| gjp_lin_parallel_cpu | forward | gjp-lin | cpu | ERROR |.*cannot run S16' unfit.md ||
  fail "no ERROR row for gjp_lin_parallel_cpu: $(cat unfit.md)"
# (the reference where AVX2 is the widest ISA, else checked against its AVX-512 twin)
grep -Eq '\| gjp_lin_cone_cpu \| forward \| gjp-lin \| cpu \| (reference|PASS) \|' unfit.md ||
  fail "the fitting variant did not run: $(cat unfit.md)"

# Names and backends that do not exist.
out=$("$gjp" check --scene S16 --variant no_such_variant 2>&1); status=$?
[ "$status" -eq 1 ] && grep -q "no compiled variant is named 'no_such_variant'" <<<"$out" ||
  fail "unknown --variant: exit $status: $out"
out=$("$gjp" check --scene S16 --backend vulkan 2>&1); status=$?
[ "$status" -eq 1 ] && grep -q "'vulkan' is not gpu, all, cpu, cuda or opencl" <<<"$out" ||
  fail "unknown --backend: exit $status: $out"
out=$("$gjp" check --scene S16 --only nothing_matches 2>&1); status=$?
[ "$status" -eq 1 ] && grep -q "no variant selected" <<<"$out" || fail "--only matching nothing: exit $status: $out"

[ "$failures" -eq 0 ] && echo "gjp check: all checks passed" && exit 0
exit 1
