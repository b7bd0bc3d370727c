#!/usr/bin/env bash
# Start-up: a gjp call on raw files loads no image library (OpenImageIO and
# the ~250 libraries behind it come with the codec module, opened for image
# files only), and an image file still round-trips through the module.
#   tests/cli/startup.sh path/to/gjp source-dir work-dir
set -u
gjp=$1 source=$2 work=$3
rm -rf "$work" && mkdir -p "$work" && cd "$work" || exit 1
failures=0
fail() { echo "FAIL: $*"; failures=$((failures + 1)); }

if ldd "$gjp" | grep -qi openimageio; then fail "gjp links OpenImageIO: $(ldd "$gjp" | grep -i openimageio)"; fi

"$gjp" phantom --shape 16,14,12 --out phantom.raw > /dev/null 2>&1 || fail "phantom.raw not written"
LD_DEBUG=files "$gjp" project --scene-file "$source/examples/scenes/tiny.json" --volume phantom.raw \
  --backend cpu --out proj.raw > /dev/null 2> raw.log || fail "gjp project on raw files failed: $(tail -3 raw.log)"
if grep -q "libOpenImageIO" raw.log; then fail "a call on raw files loaded OpenImageIO"; fi

LD_DEBUG=files "$gjp" project --scene-file "$source/examples/scenes/tiny.json" --volume phantom.raw \
  --backend cpu --out proj.tif > /dev/null 2> tif.log || fail "gjp project to a TIFF failed: $(tail -3 tif.log)"
grep -q "libgjp_image_codec" tif.log || fail "writing a TIFF did not open the codec module"
out=$("$gjp" compare --reference proj.raw --test proj.tif --shape 8,12,18 --tolerance 0 2>&1) ||
  fail "the TIFF differs from the raw projections: $out"

[ "$failures" -eq 0 ] && echo "startup: all checks passed"
exit "$failures"
