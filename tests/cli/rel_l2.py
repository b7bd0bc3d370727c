"""The relative l2 difference of two float32 .raw files, B against A:
    python3 rel_l2.py A B   (prints it; inf where A is all zeros)
For the CLI tests (large_volume.sh, mpi.sh): plain Python, no numpy."""
import math
import struct
import sys

a = open(sys.argv[1], "rb").read()
b = open(sys.argv[2], "rb").read()
if len(a) != len(b):
    sys.exit(f"{sys.argv[1]} and {sys.argv[2]} differ in size ({len(a)} and {len(b)} bytes)")
n = len(a) // 4
x = struct.unpack("<%df" % n, a)
y = struct.unpack("<%df" % n, b)
num = sum((p - q) ** 2 for p, q in zip(x, y))
den = sum(p * p for p in x)
print(math.sqrt(num / den) if den > 0 else float("inf"))
