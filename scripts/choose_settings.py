#!/usr/bin/env python3
"""Picks the default model and the sampler settings from scripts/tune_sampler.py --json outputs.

    python scripts/choose_settings.py tuning_s0.json tuning_s1.json
    -> prints "DEFAULT TOP_K RADIUS STEPS OTHER OTHER_TOP_K" (DEFAULT, OTHER: indices into the
       arguments; STEPS: sampler_mean_shift_steps)

Per model: the lowest INTERACTION minFDE6 among the (top_k, radius, steps) rows with MR6 <= 5 %
(the project's targets), or among all rows when none reaches it. The default model is the one
whose choice is better by the same rule. The other model keeps the default's radius and steps,
because ensembled models share one sampler; its top_k is chosen by the rule among those rows.
"""
from __future__ import annotations

import json
import sys

MAX_MR = 0.05


def choose(rows):
    ok = [r for r in rows if r["interaction"]["MR"] <= MAX_MR] or rows
    return min(ok, key=lambda r: (round(r["interaction"]["minFDE"], 3), r["interaction"]["MR"]))


def rank(row):
    return (row["interaction"]["MR"] > MAX_MR, round(row["interaction"]["minFDE"], 3), row["interaction"]["MR"])


def main(paths) -> int:
    if len(paths) != 2:
        print(__doc__, file=sys.stderr)
        return 2
    tables = [json.load(open(p)) for p in paths]
    best = [choose(t) for t in tables]
    default = min(range(2), key=lambda i: rank(best[i]))
    other = 1 - default
    radius, steps = best[default]["radius"], best[default]["mean_shift_steps"]
    same = [r for r in tables[other] if r["radius"] == radius and r["mean_shift_steps"] == steps]
    if not same:
        print(f"{paths[other]} has no row with radius {radius} and {steps} mean-shift steps", file=sys.stderr)
        return 1
    print(default, best[default]["top_k"], radius, steps, other, choose(same)["top_k"])
    return 0


if __name__ == "__main__":
    raise SystemExit(main(sys.argv[1:]))
