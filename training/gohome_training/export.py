"""gohome-export: torch checkpoint -> safetensors weights file for the C++ core, and golden vectors.

    gohome-export --checkpoint runs/x/checkpoint_last.pt --out model.safetensors
    gohome-export --random-seed 0 --model channels=16 --out tiny.safetensors --golden tiny.golden.json
    gohome-export --checkpoint runs/x/checkpoint_last.pt --set sampler_radius=1.4 sampler_mean_shift_steps=2 top_k=16 --out model.safetensors

The file's __metadata__ holds "format_version" ("1") and "gohome_config" (JSON with every
gohome::ModelConfig key), as docs/architecture.md specifies; tensors are float32, contiguous.

The golden file (JSON, --golden) records, for one synthetic scene and target, what the torch model
computes: the scene, its features, the activations lane_enc, graph1, agent_enc, agents, graph2,
lane_scores, top_lanes (plus cell_geom, cell_pixel, cell_feats, cell_prob), the heatmap (sparse),
the sampler's end points and the completed trajectories (target frame, metres). The C++ side can
replay it: rebuild the scene, featurize, run Model on "weights" (a path relative to the golden file).
"""
from __future__ import annotations

import argparse
import json
import math
import os
import sys
from pathlib import Path
from typing import Dict, List, Mapping, Optional, Sequence

import numpy as np
import torch

from . import _core
from .featurizer import Featurizer, model_config
from .data import collate, enumerate_samples, load_source
from .datasets.scene import Sample, Scenario
from .modules.gohome import GOHOME, model_end_points

FORMAT_VERSION = str(_core.FORMAT_VERSION)
GOLDEN_FORMAT = "gohome-golden-1"


# Config keys that change inference only (no tensor shape): chosen on validation after training.
INFERENCE_KEYS = frozenset({"sampler_radius", "sampler_mean_shift_steps", "top_k"})


def with_settings(model: GOHOME, settings: Mapping) -> GOHOME:
    """The same weights under a config with some INFERENCE_KEYS changed (validated by C++)."""
    bad = set(settings) - INFERENCE_KEYS
    if bad:
        raise ValueError(f"not inference settings: {sorted(bad)} (allowed: {sorted(INFERENCE_KEYS)})")
    cfg = dict(model.cfg)
    cfg.update(settings)
    out = GOHOME(model_config(cfg))
    out.load_state_dict(model.state_dict())
    return out.train(model.training)


def export_weights(model: GOHOME, path: str) -> None:
    """Writes the weights file with the C++ core's writer (WeightsFile::save: tensors in name order,
    sorted JSON header), so the same weights and config always give the same bytes, and reads it
    back with the C++ loader (every check the Predictor makes) before it replaces `path`."""
    tensors = {k: v.detach().to(torch.float32).cpu().numpy() for k, v in model.state_dict().items()}
    cfg = _core.ModelConfig.from_json(json.dumps(model.cfg))
    out = Path(path)
    out.parent.mkdir(parents=True, exist_ok=True)
    tmp = out.with_name(out.name + ".tmp")
    try:
        _core.WeightsFile.save(str(tmp), cfg, tensors)
        _core.WeightsFile.load(str(tmp))
        os.replace(tmp, out)
    finally:
        tmp.unlink(missing_ok=True)


def load_weights(path: str) -> GOHOME:
    """A torch model from a weights file (the inverse of export_weights)."""
    from safetensors import safe_open
    from safetensors.torch import load_file

    with safe_open(str(path), framework="pt") as f:
        meta = f.metadata() or {}
    if meta.get("format_version") != FORMAT_VERSION:
        raise _core.WeightsError(f"{path}: format_version {meta.get('format_version')!r}, "
                                 f"expected {FORMAT_VERSION!r}")
    cfg = json.loads(_core.ModelConfig.from_json(meta["gohome_config"]).to_json())
    model = GOHOME(cfg)
    model.load_state_dict(load_file(str(path)))
    return model


# Inference keys added after checkpoints were written, with the value those checkpoints ran with.
_LATER_KEYS = {"sampler_mean_shift_steps": 0, "lane_frame": "target"}


def load_checkpoint(path: str) -> GOHOME:
    from .train import read_checkpoint
    ckpt = read_checkpoint(path)
    model = GOHOME({**_LATER_KEYS, **ckpt["model_config"]})
    model.load_state_dict(ckpt["model"])
    return model


def load_model(path: str) -> GOHOME:
    """A torch model from an exported weights file (.safetensors) or a training checkpoint."""
    return load_weights(path) if str(path).endswith(".safetensors") else load_checkpoint(path)


# ---- golden vectors --------------------------------------------------------------------------
def _np(a) -> list:
    if isinstance(a, torch.Tensor):
        a = a.detach().cpu().numpy()
    return np.asarray(a).tolist()


def _polyline(a) -> list:
    return [] if a is None else np.asarray(a, dtype=np.float64).reshape(-1, 2).tolist()


def scene_record(scenario: Scenario, t_now: float) -> dict:
    lanelets = []
    for l in scenario.lanelets:
        lanelets.append(dict(
            id=int(l.id), centerline=_polyline(l.centerline), left_bound=_polyline(l.left_bound),
            right_bound=_polyline(l.right_bound), width=None if math.isnan(l.width) else float(l.width),
            predecessors=[int(i) for i in l.predecessors], successors=[int(i) for i in l.successors],
            left_neighbors=[int(i) for i in l.left_neighbors],
            right_neighbors=[int(i) for i in l.right_neighbors]))
    agents = []
    for t in scenario.tracks:
        xy = np.asarray(t.xy, dtype=np.float64).reshape(-1, 2)
        v = np.asarray(t.vxy, dtype=np.float64).reshape(-1, 2)
        agents.append(dict(id=int(t.id), cls=t.cls, length=float(t.length), width=float(t.width),
                           t=_np(t.t), x=_np(xy[:, 0]), y=_np(xy[:, 1]), yaw=_np(t.yaw),
                           vx=_np(v[:, 0]), vy=_np(v[:, 1]),
                           valid=[bool(b) for b in np.asarray(t.valid)]))
    return dict(lanelets=lanelets, agents=agents, current_time=float(t_now))


def scenario_from_record(record: Mapping, name: str = "golden") -> Scenario:
    """The inverse of scene_record (replaying a golden file)."""
    from .datasets.scene import Lanelet, Track

    def poly(a):
        return np.asarray(a, dtype=np.float64).reshape(-1, 2) if a else None

    lanelets = [Lanelet(id=l["id"], centerline=np.asarray(l["centerline"], dtype=np.float64).reshape(-1, 2),
                        left_bound=poly(l["left_bound"]), right_bound=poly(l["right_bound"]),
                        width=float("nan") if l["width"] is None else l["width"],
                        predecessors=l["predecessors"], successors=l["successors"],
                        left_neighbors=l["left_neighbors"], right_neighbors=l["right_neighbors"])
                for l in record["lanelets"]]
    tracks = [Track(id=a["id"], cls=a["cls"], t=np.asarray(a["t"]),
                    xy=np.stack([a["x"], a["y"]], axis=1).reshape(-1, 2), yaw=np.asarray(a["yaw"]),
                    vxy=np.stack([a["vx"], a["vy"]], axis=1).reshape(-1, 2),
                    valid=np.asarray(a["valid"], dtype=bool), length=a["length"], width=a["width"])
              for a in record["agents"]]
    return Scenario(dataset="golden", name=name, lanelets=lanelets, tracks=tracks)


@torch.no_grad()
def torch_reference(model: GOHOME, featurizer: Featurizer, sample: Sample) -> dict:
    """Features, activations, heatmap, end points and trajectories of one sample (torch)."""
    model.eval()
    feats = featurizer.featurize(sample)
    batch = collate([feats])
    out = model(batch)
    heat = out["heatmap"][0].numpy()
    ends = model_end_points(model, heat)
    end_xy = torch.tensor([[[e["x"], e["y"]] for e in ends]], dtype=torch.float32).reshape(1, -1, 2)
    traj = model.complete(batch["target_hist"], end_xy)[0].numpy() if ends else np.zeros((0, model.future_steps, 2))
    top = out["top_lanes"][0]
    k = int((top >= 0).sum())
    nl, na = len(feats["lane_piece"]), len(feats["agent_ids"])
    hw = model.h * model.w
    return dict(
        features=feats,
        activations=dict(
            lane_enc=out["lane_enc"][0, :nl].numpy(), graph1=out["graph1"][0, :nl].numpy(),
            agent_enc=out["agent_enc"][0, :na].numpy(), agents=out["agents"][0, :na].numpy(),
            graph2=out["graph2"][0, :nl].numpy(), lane_scores=out["lane_scores"][0, :nl].numpy(),
            top_lanes=top[:k].numpy(),
            cell_geom=out["cell_geom"][0, :k].reshape(k * hw, -1).numpy(),
            cell_pixel=out["cell_pixel"][0, :k].reshape(-1).numpy(),
            cell_feats=out["cell_feats"][0, :k].reshape(k * hw, -1).numpy(),
            cell_prob=out["cell_prob"][0, :k].reshape(-1).numpy()),
        heatmap=heat, end_points=ends, trajectories=traj)


def write_golden(model: GOHOME, weights_path: str, golden_path: str, scenario: Scenario,
                 sample: Sample) -> dict:
    ref = torch_reference(model, Featurizer(model.cfg), sample)
    f = ref["features"]
    heat = ref["heatmap"]
    support = np.flatnonzero(heat)
    record = dict(
        format=GOLDEN_FORMAT,
        weights=os.path.relpath(os.path.abspath(weights_path), os.path.dirname(os.path.abspath(golden_path))),
        config=model.cfg,
        scene=scene_record(scenario, sample.t_now), target_id=int(sample.target_id),
        t_now=float(sample.t_now),
        features=dict(
            frame=_np(f["frame"]), lane_points=_np(f["lane_points"]), lane_piece=_np(f["lane_piece"]),
            relations=[_np(r) for r in f["relations"]], agent_feats=_np(f["agent_feats"]),
            agent_ids=_np(f["agent_ids"]), target_hist=_np(f["target_hist"])),
        activations={k: _np(v) for k, v in ref["activations"].items()},
        heatmap=dict(rows=model.grid.rows, cols=model.grid.cols, support=_np(support),
                     values=_np(heat[support])),
        end_points=ref["end_points"],
        trajectories=_np(ref["trajectories"]),
        tolerances=dict(activations=1e-4, heatmap=1e-4, end_point_cells=1, trajectory_m=1e-3),
    )
    Path(golden_path).parent.mkdir(parents=True, exist_ok=True)
    with open(golden_path, "w") as fh:
        json.dump(record, fh)
    return record


def golden_sample(spec: str, cfg: Mapping, index: int = 0):
    scenarios = load_source(spec)
    samples = enumerate_samples(scenarios, cfg, stride=10)
    featurizer = Featurizer(cfg)
    usable = []
    for s in samples:
        try:
            f = featurizer.featurize(s, with_cells=False)
        except _core.InputError:
            continue
        if len(f["lane_piece"]):
            usable.append(s)
        if len(usable) > index:
            break
    if len(usable) <= index:
        raise RuntimeError(f"golden scene '{spec}' has no usable sample #{index}")
    return usable[index].scenario, usable[index]


def main(argv: Optional[Sequence[str]] = None) -> int:
    p = argparse.ArgumentParser(prog="gohome-export", description=__doc__,
                                formatter_class=argparse.RawDescriptionHelpFormatter)
    src = p.add_mutually_exclusive_group(required=True)
    src.add_argument("--checkpoint", help="training checkpoint (gohome-train)")
    src.add_argument("--random-seed", type=int, help="export an untrained model (torch init)")
    p.add_argument("--model", nargs="*", default=[], help="with --random-seed: ModelConfig key=value")
    p.add_argument("--set", nargs="*", default=[], metavar="KEY=VALUE", dest="settings",
                   help=f"inference settings chosen after training, written into the file's config "
                        f"(only {', '.join(sorted(INFERENCE_KEYS))})")
    p.add_argument("--out", required=True, help="weights file (.safetensors)")
    p.add_argument("--golden", help="also write a golden-vector JSON file")
    p.add_argument("--golden-scene", default="synthetic:scenes=1,seed=0,layouts=intersection4",
                   help="data source spec of the golden scene (its first usable sample is used)")
    p.add_argument("--golden-sample", type=int, default=0)
    args = p.parse_args(argv)

    import yaml
    if args.checkpoint:
        model = load_checkpoint(args.checkpoint)
    else:
        overrides = {}
        for item in args.model:
            k, _, v = item.partition("=")
            overrides[k] = yaml.safe_load(v)
        torch.manual_seed(args.random_seed)
        model = GOHOME(model_config(overrides))
    if args.settings:
        settings = {}
        for item in args.settings:
            k, sep, v = item.partition("=")
            if not sep or k not in INFERENCE_KEYS:
                p.error(f"--set {item!r}: expected KEY=VALUE with KEY one of {sorted(INFERENCE_KEYS)}")
            settings[k] = yaml.safe_load(v)
        model = with_settings(model, settings)
    export_weights(model, args.out)
    # Read back through the C++ reader: the file is only done when the core accepts it.
    _core.Model(_core.WeightsFile.load(args.out))
    print(f"wrote {args.out}")
    if args.golden:
        scenario, sample = golden_sample(args.golden_scene, model.cfg, args.golden_sample)
        write_golden(model, args.out, args.golden, scenario, sample)
        print(f"wrote {args.golden} ({sample.sample_id})")
    return 0


if __name__ == "__main__":
    sys.exit(main())
