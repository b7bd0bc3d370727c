#!/usr/bin/env bash
# gjp under mpirun (tools/gjp/ranks.h) against one process, on S32 (24 of its
# views), with 2 and 3 ranks (3 oversubscribe the 2 cores):
# - project splits the views: the same projections bit for bit;
# - backproject gives each rank a z-slab: the same volume to the rounding of
#   a slab's grid (tests/test_slabs.cpp), written by rank 0 (.raw through a
#   memory map, and .tif);
# - reconstruct runs 2 SIRT and 2 CGLS iterations with every projection and
#   backprojection split over the ranks: the same volume to float
#   reassociation of the sums over views;
# - SIRT and CGLS past memory (--memory-limit): the ranks split the volume's
#   z planes, their forward projections (and CGLS's norms) summed over all
#   ranks; 2 iterations on 2 ranks (.raw) and 3 ranks (.tif) against one
#   process past memory, to float reassociation, with no scratch file left;
# - a failing run ends every rank with a message and leaves no output; a
#   command that does not split its work refuses to run under mpirun;
# - a rank killed mid-run (SIGKILL) ends the job: mpirun exits non-zero, and
#   rank 0, ended by mpirun's SIGTERM while it waits for that rank's slab,
#   leaves neither the output nor its temporary file.
#   tests/cli/mpi.sh path/to/gjp work-dir
set -u
gjp=$1
work=$2
source "$(dirname "$0")/checks.sh"
rm -rf "$work" && mkdir -p "$work" && cd "$work" || exit 1
# CI runs as root; Open MPI refuses that unless told.
export OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1
run() { local np=$1; shift; mpirun -np "$np" --oversubscribe --bind-to none "$gjp" "$@"; }

scene=(--scene S32 --views 24 --backend cpu)
"$gjp" phantom --shape 32 --supersample 1 --out phantom.raw > /dev/null 2>&1 || fail "gjp phantom"
"$gjp" project "${scene[@]}" --volume phantom.raw --out p1.raw 2> /dev/null || fail "project, one process"
"$gjp" backproject "${scene[@]}" --projections p1.raw --out b1.raw 2> /dev/null || fail "backproject, one process"
for a in sirt cgls; do
  "$gjp" reconstruct "${scene[@]}" --projections p1.raw --algorithm "$a" --iterations 2 --out "$a"1.raw \
    > /dev/null 2>&1 || fail "reconstruct $a, one process"
done

for np in 2 3; do
  out=$(run "$np" project "${scene[@]}" --volume phantom.raw --out "p$np.raw" 2>&1) || fail "project on $np ranks: $out"
  grep -q "$np ranks" <<<"$out" || fail "project on $np ranks does not say so: $out"
  cmp -s p1.raw "p$np.raw" || fail "project on $np ranks differs from one process (rel l2 $(rel_l2 p1.raw "p$np.raw"))"
  out=$(run "$np" backproject "${scene[@]}" --projections p1.raw --out "b$np.raw" 2>&1) ||
    fail "backproject on $np ranks: $out"
  [ -s "b$np.raw" ] && { d=$(rel_l2 b1.raw "b$np.raw"); below "$d" 4e-6 || fail "backproject on $np ranks: rel l2 $d"; }
  for a in sirt cgls; do
    out=$(run "$np" reconstruct "${scene[@]}" --projections p1.raw --algorithm "$a" --iterations 2 \
          --out "$a$np.raw" 2>&1) || fail "reconstruct $a on $np ranks: $out"
    [ "$(grep -c '^iteration' <<<"$out")" -eq 2 ] || fail "reconstruct $a on $np ranks: not one report per iteration: $out"
    [ -s "$a$np.raw" ] && { d=$(rel_l2 "$a"1.raw "$a$np.raw"); below "$d" 1e-5 || fail "$a on $np ranks: rel l2 $d"; }
  done
done
"$gjp" phantom --shape 64 --supersample 1 --out phantom64.raw > /dev/null 2>&1 || fail "gjp phantom 64"
"$gjp" project --scene S64 --views 12 --backend cpu --volume phantom64.raw --out p64.raw 2> /dev/null || fail "project S64"
for a in sirt cgls; do
  past=(--scene S64 --views 12 --backend cpu --algorithm "$a" --iterations 2 --memory-limit 6M --slab-planes 13)
  out=$("$gjp" reconstruct "${past[@]}" --projections p64.raw --out "${a}64_1.raw" 2>&1) ||
    fail "$a past memory, one process: $out"
  grep -q "past memory" <<<"$out" || fail "$a within 6M did not go past memory: $out"
  for np_out in "2,${a}64_2.raw" "3,${a}64_3.tif"; do
    IFS=, read -r np result <<<"$np_out"
    out=$(run "$np" reconstruct "${past[@]}" --projections p64.raw --out "$result" 2>&1) ||
      fail "$a past memory on $np ranks: $out"
    grep -q "z planes split over $np ranks" <<<"$out" || fail "$a past memory on $np ranks did not split the planes: $out"
    [ -s "$result" ] && { "$gjp" compare --reference "${a}64_1.raw" --test "$result" --shape 64,64,64 --tolerance 1e-5 > /dev/null ||
      fail "$a past memory on $np ranks differs from one process: $("$gjp" compare --reference "${a}64_1.raw" --test "$result" --shape 64,64,64)"; }
  done
done
out=$(run 2 backproject "${scene[@]}" --projections p1.raw --out b2.tif 2>&1) || fail "backproject to .tif on 2 ranks: $out"
[ -s b2.tif ] || fail "no b2.tif"
ls ./*.tmp-* > /dev/null 2>&1 && fail "a temporary file stayed: $(ls ./*.tmp-*)"

# Failures: every rank ends, mpirun exits non-zero, nothing is written.
out=$(run 2 project "${scene[@]}" --volume missing.raw --out none.raw 2>&1) && fail "a missing volume on 2 ranks exited 0"
grep -q "missing.raw" <<<"$out" || fail "the missing volume is not named: $out"
out=$(run 2 bench --scene S32 2>&1) && fail "gjp bench under mpirun exited 0"
grep -q "runs as one process" <<<"$out" || fail "gjp bench under mpirun: $out"
out=$(run 2 reconstruct "${scene[@]}" --projections p1.raw --algorithm fdk --out none.raw 2>&1) &&
  fail "fdk under mpirun exited 0"
[ -e none.raw ] && fail "a failed run wrote none.raw"

# A rank that dies. Rank 1 is stopped once it runs, so that rank 0 finishes
# its own slab and opens the output (its temporary file) while waiting for
# rank 1's; rank 1 is then killed. (Should rank 1 be stopped before rank 0
# opens the output, the checks below still hold; only the temporary file is
# then never seen, which is said.)
rank_pid() {  # the pid of gjp rank $1 of this test, if running
  local p
  for p in $(pgrep -x gjp); do
    { tr '\0' '\n' < "/proc/$p/environ"; } 2> /dev/null | grep -qx "OMPI_COMM_WORLD_RANK=$1" && { echo "$p"; return; }
  done
}
# (S128: a rank's slab takes long enough to be stopped mid-run, 0.45 s on
# the fastest VM seen, a Zen 5, where S96's 0.2 s slab ended before the stop.)
"$gjp" phantom --shape 128 --supersample 1 --out phantom128.raw > /dev/null 2>&1 || fail "gjp phantom 128"
"$gjp" project --scene S128 --backend cpu --volume phantom128.raw --out p128.raw 2> /dev/null || fail "project S128"
timeout 120 mpirun -np 2 --oversubscribe --bind-to none "$gjp" backproject --scene S128 --backend cpu \
  --projections p128.raw --out killed.raw > killed.log 2>&1 &
job=$!
victim=""
for _ in $(seq 500); do
  victim=$(rank_pid 1)
  [ -n "$victim" ] && [ "$(ls "/proc/$victim/task" 2> /dev/null | wc -l)" -gt 3 ] && break
  sleep 0.02
done
[ -n "$victim" ] || fail "rank 1 never started"
sleep 0.05
kill -STOP "$victim" 2> /dev/null
seen=0
for _ in $(seq 200); do
  ls killed.tmp-* > /dev/null 2>&1 && { seen=1; break; }
  sleep 0.05
done
kill -KILL "$victim" 2> /dev/null
wait "$job"
status=$?
[ "$status" -ne 0 ] || fail "a killed rank: mpirun exited 0"
[ "$status" -eq 124 ] && fail "a killed rank: the job hung until the timeout"
[ -e killed.raw ] && fail "a killed rank: killed.raw was written"
ls ./*.tmp-* > /dev/null 2>&1 && fail "a killed rank: a temporary file stayed: $(ls ./*.tmp-*)"
[ "$seen" -eq 1 ] || echo "note: rank 1 stopped before rank 0 opened its output; its temporary file was not seen"
grep -q "rank 1" killed.log || fail "a killed rank: mpirun does not name it: $(cat killed.log)"

[ "$failures" -eq 0 ] && echo "mpi: all checks passed"
exit "$failures"
