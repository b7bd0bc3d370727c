#!/usr/bin/env python3
"""Project the Shepp-Logan phantom on S128 and reconstruct it with SART and FDK.

    python examples/python/reconstruct_s128.py [--scene S128] [--out s128.png] [--show]

Writes one figure: the central slices (axial, coronal, sagittal) of the
phantom, the SART reconstruction and the FDK one, with each one's relative
l2 error; --show opens it in a window as well.
"""
import argparse
import time

import numpy as np

import gjp


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--scene", default="S128", help="benchmark scene S<N> (docs/conventions.md)")
    ap.add_argument("--iterations", type=int, default=1, help="SART sweeps")
    ap.add_argument("--out", default="s128_reconstructions.png")
    ap.add_argument("--show", action="store_true")
    a = ap.parse_args()

    vol, geom, detector = gjp.scene(a.scene)
    P = gjp.Projector(vol, geom, detector)
    print(f"{a.scene}: {vol.shape} voxels, {geom.n_views} views of {detector}; runs {P.variant}")
    phantom = gjp.shepp_logan(vol)
    t = time.perf_counter()
    y = P(phantom)
    print(f"forward projection: {time.perf_counter() - t:.2f} s")

    def report(r):
        print(f"  SART iteration {r.iteration}: residual {r.residual:.4g} ({r.seconds:.1f} s)")

    t = time.perf_counter()
    sart = gjp.reconstruct(P, y, "sart", iterations=a.iterations, callback=report)
    t_sart = time.perf_counter() - t
    t = time.perf_counter()
    fdk = gjp.reconstruct(P, y, "fdk")
    t_fdk = time.perf_counter() - t

    def error(x):
        return float(np.linalg.norm(x - phantom) / np.linalg.norm(phantom))

    print(f"SART ({a.iterations} sweep(s)): {t_sart:.2f} s, error {error(sart):.4f}; "
          f"FDK: {t_fdk:.2f} s, error {error(fdk):.4f}")

    import matplotlib
    if not a.show:
        matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    volumes = [("phantom", phantom), (f"SART, {a.iterations} sweep(s): {error(sart):.3f}", sart),
               (f"FDK (ram-lak): {error(fdk):.3f}", fdk)]
    fig, axes = plt.subplots(3, 3, figsize=(9, 9))
    nz, ny, nx = phantom.shape
    for col, (title, x) in enumerate(volumes):
        for row, (name, cut) in enumerate([("axial", x[nz // 2]), ("coronal", x[:, ny // 2, :]),
                                           ("sagittal", x[:, :, nx // 2])]):
            ax = axes[row, col]
            ax.imshow(cut, cmap="gray", vmin=0.0, vmax=0.4, origin="lower")
            ax.set_xticks([])
            ax.set_yticks([])
            if row == 0:
                ax.set_title(title, fontsize=9)
            if col == 0:
                ax.set_ylabel(name)
    fig.suptitle(f"{a.scene}, {geom.n_views} views, {P.variant}")
    fig.tight_layout()
    fig.savefig(a.out, dpi=100)
    print(f"wrote {a.out}")
    if a.show:
        plt.show()


if __name__ == "__main__":
    main()
