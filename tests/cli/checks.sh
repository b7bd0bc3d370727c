# What the CLI test scripts share (sourced): a failure count, and numbers
# compared on float32 .raw files.
failures=0
fail() { echo "FAIL: $*"; failures=$((failures + 1)); }
checks_dir=$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)
# rel_l2 A B: the relative l2 difference of two float32 files (B against A).
rel_l2() { python3 "$checks_dir/rel_l2.py" "$1" "$2"; }
# below VALUE LIMIT: exit 0 when VALUE <= LIMIT.
below() { python3 -c 'import sys; sys.exit(0 if float(sys.argv[1]) <= float(sys.argv[2]) else 1)' "$1" "$2"; }
