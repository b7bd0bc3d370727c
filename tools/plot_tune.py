#!/usr/bin/env python3
"""Plot the candidates of a `gjp tune` run: time over the default's, per candidate.

Usage: plot_tune.py TUNE.csv OUT.png [TITLE]

TUNE.csv is what `gjp tune` writes (OUT_DIR/tune_<scene>_<target>.csv). One
horizontal bar per candidate that agreed with the reference: its median time
over the median of its class's default in interleaved runs (on a shared
machine the load moves between candidates, the ratio much less), sorted and
coloured by scene class, with its median ms per projection written beside it;
rejected candidates are listed with their reason below the bars.
Exit status: 0 on success, 3 when matplotlib cannot be imported, 1 on other errors.
"""
import csv
import sys


def main(argv):
    if len(argv) < 3:
        print(__doc__, file=sys.stderr)
        return 1
    try:
        import matplotlib
        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
    except ImportError as e:
        print(f"plot_tune.py: matplotlib is missing ({e})", file=sys.stderr)
        return 3
    with open(argv[1], newline="") as f:
        rows = list(csv.DictReader(f))
    ok = sorted((r for r in rows if r["status"] == "ok" and float(r["time_over_default"]) > 0),
                key=lambda r: (r["scene_class"], float(r["time_over_default"])))
    rejected = [r for r in rows if r["status"] != "ok"]
    if not ok:
        print("plot_tune.py: no candidate agreed with the reference", file=sys.stderr)
        return 1
    classes = sorted({r["scene_class"] for r in ok})
    colours = dict(zip(classes, plt.rcParams["axes.prop_cycle"].by_key()["color"]))
    fig, ax = plt.subplots(figsize=(9, 0.32 * len(ok) + 1.6 + 0.18 * len(rejected)))
    y = range(len(ok))
    ratio = [float(r["time_over_default"]) for r in ok]
    ax.barh(list(y), ratio, color=[colours[r["scene_class"]] for r in ok],
            edgecolor=["black" if r["default"] == "1" else "none" for r in ok], linewidth=1.5)
    for k, r in enumerate(ok):
        ax.text(ratio[k] + 0.01, k, f'{float(r["ms_per_projection_median"]):.1f} ms', va="center", fontsize=7)
    ax.axvline(1.0, color="black", linewidth=0.8)
    ax.set_xlim(0, max(ratio) * 1.15)
    ax.set_yticks(list(y))
    ax.set_yticklabels([r["label"] for r in ok], fontsize=8)
    ax.invert_yaxis()
    ax.set_xlabel("time over the default of its class (interleaved runs; < 1: faster); outlined: the default")
    handles = [plt.Rectangle((0, 0), 1, 1, color=colours[c]) for c in classes]
    ax.legend(handles, classes, loc="lower right", fontsize=8)
    ax.set_title(argv[3] if len(argv) > 3 else "gjp tune", fontsize=10)
    if rejected:
        text = "rejected: " + "; ".join(f'{r["label"]} ({r["reason"][:70]})' for r in rejected)
        fig.text(0.01, 0.01, text, fontsize=6, wrap=True, va="bottom")
    fig.tight_layout(rect=(0, 0.04 + 0.012 * len(rejected), 1, 1))
    fig.savefig(argv[2], dpi=110)
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
