#!/usr/bin/env bash
# gjp bench end to end on S32 (4 views, 1 run, CPU, no RTK): the report has a
# row per CPU variant and per plain loop, its files and plots are written, and
# the two independent implementations of gjp-lin (Halide and the plain C++
# loop) report the same error against the analytic projections. Bad options
# fail with a message; --only may pick backprojectors alone.
#   tests/cli/bench.sh path/to/gjp work-dir
set -u
gjp=$1
work=$2
rm -rf "$work" && mkdir -p "$work" && cd "$work" || exit 1
failures=0
fail() { echo "FAIL: $*"; failures=$((failures + 1)); }

"$gjp" bench --scene S32 --views 4 --runs 1 --cpu-only --no-rtk --out-dir out > table.md 2> progress.txt ||
  fail "gjp bench exited with $?: $(tail -3 progress.txt)"
for f in bench.md bench.csv bench.json error_vs_angle.csv; do
  [ -s "out/$f" ] || fail "out/$f missing"
done
if /usr/bin/python3 -c 'import matplotlib' 2>/dev/null; then
  for f in error_vs_time.png error_vs_angle.png; do [ -s "out/$f" ] || fail "out/$f missing"; done
fi
grep -q "4 of the 360 views" table.md || fail "the table does not say which views were timed"
grep -Eq "memory bandwidth [0-9.]+ GB/s before the runs and [0-9.]+ after" table.md ||
  fail "the table does not give the memory's bandwidth before and after the runs"
for name in gjp_lin_cone_cpu gjp_spl_cone_cpu pencil_cone_cpu pencil2x2_cone_cpu plain_loop_gjp_lin plain_loop_gjp_spl; do
  grep -q "| $name |" table.md || fail "no row $name"
done
for name in gjp_lin_cone_cpu_backward pencil_cone_cpu_backward voxel_driven_cone_cpu; do
  grep -q "| $name |" table.md || fail "no backprojection row $name"
done
/usr/bin/python3 - out/bench.json <<'PY' || fail "bench.json checks"
import json, sys
rows = {r["name"]: r for r in json.load(open(sys.argv[1]))["rows"]}
a, b = rows["gjp_lin_cone_cpu"], rows["plain_loop_gjp_lin"]
ea, eb = a["rel_l2_vs_analytic"], b["rel_l2_vs_analytic"]
assert 0 < ea < 1 and abs(ea - eb) <= 1e-4 * ea, (ea, eb)
assert len(a["rel_l2_per_projection"]) == 4
for r in rows.values():
    assert r["ms_per_projection_median"] > 0 and r["g_ray_samples_per_s"] > 0, r["name"]
    assert abs(r["memory_access_gb_per_s"] - 16 * r["g_ray_samples_per_s"]) < 1e-6 * r["memory_access_gb_per_s"]
# The memory's bandwidth beside the figures (a triad: two reads and a write
# per element); any machine this runs on moves well over 0.1 GB/s.
d = json.load(open(sys.argv[1]))
assert d["memory_triad_gb_per_s_before_runs"] > 0.1 and d["memory_triad_gb_per_s_after_runs"] > 0.1, d
back = {b["name"]: b for b in json.load(open(sys.argv[1]))["backprojection"]}
# GUPS is voxels (32^3) x views (4) per second, from the same median time.
g = back["gjp_lin_cone_cpu_backward"]
assert g["gups"] > 0 and abs(g["gups"] * g["ms_per_projection_median"] - 32**3 * 1e-6) < 1e-3 * 32**3 * 1e-6, g
print("bench.json: gjp-lin error", ea, "(Halide) and", eb, "(plain loop)")
PY

# --only may pick a backprojector alone (one view: a SART update's shape).
"$gjp" bench --scene S32 --views 1 --runs 1 --cpu-only --no-rtk --only gjp_lin_cone_cpu_backward \
  --out-dir only-back > only-back.md 2> only-back.txt || fail "bench --only a backprojector: $(tail -1 only-back.txt)"
grep -q "| gjp_lin_cone_cpu_backward |" only-back.md || fail "bench --only a backprojector: no row"

# --scaling with --rounds: every size timed once per round, the table and
# scaling.json give the median of the rounds' medians, and keep each round's.
"$gjp" bench --scaling 16,32 --rounds 3 --views 2 --runs 1 --only gjp_lin_cone_cpu_columns_gather,plain_loop_gjp_lin \
  --out-dir scaling > scaling.md 2> scaling.txt || fail "bench --scaling --rounds: $(tail -1 scaling.txt)"
[ "$(grep -c 'round [123] of 3' scaling.txt)" -eq 6 ] || fail "bench --scaling --rounds: not 3 rounds of 2 sizes"
/usr/bin/python3 - scaling/scaling.json <<'PY' || fail "scaling.json checks"
import json, sys
d = json.load(open(sys.argv[1]))
assert d["rounds"] == 3 and d["memory_triad_gb_per_s_before_runs"] > 0.1, d
assert d["memory_triad_gb_per_s_after_runs"] > 0.1, d
for name, pts in d["series"].items():
    assert [p["n"] for p in pts] == [16, 32], (name, pts)
    for p in pts:
        r = sorted(p["ms_per_projection_round_medians"])
        assert len(r) == 3 and p["ms_per_projection_median"] == r[1], (name, p)
        assert 0 < p["ms_per_projection_min"] <= r[0], (name, p)
print("scaling.json:", sorted(d["series"]))
PY

expect() {
  local pattern=$1; shift
  local err status
  err=$("$gjp" "$@" 2>&1 >/dev/null); status=$?
  if [ "$status" -ne 1 ] || ! grep -Eq -e "$pattern" <<<"$err"; then
    fail "gjp $* -> status $status, message: $err (wanted /$pattern/)"
  else
    echo "ok:   $err"
  fi
}
expect "--views: expected a count of at least 1 or 'all', got 'some'" bench --scene S32 --views some --out-dir bad
expect "--views: expected a count of at least 1 or 'all', got '0'" bench --scene S32 --views 0 --out-dir bad
expect "--scaling: 'x' is not a size" bench --scaling 32,x --out-dir bad
expect "--runs must be at least 1" bench --scene S32 --runs 0 --out-dir bad
expect "--rounds goes with --scaling" bench --scene S32 --rounds 2 --out-dir bad
expect "--rounds must be at least 1" bench --scaling 16 --rounds 0 --out-dir bad
expect "unknown scene" bench --scene Q32 --out-dir bad
expect "nothing to benchmark" bench --scene S32 --views 1 --runs 1 --cpu-only --no-rtk --only no_such_row --out-dir bad

[ "$failures" -eq 0 ] && echo "all bench checks passed"
exit "$failures"
