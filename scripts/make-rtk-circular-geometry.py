#!/usr/bin/env python3
"""A circular scan in RTK's own convention, as gjp cone_vec rows.

RTK's ThreeDCircularProjectionGeometry rotates the gantry about the world y
axis and places each projection with a source-to-isocentre distance, a
source-to-detector distance, detector offsets and out-of-plane and in-plane
tilts. This script asks RTK itself (through its matrices, not a formula
copied here) where each view's source and detector pixels lie, and writes one
cone_vec row per view (source, detector centre, u = the step to the next
column, v = the step to the next row; mm), for `gjp bench --geometry`,
`gjp project --geometry` and the scene file's "file" key.

The detector image is centred on the detector's origin (the RTK stack of
tools/rtk_joseph.py: origin -(n-1)/2 pixels), so pixel (row, col) of gjp and
of RTK are the same point.

Needs itk-rtk (scripts/install-rtk.sh); run with that environment's python:
  .venv-rtk/bin/python scripts/make-rtk-circular-geometry.py --out rtk_y.txt
The defaults are a tilted scan: N = 256 voxels of 1 mm at a 10 degree full
cone (S256's distances), 262 rows x 266 columns, detector offsets (3, -2) mm,
3 degrees out of plane, 5 degrees in plane, 360 views; --cone 30 gives a
C-arm's or dental CBCT's cone.
"""
import argparse
import importlib.util
import math
import os
import sys


def rtk_rows():
    """python/gjp/rtk.py, the package's RTK mapping (gjp.from_rtk), loaded by
    path: this script runs in RTK's environment, where gjp is not installed."""
    path = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "python", "gjp", "rtk.py")
    spec = importlib.util.spec_from_file_location("gjp_rtk", path)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--n", type=int, default=256, help="volume of N^3 voxels of 1 mm: sets the distances (S<N>)")
    ap.add_argument("--cone", type=float, default=10.0,
                    help="full cone angle, degrees: the volume's half width seen at half of it (S<N>: 10)")
    ap.add_argument("--views", type=int, default=360)
    ap.add_argument("--arc", type=float, default=360.0, help="degrees")
    ap.add_argument("--rows", type=int, default=262)
    ap.add_argument("--cols", type=int, default=266)
    ap.add_argument("--offset-x", type=float, default=3.0, help="detector offset along its columns, mm")
    ap.add_argument("--offset-y", type=float, default=-2.0, help="detector offset along its rows, mm")
    ap.add_argument("--out-of-plane", type=float, default=3.0, help="degrees")
    ap.add_argument("--in-plane", type=float, default=5.0, help="degrees")
    ap.add_argument("--out", required=True, help="geometry file: one cone_vec row per line")
    a = ap.parse_args()

    import itk
    from itk import RTK as rtk

    # S<N>'s distances and pixel (docs/conventions.md) for a full cone of 2 t:
    # SOD = (N/2) / sin(t), SDD = 2 SOD, pixel 2 SDD tan(t) / N (t = 5 deg for S<N>).
    half = math.radians(0.5 * a.cone)
    sod = 0.5 * a.n / math.sin(half)
    sdd = 2.0 * sod
    pixel = 2.0 * sdd * math.tan(half) / a.n
    geometry = rtk.ThreeDCircularProjectionGeometry.New()
    for k in range(a.views):
        geometry.AddProjection(sod, sdd, k * a.arc / a.views, a.offset_x, a.offset_y, a.out_of_plane, a.in_plane)

    with open(a.out, "w") as f:
        f.write(f"# RTK ThreeDCircularProjectionGeometry (RTK {itk.Version.GetITKVersion()}): rotation about y, "
                f"SID {sod:.6f} mm, SDD {sdd:.6f} mm, detector offsets ({a.offset_x}, {a.offset_y}) mm, "
                f"out of plane {a.out_of_plane} deg, in plane {a.in_plane} deg, {a.views} views over {a.arc} deg; "
                f"detector {a.rows} rows x {a.cols} cols of {pixel:.6f} mm; volume {a.n}^3 of 1 mm\n")
        # The detector image centred on the detector's origin: pixel (0, 0) at -(n - 1) / 2 pixels.
        origin = (-0.5 * (a.cols - 1) * pixel, -0.5 * (a.rows - 1) * pixel)
        for row in rtk_rows().cone_vec_rows(geometry, (a.rows, a.cols), (pixel, pixel), origin):
            f.write(" ".join(f"{x:.9f}" for x in row) + "\n")
    print(f"wrote {a.views} views to {a.out}: detector {a.rows},{a.cols} (rows,cols), volume {a.n},{a.n},{a.n}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
