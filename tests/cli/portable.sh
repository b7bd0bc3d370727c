#!/usr/bin/env bash
# The build on a CPU without AVX2: qemu-x86_64 with a Nehalem CPU model
# (SSE4.2, no AVX), whose CPUID Halide's feature check reads. The registry
# lists the SSE4.1 variants as runnable and the AVX ones as not (naming the
# instruction set the CPU lacks), the suite's forward tests pass on what runs
# there, `gjp project` picks the SSE4.1 variants and agrees with the
# double-precision reference, and a library compiled for AVX2 is refused with a
# message naming avx2.
#   tests/cli/portable.sh build-dir source-dir work-dir
# (qemu-user's TCG executes AVX instructions whatever the CPU model says, so
# this checks the choices, not the absence of stray instructions: the shared
# Halide runtime's object is checked for ymm registers instead.)
set -u
build=$1
source=$2
work=$3
gjp=$build/tools/gjp
qemu=(qemu-x86_64 -cpu Nehalem)
rm -rf "$work" && mkdir -p "$work" && cd "$work" || exit 1
failures=0
fail() { echo "FAIL: $*"; failures=$((failures + 1)); }

info=$("${qemu[@]}" "$gjp" info 2>&1) || fail "gjp info under qemu exited $?: $info"
grep -Eq "^ *gjp_lin_cone_cpu_sse41 .* yes " <<<"$info" || fail "gjp_lin_cone_cpu_sse41 does not run under Nehalem: $info"
grep -Eq "^ *gjp_lin_cone_cpu .* no \(CPU lacks avx2\)" <<<"$info" || fail "the AVX2 variant is not refused, naming avx2: $info"

# The forward tests of every variant that runs there (the registry's list:
# the SSE4.1 ones), against the double-precision Algorithm 1.
out=$("${qemu[@]}" "$build/tests/test_against_reference" 2>&1) || fail "test_against_reference under qemu: $(tail -20 <<<"$out")"
grep -q "_sse41" <<<"$out" || fail "test_against_reference ran no SSE4.1 variant: $(tail -5 <<<"$out")"
grep -Eq "gjp_lin_cone_cpu(_avx512)?( |$)" <<<"$out" && fail "test_against_reference ran an AVX variant under Nehalem"
out=$("${qemu[@]}" "$build/tests/test_registry" --gtest_filter='InstructionSets.*' 2>&1) ||
  fail "test_registry InstructionSets under qemu: $(tail -20 <<<"$out")"

# gjp project on S32 (a circular scan: the SSE4.1 column-shared gather), against the reference.
"$gjp" phantom --shape 32 --kind shepp-logan --out phantom.raw > /dev/null || fail "gjp phantom"
"$build/tests/gjp_reference_project" --scene S32 --volume phantom.raw --model gjp-lin --out ref.raw > /dev/null 2>&1 ||
  fail "reference"
out=$("${qemu[@]}" "$gjp" project --scene S32 --volume phantom.raw --backend cpu --out qemu.raw 2>&1) ||
  fail "gjp project under qemu exited $?: $out"
grep -q "gjp_lin_cone_cpu_columns_gather_sse41" <<<"$out" || fail "gjp project did not pick the SSE4.1 gather: $out"
"$gjp" compare --reference ref.raw --test qemu.raw --shape 360,32,32 --tolerance 1e-5 || fail "the SSE4.1 projection disagrees with the reference"

# A library for AVX2, compiled natively, is refused under Nehalem with a message naming avx2.
"$gjp" compile "$source/examples/scenes/tiny.json" -o libavx2 --targets avx2 > /dev/null 2>&1 || fail "gjp compile --targets avx2"
"$gjp" phantom --shape 16,14,12 --voxel-size 1,1.1,0.9 --out tiny.raw > /dev/null || fail "gjp phantom (tiny)"
err=$("${qemu[@]}" "$gjp" project --scene-file "$source/examples/scenes/tiny.json" --volume tiny.raw --library libavx2 \
      --out never.raw 2>&1)
[ $? -eq 1 ] && grep -q "avx2" <<<"$err" || fail "the AVX2 library under Nehalem: $err"
[ -e never.raw ] && fail "the refused library wrote an output file"

# The shared Halide runtime is built for what every target has in common
# (SSE4.1): no AVX register in its code.
runtime=$(ls "$build"/variants/*.runtime.o 2>/dev/null | head -1)
if [ -n "$runtime" ]; then
  ymm=$(objdump -d "$runtime" | grep -c "%ymm\|%zmm")
  [ "$ymm" -eq 0 ] || fail "the shared Halide runtime $runtime uses $ymm AVX instructions"
else
  fail "no shared Halide runtime object in $build/variants"
fi

if [ "$failures" -ne 0 ]; then echo "$failures failure(s)"; exit 1; fi
echo "a CPU without AVX2 (qemu Nehalem): the SSE4.1 variants run and agree; AVX2 code is refused, by name"
