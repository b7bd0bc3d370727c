#!/usr/bin/env bash
# Fuzzes the scene parsers (tests/fuzz/fuzz_scene_parsers.cpp) with libFuzzer,
# ASan and UBSan for a bounded time: scripts/fuzz.sh [seconds] (default 60).
# Builds only the fuzz target, in build-fuzz/ (clang-14, GJP_FUZZ=ON).
# Exits non-zero when the fuzzer finds a crash, a hang or a sanitizer report;
# the failing input is left in build-fuzz/artifacts/.
set -euo pipefail
seconds="${1:-60}"
root="$(cd "$(dirname "$0")/.." && pwd)"
build="${GJP_FUZZ_BUILD_DIR:-$root/build-fuzz}"
jobs="${GJP_JOBS:-2}"

cmake -S "$root" -B "$build" -G Ninja \
  -DCMAKE_C_COMPILER=clang-14 -DCMAKE_CXX_COMPILER=clang++-14 \
  -DCMAKE_BUILD_TYPE=RelWithDebInfo -DGJP_FUZZ=ON >/dev/null
ninja -C "$build" -j"$jobs" fuzz_scene_parsers

work="$build/corpus"          # grows with what the fuzzer finds
artifacts="$build/artifacts/"
mkdir -p "$work" "$artifacts"
# The seeds first, once, as a regression check; then the timed run.
"$build/tests/fuzz/fuzz_scene_parsers" -runs=0 "$root/tests/fuzz/corpus"
"$build/tests/fuzz/fuzz_scene_parsers" \
  -max_total_time="$seconds" -timeout=10 -rss_limit_mb=2048 -max_len=4096 \
  -print_final_stats=1 -artifact_prefix="$artifacts" \
  "$work" "$root/tests/fuzz/corpus"
echo "fuzz: no crash in ${seconds} s ($(ls "$work" | wc -l) inputs in $work)"
