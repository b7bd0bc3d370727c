#!/usr/bin/env python3
"""RTK's JosephForwardProjectionImageFilter on a gjp scene: the benchmark's
external reference point (gjp bench runs it when RTK is installed:
scripts/install-rtk.sh).

The scene in gjp's conventions (docs/conventions.md): a volume file (raw float32, x
fastest), its grid (shape, spacing, offset of the centre, mm), cone_vec rows
(source, detector centre, u, v in mm) and the detector shape. Mapped onto
RTK's ThreeDCircularProjectionGeometry with its vector form
AddProjection(source, detector position, row vector, column vector): the
projection image's x axis runs along u (columns), its y axis along v (rows),
with spacing |u|, |v| and origin -(n-1)/2 pixels, so that pixel (row, col) of
the RTK stack lies where gjp puts it; the volume's ITK origin is the centre
of voxel (0, 0, 0). Prints the time per projection (median and min of the
timed runs after one warm-up) and writes the projections (raw float32,
column fastest, then row, then projection).
"""
import argparse
import statistics
import sys
import time

import numpy as np


def triple(text, kind=float):
    v = [kind(x) for x in text.split(",")]
    if len(v) == 1:
        v = v * 3
    if len(v) != 3:
        raise SystemExit(f"expected 3 comma-separated values, got '{text}'")
    return v


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--volume", required=True, help="raw float32, x fastest")
    ap.add_argument("--shape", required=True, help="Nx,Ny,Nz")
    ap.add_argument("--spacing", default="1", help="sx,sy,sz mm")
    ap.add_argument("--offset", default="0", help="centre of the grid, mm")
    ap.add_argument("--geometry", required=True, help="cone_vec rows, 12 numbers per line")
    ap.add_argument("--detector", required=True, help="rows,cols")
    ap.add_argument("--out", required=True, help="projections, raw float32")
    ap.add_argument("--threads", type=int, default=2)
    ap.add_argument("--runs", type=int, default=3, help="timed runs after one warm-up")
    a = ap.parse_args()

    import itk
    from itk import RTK as rtk

    itk.MultiThreaderBase.SetGlobalMaximumNumberOfThreads(a.threads)
    itk.MultiThreaderBase.SetGlobalDefaultNumberOfThreads(a.threads)

    shape = triple(a.shape, int)
    spacing = triple(a.spacing)
    offset = triple(a.offset)
    rows, cols = [int(x) for x in a.detector.split(",")]
    views = np.loadtxt(a.geometry, comments="#", ndmin=2)
    if views.shape[1] != 12:
        raise SystemExit(f"{a.geometry}: expected 12 numbers per line")

    data = np.fromfile(a.volume, dtype=np.float32)
    if data.size != shape[0] * shape[1] * shape[2]:
        raise SystemExit(f"{a.volume}: {data.size} floats, expected {shape}")
    volume = itk.image_from_array(data.reshape(shape[2], shape[1], shape[0]))  # [z][y][x]
    volume.SetSpacing(spacing)
    volume.SetOrigin([offset[k] - 0.5 * (shape[k] - 1) * spacing[k] for k in range(3)])

    geometry = rtk.ThreeDCircularProjectionGeometry.New()
    du = np.linalg.norm(views[0, 6:9])
    dv = np.linalg.norm(views[0, 9:12])
    for g in views:
        if abs(np.linalg.norm(g[6:9]) - du) > 1e-9 * du or abs(np.linalg.norm(g[9:12]) - dv) > 1e-9 * dv:
            raise SystemExit("RTK's projection stack has one pixel size: all views need the same |u|, |v|")
        ok = geometry.AddProjection(itk.Point[itk.D, 3](list(g[0:3])), itk.Point[itk.D, 3](list(g[3:6])),
                                    itk.Vector[itk.D, 3](list(g[6:9] / du)),
                                    itk.Vector[itk.D, 3](list(g[9:12] / dv)))
        if not ok:
            raise SystemExit("RTK refused a view of the geometry")

    image_type = itk.Image[itk.F, 3]
    source = rtk.ConstantImageSource[image_type].New()
    source.SetOrigin([-0.5 * (cols - 1) * du, -0.5 * (rows - 1) * dv, 0.0])
    source.SetSpacing([du, dv, 1.0])
    source.SetSize([cols, rows, len(views)])
    source.SetConstant(0.0)

    projector = rtk.JosephForwardProjectionImageFilter[image_type, image_type].New()
    projector.SetInput(0, source.GetOutput())
    projector.SetInput(1, volume)
    projector.SetGeometry(geometry)
    projector.SetNumberOfWorkUnits(a.threads)

    times = []
    for k in range(1 + max(a.runs, 1)):
        projector.Modified()
        t0 = time.perf_counter()
        projector.Update()
        if k > 0:
            times.append(time.perf_counter() - t0)
    out = itk.array_from_image(projector.GetOutput()).astype(np.float32)  # [view][row][col]
    out.tofile(a.out)
    n = len(views)
    print(f"rtk {itk.Version.GetITKVersion()} threads {a.threads} views {n}")
    print(f"ms_per_projection_median {1e3 * statistics.median(times) / n:.4f}")
    print(f"ms_per_projection_min {1e3 * min(times) / n:.4f}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
