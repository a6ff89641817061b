#!/usr/bin/env python3
"""What encoding fewer lanes costs in accuracy: the bundled weights run with a smaller input
square (input_range, the side of the square around the target whose lanes and agents are
encoded; trained at 128 m), on validation windows of every INTERACTION location. Per side: the
mean number of lanes and agents encoded, minFDE6, MR6 (2 m) and minFDE1, through the C++
Predictor. The lane encoder and graph layers run once per encoded lane and make about 90 % of a
target's multiply-adds (docs/benchmarks.md), so the lane count is the cost; time it with
bench_pipeline or compare_backends on a quiet machine.

    source scripts/env.sh && cd training
    python ../bench/input_range.py [--weights W] [--windows 100] [--ranges 128 112 96 80 64]
"""
from __future__ import annotations

import argparse
import json
import sys
import tempfile
from pathlib import Path

import numpy as np

from gohome_training import _core
from gohome_training.datasets.samples import WindowSpec, evenly_spaced_windows, ground_truth
from gohome_training.datasets.interaction import scenario_name_of
from gohome_training.datasets.splits import load_split, split_files
from gohome_training.featurizer import to_core_agents, to_core_lanelets

ROOT = Path(__file__).resolve().parents[1]


def with_input_range(weights: Path, side: float, out: Path) -> Path:
    """A copy of the weights file whose config encodes a square of the given side."""
    wf = _core.WeightsFile.load(str(weights))
    cfg = json.loads(wf.config.to_json())
    cfg["input_range"] = float(side)
    _core.WeightsFile.save(str(out), _core.ModelConfig.from_json(json.dumps(cfg)), wf.tensors())
    return out


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0],
                                 formatter_class=argparse.RawDescriptionHelpFormatter, epilog=__doc__)
    ap.add_argument("--weights", type=Path, default=ROOT / "models" / "gohome_interaction.safetensors")
    ap.add_argument("--windows", type=int, default=100, help="validation windows per location, evenly spaced")
    ap.add_argument("--ranges", nargs="+", type=float, default=[128, 112, 96, 80, 64])
    ap.add_argument("--miss", type=float, default=2.0)
    args = ap.parse_args()
    tmp = Path(tempfile.mkdtemp(prefix="gohome_input_range_"))
    preds, feats = {}, {}
    for side in args.ranges:
        path = with_input_range(args.weights, side, tmp / f"w{side:g}.safetensors")
        preds[side] = _core.Predictor([str(path)])
        feats[side] = _core.Featurizer(preds[side].config)
    cfg = preds[args.ranges[0]].config
    k, steps = int(cfg.num_modes), int(cfg.future_steps)
    spec = WindowSpec(hist_steps=int(cfg.hist_steps), future_steps=steps, stride=10)
    rec = {s: dict(lanes=[], agents=[], fde=[], fde1=[]) for s in args.ranges}
    locations = sorted({scenario_name_of(sf.path) for sf in split_files("val", parts=("interaction",))})
    for loc in locations:
        scenarios = load_split("val", parts=("interaction",), locations=[loc])
        current = None
        for sc, s in evenly_spaced_windows(scenarios, spec, args.windows, cfg.classes):
            gt = ground_truth(s, steps)
            if gt is None:
                continue
            if current is not sc:
                lanelets, agents = to_core_lanelets(sc.lanelets), to_core_agents(sc.tracks)
                graphs = {}
                for side in args.ranges:
                    preds[side].set_map(lanelets)
                    graphs[side] = _core.LaneGraph.build(lanelets, preds[side].config)
                index_of = {int(t.id): i for i, t in enumerate(sc.tracks)}
                current = sc
            for side in args.ranges:
                p = preds[side].predict(agents, s.t_now, [s.target_id])[0]
                if p.fallback:
                    continue
                f = feats[side].featurize(graphs[side], agents, index_of[s.target_id], float(s.t_now))
                ends = np.array([np.asarray(m.points)[-1] for m in p.modes])
                err = np.linalg.norm(ends - gt.xy[-1], axis=1)
                best = int(np.argmax([m.probability for m in p.modes]))
                r = rec[side]
                r["lanes"].append(f.num_lanes)
                r["agents"].append(f.num_agents)
                r["fde"].append(float(err.min()))
                r["fde1"].append(float(err[best]))
        print(f"{loc} done", file=sys.stderr, flush=True)
    print(f"`{args.weights.name}` (trained at input_range {preds[args.ranges[0]].config.input_range:g} m "
          f"unless the row says otherwise), {len(rec[args.ranges[0]]['fde'])} validation windows, "
          f"{args.windows} per location at most")
    print()
    print(f"| input square side [m] | lanes encoded (mean) | agents (mean) | minFDE{k} [m] | MR{k} ({args.miss:g} m) | minFDE1 [m] |")
    print("|---:|---:|---:|---:|---:|---:|")
    for side in args.ranges:
        r = rec[side]
        fde = np.asarray(r["fde"])
        print(f"| {side:g} | {np.mean(r['lanes']):.1f} | {np.mean(r['agents']):.1f} | {fde.mean():.3f} | "
              f"{100 * np.mean(fde > args.miss):.1f} % | {np.mean(r['fde1']):.3f} |")
    return 0


if __name__ == "__main__":
    sys.exit(main())
