#!/usr/bin/env python3
"""Regenerates docs/results.md (and its figures in docs/img/): the bundled model per INTERACTION
location on the whole-file validation split of gohome_training.datasets.splits (never seen in
training), next to the previous models, constant velocity and lane following; the old EP0 rows
(with the torch backend too), CommonRoad, Argoverse 2 zero-shot, where the error comes from
(training files against validation files) and the learning curve.

    source scripts/env.sh
    python scripts/make_results.py [--models models/gohome_interaction.safetensors ...]
        [--previous models/previous/gohome_interaction10_laneframe.safetensors ...]
        [--runs models/runs/interaction10_laneframe models/runs/interaction10_sublanes] [--stride 50] [--windows 1500] [--out docs/results.md]
"""
from __future__ import annotations

import argparse
import json
import time
from dataclasses import replace
from pathlib import Path
from typing import Dict, List, Sequence

import numpy as np

from gohome_training.datasets.samples import WindowSpec, scenario_samples
from gohome_training.datasets.splits import (COMMONROAD_VAL_EVERY, EP0_VAL_START, commonroad_files,
                                             data_root, interaction_files, load_ep0_validation,
                                             load_split)
from gohome_training.evaluate import COLUMNS, evaluate
from gohome_training.metrics.displacement import MISS_THRESHOLD_M as MISS_THRESHOLD
from gohome_training.predict import BaselineBackend, CppBackend, TorchBackend

ROOT = Path(__file__).resolve().parents[1]
# The models the bundled one replaced, newest first: rows beside it in the tables.
PREVIOUS_MODELS = [ROOT / "models" / "previous" / n for n in
                   ("gohome_interaction10_sublanes_ep20.safetensors", "gohome_interaction10_laneframe.safetensors",
                    "gohome_interaction10_target.safetensors",
                    "gohome_interaction_ep0.safetensors")]


def predict_all(backend, scenarios, spec: WindowSpec, classes) -> Dict:
    preds = {}
    for sc in scenarios:
        samples = scenario_samples(sc, spec, require_future=True, classes=classes)
        if not samples:
            continue
        for p in backend.predict(sc, samples):
            preds[(sc.dataset, p.sample.sample_id, p.sample.target_id)] = (p.modes, p.probs)
    return preds


def classify_by_motion(scenarios, spec: WindowSpec, classes, cfg, parked_speed: float):
    """Per target key: "moving", or "stationary" when its speed at t_now is below parked_speed
    (the threshold of the C++ Predictor's parked rule), and its distance to the nearest lane as the
    Predictor measures it (LaneGraph.distance_to_nearest_lane)."""
    from gohome_training import _core, featurizer
    part, distance = {}, {}
    for sc in scenarios:
        graph = _core.LaneGraph.build(featurizer.to_core_lanelets(sc.lanelets), cfg)
        tracks = {tr.id: tr for tr in sc.tracks}
        for s in scenario_samples(sc, spec, require_future=True, classes=classes):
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
    """The heatmap focal loss (Eq. 1, pixel mean, whatever loss.heatmap_reduction trained it) on
    training and validation, and validation minFDE6, against windows seen. The runs are stages of
    one training, in order: each is drawn from where the one before it ended."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, axes = plt.subplots(1, 2, figsize=(10, 3.6))
    any_run = False
    offset = 0.0
    later: List[float] = []  # losses after each run's first epoch, which starts far above the rest
    for run in run_dirs:
        f = run / "metrics.jsonl"
        if not f.exists():
            continue
        rows = [json.loads(line) for line in f.read_text().splitlines() if line.strip()]
        rows = [r for r in rows if "train/samples_seen" in r]
        if not rows:
            continue
        seen = [offset + r["train/samples_seen"] / 1e3 for r in rows]
        axes[0].plot(seen, [r["train/heatmap"] for r in rows], "o-", ms=3, label=f"{run.name} train")
        if "val/heatmap" in rows[0]:
            axes[0].plot(seen, [r["val/heatmap"] for r in rows], "s--", ms=3, label=f"{run.name} val")
        if "val/minFDE6" in rows[0]:
            axes[1].plot(seen, [r["val/minFDE6"] for r in rows], "o-", ms=3, label=f"{run.name} val minFDE6")
        later += [r[k] for r in rows[1:] for k in ("train/heatmap", "val/heatmap") if k in r]
        offset = seen[-1]
        any_run = True
    if not any_run:
        plt.close(fig)
        return False
    if later:
        axes[0].set_ylim(0.95 * min(later), 1.1 * max(later))
    for ax, title in zip(axes, ("heatmap focal loss (Eq. 1, pixel mean)", "validation minFDE6 (m)")):
        ax.set_title(title)
        ax.set_xlabel("training windows seen (thousands)")
        ax.grid(alpha=0.3)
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
    from gohome_training import _core, featurizer
    from gohome_training.datasets.samples import ground_truth

    predictor = _core.Predictor([str(weights)], [])
    cfg = predictor.config
    opts = _core.PredictOptions()
    opts.return_heatmap = True
    picks = []
    for sc in scenarios:
        samples = scenario_samples(sc, spec, require_future=True, classes=classes)
        if samples:
            picks.append((sc, samples[len(samples) // 2]))
        if len(picks) >= n:
            break
    if not picks:
        return False
    fig, axes = plt.subplots(1, len(picks), figsize=(4.2 * len(picks), 4.4))
    axes = np.atleast_1d(axes)
    for ax, (sc, s) in zip(axes, picks):
        predictor.set_map(featurizer.to_core_lanelets(sc.lanelets))
        p = predictor.predict(featurizer.to_core_agents(sc.tracks), s.t_now, [s.target_id], opts)[0]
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


def error_sources(weights: Path, parts: Dict[str, object], windows: int) -> List[dict]:
    """Where the K-mode end-point error comes from, per part (a dataset without raster cells, e.g.
    the INTERACTION training and validation files from the feature cache), on `windows` of its
    windows evenly spaced (torch model, its own settings):
    the network's minFDE; the same with the ground-truth lanes forced into the top-k (the lane
    ranking's share); the sampler on the training target itself, the Gaussian around the ground
    truth (the floor of pixels and sampler); whether the ground truth lies in the heatmap's support;
    and the share of the heatmap's mass within the miss threshold of it."""
    import torch
    from gohome_training import _core
    from gohome_training.featurizer import to_core_config
    from gohome_training.data import collate
    from gohome_training.export import load_weights
    from gohome_training.feature_cache import cells_for_top_lanes, evenly_spaced_indices
    from gohome_training.losses.losses import DEFAULT_HEATMAP_SIGMA, gaussian_window
    from gohome_training.modules.gohome import model_end_points, nearest_end_distance

    model = load_weights(str(weights)).eval()
    cfg, grid = model.cfg, model.grid
    fz = _core.Featurizer(to_core_config(cfg))
    centers = grid.centers()
    centers_t = torch.as_tensor(centers, dtype=torch.float32)
    half_pixel = grid.resolution / np.sqrt(2.0)

    def min_fde(heat, gt):
        return nearest_end_distance(model_end_points(model, heat), gt)

    out = []
    for name, ds in parts.items():
        rows, vehicles = [], []
        indices = evenly_spaced_indices(len(ds), windows)
        for b0 in range(0, len(indices), 32):
            idx = indices[b0:b0 + 32]
            batch = collate([ds[i] for i in idx])
            cells = lambda top: cells_for_top_lanes(fz, ds.lane_graph, batch, top)  # noqa: E731
            with torch.no_grad():
                o = model(batch, None, cells)
                forced = model(batch, 2.0 * batch["lane_positive"], cells)
            for j, i in enumerate(idx):
                gt = batch["gt_future"][j, -1].numpy().astype(float)
                heat = o["heatmap"][j].numpy().astype(float)
                index, values = gaussian_window(batch["gt_pixel"][j:j + 1], grid, DEFAULT_HEATMAP_SIGMA, centers_t)
                ideal = np.zeros(grid.pixels)
                ideal[index.numpy()] = values.numpy()
                d = np.hypot(centers[:, 0] - gt[0], centers[:, 1] - gt[1])
                support = heat > 0
                positive = set(np.flatnonzero(batch["lane_positive"][j].numpy() > 0).tolist())
                top = set(int(t) for t in o["top_lanes"][j] if t >= 0)
                rows.append((min_fde(heat, gt), min_fde(forced["heatmap"][j].numpy().astype(float), gt),
                             min_fde(ideal, gt), bool(support.any() and d[support].min() <= half_pixel),
                             bool(positive & top), float(heat[d <= MISS_THRESHOLD].sum() / max(heat.sum(), 1e-12))))
                vehicles.append(ds.vehicle_of(i))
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


POOLED = "all locations, pooled"
LOCATION_COLUMNS = [("minADE", "minADE6", 6), ("minFDE", "minFDE6", 6), ("MR", "MR6 (2 m)", 6),
                    ("MR_interaction", "MR6 (INTERACTION)", 6), ("minFDE", "minFDE1", 1),
                    ("brier_minFDE", "brier-minFDE6", 6)]


def vehicles_of(preds: Dict) -> int:
    """Distinct vehicles among the predicted windows: (recording, track id) of each windowed
    sample id `<recording>/<track id>/<step>`."""
    return len({(key[1].rsplit("/", 2)[0], key[2]) for key in preds})


def pooled(results: Sequence[dict]) -> dict:
    """Count-weighted means of several evaluate() results of one dataset (every metric is a mean)."""
    out: Dict[str, Dict[str, float]] = {}
    for kname in ("k=1", "k=6"):
        parts = [r["datasets"]["interaction"][kname] for r in results if "interaction" in r["datasets"]]
        n = sum(p["count"] for p in parts)
        out[kname] = {key: (sum(p[key] * p["count"] for p in parts) / n if n else float("nan"))
                      for key in parts[0] if key != "count"} if parts else {}
        out[kname]["count"] = n
    return out


def location_table(by_backend: Dict[str, Dict[str, tuple]], locations: Sequence[str]) -> str:
    names = list(by_backend)
    out = ["| location | vehicles | windows | backend | " + " | ".join(c[1] for c in LOCATION_COLUMNS) + " |",
           "|---|---|---|---|" + "---|" * len(LOCATION_COLUMNS)]
    for loc in list(locations) + [POOLED]:
        for name in names:
            if loc not in by_backend[name]:
                continue
            metrics, vehicles = by_backend[name][loc]
            cells = []
            for key, _, k in LOCATION_COLUMNS:
                m = metrics.get(f"k={k}", {})
                cells.append(f"{m[key]:.3f}" if key in m else "-")
            out.append(f"| {loc} | {vehicles} | {metrics['k=6']['count']} | {name} | " + " | ".join(cells) + " |")
    return "\n".join(out)


def parse_args():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--models", nargs="+", type=Path, default=[ROOT / "models" / "gohome_interaction.safetensors"])
    ap.add_argument("--previous", nargs="*", type=Path, default=PREVIOUS_MODELS,
                    help="the models the bundled one replaced, newest first, for comparison (each skipped "
                         "when absent)")
    ap.add_argument("--runs", nargs="*", type=Path, default=[ROOT / "models" / "runs" / n for n in
                                                     ("interaction10_laneframe", "interaction10_sublanes")],
                    help="training run dirs (with metrics.jsonl) for the learning curve")
    ap.add_argument("--stride", type=int, default=50,
                    help="steps between the validation windows of the location table (50: one every 5 s)")
    ap.add_argument("--windows", type=int, default=1500,
                    help="windows of each of the training and validation files for the error breakdown")
    ap.add_argument("--locations", nargs="+", default=None,
                    help="INTERACTION locations to report (default: every location with validation files)")
    ap.add_argument("--out", type=Path, default=ROOT / "docs" / "results.md")
    ap.add_argument("--no-torch", action="store_true", help="skip the torch backend (EP0 rows)")
    args = ap.parse_args()
    missing = [m for m in args.models if not m.exists()]
    if missing:
        ap.error(f"no such model: {', '.join(map(str, missing))}")
    return args


def make_backends(args, future: int) -> List[tuple]:
    """(row name, factory) of every backend of the tables: the models, their ensemble, the
    previous model and the two baselines."""
    backends = [(f"GOHOME `{m.name}`", lambda m=m: CppBackend([m], [])) for m in args.models]
    if len(args.models) > 1:
        backends.append((f"ensemble of {len(args.models)}", lambda: CppBackend(args.models, [1.0] * len(args.models))))
    for prev in args.previous:
        if prev.exists():
            backends.append((f"previous model `{prev.name}`", lambda prev=prev: CppBackend([prev], [])))
    backends += [("constant velocity", lambda: BaselineBackend("cv", future)),
                 ("lane following", lambda: BaselineBackend("lane", future))]
    return backends


def interaction_results(backends, locations, spec: WindowSpec, classes, stride: int, t0: float,
                        split: str = "val") -> Dict:
    """{backend: {location or POOLED: (interaction metrics, vehicles)}} on the split's files."""
    by_backend: Dict[str, Dict[str, tuple]] = {name: {} for name, _ in backends}
    for loc in locations:
        scenarios = load_split(split, parts=("interaction",), locations=[loc])
        for name, make in backends:
            preds = predict_all(make(), scenarios, spec, classes)
            by_backend[name][loc] = (evaluate(preds, scenarios, [1, 6], stride), vehicles_of(preds))
        print(f"{loc} done ({time.time() - t0:.0f} s)", flush=True)
    for name in by_backend:
        results = [by_backend[name][loc][0] for loc in locations]
        by_backend[name] = {loc: (by_backend[name][loc][0]["datasets"]["interaction"], by_backend[name][loc][1])
                            for loc in locations}
        by_backend[name][POOLED] = (pooled(results), sum(by_backend[name][loc][1] for loc in locations))
    return by_backend


def commonroad_and_ep0_rows(backends, args, spec: WindowSpec, classes, root: Path):
    """Rows of the CommonRoad validation files, and of the old EP0 validation scene (the last 36 s
    of the EP0 sample, every 1 s, as in the earlier results) with the torch backend as well."""
    future = spec.future_steps
    cr = load_split("val", parts=("commonroad",))
    cr_spec = WindowSpec(hist_steps=spec.hist_steps, future_steps=future, stride=args.stride)
    rows_cr = [(name, evaluate(predict_all(make(), cr, cr_spec, classes), cr, [1, 6], args.stride))
               for name, make in backends]
    ep0 = load_ep0_validation(root)
    ep0_spec = WindowSpec(hist_steps=spec.hist_steps, future_steps=future, stride=10)
    ep0_backends = list(backends)
    if not args.no_torch:
        ep0_backends.insert(1, (f"GOHOME torch `{args.models[0].name}`", lambda: TorchBackend([args.models[0]], [])))
    rows_ep0 = [(name, evaluate(predict_all(make(), ep0, ep0_spec, classes), ep0, [1, 6], 10))
                for name, make in ep0_backends]
    return rows_cr, rows_ep0


class Av2Results:
    def __init__(self, dirs: List[Path]):
        self.dirs = dirs
        self.rows: List[tuple] = []
        self.parts: List[tuple] = []  # the rows split into moving and stationary
        self.count = 0
        self.lane_distance: Dict[str, list] = {}
        self.parked_speed = 0.0


def av2_results(backends, root: Path, spec: WindowSpec, classes, cfg) -> Av2Results:
    """A city no training data comes from (Argoverse 2, Austin): the scenarios with a future."""
    out = Av2Results(dirs=sorted(p for p in (root / "av2").glob("*") if p.is_dir()))
    if not out.dirs:
        return out
    from gohome_training import _core
    from gohome_training.datasets.registry import load
    av2_spec = WindowSpec(hist_steps=spec.hist_steps, future_steps=spec.future_steps, stride=10)
    out.parked_speed = _core.PredictOptions().parked_speed  # the rule the C++ rows below run with
    av2, _ = load("av2", out.dirs)
    # Every vehicle with a full history and future, not only AV2's focal and scored tracks.
    av2 = [replace(sc, target_ids=[]) for sc in av2]
    motion, lane_distance = classify_by_motion(av2, av2_spec, classes, cfg, out.parked_speed)
    for key, part in motion.items():
        out.lane_distance.setdefault(part, []).append(lane_distance[key])
    for name, make in backends:
        preds = predict_all(make(), av2, av2_spec, classes)
        out.count = max(out.count, len(preds))
        if preds:
            out.rows.append((name, evaluate(preds, av2, [1, 6], 10)))
            for part in ("moving", "stationary"):
                sub = {k: v for k, v in preds.items() if motion.get(k) == part}
                if sub:
                    out.parts.append((f"{name}, {part}", evaluate(sub, av2, [1, 6], 10)))
    return out


def error_text(sources: List[dict], args, cfg, k: int) -> List[str]:
    tr, va = sources
    return [f"## Where the error comes from (INTERACTION, `{args.models[0].name}`, torch)", "",
            f"{args.windows} windows, evenly spaced, of the training files and of the validation "
            f"files, at the model's own settings (top_k {int(cfg.top_k)}, radius "
            f"{float(cfg.sampler_radius):g} m, {int(cfg.sampler_mean_shift_steps)} mean-shift steps). "
            f"Misses: end-point error above {MISS_THRESHOLD:g} m. The training target is the Gaussian "
            "of the focal loss (docs/architecture.md, Training). The 95 % intervals resample whole "
            "vehicles (2000 bootstrap draws).", "",
            error_table(sources, k), "",
            f"- Training against validation files: minFDE{k} {tr['minFDE']:.2f} m against "
            f"{va['minFDE']:.2f} m. " + (
                "The model does no better on windows it was trained on: the gap to the target "
                "is not overfitting." if tr["minFDE"] > 0.9 * va["minFDE"] else
                f"The training windows are {100 * (1 - tr['minFDE'] / va['minFDE']):.0f} % better: "
                "part of the error is overfitting."),
            f"- Lane ranking: a lane holding the ground truth is in the top-k in "
            f"{100 * va['recall']:.0f} % of the validation windows; forcing those lanes in gives "
            f"{va['forced']:.3f} m (against {va['minFDE']:.3f} m).",
            f"- Support, pixels and sampler: the ground truth lies in the heatmap's support in "
            f"{100 * va['in_support']:.0f} % of the validation windows, and the sampler run on the "
            f"training target itself gets {va['ideal']:.3f} m.",
            f"- Spread: median {va['median']:.2f} m, the misses make {100 * va['share_over']:.0f} % "
            f"of the sum, and on average {100 * va['mass']:.0f} % of the heatmap's mass lies "
            f"within {MISS_THRESHOLD:g} m of the ground truth.", ""]


def av2_text(av2: Av2Results) -> List[str]:
    return ["## A city never seen in training: Argoverse 2 (zero-shot)", "",
            f"The AV2 scenarios with a ground-truth future in `../shared/data/av2` "
            f"({', '.join(p.name[:8] for p in av2.dirs)}; test-split scenarios without a future "
            f"are skipped), {av2.count} targets: every vehicle with a full 1 s history and 3 s "
            "future at the scenario's current time (4.9 s), scored on the model's horizon. Far too "
            "few targets for a conclusion; it shows the model runs on a new map format and city.", "",
            table(av2.rows), "",
            f"The same targets split by their speed at the current time (stationary: below "
            f"`parked_speed`, {av2.parked_speed:g} m/s). Distance from the target to the nearest "
            "resampled lane point at the current time, median (min to max): " + "; ".join(
                f"{part} {np.median(d):.2f} m ({np.min(d):.2f} to {np.max(d):.2f}, n={len(d)})"
                for part, d in sorted(av2.lane_distance.items())) + ". "
            "The C++ Predictor gives a stationary target beyond the lane rasters' reach the physics "
            "fallback, which keeps it in place (`config/predictor.yaml`, `PredictOptions`).", "",
            table(av2.parts), ""]


def tables_text(args, *, val_files, val_cr, locations, classes, k, by_backend, rows_cr, rows_ep0,
                seconds) -> List[str]:
    """The page's introduction and its INTERACTION, CommonRoad and EP0 tables."""
    return [
        "# Results on the validation split",
        "",
        "Regenerated by `python scripts/make_results.py` (after `source scripts/env.sh`). "
        f"Took {seconds:.0f} s on this machine.",
        "",
        "Validation split (`gohome_training/datasets/splits.py`, whole recording files, never used for "
        "training; the files are listed in docs/data.md):",
        f"- INTERACTION: {len(val_files)} recordings, at least one of each of the {len(locations)} locations;",
        f"- CommonRoad NGSIM, every {COMMONROAD_VAL_EVERY}th file: " + ", ".join(f.stem for f in val_cr) + ".",
        "",
        f"Windows: 1 s history + 3 s future at 10 Hz, one every {args.stride} steps of each validation "
        f"file, targets of the model's classes ({', '.join(classes)}). Metrics: docs/metrics.md (minADE "
        "and minFDE over the modes; MR at 2 m; INTERACTION's MR; brier-minFDE as Argoverse). Vehicles: "
        "distinct tracks among the windows. The pooled row weights each location by its windows.",
        "",
        f"## INTERACTION, per location (K = {k})",
        "",
        location_table(by_backend, locations),
        "",
        "## CommonRoad NGSIM (validation files)",
        "",
        table(rows_cr),
        "",
        f"## The earlier validation scene: EP0 sample, t >= {EP0_VAL_START:g} s",
        "",
        "The rows the results of the earlier models were given on (windows every 1 s), kept for "
        "continuity. This scene lies in the validation file `DR_USA_Intersection_EP0/"
        "vehicle_tracks_000.csv`. The torch row runs the same weights through the torch model.",
        "",
        table(rows_ep0),
        "",
    ]


def main() -> int:
    args = parse_args()
    t0 = time.time()
    probe = CppBackend([args.models[0]], [])
    cfg = probe.predictor.config
    spec = WindowSpec(hist_steps=int(cfg.hist_steps), future_steps=int(cfg.future_steps), stride=args.stride)
    classes = list(cfg.classes)
    backends = make_backends(args, int(cfg.future_steps))

    root = data_root()
    val_files = interaction_files(root, "val", args.locations)
    locations = sorted({f.path.parent.name for f in val_files})
    by_backend = interaction_results(backends, locations, spec, classes, args.stride, t0)
    rows_cr, rows_ep0 = commonroad_and_ep0_rows(backends, args, spec, classes, root)
    print(f"CommonRoad and EP0 done ({time.time() - t0:.0f} s)", flush=True)
    av2 = av2_results(backends, root, spec, classes, cfg)

    from gohome_training.feature_cache import cached_split
    from gohome_training.export import load_weights
    mcfg = load_weights(str(args.models[0])).cfg
    only = f",locations={'+'.join(locations)}"
    sources = error_sources(args.models[0], {
        "training files": cached_split("splits:train,parts=interaction" + only, mcfg),
        "validation files": cached_split("splits:val,parts=interaction" + only, mcfg)}, args.windows)
    print(f"error sources done ({time.time() - t0:.0f} s)", flush=True)
    img = args.out.parent / "img"
    curves = plot_curves(args.runs, img / "training_curves.png")
    heat = plot_heatmaps(args.models[0], load_split("val", parts=("interaction",), locations=locations[:4]),
                         spec, classes, img / "heatmaps_val.png")
    _, val_cr = commonroad_files(root)
    k = int(cfg.num_modes)
    text = tables_text(args, val_files=val_files, val_cr=val_cr, locations=locations, classes=classes, k=k,
                       by_backend=by_backend, rows_cr=rows_cr, rows_ep0=rows_ep0, seconds=time.time() - t0)
    if len(sources) == 2:
        text += error_text(sources, args, cfg, k)
    if av2.rows:
        text += av2_text(av2)
    if curves:
        text += ["## Learning curve", "",
                 "The heatmap focal loss (Eq. 1 as a pixel mean; the mean over each epoch of 50000 "
                 "training windows, and on the validation windows) and validation minFDE6 (2000 "
                 "validation windows evenly spaced over the validation files, all datasets, at the "
                 "training default settings: top_k 20, radius 1.8 m, no mean-shift steps) against the "
                 "training windows seen; " + (
                     f"the run {args.runs[0].name}." if len(args.runs) == 1 else
                     "the runs (" + ", ".join(r.name for r in args.runs) + ") are the stages of the "
                     "training, each drawn from where the one before it ended."), "",
                 "![learning curve](img/training_curves.png)", ""]
    if heat:
        text += ["## Heatmap examples (validation)", "",
                 "Log-scale heatmap, history (cyan), ground truth (green), the K trajectories (white, "
                 "width by probability), target frame.", "", "![heatmaps](img/heatmaps_val.png)", ""]
    args.out.write_text("\n".join(text))
    print("\n".join(text))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
