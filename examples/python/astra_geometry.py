#!/usr/bin/env python3
"""Use a geometry written for ASTRA: its dicts in, gjp's operators out.

    python examples/python/astra_geometry.py [--out astra.png]

ASTRA describes a scan with astra.create_proj_geom / create_vol_geom dicts;
gjp.from_astra reads those dicts as they are (astra itself is not needed).
This example builds a circular `cone` scan and the same scan as `cone_vec`
rows with its detector tilted by 10 degrees, projects the phantom through
both, and compares each with the exact line integrals. Note the layouts:
ASTRA stores projections as (rows, views, cols), gjp as (views, rows, cols).
"""
import argparse

import numpy as np

import gjp


def astra_cone_dict(angles, sod, odd, pixel, rows, cols):
    return {"type": "cone", "DetectorSpacingX": pixel, "DetectorSpacingY": pixel, "DetectorRowCount": rows,
            "DetectorColCount": cols, "ProjectionAngles": angles, "DistanceOriginSource": sod,
            "DistanceOriginDetector": odd}


def tilted(rows, degrees):
    """The same scan with each detector turned about its own v axis."""
    out = rows.copy()
    a = np.radians(degrees)
    for r in out:
        v = r[9:12] / np.linalg.norm(r[9:12])
        u = r[6:9]
        # Rodrigues' rotation of u about v.
        r[6:9] = u * np.cos(a) + np.cross(v, u) * np.sin(a) + v * np.dot(v, u) * (1 - np.cos(a))
    return out


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--out", default="astra_geometry.png")
    a = ap.parse_args()

    angles = np.linspace(0, 2 * np.pi, 180, endpoint=False)
    vol_geom = {"GridColCount": 96, "GridRowCount": 96, "GridSliceCount": 80}
    cone = astra_cone_dict(angles, sod=500.0, odd=500.0, pixel=2.0, rows=96, cols=112)
    vol, geom, detector = gjp.from_astra(cone, vol_geom)
    cone_vec = {"type": "cone_vec", "DetectorRowCount": 96, "DetectorColCount": 112,
                "Vectors": tilted(geom.vectors, 10.0)}
    phantom = gjp.shepp_logan(vol)
    results = []
    for name, d in [("cone", cone), ("cone_vec, detector tilted 10 deg", cone_vec)]:
        v, g, det = gjp.from_astra(d, vol_geom)
        P = gjp.Projector(v, g, det)
        y = P(phantom)
        exact = gjp.analytic(v, g, det, subpixels=4)
        err = float(np.linalg.norm(y - exact) / np.linalg.norm(exact))
        print(f"{name}: {P.variant}, relative l2 error against exact line integrals {err:.4f}")
        results.append((name, y, err))
        astra_layout = np.transpose(y, (1, 0, 2))  # what astra.data3d would hold
        assert astra_layout.shape == (96, 180, 112)

    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, 2, figsize=(9, 4))
    for ax, (name, y, err) in zip(axes, results):
        ax.imshow(y[45], cmap="gray", origin="lower")
        ax.set_title(f"{name}\nview 45, error {err:.3f}", fontsize=9)
        ax.set_xticks([])
        ax.set_yticks([])
    fig.tight_layout()
    fig.savefig(a.out, dpi=100)
    print(f"wrote {a.out}")


if __name__ == "__main__":
    main()
