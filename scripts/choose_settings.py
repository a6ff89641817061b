#!/usr/bin/env python3
"""Picks the default model and its sampler settings from scripts/tune_sampler.py --json outputs.

    python scripts/choose_settings.py tuning.json [tuning_other.json ...]
    -> prints "DEFAULT TOP_K RADIUS STEPS" (DEFAULT: index into the arguments; STEPS:
       sampler_mean_shift_steps)

Per model: the lowest INTERACTION minFDE6 among the (top_k, radius, steps) rows with MR6 <= 4 %
(the project's target), or among all rows when none reaches it. Rows within a millimetre of that
lowest minFDE6 count as level and go to the cheaper setting (fewer top lanes, then fewer
mean-shift steps: on 4000 windows a millimetre or one missed window is noise, and each top lane
costs a raster), then the lower MR6, then the lower minFDE6.
With several models, the default is the one whose choice has the lower minFDE6 (within the MR6
target first), then the lower MR6.
"""
from __future__ import annotations

import json
import sys

MAX_MR = 0.04
LEVEL_M = 1e-3  # minFDE6 differences below this are noise on 4000 windows


def choose(rows):
    ok = [r for r in rows if r["interaction"]["MR"] <= MAX_MR] or rows
    best = min(r["interaction"]["minFDE"] for r in ok)
    level = [r for r in ok if r["interaction"]["minFDE"] < best + LEVEL_M]
    return min(level, key=lambda r: (r["top_k"], r["mean_shift_steps"], r["interaction"]["MR"],
                                     r["interaction"]["minFDE"]))


def rank(row):
    return (row["interaction"]["MR"] > MAX_MR, row["interaction"]["minFDE"], row["interaction"]["MR"])


def main(paths) -> int:
    if not paths or any(p in ("-h", "--help") for p in paths):
        print(__doc__, file=sys.stderr)
        return 0 if paths else 2
    tables = []
    for p in paths:
        with open(p) as f:
            rows = json.load(f)
        if not rows or any("interaction" not in r for r in rows):
            print(f"{p}: no INTERACTION rows to choose by", file=sys.stderr)
            return 1
        tables.append(rows)
    best = [choose(t) for t in tables]
    default = min(range(len(best)), key=lambda i: rank(best[i]))
    b = best[default]
    print(default, b["top_k"], b["radius"], b["mean_shift_steps"])
    return 0


if __name__ == "__main__":
    raise SystemExit(main(sys.argv[1:]))
