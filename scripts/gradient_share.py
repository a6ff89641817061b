#!/usr/bin/env python3
"""How much of each module's gradient comes from the heatmap loss and how much from the lane
BCE, for a trained model on training windows: the L2 norm of each term's gradient per top-level
module (mean over batches), their ratio, and the heatmap term's gradient per element (RMS), to
set beside Adam's eps (1e-8). The evidence for loss.heatmap_reduction (docs/training.md, "The
heatmap loss's share of the gradient").

    source scripts/env.sh && cd training
    python ../scripts/gradient_share.py --weights ../models/runs/interaction10/checkpoint_last.pt \\
        [--config configs/interaction10.yaml] [--batches 8] [key=value ...]

The loss settings (loss.*) come from the config and the overrides, e.g.
loss.heatmap_reduction=sample_sum; the lane term is weighted as in training (loss.lane_weight),
with the ground-truth lanes forced into the top-k as in training.
"""
from __future__ import annotations

import argparse
import math
import sys
from typing import Dict, List, Mapping

import numpy as np
import torch

from gohome_training import train as T
from gohome_training.export import load_model


def gradient_share(model, loss_fn, batches, cells) -> Dict[str, Dict[str, float]]:
    """Per top-level module of model: mean over batches of |grad| of the heatmap term (as the total
    weights it: heatmap_scale * focal loss) and of the weighted lane term, and the heatmap term's
    per-element RMS gradient."""
    groups: Dict[str, List[torch.nn.Parameter]] = {}
    for name, p in model.named_parameters():
        groups.setdefault(name.split(".")[0], []).append(p)
    acc: Dict[str, Dict[str, List[float]]] = {g: {"heatmap": [], "lane": [], "heatmap_rms": []} for g in groups}
    for batch in batches:
        out = model(batch, 2.0 * batch["lane_positive"], cells(batch))
        terms = loss_fn.terms(out, batch)
        heat = loss_fn.heatmap_scale * terms["heatmap"]
        lane = loss_fn.lane_weight * terms["lane"]
        for term, value in (("heatmap", heat), ("lane", lane)):
            params = [p for ps in groups.values() for p in ps]
            grads = torch.autograd.grad(value, params, retain_graph=True, allow_unused=True)
            by_param = dict(zip(map(id, params), grads))
            for g, ps in groups.items():
                sq = sum(float((by_param[id(p)] ** 2).sum()) for p in ps if by_param[id(p)] is not None)
                acc[g][term].append(math.sqrt(sq))
                if term == "heatmap":
                    acc[g]["heatmap_rms"].append(math.sqrt(sq / sum(p.numel() for p in ps)))
    return {g: {k: float(np.mean(v)) for k, v in d.items()} for g, d in acc.items()}


def table(share: Mapping[str, Mapping[str, float]]) -> str:
    lines = ["| module | heatmap term | lane term | heatmap / lane | heatmap per element (RMS) |",
             "|---|---:|---:|---:|---:|"]
    for g, d in share.items():
        ratio = d["heatmap"] / d["lane"] if d["lane"] > 0 else float("inf")
        lines.append(f"| {g} | {d['heatmap']:.3e} | {d['lane']:.3e} | {ratio:.3g} | {d['heatmap_rms']:.1e} |")
    return "\n".join(lines)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0],
                                 formatter_class=argparse.RawDescriptionHelpFormatter, epilog=__doc__)
    ap.add_argument("--weights", required=True, help="a training checkpoint (.pt) or exported .safetensors")
    ap.add_argument("--config", default="configs/interaction10.yaml")
    ap.add_argument("--batches", type=int, default=8, help="batches of train.batch_size random training windows")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("overrides", nargs="*", help="config overrides, key=value")
    args = ap.parse_args(argv)
    torch.set_num_threads(1)
    cfg = T.load_config(args.config, args.overrides)
    # The network and its features come from the weights (their config travels in the file);
    # --config gives the data and the loss.
    model = load_model(args.weights)
    mcfg = dict(model.cfg)
    cfg["model"] = mcfg
    lcfg = cfg["loss"]
    loss_fn = T.GohomeLoss.from_config(model.grid, lcfg)
    train_ds, _ = T.build_datasets({**cfg, "val_data": None}, mcfg, progress=False)
    top_cells = T.TopLaneCells(T._base_dataset(train_ds), mcfg)
    rng = np.random.default_rng(args.seed)
    size = min(int(cfg["train"]["batch_size"]), len(train_ds))
    batches = [T.collate([train_ds[int(i)] for i in rng.choice(len(train_ds), size, replace=False)])
               for _ in range(args.batches)]
    share = gradient_share(model, loss_fn, batches, lambda b: top_cells(b, torch.device("cpu")))
    print(f"{args.weights}, {len(batches)} batches of {size} training windows of {cfg['data']}, "
          f"loss.heatmap_reduction={lcfg['heatmap_reduction']}, loss.lane_weight={lcfg['lane_weight']}")
    print(table(share))
    return 0


if __name__ == "__main__":
    sys.exit(main())
