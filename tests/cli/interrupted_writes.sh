#!/usr/bin/env bash
# Outputs that cannot be finished leave nothing behind (runtime
# gjp/output_files.h):
# - a full disk, stood in for by a file-size limit (ulimit -f: the writes
#   fail with EFBIG as they would with ENOSPC): every writer (.raw by
#   fwrite, .raw through a memory map, .tif and .exr through OpenImageIO,
#   whose TIFF writer reports no error itself, the text reports) exits 1
#   with a message naming the file, and leaves neither it nor a temporary file;
# - a run ended by SIGTERM (what mpirun sends when another rank fails),
#   SIGINT (Ctrl-C) or SIGPIPE (its output piped into `head`, which has
#   exited) while it writes removes its temporary file and ends by that
#   signal.
#   tests/cli/interrupted_writes.sh path/to/gjp work-dir
set -u
gjp=$1
work=$2
source "$(dirname "$0")/checks.sh"
rm -rf "$work" && mkdir -p "$work" && cd "$work" || exit 1

scene=(--scene S32 --views 24 --backend cpu)
"$gjp" phantom --shape 32 --supersample 1 --out phantom.raw > /dev/null 2>&1 || fail "gjp phantom"
"$gjp" project "${scene[@]}" --volume phantom.raw --out p.raw 2> /dev/null || fail "gjp project"
left_over() { ls ./*.tmp-* ./*.tmp 2> /dev/null; }

# limited KIB OUT PATTERN ARGS...: gjp ARGS under a KIB KiB file-size limit
# exits 1, names OUT with PATTERN, and leaves neither OUT nor a temporary file.
limited() {
  local kib=$1 out=$2 pattern=$3; shift 3
  local err status
  err=$(ulimit -f "$kib"; "$gjp" "$@" 2>&1 > /dev/null); status=$?
  if [ "$status" -ne 1 ] || ! grep -Eq "cannot write $out: .*$pattern" <<<"$err" || [ -e "$out" ] || [ -n "$(left_over)" ]
  then
    fail "gjp $* under ulimit -f $kib -> status $status, message: $err, left: $(ls)"
  else
    echo "ok:   $(grep -E "$pattern" <<<"$err" | head -1)"
  fi
}
# 24 projections of 32x32 floats: 96 KiB; the phantom 128 KiB.
limited 40 q.raw 'File too large' project "${scene[@]}" --volume phantom.raw --out q.raw
limited 8 q.tif 'did not read back as written' project "${scene[@]}" --volume phantom.raw --out q.tif
limited 8 q.exr 'File too large' project "${scene[@]}" --volume phantom.raw --out q.exr
limited 40 b.raw 'File too large' backproject "${scene[@]}" --projections p.raw --out b.raw
# Through a memory map (slab by slab): the blocks are reserved first.
limited 40 b.raw 'reserving 131072 bytes failed \(File too large\)' \
  backproject "${scene[@]}" --projections p.raw --out b.raw --memory-limit 440K
# A .tif slab by slab: its scratch .raw beside it, reserved first.
limited 40 b.tif 'its scratch file .*reserving 131072 bytes failed \(File too large\)' \
  backproject "${scene[@]}" --projections p.raw --out b.tif --memory-limit 440K
limited 40 big.raw 'reserving 1048576 bytes failed \(File too large\)' \
  phantom --shape 64 --supersample 1 --out big.raw --memory-limit 100K
limited 0 a.csv 'File too large' error --reference p.raw --test p.raw --shape 24,32,32 --csv a.csv
# Under the limit the same runs write their files.
(ulimit -f 400; "$gjp" project "${scene[@]}" --volume phantom.raw --out q.tif > /dev/null 2>&1) ||
  fail "project to .tif under a 400 KiB limit"
[ -s q.tif ] || fail "no q.tif under a 400 KiB limit"

# interrupted SIGNAL STATUS: gjp phantom writing a .raw slab by slab (through
# a memory-mapped temporary file) gets SIGNAL once that file exists.
interrupted() {
  local signal=$1 status_wanted=$2
  rm -f big.raw
  "$gjp" phantom --shape 192 --supersample 3 --memory-limit 8M --out big.raw > /dev/null 2>&1 &
  local pid=$! seen=0
  for _ in $(seq 400); do
    if [ -n "$(left_over)" ]; then seen=1; break; fi
    sleep 0.02
  done
  kill "-$signal" "$pid"
  wait "$pid"
  local status=$?
  local before=$failures
  [ "$seen" -eq 1 ] || fail "SIG$signal: the temporary file of big.raw never appeared"
  [ "$status" -eq "$status_wanted" ] || fail "SIG$signal: exit status $status, wanted $status_wanted"
  [ -e big.raw ] && fail "SIG$signal: big.raw was left behind"
  [ -n "$(left_over)" ] && fail "SIG$signal: a temporary file was left behind: $(left_over)"
  [ "$failures" -eq "$before" ] && echo "ok:   SIG$signal while writing: status $status, nothing left"
}
interrupted TERM 143
interrupted INT 130
interrupted PIPE 141

[ "$failures" -eq 0 ] && echo "interrupted_writes: all checks passed"
exit "$failures"
