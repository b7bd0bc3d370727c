#!/usr/bin/env python3
"""Plot relative l2 error per projection against projection angle (Dittmann 2016, Fig. 7).

Usage: plot_error_vs_angle.py ERRORS.csv OUT.png [TITLE]

ERRORS.csv is what `gjp error --csv` writes: a header `index,angle_deg,LABEL1,LABEL2,...`
and one row per projection; angle_deg may be empty (no scene given), in which case the
errors are plotted against the projection index. One line per label (model).
Exit status: 0 on success, 3 when matplotlib cannot be imported, 1 on other errors.
"""
import csv
import sys


def main(argv):
    if len(argv) < 3:
        print(__doc__, file=sys.stderr)
        return 1
    csv_path, png_path = argv[1], argv[2]
    title = argv[3] if len(argv) > 3 else "relative l2 error against analytic line integrals"
    try:
        import matplotlib
        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
    except ImportError as e:
        print(f"plot_error_vs_angle.py: matplotlib is missing ({e})", file=sys.stderr)
        return 3

    with open(csv_path, newline="") as f:
        rows = list(csv.reader(f))
    if len(rows) < 2 or len(rows[0]) < 3:
        print(f"plot_error_vs_angle.py: {csv_path}: no data", file=sys.stderr)
        return 1
    header, data = rows[0], rows[1:]
    labels = header[2:]
    have_angles = all(r[1].strip() != "" for r in data)
    x = [float(r[1]) if have_angles else int(r[0]) for r in data]

    fig, ax = plt.subplots(figsize=(8, 4.5), dpi=120)
    for j, label in enumerate(labels):
        y = [float(r[2 + j]) for r in data]
        mean = sum(y) / len(y)
        ax.plot(x, y, linewidth=1.2, label=f"{label} (mean {mean:.3g}, max {max(y):.3g})")
    ax.set_xlabel("projection angle (degrees)" if have_angles else "projection index")
    ax.set_ylabel("relative l2 error per projection")
    if have_angles and x and max(x) - min(x) > 180:
        ax.set_xticks(range(0, 361, 45))
        ax.set_xlim(0, 360)
    ax.set_ylim(bottom=0)
    ax.grid(True, alpha=0.3)
    ax.set_title(title)
    ax.legend(loc="best", fontsize="small")
    fig.tight_layout()
    fig.savefig(png_path)
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
