#!/usr/bin/env bash
# The embedding story end to end: install gjp into a temporary prefix, configure
# examples/consumer against the installed package (find_package(gjp)), build it
# (gjp_add_projector runs the installed gjp compile), run it (its projector
# against the built-in generic variant).
# Usage: run.sh BUILD_DIR SOURCE_DIR WORK_DIR [extra cmake arguments for the consumer]
set -euo pipefail
build=$1 source=$2 work=$3
shift 3
rm -rf "$work"
mkdir -p "$work"
cmake --install "$build" --prefix "$work/prefix" > "$work/install.log"
cmake -S "$source/examples/consumer" -B "$work/build" -G Ninja -DCMAKE_PREFIX_PATH="$work/prefix" \
  -DCMAKE_BUILD_TYPE=Release "$@" > "$work/configure.log"
cmake --build "$work/build"
"$work/build/consumer"
