#!/usr/bin/env python3
"""ASTRA's cone_vec forward and back projection (FP3D_CUDA, BP3D_CUDA) on the
rows, volume and detector gjp's kit run wrote: the speed anchor of the GPU
kit's report (docs/gpu.md), and its agreement with gjp's projection of the
same volume.

Two timings: with the data in host memory (ASTRA copies it to the GPU on
every call, as its plain Python API does), and, where torch sees the GPU,
with the data linked on the GPU (DLPack), as gjp's timings are (gjp's
pipelines keep their inputs on the device between runs).

The rows are ASTRA's own vector convention (docs/conventions.md): source,
detector centre, u (to the next column), v (to the next row), in mm; the
volume is x fastest, 1 mm voxels, centred on the origin (the S<N> scenes).
"""
import argparse
import json
import os
import sys
import tempfile
import time

import numpy as np


def median_min(times):
    t = sorted(times)
    return t[len(t) // 2], t[0]


def timed(run, runs):
    run()  # warm-up
    out = []
    for _ in range(runs):
        t0 = time.perf_counter()
        run()
        out.append(time.perf_counter() - t0)
    return median_min(out)


def main():
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--rows", required=True, help="cone_vec rows, 12 numbers per view")
    ap.add_argument("--volume", required=True, help="float32 raw volume, x fastest")
    ap.add_argument("--shape", required=True, help="NX,NY,NZ")
    ap.add_argument("--detector", required=True, help="ROWS,COLS")
    ap.add_argument("--gjp-projections", help="gjp's projections of the same volume (raw: view, row, col)")
    ap.add_argument("--runs", type=int, default=3)
    ap.add_argument("--out", required=True, help="JSON report")
    a = ap.parse_args()

    scipy_note = "installed"
    try:
        import scipy.sparse.linalg  # noqa: F401
    except ImportError:
        # ASTRA imports scipy.sparse (its matrix and OpTomo classes), which the
        # GPU machine may lack and the kit has no room for (~40 MB); neither
        # is used here, so a stub with the one base class stands in for it.
        stub = tempfile.mkdtemp(prefix="gjp-scipy-stub-")
        os.makedirs(os.path.join(stub, "scipy", "sparse", "linalg"))
        for d in ("scipy", "scipy/sparse"):
            open(os.path.join(stub, d, "__init__.py"), "w").close()
        with open(os.path.join(stub, "scipy", "sparse", "linalg", "__init__.py"), "w") as f:
            f.write("class LinearOperator:\n    pass\n")
        sys.path.insert(0, stub)
        scipy_note = "absent: a stub stood in (ASTRA's matrix classes unusable, not needed here)"
    import astra  # noqa: E402 (the caller has set up its path and CUDA libraries)

    if not astra.use_cuda():  # without a device ASTRA's CUDA algorithms crash (SIGFPE), not fail
        sys.exit("ASTRA sees no CUDA device (astra.use_cuda() is False)")
    nx, ny, nz = (int(v) for v in a.shape.split(","))
    rows, cols = (int(v) for v in a.detector.split(","))
    vectors = np.loadtxt(a.rows, comments="#", ndmin=2)
    if vectors.shape[1] != 12:
        sys.exit(f"{a.rows}: expected 12 numbers per row, got {vectors.shape[1]}")
    n = vectors.shape[0]
    vol = np.fromfile(a.volume, dtype=np.float32)
    if vol.size != nx * ny * nz:
        sys.exit(f"{a.volume}: {vol.size} floats, expected {nx}x{ny}x{nz}")
    vol = vol.reshape(nz, ny, nx)
    report = {"astra_version": astra.__version__ if hasattr(astra, "__version__") else "?",
              "views": n, "volume_shape": [nx, ny, nz], "detector": [rows, cols], "runs": a.runs,
              "scipy": scipy_note}
    try:
        report["gpu"] = str(astra.get_gpu_info())
    except Exception as e:  # informative only
        report["gpu"] = f"? ({e})"
    # ASTRA's volume geometry: rows = y, columns = x, slices = z; 1 mm voxels centred on the origin.
    vol_geom = astra.create_vol_geom(ny, nx, nz)
    proj_geom = astra.create_proj_geom("cone_vec", rows, cols, vectors)

    def run_pair(vid, pid, bid, label):
        fp = astra.astra_dict("FP3D_CUDA")
        fp["VolumeDataId"], fp["ProjectionDataId"] = vid, pid
        bp = astra.astra_dict("BP3D_CUDA")
        bp["ReconstructionDataId"], bp["ProjectionDataId"] = bid, pid
        fa, ba = astra.algorithm.create(fp), astra.algorithm.create(bp)
        try:
            f_med, f_min = timed(lambda: astra.algorithm.run(fa), a.runs)
            b_med, b_min = timed(lambda: astra.algorithm.run(ba), a.runs)
        finally:
            astra.algorithm.delete([fa, ba])
        report[label] = {"forward_ms_per_projection_median": 1e3 * f_med / n,
                         "forward_ms_per_projection_min": 1e3 * f_min / n,
                         "backward_ms_per_projection_median": 1e3 * b_med / n,
                         "backward_ms_per_projection_min": 1e3 * b_min / n}
        print(f"ASTRA {label}: forward {1e3 * f_med / n:.3f} ms/projection, "
              f"backward {1e3 * b_med / n:.3f} ms/projection (median of {a.runs})", flush=True)

    # 1. Host memory: ASTRA uploads the volume (or projections) on every call.
    vid = astra.data3d.create("-vol", vol_geom, vol)
    pid = astra.data3d.create("-sino", proj_geom, 0)
    bid = astra.data3d.create("-vol", vol_geom, 0)
    try:
        run_pair(vid, pid, bid, "host_memory")
        astra_proj = astra.data3d.get(pid)  # (rows, views, cols)
    finally:
        astra.data3d.delete([vid, pid, bid])
    if a.gjp_projections:
        g = np.fromfile(a.gjp_projections, dtype=np.float32)
        if g.size != n * rows * cols:
            sys.exit(f"{a.gjp_projections}: {g.size} floats, expected {n}x{rows}x{cols}")
        g = g.reshape(n, rows, cols).transpose(1, 0, 2).astype(np.float64)
        d = astra_proj.astype(np.float64) - g
        report["rel_l2_astra_vs_gjp"] = float(np.linalg.norm(d) / max(np.linalg.norm(g), 1e-300))
        report["max_abs_astra_vs_gjp"] = float(np.abs(d).max())
        print(f"ASTRA against gjp: rel. l2 {report['rel_l2_astra_vs_gjp']:.3e} "
              "(different interpolation: an anchor of scale, not a check)", flush=True)

    # 2. Data on the GPU, linked through DLPack (torch), as gjp times its pipelines.
    try:
        import torch
        if not torch.cuda.is_available():
            raise RuntimeError("torch sees no CUDA device")
        tv = torch.from_numpy(vol).cuda()
        tp = torch.zeros((rows, n, cols), dtype=torch.float32, device="cuda")
        tb = torch.zeros_like(tv)
        vid = astra.data3d.link("-vol", vol_geom, tv)
        pid = astra.data3d.link("-sino", proj_geom, tp)
        bid = astra.data3d.link("-vol", vol_geom, tb)
        try:
            run_pair(vid, pid, bid, "gpu_memory")
            torch.cuda.synchronize()
        finally:
            astra.data3d.delete([vid, pid, bid])
    except Exception as e:
        report["gpu_memory"] = f"skipped: {e}"
        print(f"ASTRA with GPU-resident data skipped: {e}", flush=True)

    with open(a.out, "w") as f:
        json.dump(report, f, indent=2)
        f.write("\n")


if __name__ == "__main__":
    main()
