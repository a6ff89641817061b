#!/usr/bin/env python3
"""Whether 16-bit floats could replace float32 in the forward (issue 14, "float16/bf16 weights
where the result stays within the parity tolerance"): a model on validation windows, each
variant against the float32 forward of the same windows.

Variants:
- weights rounded to bfloat16 or float16, arithmetic in float32 (what storing the weights in 16
  bits does; halves the bytes read, no faster arithmetic);
- the whole forward under torch.autocast("cpu", bfloat16): products of bf16 inputs with float32
  sums, what AVX-512 BF16's dot products (vdpbf16ps, twice the float32 rate) would compute.

Reported per variant: the largest heatmap difference (a pixel's probability; the C++/torch parity
tests allow 1e-4), end points moved (the sampler at the model's own settings: top_k, radius,
mean-shift steps), and minFDE6 / MR6 against the ground truth.

    source scripts/env.sh && cd training
    python ../bench/reduced_precision.py [--weights W] [--windows 500]
"""
from __future__ import annotations

import argparse
import copy
import math
import time
from pathlib import Path

import numpy as np
import torch

from gohome_training.export import load_weights
from gohome_training.feature_cache import cached_split, evenly_spaced_indices, heatmap_of, window_batches
from gohome_training.featurizer import to_core_config
from gohome_training.metrics.displacement import MISS_THRESHOLD_M
from gohome_training.modules.gohome import greedy_sample, nearest_end_distance
from gohome_training import _core

ROOT = Path(__file__).resolve().parents[1]


def rounded(model, dtype):
    """A copy of the model whose parameters are rounded to dtype (kept as float32)."""
    m = copy.deepcopy(model)
    with torch.no_grad():
        for p in m.parameters():
            p.copy_(p.to(dtype).to(torch.float32))
    return m


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--weights", type=Path, default=ROOT / "models" / "gohome_interaction.safetensors")
    ap.add_argument("--windows", type=int, default=500, help="validation windows, evenly spaced")
    ap.add_argument("--batch", type=int, default=32)
    args = ap.parse_args()
    torch.set_num_threads(1)

    ref = load_weights(str(args.weights)).eval()
    cfg = ref.cfg
    k, radius, steps = int(cfg["num_modes"]), float(cfg["sampler_radius"]), int(cfg["sampler_mean_shift_steps"])
    variants = {"float32": (ref, False), "bf16 weights": (rounded(ref, torch.bfloat16), False),
                "fp16 weights": (rounded(ref, torch.float16), False), "bf16 autocast": (ref, True)}
    val = cached_split("splits:val", cfg)
    indices = evenly_spaced_indices(len(val), args.windows)
    fz = _core.Featurizer(to_core_config(cfg))
    stats = {name: dict(max_diff=0.0, rel=[], moved=[], fde=[], seconds=0.0) for name in variants}
    print(f"{args.weights.name}: top_k {int(cfg['top_k'])}, radius {radius:g} m, {steps} mean-shift steps; "
          f"{len(indices)} of {len(val)} validation windows; torch {torch.__version__}, 1 thread")
    for _, batch in window_batches(val, indices, args.batch):
        heats, ends = {}, {}
        for name, (model, autocast) in variants.items():
            t0 = time.perf_counter()
            heats[name] = heatmap_of(model, fz, val, batch, autocast)
            stats[name]["seconds"] += time.perf_counter() - t0
            ends[name] = [greedy_sample(h, ref.grid, k, radius, steps) for h in heats[name]]
        gt = batch["gt_future"][:, -1].numpy().astype(float)
        for name in variants:
            s = stats[name]
            diff = np.abs(heats[name] - heats["float32"])
            s["max_diff"] = max(s["max_diff"], float(diff.max()))
            s["rel"] += list(diff.max(axis=1) / heats["float32"].max(axis=1))
            for j, (e, e_ref) in enumerate(zip(ends[name], ends["float32"])):
                # each reference end point to the nearest end point of the variant
                s["moved"] += [min((math.hypot(p["x"] - q["x"], p["y"] - q["y"]) for p in e), default=math.inf)
                               for q in e_ref]
                s["fde"].append(nearest_end_distance(e, gt[j]))
    print("\n| variant | max heatmap difference | max difference / peak (median over windows) | "
          "end points moved > 1 cm | largest move [m] | minFDE6 [m] | MR6 (2 m) | forward [ms/window] |")
    print("|---|---:|---:|---:|---:|---:|---:|---:|")
    for name, s in stats.items():
        moved, fde = np.asarray(s["moved"]), np.asarray(s["fde"])
        print(f"| {name} | {s['max_diff']:.2e} | {np.median(s['rel']):.2e} | {100 * np.mean(moved > 0.01):.1f} % | "
              f"{moved.max():.2f} | {fde.mean():.4f} | {100 * np.mean(fde > MISS_THRESHOLD_M):.2f} % | "
              f"{1e3 * s['seconds'] / len(indices):.1f} |")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
