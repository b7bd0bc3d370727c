#!/usr/bin/env bash
# Builds gjp's runtime, tools and tests with AddressSanitizer and UBSan
# (GJP_SANITIZE=ON, in build-asan/) and runs the whole test suite under them.
# The AOT Halide pipelines and the generator are not instrumented.
# Usage: scripts/sanitize.sh [extra ctest arguments]
set -euo pipefail
root="$(cd "$(dirname "$0")/.." && pwd)"
build="${GJP_ASAN_BUILD_DIR:-$root/build-asan}"
jobs="${GJP_JOBS:-2}"

start=$(date +%s)
cmake -S "$root" -B "$build" -G Ninja -DGJP_SANITIZE=ON
ninja -C "$build" -j"$jobs"
built=$(date +%s)
ctest --test-dir "$build" -j"$jobs" --output-on-failure "$@"
done_at=$(date +%s)
echo "sanitize: build $((built - start)) s, tests $((done_at - built)) s"
