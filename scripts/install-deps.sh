#!/usr/bin/env bash
# Installs gjp's build and test dependencies from Debian 12 packages.
# Used by the README's set-up commands and by .ci/run.
set -euo pipefail
SUDO=""
if [ "$(id -u)" -ne 0 ]; then SUDO="sudo"; fi
export DEBIAN_FRONTEND=noninteractive
$SUDO apt-get update -q
$SUDO apt-get install -y -q --no-install-recommends \
  cmake g++ make ninja-build pkg-config \
  libhalide14-0-dev \
  pocl-opencl-icd ocl-icd-opencl-dev opencl-headers clinfo \
  libopenimageio-dev openimageio-tools \
  libgtest-dev \
  libcli11-dev nlohmann-json3-dev python3-matplotlib \
  python3-dev python3-venv \
  libfftw3-dev \
  llvm-14 \
  clang-14 libclang-rt-14-dev libomp-14-dev \
  qemu-user \
  libopenmpi-dev openmpi-bin
# llvm-14: llvm-as-14 assembles the gather instructions' bitcode
# (schedules/gather_instructions/*.ll) for the generator.
# libopenmpi-dev, openmpi-bin: `mpirun -np R gjp ...` (docs/large-volumes.md);
# without them gjp builds as one process.
# clang-14, libclang-rt-14-dev (libFuzzer) and libomp-14-dev (OpenMP for clang):
# scripts/fuzz.sh. qemu-user: the suite's check of a CPU without AVX2
# (tests/cli/portable.sh, qemu-x86_64 -cpu Nehalem); without it that test is left out.
