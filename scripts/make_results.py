#!/usr/bin/env python3
"""Regenerates docs/results.md (and its figures in docs/img/): the bundled model(s) with the C++
and the torch backend, their ensemble, and the constant-velocity and lane-following baselines,
on the validation split of gohome_training.datasets.splits (never seen in training).

    source scripts/env.sh
    python scripts/make_results.py [--models models/gohome_interaction.safetensors ...]
        [--runs models/runs/...] [--stride 10] [--out docs/results.md]
"""
from __future__ import annotations

import argparse
import json
import time
from pathlib import Path
from typing import Dict, List, Sequence

import numpy as np

from gohome_training.datasets.samples import WindowSpec, enumerate_samples
from gohome_training.datasets.splits import (COMMONROAD_VAL_EVERY, EP0_TRAIN_END, EP0_VAL_START,
                                             commonroad_files, data_root, load_split)
from gohome_training.evaluate import COLUMNS, evaluate
from gohome_training.metrics.displacement import MISS_THRESHOLD_M as MISS_THRESHOLD
from gohome_training.predict import BaselineBackend, CppBackend, TorchBackend

ROOT = Path(__file__).resolve().parents[1]


def predict_all(backend, scenarios, spec: WindowSpec, classes) -> Dict:
    preds = {}
    for sc in scenarios:
        samples = enumerate_samples(sc, spec, require_future=True, classes=classes)
        if not samples:
            continue
        for p in backend.predict(sc, samples):
            preds[(sc.dataset, p.sample.sample_id, p.sample.target_id)] = (p.modes, p.probs)
    return preds


def classify_by_motion(scenarios, spec: WindowSpec, classes, cfg, parked_speed: float):
    """Per target key: "moving", or "stationary" when its speed at t_now is below parked_speed
    (the threshold of the C++ Predictor's parked rule), and its distance to the nearest lane as the
    Predictor measures it (LaneGraph.distance_to_nearest_lane)."""
    from gohome_training import _core, core
    part, distance = {}, {}
    for sc in scenarios:
        graph = _core.LaneGraph.build(core.to_core_lanelets(sc.lanelets), cfg)
        tracks = {tr.id: tr for tr in sc.tracks}
        for s in enumerate_samples(sc, spec, require_future=True, classes=classes):
            key = (sc.dataset, s.sample_id, s.target_id)
            tr = tracks[s.target_id]
            i = int(np.argmin(np.abs(np.asarray(tr.t) - s.t_now)))
            speed = float(np.linalg.norm(np.asarray(tr.vxy)[i]))
            part[key] = "moving" if speed >= parked_speed else "stationary"
            distance[key] = graph.distance_to_nearest_lane(*map(float, np.asarray(tr.xy)[i]))
    return part, distance


def table(rows: List[tuple]) -> str:
    out = ["| backend | dataset | k | targets | " + " | ".join(c[1] for c in COLUMNS) + " |",
           "|---|---|---|---|" + "---|" * len(COLUMNS)]
    for name, result in rows:
        for ds, by_k in result["datasets"].items():
            for kname, m in by_k.items():
                out.append(f"| {name} | {ds} | {kname[2:]} | {m['count']} | " +
                           " | ".join(f"{m[c[0]]:.3f}" for c in COLUMNS) + " |")
    return "\n".join(out)


def plot_curves(run_dirs: Sequence[Path], out: Path) -> bool:
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, axes = plt.subplots(1, 3, figsize=(13, 3.6))
    any_run = False
    for run in run_dirs:
        f = run / "metrics.jsonl"
        if not f.exists():
            continue
        rows = [json.loads(line) for line in f.read_text().splitlines() if line.strip()]
        ep = [r["epoch"] for r in rows]
        axes[0].plot(ep, [r["train/loss"] for r in rows], label=f"{run.name} train")
        axes[0].plot(ep, [r["val/loss"] for r in rows], "--", label=f"{run.name} val")
        axes[1].plot(ep, [r["train/heatmap"] for r in rows], label=f"{run.name} train")
        axes[1].plot(ep, [r["val/heatmap"] for r in rows], "--", label=f"{run.name} val")
        axes[2].plot(ep, [r["val/minFDE6"] for r in rows], label=f"{run.name} val minFDE6")
        any_run = True
    if not any_run:
        plt.close(fig)
        return False
    for ax, title in zip(axes, ("total loss", "heatmap focal loss", "val minFDE6 (m)")):
        ax.set_title(title)
        ax.set_xlabel("epoch of the run")
        ax.set_yscale("log")   # the first epoch is orders of magnitude above the rest
        ax.legend(fontsize=7)
    fig.tight_layout()
    out.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(out, dpi=110)
    plt.close(fig)
    return True


def plot_heatmaps(weights: Path, scenarios, spec: WindowSpec, classes, out: Path, n: int = 4) -> bool:
    """A few validation samples: lanes, history, heatmap (log scale), K trajectories, ground truth."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from gohome_training import _core, core
    from gohome_training.datasets.samples import ground_truth

    predictor = _core.Predictor([str(weights)], [])
    cfg = predictor.config
    opts = _core.PredictOptions()
    opts.return_heatmap = True
    picks = []
    for sc in scenarios:
        samples = enumerate_samples(sc, spec, require_future=True, classes=classes)
        if samples:
            picks.append((sc, samples[len(samples) // 2]))
        if len(picks) >= n:
            break
    if not picks:
        return False
    fig, axes = plt.subplots(1, len(picks), figsize=(4.2 * len(picks), 4.4))
    axes = np.atleast_1d(axes)
    for ax, (sc, s) in zip(axes, picks):
        predictor.set_map(core.to_core_lanelets(sc.lanelets))
        p = predictor.predict(core.to_core_agents(sc.tracks), s.t_now, [s.target_id], opts)[0]
        fx, fy, fyaw = p.frame.x, p.frame.y, p.frame.yaw
        c, si = np.cos(fyaw), np.sin(fyaw)

        def local(xy):
            d = np.asarray(xy, float) - [fx, fy]
            return np.stack([c * d[:, 0] + si * d[:, 1], -si * d[:, 0] + c * d[:, 1]], 1)

        for ln in sc.lanelets:
            if len(ln.centerline) > 1:
                q = local(ln.centerline)
                ax.plot(q[:, 0], q[:, 1], color="0.8", lw=0.8)
        if p.heatmap is not None:
            g = p.heatmap.geometry
            img = np.asarray(p.heatmap.values).reshape(g.rows, g.cols)
            ext = (g.origin_x, g.origin_x + g.cols * g.resolution, g.origin_y, g.origin_y + g.rows * g.resolution)
            ax.imshow(np.log10(img + 1e-4), origin="lower", extent=ext, cmap="magma", alpha=0.85,
                      vmin=-4, vmax=0)
        tr = next(t for t in sc.tracks if t.id == s.target_id)
        hist = tr.valid & (tr.t <= s.t_now + 1e-6) & (tr.t >= s.t_now - (cfg.hist_steps - 1) * cfg.dt - 1e-6)
        ax.plot(*local(tr.xy[hist]).T, color="cyan", lw=2, label="history")
        gt = ground_truth(s, int(cfg.future_steps))
        if gt is not None:
            ax.plot(*local(gt.xy).T, color="lime", lw=2, label="ground truth")
        for m in p.modes:
            q = local(m.points)
            ax.plot(q[:, 0], q[:, 1], color="white", lw=1.0 + 3 * m.probability)
        ax.set_xlim(-20, 50)
        ax.set_ylim(-35, 35)
        ax.set_title(f"{sc.dataset}: {s.sample_id}" + (" (fallback)" if p.fallback else ""), fontsize=7)
        ax.set_aspect("equal")
    axes[0].legend(fontsize=7, loc="lower left")
    fig.tight_layout()
    out.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(out, dpi=110)
    plt.close(fig)
    return True


def error_sources(weights: Path, parts: Dict[str, list], spec: WindowSpec, classes) -> List[dict]:
    """Where the K-mode end-point error comes from, per part of the data (torch model, its own
    settings): the network's minFDE; the same with the ground-truth lanes forced into the top-k
    (the lane ranking's share); the sampler on the training target itself, the Gaussian around the
    ground truth (the floor of pixels and sampler); whether the ground truth lies in the heatmap's
    support; and the share of the heatmap's mass within the miss threshold of it."""
    import torch
    from gohome_training.core import Featurizer
    from gohome_training.data import collate
    from gohome_training.export import load_weights
    from gohome_training.losses.losses import DEFAULT_HEATMAP_SIGMA, gaussian_window
    from gohome_training.modules.gohome import model_end_points, nearest_end_distance

    model = load_weights(str(weights)).eval()
    cfg, grid = model.cfg, model.grid
    featurizer = Featurizer(cfg)
    centers = grid.centers()
    centers_t = torch.as_tensor(centers, dtype=torch.float32)
    half_pixel = grid.resolution / np.sqrt(2.0)

    def min_fde(heat, gt):
        return nearest_end_distance(model_end_points(model, heat), gt)

    out = []
    for name, scenarios in parts.items():
        rows, vehicles = [], []
        for sc in scenarios:
            for s in enumerate_samples(sc, spec, require_future=True, classes=classes):
                f = featurizer.featurize(s)
                if not (len(f["lane_piece"]) and f["gt_valid"].all()):
                    continue
                batch = collate([f])
                gt = f["gt_future"][-1].astype(float)
                with torch.no_grad():
                    o = model(batch)
                    forced = model(batch, lane_priority=2.0 * batch["lane_positive"].float())
                heat = o["heatmap"][0].numpy().astype(float)
                index, values = gaussian_window(batch["gt_pixel"], grid, DEFAULT_HEATMAP_SIGMA, centers_t)
                ideal = np.zeros(grid.pixels)
                ideal[index.numpy()] = values.numpy()
                d = np.hypot(centers[:, 0] - gt[0], centers[:, 1] - gt[1])
                support = heat > 0
                positive = set(np.flatnonzero(f["lane_positive"]).tolist())
                top = set(int(i) for i in o["top_lanes"][0] if i >= 0)
                rows.append((min_fde(heat, gt), min_fde(forced["heatmap"][0].numpy().astype(float), gt),
                             min_fde(ideal, gt), bool(support.any() and d[support].min() <= half_pixel),
                             bool(positive & top), float(heat[d <= MISS_THRESHOLD].sum() / max(heat.sum(), 1e-12))))
                vehicles.append(f"{sc.name}/{s.target_id}")
        if rows:
            out.append(summarize_error_rows(name, rows, vehicles))
    return out


def summarize_error_rows(name: str, rows: Sequence[tuple], vehicles: Sequence[str],
                         resamples: int = 2000, seed: int = 0) -> dict:
    """rows: per window (minFDE, minFDE with the ground-truth lanes forced in, minFDE on the
    training target, ground truth in the support, a ground-truth lane in the top-k, heatmap mass
    share within the miss threshold); vehicles: the window's vehicle. The 95 % intervals of minFDE
    and MR resample whole vehicles (the windows of one vehicle are strongly correlated)."""
    a = np.asarray(rows, float)
    fde = a[:, 0]
    miss = fde > MISS_THRESHOLD
    _, group = np.unique(np.asarray(vehicles), return_inverse=True)
    n_groups = int(group.max()) + 1
    count = np.bincount(group, minlength=n_groups).astype(float)
    fde_sum = np.bincount(group, weights=fde, minlength=n_groups)
    miss_sum = np.bincount(group, weights=miss.astype(float), minlength=n_groups)
    pick = np.random.default_rng(seed).integers(0, n_groups, size=(resamples, n_groups))
    n = count[pick].sum(1)
    fde_ci = np.percentile(fde_sum[pick].sum(1) / n, [2.5, 97.5])
    mr_ci = np.percentile(miss_sum[pick].sum(1) / n, [2.5, 97.5])
    return dict(part=name, count=len(a), vehicles=n_groups, minFDE=float(fde.mean()),
                minFDE_ci=tuple(float(v) for v in fde_ci), median=float(np.median(fde)),
                over_threshold=float(miss.mean()), MR_ci=tuple(float(v) for v in mr_ci),
                share_over=float(fde[miss].sum() / fde.sum()),
                forced=float(a[:, 1].mean()), ideal=float(a[:, 2].mean()),
                in_support=float(a[:, 3].mean()), recall=float(a[:, 4].mean()), mass=float(a[:, 5].mean()))


def error_table(rows: List[dict], k: int) -> str:
    out = [f"| part | windows (vehicles) | minFDE{k} (95 % interval) | median | MR{k} (95 % interval) | share of the sum from misses | "
           f"minFDE{k}, ground-truth lanes forced into the top-k | minFDE{k}, sampler on the training "
           "target | ground truth in the support | a ground-truth lane in the top-k | heatmap mass "
           f"within {MISS_THRESHOLD:g} m of the ground truth |",
           "|---|---|---|---|---|---|---|---|---|---|---|"]
    for r in rows:
        lo, hi = r["minFDE_ci"]
        mlo, mhi = r["MR_ci"]
        out.append(f"| {r['part']} | {r['count']} ({r['vehicles']}) | {r['minFDE']:.3f} ({lo:.3f} to {hi:.3f}) | "
                   f"{r['median']:.3f} | {100 * r['over_threshold']:.1f} % ({100 * mlo:.1f} to {100 * mhi:.1f} %) | "
                   f"{100 * r['share_over']:.0f} % | {r['forced']:.3f} | "
                   f"{r['ideal']:.3f} | {100 * r['in_support']:.0f} % | {100 * r['recall']:.0f} % | "
                   f"{100 * r['mass']:.0f} % |")
    return "\n".join(out)


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--models", nargs="+", type=Path,
                    default=sorted((ROOT / "models").glob("gohome_interaction*.safetensors")))
    ap.add_argument("--runs", nargs="*", type=Path, default=sorted((ROOT / "models" / "runs").glob("*")),
                    help="training run dirs (with metrics.jsonl) for the curves; default: models/runs/*")
    ap.add_argument("--stride", type=int, default=10, help="steps between validation windows")
    ap.add_argument("--out", type=Path, default=ROOT / "docs" / "results.md")
    ap.add_argument("--no-torch", action="store_true", help="skip the torch backend")
    args = ap.parse_args()
    if not args.models:
        ap.error("no model: pass --models or bundle models/gohome_interaction*.safetensors")

    t0 = time.time()
    scenarios = load_split("val")
    probe = CppBackend([args.models[0]], [])
    cfg = probe.predictor.config
    spec = WindowSpec(hist_steps=int(cfg.hist_steps), future_steps=int(cfg.future_steps), stride=args.stride)
    classes = list(cfg.classes)

    rows = []
    for m in args.models:
        rows.append((f"GOHOME C++ `{m.name}`", evaluate(predict_all(CppBackend([m], []), scenarios, spec, classes),
                                                     scenarios, [1, 6], args.stride)))
    if not args.no_torch:
        rows.append((f"GOHOME torch `{args.models[0].name}`",
                     evaluate(predict_all(TorchBackend([args.models[0]], []), scenarios, spec, classes),
                              scenarios, [1, 6], args.stride)))
    if len(args.models) > 1:
        w = [1.0] * len(args.models)
        rows.append((f"ensemble of {len(args.models)} (C++)",
                     evaluate(predict_all(CppBackend(args.models, w), scenarios, spec, classes),
                              scenarios, [1, 6], args.stride)))
    for kind, name in (("cv", "constant velocity"), ("lane", "lane following")):
        rows.append((name, evaluate(predict_all(BaselineBackend(kind, int(cfg.future_steps)), scenarios, spec,
                                                classes), scenarios, [1, 6], args.stride)))

    # A city no training data comes from (Argoverse 2, Austin): the scenarios with a future.
    av2_dirs = sorted(p for p in (data_root() / "av2").glob("*") if p.is_dir())
    av2_rows, av2_parts, av2_count, av2_lane_distance = [], [], 0, {}
    if av2_dirs:
        from gohome_training import _core
        from gohome_training.datasets.registry import load
        from dataclasses import replace
        parked_speed = _core.PredictOptions().parked_speed  # the rule the C++ rows below run with
        av2, _ = load("av2", av2_dirs)
        # Every vehicle with a full history and future, not only AV2's focal and scored tracks.
        av2 = [replace(sc, target_ids=[]) for sc in av2]
        motion, lane_distance = classify_by_motion(av2, spec, classes, cfg, parked_speed)
        for key, part in motion.items():
            av2_lane_distance.setdefault(part, []).append(lane_distance[key])
        backends = [(f"GOHOME C++ `{m.name}`", CppBackend([m], [])) for m in args.models]
        if len(args.models) > 1:
            backends.append((f"ensemble of {len(args.models)} (C++)", CppBackend(args.models, [1.0] * len(args.models))))
        backends += [(name, BaselineBackend(kind, int(cfg.future_steps)))
                     for kind, name in (("cv", "constant velocity"), ("lane", "lane following"))]
        for name, backend in backends:
            preds = predict_all(backend, av2, spec, classes)
            av2_count = max(av2_count, len(preds))
            if preds:
                av2_rows.append((name, evaluate(preds, av2, [1, 6], args.stride)))
                for part in ("moving", "stationary"):
                    sub = {k: v for k, v in preds.items() if motion.get(k) == part}
                    if sub:
                        av2_parts.append((f"{name}, {part}", evaluate(sub, av2, [1, 6], args.stride)))

    # Training and validation part of the INTERACTION recording, with the same model and settings.
    ep0_parts = {f"EP0 training part (t <= {EP0_TRAIN_END:g} s)": load_split("train", parts=("interaction",)),
                 f"EP0 validation part (t >= {EP0_VAL_START:g} s)": [sc for sc in scenarios
                                                                   if sc.dataset == "interaction"]}
    sources = error_sources(args.models[0], ep0_parts, spec, classes)

    img = args.out.parent / "img"
    curves = plot_curves(args.runs, img / "training_curves.png")
    heat = plot_heatmaps(args.models[0], scenarios, spec, classes, img / "heatmaps_val.png")
    train_cr, val_cr = commonroad_files(data_root())
    text = [
        "# Results on the validation split",
        "",
        "Regenerated by `python scripts/make_results.py` (after `source scripts/env.sh`). "
        f"Took {time.time() - t0:.0f} s on this machine.",
        "",
        "Validation split (`gohome_training/datasets/splits.py`, never used for training):",
        f"- INTERACTION DR_USA_Intersection_EP0, recording `vehicle_tracks_000.csv`, t >= {EP0_VAL_START} s "
        f"(training uses t <= {EP0_TRAIN_END} s);",
        f"- CommonRoad NGSIM, every {COMMONROAD_VAL_EVERY}th file: " + ", ".join(f.stem for f in val_cr) + ".",
        "",
        f"Windows: 1 s history + 3 s future at 10 Hz, one every {args.stride} steps, targets of the model's "
        f"classes ({', '.join(classes)}). Metrics: docs/metrics.md (minADE over modes; ADE@minFDE as "
        "Argoverse; MR at 2 m; INTERACTION's MR).",
        "",
        table(rows),
        "",
    ]
    if len(sources) == 2:
        tr, va = sources
        text += [f"## Where the error comes from (INTERACTION, `{args.models[0].name}`, torch)", "",
                 f"Windows every {args.stride} steps of both parts of the EP0 recording, the model's "
                 f"own settings (top_k {int(cfg.top_k)}, radius {float(cfg.sampler_radius):g} m, "
                 f"{int(cfg.sampler_mean_shift_steps)} mean-shift steps). "
                 "Misses: end-point error above "
                 f"{MISS_THRESHOLD:g} m. The training target is the Gaussian of the focal loss "
                 "(docs/architecture.md, Training). The 95 % intervals resample whole vehicles "
                 "(2000 bootstrap draws): they show how far a number on so few vehicles can move by "
                 "chance. The validation part is the same set of windows as the INTERACTION rows of "
                 "the first table.", "",
                 error_table(sources, int(cfg.num_modes)), "",
                 f"- Training against validation part: minFDE{int(cfg.num_modes)} {tr['minFDE']:.2f} m "
                 f"against {va['minFDE']:.2f} m. " + (
                     "The model does no better on windows it was trained on: the gap to the target "
                     "is not overfitting." if tr["minFDE"] > 0.9 * va["minFDE"] else
                     f"The training windows are {100 * (1 - tr['minFDE'] / va['minFDE']):.0f} % better: "
                     "part of the error is overfitting."),
                 f"- Lane ranking: a lane holding the ground truth is in the top-k in "
                 f"{100 * va['recall']:.0f} % of the validation windows; forcing those lanes in gives "
                 f"{va['forced']:.3f} m (against {va['minFDE']:.3f} m).",
                 f"- Support, pixels and sampler: the ground truth lies in the heatmap's support (within "
                 f"half a pixel diagonal of a support pixel's centre) in {100 * va['in_support']:.0f} % of "
                 f"the validation windows, and the sampler run on the training target itself gets "
                 f"{va['ideal']:.3f} m.",
                 f"- Spread: median {va['median']:.2f} m, the misses make {100 * va['share_over']:.0f} % "
                 f"of the sum, and on average {100 * va['mass']:.0f} % of the heatmap's mass lies "
                 f"within {MISS_THRESHOLD:g} m of the ground truth. What this points to: "
                 "models/MODEL_CARD.md, Limits.", ""]
    if av2_rows:
        text += ["## A city never seen in training: Argoverse 2", "",
                 f"The AV2 scenarios with a ground-truth future in `../shared/data/av2` "
                 f"({', '.join(p.name[:8] for p in av2_dirs)}; test-split scenarios without a future "
                 f"are skipped), {av2_count} targets: every vehicle with a full 1 s history and 3 s "
                 "future at the scenario's current time (4.9 s), scored on the model's horizon (AV2's own task is 5 s + 6 s). Far too few "
                 "targets for a conclusion; it shows the model runs on a new map format and city.", "",
                 table(av2_rows), "",
                 f"The same targets split by their speed at the current time (stationary: below "
                 f"`parked_speed`, {parked_speed:g} m/s). Distance from the target to the nearest "
                 "resampled lane point at the current time (as the Predictor measures it), median "
                 "(min to max): " + "; ".join(
                     f"{part} {np.median(d):.2f} m ({np.min(d):.2f} to {np.max(d):.2f}, n={len(d)})"
                     for part, d in sorted(av2_lane_distance.items())) + ". "
                 f"The lane rasters reach {float(cfg.raster_width) / 2:g} m to each side of a "
                 "centreline (raster_width), and they hold all of the heatmap's support: the network "
                 "can only put the end points of a car parked at the kerb beyond that on a lane. The "
                 "C++ Predictor therefore gives a stationary target beyond that reach the physics "
                 "fallback, which keeps it in place (`config/predictor.yaml`, `PredictOptions`).", "",
                 table(av2_parts), ""]
    if curves:
        text += ["## Training curves", "",
                 "Per run, log scale. Each fine-tuning run (finetune_s*) starts from the end of "
                 "stage1 (docs/training.md); the validation minFDE6 here is on the first "
                 "300 validation windows at the training default settings, so it is noisier than the "
                 "tables above.", "", "![training curves](img/training_curves.png)", ""]
    if heat:
        text += ["## Heatmap examples (validation)", "",
                 "Log-scale heatmap, history (cyan), ground truth (green), the K trajectories (white, "
                 "width by probability), target frame.", "", "![heatmaps](img/heatmaps_val.png)", ""]
    args.out.write_text("\n".join(text))
    print("\n".join(text))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
