"""gohome-eval: metrics of a predictions CSV against the ground truth of the inputs.

    gohome-eval --predictions predictions.csv --format interaction --input cases/ --k 1 6

Metrics per dataset and cut-off k (docs/metrics.md) as a markdown table on stdout, and with --out
as JSON. The horizon is the predictions' (T steps); a target needs T future samples to count.
Predictions without a matching target, and targets with ground truth but no prediction, are
counted in the report. Tracks that fail the core's input checks are left out of the ground
truth, listed in the report and on stderr (one line per cause), and the exit status is then 2.
"""
from __future__ import annotations

import argparse
import csv
import json
import sys
from collections import defaultdict
from pathlib import Path
from typing import Dict, Optional, Sequence, Tuple

import numpy as np

from .datasets import DatasetError, WindowSpec, ground_truth, scenario_samples
from .metrics import aggregate, target_metrics
from .featurizer import without_bad_tracks
from .predict import HEADER, UsageError, add_input_args, load_inputs, rejection_lines

Key = Tuple[str, str, int]  # dataset, sample_id, track_id


def read_predictions(path: Path) -> Dict[Key, Tuple[np.ndarray, np.ndarray]]:
    """CSV -> {(dataset, sample_id, track_id): (modes (K, T, 2), probs (K,))}, checked."""
    raw: Dict[Key, Dict[int, Dict[int, Tuple[float, float, float]]]] = defaultdict(lambda: defaultdict(dict))
    try:
        f = open(path, newline="")
    except OSError as e:
        raise DatasetError(path, None, str(e)) from None
    with f:
        r = csv.reader(f)
        header = next(r, None)
        if header != HEADER:
            raise DatasetError(path, "header", f"expected {','.join(HEADER)}, got {header}")
        for line, row in enumerate(r, start=2):
            if len(row) != len(HEADER):
                raise DatasetError(path, f"row {line}", f"expected {len(HEADER)} fields, got {len(row)}")
            try:
                key = (row[0], row[1], int(row[2]))
                mode, step = int(row[3]), int(row[5])
                p, x, y = float(row[4]), float(row[6]), float(row[7])
            except ValueError as e:
                raise DatasetError(path, f"row {line}", str(e)) from None
            if not (np.isfinite(x) and np.isfinite(y) and np.isfinite(p) and p >= 0):
                raise DatasetError(path, f"row {line}", "x, y and probability must be finite, probability >= 0")
            if step in raw[key][mode]:
                raise DatasetError(path, f"row {line}", f"repeated step {step} of mode {mode} for {key}")
            raw[key][mode][step] = (p, x, y)
    out = {}
    for key, modes in raw.items():
        ks = sorted(modes)
        if ks != list(range(len(ks))):
            raise DatasetError(path, f"{key}", f"modes must be 0..K-1, got {ks}")
        steps = sorted(modes[0])
        T = len(steps)
        if steps != list(range(1, T + 1)):
            raise DatasetError(path, f"{key}", f"steps must be 1..T, got {steps[:3]}...")
        arr = np.zeros((len(ks), T, 2))
        probs = np.zeros(len(ks))
        for m in ks:
            if sorted(modes[m]) != steps:
                raise DatasetError(path, f"{key}", f"mode {m} has other steps than mode 0")
            ps = {v[0] for v in modes[m].values()}
            if len(ps) != 1:
                raise DatasetError(path, f"{key}", f"mode {m} has several probabilities")
            probs[m] = ps.pop()
            arr[m] = [modes[m][s][1:] for s in steps]
        out[key] = (arr, probs)
    return out


def evaluate(preds: Dict[Key, Tuple[np.ndarray, np.ndarray]], scenarios, ks: Sequence[int],
             stride: int = 10) -> dict:
    horizons = {v[0].shape[1] for v in preds.values()}
    if len(horizons) > 1:
        raise UsageError(f"predictions have different horizons {sorted(horizons)}")
    T = horizons.pop() if horizons else 0
    rows: Dict[Tuple[str, int], list] = defaultdict(list)
    matched = set()
    no_gt = 0
    missing_pred = defaultdict(int)
    spec = WindowSpec(future_steps=T, stride=stride)
    for sc in scenarios:
        for s in scenario_samples(sc, spec, require_future=False):
            key = (sc.dataset, s.sample_id, s.target_id)
            gt = ground_truth(s, T)
            if key not in preds:
                if gt is not None:
                    missing_pred[sc.dataset] += 1
                continue
            matched.add(key)
            if gt is None:
                no_gt += 1
                continue
            modes, probs = preds[key]
            for k in ks:
                rows[(sc.dataset, k)].append(target_metrics(
                    modes, probs, gt.xy, k, float(gt.yaw[-1]), float(np.linalg.norm(gt.vxy[-1]))))
    result = {"horizon_steps": T, "datasets": {},
              "predictions_without_target": len(set(preds) - matched),
              "predictions_without_ground_truth": no_gt,
              "targets_without_prediction": dict(missing_pred)}
    for (ds, k), r in sorted(rows.items()):
        result["datasets"].setdefault(ds, {})[f"k={k}"] = aggregate(r)
    return result


COLUMNS = [("minADE", "minADE"), ("minADE_of_minFDE", "ADE@minFDE"), ("minFDE", "minFDE"),
           ("MR", "MR(2m)"), ("brier_minFDE", "brier-minFDE"), ("MR_interaction", "MR(INTERACTION)")]


def markdown(result: dict) -> str:
    lines = ["| dataset | k | targets | " + " | ".join(c[1] for c in COLUMNS) + " |",
             "|---|---|---|" + "---|" * len(COLUMNS)]
    for ds, by_k in result["datasets"].items():
        for kname, m in by_k.items():
            lines.append(f"| {ds} | {kname[2:]} | {m['count']} | " +
                         " | ".join(f"{m[c[0]]:.3f}" for c in COLUMNS) + " |")
    lines.append("")
    lines.append(f"horizon {result['horizon_steps']} steps; predictions without target: "
                 f"{result['predictions_without_target']}, without ground truth: "
                 f"{result['predictions_without_ground_truth']}; targets without prediction: "
                 f"{result['targets_without_prediction'] or 0}")
    return "\n".join(lines)


def build_parser() -> argparse.ArgumentParser:
    ap = argparse.ArgumentParser(prog="gohome-eval", description=__doc__.split("\n")[0])
    ap.add_argument("--predictions", required=True, type=Path)
    add_input_args(ap)
    ap.add_argument("--k", nargs="+", type=int, default=[1, 6])
    ap.add_argument("--stride", type=int, default=10, help="window stride used by gohome-predict")
    ap.add_argument("--out", type=Path, default=None, help="JSON report")
    return ap


def main(argv: Optional[Sequence[str]] = None) -> int:
    args = build_parser().parse_args(argv)
    try:
        if any(k < 1 for k in args.k):
            raise UsageError("--k values must be >= 1")
        preds = read_predictions(args.predictions)
        scenarios, report = load_inputs(args)
        # The ground truth passes the core's input checks too (the same ones gohome-predict
        # applies): a non-finite future would turn every metric it enters into NaN.
        rejections, clean = [], []
        for sc in scenarios:
            kept, rejected = without_bad_tracks(sc)
            clean.append(kept)
            rejections.extend((sc.name, r) for r in rejected)
        result = evaluate(preds, clean, args.k, args.stride)
        result["read_report"] = {"dropped": dict(report.dropped), "flagged": dict(report.flagged),
                                 "notes": report.notes}
        result["rejected_tracks"] = [{"scenario": name, "track_id": int(r.agent_id), "cause": r.cause_name,
                                      "detail": r.detail} for name, r in rejections]
    except (UsageError, DatasetError) as e:
        print(f"gohome-eval: error: {e}", file=sys.stderr)
        return 2
    print(markdown(result))
    if args.out:
        args.out.parent.mkdir(parents=True, exist_ok=True)
        args.out.write_text(json.dumps(result, indent=2))
    for line in rejection_lines(rejections):
        print(f"gohome-eval: error: {line}", file=sys.stderr)
    return 2 if rejections else 0


if __name__ == "__main__":
    sys.exit(main())
