#!/usr/bin/env bash
# The gjp command line on bad input: each case must exit 1 with a message
# naming the problem, and leave no output file behind.
#   tests/cli/bad_input.sh path/to/gjp work-dir
set -u
gjp=$1
work=$2
rm -rf "$work" && mkdir -p "$work" && cd "$work" || exit 1
failures=0

printf "1000 0 0 -500 0 0 0 1 0 0 0 1\n" > ok.txt
printf "1000 0 0 -500 0 0 0 1 0 0 0 1\n1000 0 nan -500 0 0 0 1 0 0 0 1\n" > nan.txt
printf "1000 0 0 -500 0 0 0 0 0 0 0 1\n" > zero_u.txt
printf "1000 0 0 -500 0 0 0 1 0 0 0 0\n" > zero_v.txt
printf "0 0 0 0 0 0 0 1 0 0 0 1\n" > source_on_detector.txt
printf "1000 0 0 -500 0 0 0 1 0 0 0\n" > eleven.txt
head -c 4000 /dev/zero > vol10.raw
head -c 1000 /dev/zero > truncated.raw
echo "not an image" > not_an_image.tif

# expect MESSAGE-REGEX ARGS...: exit status 1, the message on stderr, no out.raw.
expect() {
  local pattern=$1; shift
  rm -f out.raw
  local err status
  err=$("$gjp" "$@" 2>&1 >/dev/null); status=$?
  if [ "$status" -ne 1 ] || ! grep -Eq "$pattern" <<<"$err" || [ -e out.raw ] || ls out.tmp-* >/dev/null 2>&1; then
    echo "FAIL: gjp $* -> status $status, message: $err (wanted /$pattern/)"
    failures=$((failures + 1))
  else
    echo "ok:   $(grep -E "$pattern" <<<"$err" | head -1)"
  fi
}
geometry() { echo --geometry "$1" --geometry-type cone_vec --detector-shape 4,4 --volume-shape "${2:-10,10,10}"; }

expect 'line 2: nan is not finite' project $(geometry nan.txt) --volume vol10.raw --out out.raw
expect 'zero-length u' project $(geometry zero_u.txt) --volume vol10.raw --out out.raw
expect 'zero-length v' project $(geometry zero_v.txt) --volume vol10.raw --out out.raw
expect 'source lies on the detector plane' project $(geometry source_on_detector.txt) --volume vol10.raw --out out.raw
expect 'line 1 has 11 numbers, expected 12' project $(geometry eleven.txt) --volume vol10.raw --out out.raw
expect 'truncated.raw: size 1000 bytes does not match shape 10x10x10' project $(geometry ok.txt) --volume truncated.raw --out out.raw
expect 'vol10.raw: size 4000 bytes does not match shape 10x10x11' project $(geometry ok.txt 10,10,11) --volume vol10.raw --out out.raw
expect 'cannot read not_an_image.tif' project $(geometry ok.txt) --volume not_an_image.tif --out out.raw
expect 'cannot read missing.raw: No such file' project $(geometry ok.txt) --volume missing.raw --out out.raw
expect "directory '.*/nonexistent' does not exist" project $(geometry ok.txt) --volume vol10.raw --out "$work/nonexistent/out.raw"
expect "unknown projector model 'gjp-cubic' \\(known: gjp-lin, gjp-spl" project $(geometry ok.txt) --volume vol10.raw --out out.raw --projector gjp-cubic
expect "unknown geometry type 'fan'" project --geometry ok.txt --geometry-type fan --detector-shape 4,4 --volume-shape 10,10,10 --volume vol10.raw --out out.raw
# A volume past 2 GiB runs in z-slabs (tests/cli/large_volume.sh): its file is still checked first.
expect 'vol10.raw: size 4000 bytes does not match shape 1024x1024x600' project $(geometry ok.txt 1024,1024,600) --volume vol10.raw --out out.raw
expect 'too small for one slab of the 10x10x10 volume' project $(geometry ok.txt) --volume vol10.raw --out out.raw --memory-limit 1K
expect "memory-limit: 'x' is not a positive byte count" project $(geometry ok.txt) --volume vol10.raw --out out.raw --memory-limit x
expect "unknown scene 'S12x'" project --scene S12x --volume vol10.raw --out out.raw
# gjp backproject: the same scene checks, then its own (4x4 detector, one view: 64 bytes).
head -c 64 /dev/zero > proj1.raw
expect 'line 2: nan is not finite' backproject $(geometry nan.txt) --projections proj1.raw --out out.raw
expect 'truncated.raw: size 1000 bytes does not match shape' backproject $(geometry ok.txt) --projections truncated.raw --out out.raw
expect "unknown projector model 'gjp-cubic' \\(known: gjp-lin, gjp-spl" backproject $(geometry ok.txt) --projections proj1.raw --out out.raw --projector gjp-cubic
expect 'too small for one slab of the 1024x1024x600 volume' backproject $(geometry ok.txt 1024,1024,600) --projections proj1.raw --out out.raw --memory-limit 1M
expect 'runs must be at least 1' backproject $(geometry ok.txt) --projections proj1.raw --out out.raw --runs 0
# gjp reconstruct: what it cannot hold is refused before the projections are read (missing.raw).
expect 'holds its volumes and projections whole: about .* more than the memory limit of 1.00 KiB .*past memory only --algorithm sirt and cgls run' reconstruct $(geometry ok.txt) --projections missing.raw --algorithm sart --out out.raw --memory-limit 1K
expect 'too small for one slab of the 10x10x10 volume' reconstruct $(geometry ok.txt) --projections missing.raw --algorithm cgls --out out.raw --memory-limit 1K
expect 'CGLS past memory holds three projection stacks \(192 bytes\), more than the memory limit of 100 bytes' reconstruct $(geometry ok.txt) --projections missing.raw --algorithm cgls --out out.raw --memory-limit 100
expect 'too small for one slab of the 10x10x10 volume' reconstruct $(geometry ok.txt) --projections missing.raw --algorithm sirt --out out.raw --memory-limit 1K
expect 'SIRT past memory holds four projection stacks \(256 bytes\), more than the memory limit of 100 bytes' reconstruct $(geometry ok.txt) --projections missing.raw --algorithm sirt --out out.raw --memory-limit 100
# (A .tif goes slab by slab through a scratch .raw beside it, with the same limits.)
expect 'too small for one slab of the 10x10x10 volume' reconstruct $(geometry ok.txt) --projections missing.raw --algorithm sirt --out out.tif --memory-limit 1K
expect "FDK's projections .* do not fit in the memory limit" reconstruct $(geometry ok.txt) --projections missing.raw --algorithm fdk --out out.raw --memory-limit 100
expect 'slab-planes must be >= 1' reconstruct $(geometry ok.txt) --projections proj1.raw --algorithm sirt --out out.raw --slab-planes -2
# No OpenCL platform at all (the ICD loader pointed at an empty vendor directory):
# asked for explicitly, an error; not asked for, the CPU with a note.
mkdir -p no-vendors
OCL_ICD_VENDORS="$work/no-vendors" expect 'OpenCL backend requested but no OpenCL device' \
  project $(geometry ok.txt) --volume vol10.raw --out out.raw --backend opencl
# A platform name or device type that Halide's OpenCL runtime would find no
# device for: the error names the setting (and the platforms), before any call.
HL_OCL_PLATFORM_NAME='No Such Platform' expect "HL_OCL_PLATFORM_NAME='No Such Platform' matches none of the platforms" \
  project $(geometry ok.txt) --volume vol10.raw --out out.raw --backend opencl
rm -f out.raw
err=$(OCL_ICD_VENDORS="$work/no-vendors" "$gjp" project $(geometry ok.txt) --volume vol10.raw --out out.raw 2>&1)
if [ $? -eq 0 ] && [ -s out.raw ] && grep -q 'using the CPU' <<<"$err"; then
  echo "ok:   $(grep 'using the CPU' <<<"$err")"
else
  echo "FAIL: the default backend without OpenCL did not fall back to the CPU: $err"
  failures=$((failures + 1))
fi


[ "$failures" -eq 0 ]
