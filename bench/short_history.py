#!/usr/bin/env python3
"""How the bundled model does on young tracks: minFDE6 on validation windows with the target's
history cut to its m most recent states (as a track that appeared m - 1 steps ago), the network
forced (min_history 1) against the physics fallback of the same states. The numbers behind the
Predictor's min_history default (docs/architecture.md).

    source scripts/env.sh && cd training
    python ../bench/short_history.py [--weights W] [--windows 150] [--locations ...] [--keep 1 2 3 4 5 10]
"""
from __future__ import annotations

import argparse
import sys
from dataclasses import replace
from pathlib import Path

import numpy as np

from gohome_training import _core
from gohome_training.datasets.samples import WindowSpec, evenly_spaced_windows, ground_truth
from gohome_training.datasets.splits import load_split
from gohome_training.featurizer import to_core_agents, to_core_lanelets

ROOT = Path(__file__).resolve().parents[1]


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--weights", type=Path, default=ROOT / "models" / "gohome_interaction.safetensors")
    ap.add_argument("--windows", type=int, default=150, help="windows per location, evenly spaced")
    ap.add_argument("--locations", nargs="+",
                    default=["DR_USA_Intersection_GL", "DR_USA_Roundabout_FT", "DR_USA_Intersection_MA"])
    ap.add_argument("--keep", nargs="+", type=int, default=[1, 2, 3, 4, 5, 10])
    args = ap.parse_args()
    pred = _core.Predictor([str(args.weights)])
    cfg = pred.config
    k, steps, dt = int(cfg.num_modes), int(cfg.future_steps), float(cfg.dt)
    spec = WindowSpec(hist_steps=int(cfg.hist_steps), future_steps=steps, stride=10)
    opts = _core.PredictOptions()
    opts.min_history = 1  # the network for every history length
    rows, fallback = {m: {} for m in args.keep}, {}
    for loc in args.locations:
        errs = {m: [] for m in args.keep}
        errs_fb = []
        scenarios = load_split("val", parts=("interaction",), locations=[loc])
        map_of = None
        for sc, s in evenly_spaced_windows(scenarios, spec, args.windows, cfg.classes):
            gt = ground_truth(s, steps)
            if gt is None:
                continue
            if map_of is not sc:
                pred.set_map(to_core_lanelets(sc.lanelets))
                map_of = sc
            for m in args.keep:
                tracks = []
                for tr in sc.tracks:
                    if tr.id == s.target_id:
                        keep = np.asarray(tr.t) > s.t_now - m * dt + 1e-6
                        tr = replace(tr, t=np.asarray(tr.t)[keep], xy=np.asarray(tr.xy)[keep],
                                     yaw=np.asarray(tr.yaw)[keep], vxy=np.asarray(tr.vxy)[keep],
                                     valid=np.asarray(tr.valid)[keep])
                    tracks.append(tr)
                agents = to_core_agents(tracks)
                p = pred.predict(agents, s.t_now, [s.target_id], opts)[0]
                ends = np.array([np.asarray(mo.points)[-1] for mo in p.modes])
                errs[m].append(float(np.min(np.linalg.norm(ends - gt.xy[-1], axis=1))))
            # The fallback reads the state at t_now only, which every cut keeps.
            hist = next(a for a in agents if a.id == s.target_id).history
            state = min(hist, key=lambda st: abs(st.t - s.t_now))
            fb_ends = np.array([np.asarray(points)[-1] for points, _ in _core.physics_fallback(state, k, steps, dt)])
            errs_fb.append(float(np.min(np.linalg.norm(fb_ends - gt.xy[-1], axis=1))))
        for m in args.keep:
            rows[m][loc] = (np.mean(errs[m]), len(errs[m]))
        fallback[loc] = np.mean(errs_fb)
        print(f"{loc} done", file=sys.stderr, flush=True)
    print(f"minFDE{k} (m) of `{args.weights.name}` with the target's history cut to its m most recent states")
    print()
    print("| states kept | " + " | ".join(args.locations) + " |")
    print("|---|" + "---:|" * len(args.locations))
    for m in args.keep:
        print(f"| {m} | " + " | ".join(f"{rows[m][loc][0]:.2f}" for loc in args.locations) + " |")
    print(f"| physics fallback, {k} modes | " + " | ".join(f"{fallback[loc]:.2f}" for loc in args.locations) + " |")
    print()
    print("windows: " + ", ".join(f"{loc} {rows[args.keep[0]][loc][1]}" for loc in args.locations))
    return 0


if __name__ == "__main__":
    sys.exit(main())
