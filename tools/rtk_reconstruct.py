#!/usr/bin/env python3
"""RTK's own FDK and SART (Joseph forward and back projection) on a gjp scene:
the reconstruction benchmark's external reference (scripts/reconstruction-vs-rtk.sh;
itk-rtk from scripts/install-rtk.sh).

The scene in gjp's conventions, mapped onto RTK's types by tools/rtk_scene.py;
the projections are a gjp projection file (raw float32: column fastest, then
row, then view). Prints the reconstruction's wall time (after reading, before
writing) and writes the volume (raw float32, x fastest).
"""
import argparse
import sys
import time

import numpy as np

from rtk_scene import RtkScene, add_scene_arguments, set_threads


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--projections", required=True, help="raw float32 (views, rows, cols)")
    add_scene_arguments(ap)
    ap.add_argument("--algorithm", choices=["fdk", "sart"], required=True)
    ap.add_argument("--iterations", type=int, default=1, help="sart: sweeps over all views")
    ap.add_argument("--relaxation", type=float, default=1.0, help="sart: lambda")
    ap.add_argument("--out", required=True, help="volume, raw float32")
    a = ap.parse_args()

    import itk
    from itk import RTK as rtk

    set_threads(itk, a.threads)
    scene = RtkScene(itk, rtk, a)
    projections = scene.projections(a.projections)
    T = scene.image_type
    if a.algorithm == "fdk":
        f = rtk.FDKConeBeamReconstructionFilter[T].New()
        f.GetRampFilter().SetTruncationCorrection(0.0)  # ram-lak, no window, as gjp's default
        what = "fdk (ram-lak)"
    else:
        f = rtk.SARTConeBeamReconstructionFilter[T, T].New()
        f.SetForwardProjectionFilter(f.ForwardProjectionType_FP_JOSEPH)
        f.SetBackProjectionFilter(f.BackProjectionType_BP_JOSEPH)
        f.SetNumberOfProjectionsPerSubset(1)
        f.SetNumberOfIterations(a.iterations)
        f.SetLambda(a.relaxation)
        what = f"sart (joseph, {a.iterations} iteration(s), lambda {a.relaxation})"
    f.SetInput(0, scene.empty_volume())
    f.SetInput(1, projections)
    f.SetGeometry(scene.geometry)
    t0 = time.perf_counter()
    f.Update()
    seconds = time.perf_counter() - t0
    itk.array_from_image(f.GetOutput()).astype(np.float32).tofile(a.out)
    print(f"rtk {itk.Version.GetITKVersion()} threads {a.threads} {what}: {seconds:.2f} s -> {a.out}")
    print(f"seconds {seconds:.3f}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
