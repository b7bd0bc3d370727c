#!/usr/bin/env python3
"""Plots of `gjp bench`.

Usage: plot_bench.py pareto BENCH.json OUT.png    error against time per projection, Pareto front marked
       plot_bench.py scaling SCALING.json OUT.png ms per projection and ray-samples/s against N

Exit status: 0 on success, 3 when matplotlib cannot be imported, 1 on other errors.
"""
import json
import sys

MARKERS = {"gjp-lin": "o", "gjp-spl": "s", "pencil": "^", "pencil-2x2": "v"}


def pareto_front(points, noise=1e-3):
    """Indices of the points no other point beats in both time and error.
    Errors within `noise` (relative) count as equal: the variants of one model
    differ only by float rounding (~1e-6), which must not decide the front."""
    order = sorted(range(len(points)), key=lambda i: (points[i][0], points[i][1]))
    front, best = [], float("inf")
    for i in order:
        if points[i][1] < best * (1.0 - noise):
            front.append(i)
            best = points[i][1]
    return front


def short_label(r):
    if r["implementation"] == "halide":
        return r["name"]
    if r["name"] == "rtk_joseph":
        return "RTK Joseph"
    return r["name"].replace("_", " ")


def pareto(plt, data, out):
    rows = [r for r in data["rows"] if r.get("rel_l2_vs_analytic") is not None]
    if not rows:
        raise SystemExit("no rows with an error")
    pts = [(r["ms_per_projection_median"], r["rel_l2_vs_analytic"]) for r in rows]
    front = pareto_front(pts)
    fig, ax = plt.subplots(figsize=(9, 5.5), dpi=120)
    colours = {"cpu": "tab:blue", "opencl": "tab:orange"}
    for r, (x, y) in zip(rows, pts):
        if r["implementation"] == "halide":
            c = colours["opencl" if r["backend"].startswith("opencl") else "cpu"]
        else:
            c = "tab:green" if r["name"] == "rtk_joseph" else "tab:gray"
        ax.scatter(x, y, marker=MARKERS.get(r["model"], "x"), color=c, s=46, zorder=3)
        ax.annotate(short_label(r), (x, y), textcoords="offset points", xytext=(5, 3), fontsize=6.5)
    fx = [pts[i][0] for i in front]
    fy = [pts[i][1] for i in front]
    ax.step(fx, fy, where="post", color="tab:red", linewidth=1.4, zorder=2, label="Pareto front")
    ax.scatter(fx, fy, facecolors="none", edgecolors="tab:red", s=140, zorder=4)
    for m, mk in MARKERS.items():
        ax.scatter([], [], marker=mk, color="black", label=m)
    ax.scatter([], [], marker="s", color=colours["cpu"], label="Halide CPU-SIMD")
    ax.scatter([], [], marker="s", color=colours["opencl"], label="Halide OpenCL")
    ax.scatter([], [], marker="s", color="tab:gray", label="plain C++ loop")
    ax.scatter([], [], marker="s", color="tab:green", label="RTK")
    ax.set_xscale("log")
    ax.set_xlabel("ms per projection (median, log scale)")
    ax.set_ylabel("relative l2 error against analytic projections")
    ax.set_title(f"{data['scene']}: error against run time ({len(data['views_timed'])} of {data['views_total']} views)")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize="small", loc="best")
    fig.tight_layout()
    fig.savefig(out)


def scaling(plt, data, out):
    fig, (a1, a2) = plt.subplots(1, 2, figsize=(11, 4.5), dpi=120)
    for name, pts in sorted(data["series"].items()):
        n = [p["n"] for p in pts]
        a1.plot(n, [p["ms_per_projection_median"] for p in pts], marker="o", label=name)
        a2.plot(n, [p["g_ray_samples_per_s"] for p in pts], marker="o", label=name)
    for a in (a1, a2):
        a.set_xscale("log", base=2)
        a.set_xlabel("N (S<N>: N^3 volume, N x N detector)")
        a.grid(True, which="both", alpha=0.3)
    a1.set_yscale("log")
    a1.set_ylabel("ms per projection (median)")
    a2.set_ylabel("G ray-samples per second")
    a2.set_ylim(bottom=0)
    a2.legend(fontsize="x-small", loc="best")
    fig.suptitle("scaling with the volume size")
    fig.tight_layout()
    fig.savefig(out)


def main(argv):
    if len(argv) != 4 or argv[1] not in ("pareto", "scaling"):
        print(__doc__, file=sys.stderr)
        return 1
    try:
        import matplotlib
        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
    except ImportError as e:
        print(f"plot_bench.py: matplotlib is missing ({e})", file=sys.stderr)
        return 3
    with open(argv[2]) as f:
        data = json.load(f)
    (pareto if argv[1] == "pareto" else scaling)(plt, data, argv[3])
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
