#!/usr/bin/env python3
"""Writes examples/scenes/R256.json: the S256 volume and detector, 360 cone-beam
views with the source uniform on a sphere and a random detector orientation
(no column sharing; every axis drives). Fixed seed: the file is reproducible."""
import json, math, random, sys

random.seed(20261213)
n = 256
half = math.radians(5)
sod = 0.5 * n / math.sin(half)
sdd = 2 * sod
du = 2 * sdd * math.tan(half) / n


def unit(v):
    l = math.sqrt(sum(x * x for x in v))
    return [x / l for x in v]


def cross(a, b):
    return [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]]


rows = []
for k in range(360):
    d = unit([random.gauss(0, 1) for _ in range(3)])  # source direction
    h = unit([random.gauss(0, 1) for _ in range(3)])
    e1 = unit(cross(d, h))  # random in-plane orientation of the detector
    e2 = cross(d, e1)
    src = [sod * x for x in d]
    det = [-(sdd - sod) * x for x in d]
    rows.append([round(x, 9) for x in src + det + [du * x for x in e1] + [du * x for x in e2]])
scene = {"name": "R256", "geometry": {"type": "cone_vec", "rows": rows}, "volume": {"shape": [n, n, n]},
         "detector": {"rows": n, "cols": n}, "model": "gjp-lin"}
out = sys.argv[1] if len(sys.argv) > 1 else "examples/scenes/R256.json"
open(out, "w").write(json.dumps(scene))
