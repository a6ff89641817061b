#!/usr/bin/env python3
"""Draws bench_scaling's CSV: median and p90 per target against each swept quantity.

    bench/plot_scaling.py scaling.csv scaling.png
"""
import argparse
import csv
import sys
from collections import defaultdict

# x axis of each sweep: the measured quantity where there is one (lanes and agents actually
# encoded), else the swept config value.
AXES = {"lanes": ("lanes", "lanes encoded per target"), "agents": ("agents", "agents encoded per target"),
        "topk": ("value", "top-k lanes rasterised"), "range": ("value", "heatmap side [m]")}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("csv")
    ap.add_argument("png")
    ap.add_argument("--title", default="", help="figure title (e.g. the CPU)")
    args = ap.parse_args(argv)
    rows = defaultdict(list)
    with open(args.csv) as f:
        for r in csv.DictReader(f):
            if r["sweep"] in AXES and int(r["n"]) > 0:
                rows[r["sweep"]].append(r)
    if not rows:
        print(f"plot_scaling: no sweep rows in {args.csv}", file=sys.stderr)
        return 2
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, axes = plt.subplots(1, len(rows), figsize=(4 * len(rows), 3.4), squeeze=False)
    for ax, (sweep, rs) in zip(axes[0], rows.items()):
        key, label = AXES[sweep]
        x = [float(r[key]) for r in rs]
        ax.plot(x, [float(r["median_us"]) / 1e3 for r in rs], "o-", label="median")
        ax.plot(x, [float(r["p90_us"]) / 1e3 for r in rs], "s--", alpha=0.6, label="p90")
        ax.set_xlabel(label)
        ax.set_ylabel("ms per target")
        ax.set_ylim(bottom=0)
        ax.grid(alpha=0.3)
    axes[0][0].legend()
    if args.title:
        fig.suptitle(args.title)
    fig.tight_layout()
    fig.savefig(args.png, dpi=110)
    return 0


if __name__ == "__main__":
    sys.exit(main())
