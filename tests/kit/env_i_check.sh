#!/usr/bin/env bash
# Checks, on a machine without a GPU, that the GPU kit (scripts/gpu-kit.sh)
# will run where it is taken: an empty environment (env -i) and only the
# kit's own libraries (glibc's aside).
#   tests/kit/env_i_check.sh KIT_DIR [MAIN_GJP]
# MAIN_GJP (default build/tools/gjp, where built): the main build's gjp, whose
# projection of the same volume the kit's must match.
# Exit status 0 when every check passes; each failure is named.
set -uo pipefail
kit=$(cd "${1:?usage: env_i_check.sh KIT_DIR [MAIN_GJP]}" && pwd)
here=$(cd "$(dirname "$0")/../.." && pwd)
main_gjp=${2:-$here/build/tools/gjp}
limit_mib=60
failures=0
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
pass() { echo "PASS: $*"; }
fail() { echo "FAIL: $*"; failures=$((failures + 1)); }
# The kit's gjp with nothing from this machine's environment.
kgjp() { env -i LD_LIBRARY_PATH="$kit/lib" "$kit/bin/gjp" "$@"; }

# 1. Size: what the device tool takes is 64 MiB in all.
size_kib=$(du -sk "$kit" | cut -f1)
if [ "$size_kib" -le $(( limit_mib * 1024 )) ]; then pass "kit size $(( size_kib / 1024 )) MiB ($size_kib KiB) <= $limit_mib MiB"
else fail "kit size $(( size_kib / 1024 )) MiB > $limit_mib MiB"; fi

# 2. Libraries: each resolves inside the kit, or is glibc's own; nothing of
# Halide's compiler, LLVM or OpenImageIO.
[ -x "$kit/bin/gjp" ] || { fail "$kit/bin/gjp missing"; echo "$failures failure(s)"; exit 1; }
libs=$(env -i LD_LIBRARY_PATH="$kit/lib" ldd "$kit/bin/gjp" 2>&1)
outside=$(echo "$libs" | awk '/=>/ {print $1, $3}' |
          grep -v -E "^(libc|libm|libdl|libpthread|librt|libresolv)\.so\.[0-9]+ " | grep -v " $kit/lib/" || true)
if echo "$libs" | grep -q "not found"; then fail "unresolved libraries: $(echo "$libs" | grep 'not found' | tr '\n' ' ')"
elif [ -n "$outside" ]; then fail "libraries from outside the kit: $(echo "$outside" | tr '\n' ' ')"
else pass "every library resolves inside the kit or is glibc's ($(echo "$libs" | grep -c '=>') libraries)"; fi
if echo "$libs" | grep -q -i -E "libHalide|libLLVM|OpenImageIO"; then
  fail "gjp links Halide's compiler, LLVM or OpenImageIO: $(echo "$libs" | grep -i -E 'libHalide|libLLVM|OpenImageIO' | tr '\n' ' ')"
else pass "no libHalide, libLLVM or OpenImageIO"; fi

# 3. gjp info runs and lists CUDA and OpenCL variants.
if kgjp info > "$work/info.txt" 2>&1; then
  n_cuda=$(awk '$4 == "cuda"' "$work/info.txt" | wc -l)
  n_opencl=$(awk '$4 == "opencl"' "$work/info.txt" | wc -l)
  if [ "$n_cuda" -gt 0 ] && [ "$n_opencl" -gt 0 ]; then pass "gjp info: $n_cuda CUDA and $n_opencl OpenCL variants"
  else fail "gjp info lists $n_cuda CUDA and $n_opencl OpenCL variants (expected both)"; fi
else fail "gjp info exited $?: $(tail -3 "$work/info.txt")"; fi

# 3b. The fallback for a GPU machine with an older glibc (run.sh): the kit's
# own loader and glibc, nothing of this machine's libraries.
if [ -x "$kit/glibc/ld-linux-x86-64.so.2" ]; then
  if env -i "$kit/glibc/ld-linux-x86-64.so.2" --library-path "$kit/glibc:$kit/lib" "$kit/bin/gjp" info \
       > "$work/info_loader.txt" 2>&1 && cmp -s "$work/info.txt" "$work/info_loader.txt"; then
    pass "gjp info through the kit's own glibc ($(cat "$kit/GLIBC_NEEDED") needed otherwise)"
  else fail "gjp info through the kit's own glibc: $(tail -2 "$work/info_loader.txt")"; fi
else fail "no glibc/ld-linux-x86-64.so.2 in the kit"; fi

# 4. A CPU forward projection of a tiny scene to a raw file, against the main
# build's projection of the same volume (where there is one) and not zero.
if kgjp phantom --shape 32 --kind shepp-logan --supersample 2 --out "$work/vol.raw" > "$work/phantom.log" 2>&1 &&
   kgjp project --scene S32 --volume "$work/vol.raw" --projector gjp-lin --backend cpu --out "$work/kit.raw" \
        > "$work/project.log" 2>&1; then
  expected=$(( 360 * 32 * 32 * 4 ))
  got=$(stat -c %s "$work/kit.raw")
  [ "$got" -eq "$expected" ] && pass "kit projection S32: $got bytes" || fail "kit projection S32: $got bytes, expected $expected"
  head -c "$expected" /dev/zero > "$work/zero.raw"
  # Against zeros: max abs is the projection's largest value, which a
  # phantom seen through must exceed (and be finite).
  kgjp compare --reference "$work/zero.raw" --test "$work/kit.raw" --shape 360,32,32 --tolerance 1e30 \
       > "$work/nonzero.txt" 2>&1
  max=$(sed -n 's/.*max abs \([^ ]*\) at.*/\1/p' "$work/nonzero.txt")
  if [ -n "$max" ] && awk -v m="$max" 'BEGIN { exit !(m > 1 && m < 1e6) }'; then pass "kit projection finite, max $max mm"
  else fail "kit projection max '$max' (expected finite and > 1): $(cat "$work/nonzero.txt")"; fi
  if [ -x "$main_gjp" ]; then
    if "$main_gjp" project --scene S32 --volume "$work/vol.raw" --projector gjp-lin --backend cpu \
         --out "$work/main.raw" > "$work/main.log" 2>&1 &&
       kgjp compare --reference "$work/main.raw" --test "$work/kit.raw" --shape 360,32,32 --tolerance 1e-5 \
         > "$work/compare.txt" 2>&1; then pass "kit against the main build: $(cat "$work/compare.txt")"
    else fail "kit against the main build: $(cat "$work/main.log" "$work/compare.txt" 2>/dev/null | tail -3)"; fi
  else echo "SKIP: no main build at $main_gjp to compare with"; fi
else fail "CPU projection: $(cat "$work/phantom.log" "$work/project.log" | tail -3)"; fi

# 5. The kit's own cross-check of every CPU variant against its generic twin.
if kgjp check --scene S32 --views 4 --runs 1 --backend cpu > "$work/check_cpu.txt" 2>&1; then
  pass "gjp check --backend cpu: $(grep -c '| PASS |' "$work/check_cpu.txt") variants PASS on S32"
else fail "gjp check --backend cpu exited $?: $(tail -5 "$work/check_cpu.txt")"; fi

# 6. Image formats: a clear error naming the file, not a crash.
kgjp phantom --shape 8 --out "$work/vol.tif" > "$work/tif.txt" 2>&1
rc=$?
if [ "$rc" -eq 1 ] && grep -q "vol.tif" "$work/tif.txt" && grep -q "without OpenImageIO" "$work/tif.txt"; then
  pass "TIFF refused: $(head -1 "$work/tif.txt")"
else fail "TIFF in a build without OpenImageIO: exit $rc, $(head -2 "$work/tif.txt")"; fi

# 7. Every CUDA variant, asked to run here (no GPU, no driver): an error
# naming the missing device and exit status 2, never a signal.
cuda_variants=$(awk '$4 == "cuda" {print $1 ":" $3}' "$work/info.txt")
n=0
before=$failures
for entry in $cuda_variants; do
  v=${entry%%:*}
  scene=S16
  [ "${entry#*:}" = parallel3d_vec ] && scene=P16
  kgjp check --scene $scene --views 2 --runs 1 --variant "$v" > "$work/cuda_$v.txt" 2>&1
  rc=$?
  n=$((n + 1))
  if [ "$rc" -ge 128 ]; then fail "$v: killed by signal $((rc - 128))"
  elif [ "$rc" -ne 2 ]; then fail "$v: exit $rc, expected 2: $(tail -2 "$work/cuda_$v.txt")"
  elif ! grep -q "no CUDA device" "$work/cuda_$v.txt"; then fail "$v: no 'no CUDA device' message: $(tail -2 "$work/cuda_$v.txt")"
  fi
done
example=$(grep -h -m1 -o "no CUDA device[^|]*" "$work"/cuda_*.txt 2>/dev/null | head -1)
[ "$n" -gt 0 ] && [ "$failures" -eq "$before" ] && pass "$n CUDA variants refuse to run with exit 2: $example"
[ "$n" -gt 0 ] || fail "no CUDA variants to try"

# 8. Where a ptxas is at hand ($GJP_PTXAS, PATH or /usr/local/cuda; e.g. from
# the nvidia-cuda-nvcc-cu12 wheel), every PTX module in gjp assembles for the
# lent GPUs (sm_90: H100, H200), as the driver's JIT will have to.
ptxas=${GJP_PTXAS:-$(command -v ptxas || ls /usr/local/cuda/bin/ptxas 2>/dev/null || true)}
if [ -n "$ptxas" ] && [ -x "$ptxas" ]; then
  python3 - "$kit/bin/gjp" "$work/ptx" <<'PY' || fail "cannot extract the PTX modules from gjp"
import os, sys
data, out = open(sys.argv[1], "rb").read(), sys.argv[2]
os.makedirs(out, exist_ok=True)
k, i = 0, 0
while True:
    i = data.find(b"\n.target sm_", i + 1)
    if i < 0:
        break
    # From its .version line (what precedes it in the binary need not end in a NUL) to its NUL.
    start, end = data.rfind(b".version ", 0, i), data.find(b"\0", i)
    open(os.path.join(out, f"module{k}.ptx"), "wb").write(data[start:end])
    k += 1
PY
  n_ptx=0; bad_ptx=0
  for f in "$work"/ptx/*.ptx; do
    [ -f "$f" ] || continue
    n_ptx=$((n_ptx + 1))
    "$ptxas" --gpu-name sm_90 "$f" -o "$work/ptx/out.cubin" > "$work/ptx/log" 2>&1 ||
      { bad_ptx=$((bad_ptx + 1)); echo "  $(basename "$f"): $(head -2 "$work/ptx/log")"; }
  done
  if [ "$n_ptx" -gt 0 ] && [ "$bad_ptx" -eq 0 ]; then
    pass "$n_ptx PTX modules assemble for sm_90 ($("$ptxas" --version | tail -1))"
  else fail "PTX for sm_90: $bad_ptx of $n_ptx modules do not assemble"; fi
else echo "SKIP: no ptxas (PATH or GJP_PTXAS) to assemble the PTX for sm_90"; fi

if [ "$failures" -eq 0 ]; then echo "env -i check of $kit: every check passed"; exit 0; fi
echo "env -i check of $kit: $failures failure(s)"
exit 1
