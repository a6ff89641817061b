#!/usr/bin/env python3
"""compare_runs.py: two training runs' validation per epoch, side by side, as a markdown table.

    scripts/compare_runs.py models/runs/interaction10_laneframe "lane frame" \\
                            models/runs/interaction10_summed "target frame"

Reads each run's metrics.jsonl (one line per epoch, written by gohome-train) and prints, per
epoch, validation minFDE6, MR6 and the focal (heatmap) loss of both runs, and each epoch's
wall-clock seconds; a run without that epoch shows "-". docs/training.md's lane-frame table is
this script's output.
"""
import argparse
import json
import sys
from pathlib import Path


def read_metrics(run: Path) -> dict:
    path = run / "metrics.jsonl"
    if not path.is_file():
        raise SystemExit(f"compare_runs: {path}: no such file (a gohome-train out_dir?)")
    rows = {}
    for n, line in enumerate(path.read_text().splitlines(), 1):
        if not line.strip():
            continue
        try:
            d = json.loads(line)
        except json.JSONDecodeError as e:
            raise SystemExit(f"compare_runs: {path}:{n}: not JSON ({e})")
        rows[int(d["epoch"])] = d
    return rows


def cell(d, key, fmt):
    return fmt(d[key]) if d is not None and key in d else "-"


def table(a: dict, name_a: str, b: dict, name_b: str) -> str:
    cols = [("val/minFDE6", "minFDE6", lambda v: f"{v:.3f} m"),
            ("val/MR6", "MR6", lambda v: f"{100 * v:.1f} %"),
            ("val/heatmap", "focal loss", lambda v: f"{v:.3e}".replace("e-0", "e-")),
            ("train/seconds", "epoch [s]", lambda v: f"{v:.0f}")]
    head = ["epoch"] + [f"{label}, {n}" for _, label, _ in cols for n in (name_a, name_b)]
    lines = ["| " + " | ".join(head) + " |", "|---|" + "---:|" * (len(head) - 1)]
    for e in sorted(set(a) | set(b)):
        row = [str(e)] + [cell(r.get(e), key, fmt) for key, _, fmt in cols for r in (a, b)]
        lines.append("| " + " | ".join(row) + " |")
    return "\n".join(lines)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0],
                                 formatter_class=argparse.RawDescriptionHelpFormatter, epilog=__doc__)
    ap.add_argument("run_a", type=Path)
    ap.add_argument("name_a")
    ap.add_argument("run_b", type=Path)
    ap.add_argument("name_b")
    args = ap.parse_args(argv)
    print(table(read_metrics(args.run_a), args.name_a, read_metrics(args.run_b), args.name_b))
    return 0


if __name__ == "__main__":
    sys.exit(main())
