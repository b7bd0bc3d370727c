#!/usr/bin/env python3
"""RTK's JosephForwardProjectionImageFilter on a gjp scene: the benchmark's
external reference point (gjp bench runs it when RTK is installed:
scripts/install-rtk.sh).

The scene in gjp's conventions, mapped onto RTK's types by tools/rtk_scene.py.
Prints the time per projection (median and min of the
timed runs after one warm-up) and writes the projections (raw float32,
column fastest, then row, then projection).
"""
import argparse
import statistics
import sys
import time

import numpy as np

from rtk_scene import RtkScene, add_scene_arguments, set_threads


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--volume", required=True, help="raw float32, x fastest")
    add_scene_arguments(ap)
    ap.add_argument("--out", required=True, help="projections, raw float32")
    ap.add_argument("--runs", type=int, default=3, help="timed runs after one warm-up")
    a = ap.parse_args()

    import itk
    from itk import RTK as rtk

    set_threads(itk, a.threads)
    scene = RtkScene(itk, rtk, a)
    projector = rtk.JosephForwardProjectionImageFilter[scene.image_type, scene.image_type].New()
    projector.SetInput(0, scene.empty_projections())
    projector.SetInput(1, scene.volume(a.volume))
    projector.SetGeometry(scene.geometry)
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
    n = scene.n_views
    print(f"rtk {itk.Version.GetITKVersion()} threads {a.threads} views {n}")
    print(f"ms_per_projection_median {1e3 * statistics.median(times) / n:.4f}")
    print(f"ms_per_projection_min {1e3 * min(times) / n:.4f}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
