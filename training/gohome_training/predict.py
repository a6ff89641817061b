"""gohome-predict: trajectories for every target of the inputs, as a predictions CSV.

    gohome-predict --format interaction --input vehicle_tracks_000.csv --backend cpp \
        --weights models/gohome_interaction.safetensors --out predictions.csv

CSV format and sample ids: docs/predictions.md. Backends: cpp (the C++ Predictor through
gohome_training._core), torch (gohome_training.modules.gohome), cv (constant velocity), lane
(lane following); the two baselines need no weights.

Exit status 0 when every input was served. 2 on bad use, or when part of the input was bad:
tracks failing the core's input checks (docs/reliability.md, "Input bounds") are left out, and
a scenario whose map has no usable lanelet is skipped; the rest is still predicted and written,
and stderr has one line per cause.
"""
from __future__ import annotations

import argparse
import csv
import sys
from collections import OrderedDict
from dataclasses import dataclass
from pathlib import Path
from typing import Dict, Iterable, Iterator, List, Optional, Sequence, Tuple

import numpy as np

from .datasets import FORMATS, DatasetError, WindowSpec, load, scenario_samples
from .datasets.scene import Sample, Scenario
from .resources import default_weights

HEADER = ["dataset", "sample_id", "track_id", "mode", "probability", "step", "x", "y"]
DEFAULT_WEIGHTS = default_weights()
BACKENDS = ("cpp", "torch", "cv", "lane")


@dataclass
class Prediction:
    sample: Sample
    modes: np.ndarray   # (K, T, 2) world frame, at t_now + (i+1) dt
    probs: np.ndarray   # (K,), most probable first


class UsageError(Exception):
    """Bad command-line use; main() prints it and exits 2."""


class ScenarioSkipped(Exception):
    """A scenario the backend cannot serve (e.g. its map has no usable lanelet); main() skips it,
    says why, serves the others and exits 2."""


def require_usable_map(scenario: Scenario, graph) -> None:
    if graph.empty():
        first = "; ".join(graph.warnings[:3])
        raise ScenarioSkipped(f"{scenario.name}: map has no usable lanelet ({len(scenario.lanelets)} "
                              f"lanelets given{': ' + first if first else ''})")


# ---------------------------------------------------------------- backends
class BaselineBackend:
    def __init__(self, kind: str, future_steps: int, max_modes: int = 6):
        self.kind, self.future_steps, self.max_modes = kind, future_steps, max_modes
        self._followers: Dict[int, object] = {}

    def predict(self, scenario: Scenario, samples: Sequence[Sample]) -> List[Prediction]:
        from .baselines import LaneFollower, constant_velocity

        out = []
        for s in samples:
            if self.kind == "cv":
                modes, probs = constant_velocity(s, self.future_steps, scenario.dt)
            else:
                if not scenario.lanelets:
                    raise ScenarioSkipped(f"{scenario.name}: no lanelets for the lane baseline")
                key = id(scenario.lanelets)
                if key not in self._followers:
                    self._followers = {key: LaneFollower(scenario.lanelets, self.max_modes)}
                modes, probs = self._followers[key].predict(s, self.future_steps, scenario.dt)
            out.append(Prediction(s, modes, probs))
        return out


class CppBackend:
    """The C++ Predictor through the Python bindings; one predict call per (scenario, t_now)."""

    def __init__(self, weights: Sequence[Path], ensemble_weights: Sequence[float]):
        from . import _core, featurizer  # the package's __init__ has loaded _core, or said why not
        self._conv = featurizer
        try:
            self.predictor = _core.Predictor([str(w) for w in weights], list(ensemble_weights))
        except Exception as e:  # WeightsError and friends from the core
            raise UsageError(f"cannot load weights: {e}") from None
        cfg = self.predictor.config
        self.future_steps, self.dt = int(cfg.future_steps), float(cfg.dt)
        self._map_key = None
        self.fallbacks = 0
        self.rejections: List[Tuple[str, object]] = []  # (scenario, _core.Rejection)

    def predict(self, scenario: Scenario, samples: Sequence[Sample]) -> List[Prediction]:
        if abs(scenario.dt - self.dt) > 1e-9:
            raise UsageError(f"scenario {scenario.name}: dt {scenario.dt} differs from the model's {self.dt}")
        if self._map_key != id(scenario.lanelets):
            self.predictor.set_map(self._conv.to_core_lanelets(scenario.lanelets))
            self._map_key = id(scenario.lanelets)
        require_usable_map(scenario, self.predictor.graph)
        agents = self._conv.to_core_agents(scenario.tracks)
        out = []
        by_time: Dict[float, List[Sample]] = OrderedDict()
        for s in samples:
            by_time.setdefault(s.t_now, []).append(s)
        for t_now, group in by_time.items():
            preds, rejected = self.predictor.predict_or_reject(agents, t_now, [s.target_id for s in group])
            self.rejections.extend((scenario.name, r) for r in rejected)
            by_id = {int(p.agent_id): p for p in preds}
            for s in group:
                p = by_id.get(s.target_id)
                if p is None:  # rejected by the core, listed above
                    continue
                self.fallbacks += bool(p.fallback)
                modes = np.stack([np.asarray(m.points, float) for m in p.modes])
                probs = np.array([float(m.probability) for m in p.modes])
                out.append(Prediction(s, modes, probs))
        return out


class TorchBackend:
    """The torch model on CPU: featurize (C++ featurizer), forward, greedy sampler, completion.
    Several weights files: heatmaps averaged with the ensemble weights (as the C++ Predictor),
    trajectories completed by the first model. What surrounds the network is the core's, through
    the bindings: a target without lanes around it gets the core's physics fallback (counted as a
    fallback), modes the heatmap's mass cannot fill are padded with physics modes at probability
    0, and the target frame goes back to the world with the core's Pose2. The C++ Predictor's
    other fallback rules (max_lane_distance, parked_speed, min_history) are not applied: this backend is the
    network's reference, so on such targets the two backends differ by design."""

    def __init__(self, weights: Sequence[Path], ensemble_weights: Sequence[float]):
        try:
            import torch
            from .featurizer import Featurizer
            from .data import collate
            from .export import load_weights
            from .modules.gohome import model_end_points
        except ImportError as e:
            raise UsageError(f"--backend torch needs torch ({e})") from None
        from . import _core
        self._torch, self._collate, self._sample, self._core = torch, collate, model_end_points, _core
        try:
            self.models = [load_weights(str(w)).eval() for w in weights]
        except Exception as e:
            raise UsageError(f"cannot load weights: {e}") from None
        w = np.asarray(ensemble_weights or [1.0] * len(self.models), float)
        self.weights = w / w.sum()
        cfg = self.models[0].cfg
        self.featurizer = Featurizer(cfg)
        self.future_steps, self.dt = int(cfg["future_steps"]), float(cfg["dt"])
        self.num_modes = int(cfg["num_modes"])
        self.fallbacks = 0

    def physics_modes(self, sample: Sample, k: int) -> Tuple[np.ndarray, np.ndarray]:
        """k modes of the core's physics fallback for the sample's target: (k, T, 2) world, (k,)."""
        cs = self.featurizer.scenario(sample.scenario)
        state = self.featurizer.core.state_at(cs.agents[cs.index_of[sample.target_id]], float(sample.t_now))
        modes = self._core.physics_fallback(state, k, self.future_steps, self.dt)
        return np.stack([m for m, _ in modes]), np.array([p for _, p in modes], float)

    def predict(self, scenario: Scenario, samples: Sequence[Sample]) -> List[Prediction]:
        torch = self._torch
        require_usable_map(scenario, self.featurizer.scenario(scenario).graph)
        out = []
        for s in samples:
            f = self.featurizer.featurize(s)
            if len(f["lane_piece"]) == 0:
                self.fallbacks += 1
                out.append(Prediction(s, *self.physics_modes(s, self.num_modes)))
                continue
            batch = self._collate([f])
            with torch.no_grad():
                heat = sum(w * m(batch)["heatmap"][0].numpy() for w, m in zip(self.weights, self.models))
                # The ensemble shares the first model's sampler, as in the C++ Predictor.
                ends = self._sample(self.models[0], heat)
                xy = torch.tensor([[[e["x"], e["y"]] for e in ends]], dtype=torch.float32).reshape(1, -1, 2)
                local = self.models[0].complete(batch["target_hist"], xy)[0].numpy().astype(float)
            frame = self._core.Pose2(*(float(v) for v in f["frame"]))
            world = frame.to_world(local.reshape(-1, 2)).reshape(local.shape)
            probs = np.array([e["probability"] for e in ends], float)
            if len(ends) < self.num_modes:  # the heatmap's mass ran out, as in the C++ Predictor
                pad, _ = self.physics_modes(s, self.num_modes - len(ends))
                world = np.concatenate([world.reshape(-1, self.future_steps, 2), pad])
                probs = np.concatenate([probs, np.zeros(len(pad))])
            out.append(Prediction(s, world, probs))
        return out


def make_backend(args) -> object:
    if args.backend in ("cv", "lane"):
        return BaselineBackend(args.backend, args.future_steps)
    weights = [Path(w) for w in (args.weights or [DEFAULT_WEIGHTS])]
    for w in weights:
        if not w.is_file():
            hint = " (the bundled model is not there yet: train one or pass --weights)" \
                if w == DEFAULT_WEIGHTS else ""
            raise UsageError(f"weights file {w} not found{hint}")
    ens = list(args.ensemble_weights or [])
    if ens and len(ens) != len(weights):
        raise UsageError(f"--ensemble-weights has {len(ens)} values for {len(weights)} --weights files")
    if args.backend == "cpp":
        return CppBackend(weights, ens)
    return TorchBackend(weights, ens)


# ---------------------------------------------------------------- CSV
def prediction_rows(pred: Prediction) -> Iterator[list]:
    s = pred.sample
    order = np.argsort(-pred.probs, kind="stable")
    for mode, k in enumerate(order):
        p = float(pred.probs[k])
        for step, (x, y) in enumerate(pred.modes[k], start=1):
            yield [s.scenario.dataset, s.sample_id, s.target_id, mode, f"{p:.6g}", step,
                   f"{x:.4f}", f"{y:.4f}"]


def write_predictions(preds: Iterable[Prediction], out: Path) -> int:
    n = 0
    out.parent.mkdir(parents=True, exist_ok=True)
    with open(out, "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(HEADER)
        for p in preds:
            w.writerows(prediction_rows(p))
            n += 1
    return n


# ---------------------------------------------------------------- main
def add_input_args(ap: argparse.ArgumentParser) -> None:
    ap.add_argument("--format", required=True, choices=FORMATS)
    ap.add_argument("--input", required=True, nargs="+", metavar="PATH",
                    help="files or folders (searched recursively)")
    ap.add_argument("--map", default=None, metavar="FILE_OR_DIR",
                    help="INTERACTION: .osm file or maps folder (default: beside the input, ../maps); "
                         "AV2: log_map_archive json (default: beside the parquet)")


def load_inputs(args) -> Tuple[List[Scenario], object]:
    if args.map is not None and args.format in ("commonroad", "scenarionet"):
        raise UsageError(f"--map is not used by --format {args.format} (the map is in the file)")
    return load(args.format, args.input, args.map)


def build_parser() -> argparse.ArgumentParser:
    ap = argparse.ArgumentParser(prog="gohome-predict", description=__doc__.split("\n")[0])
    add_input_args(ap)
    ap.add_argument("--weights", action="append", metavar="FILE",
                    help=f"safetensors weights, repeat to ensemble (default: the bundled {DEFAULT_WEIGHTS})")
    ap.add_argument("--ensemble-weights", nargs="+", type=float, metavar="W")
    ap.add_argument("--backend", default="cpp", choices=BACKENDS)
    ap.add_argument("--future-steps", type=int, default=30,
                    help="horizon of the cv/lane baselines (the networks use their config's)")
    ap.add_argument("--stride", type=int, default=10, help="window stride (steps) for windowed formats")
    ap.add_argument("--out", required=True, type=Path)
    return ap


def rejection_lines(rejections: Sequence[Tuple[str, object]], max_examples: int = 3) -> List[str]:
    """One line per cause: how many agents, and the first few with scenario, track and value."""
    by_cause: Dict[str, List[str]] = OrderedDict()
    for scenario, r in rejections:
        detail = f": {r.detail}" if r.detail else ""
        by_cause.setdefault(r.cause_name, []).append(f"{scenario} track {r.agent_id}{detail}")
    return [f"rejected {len(items)} agent(s): {cause} (e.g. {'; '.join(items[:max_examples])})"
            for cause, items in by_cause.items()]


def main(argv: Optional[Sequence[str]] = None) -> int:
    from tqdm import tqdm
    from .featurizer import without_bad_tracks

    args = build_parser().parse_args(argv)
    rejections: List[Tuple[str, object]] = []   # (scenario, _core.Rejection)
    skipped: List[str] = []
    try:
        backend = make_backend(args)
        scenarios, report = load_inputs(args)
        if report.total_dropped or report.flagged or report.notes:
            print(report.summary(), file=sys.stderr)
        spec = WindowSpec(stride=args.stride)
        work = []
        for sc in scenarios:
            # The core's checks at the border, for every backend: a bad track leaves the scene
            # before any target is featurized, so it changes no other prediction.
            clean, rejected = without_bad_tracks(sc)
            rejections.extend((sc.name, r) for r in rejected)
            work.append((clean, scenario_samples(clean, spec, require_future=False)))
        total = sum(len(s) for _, s in work)
        if total == 0:
            raise UsageError("no targets in the inputs" + (" that pass the input checks" if rejections else ""))

        def run() -> Iterator[Prediction]:
            with tqdm(total=total, desc="predict", unit="sample", disable=None) as bar:
                for sc, samples in work:
                    if samples:
                        try:
                            yield from backend.predict(sc, samples)
                        except ScenarioSkipped as e:
                            skipped.append(str(e))
                        bar.update(len(samples))

        n = write_predictions(run(), args.out)
    except (UsageError, DatasetError) as e:
        for line in rejection_lines(rejections):
            print(f"gohome-predict: {line}", file=sys.stderr)
        print(f"gohome-predict: error: {e}", file=sys.stderr)
        return 2
    rejections.extend(getattr(backend, "rejections", []))
    extra = f", {backend.fallbacks} physics fallbacks" if getattr(backend, "fallbacks", 0) else ""
    print(f"gohome-predict: {n} targets from {len(scenarios)} scenarios -> {args.out}{extra}", file=sys.stderr)
    problems = rejection_lines(rejections) + [f"skipped scenario {s}" for s in skipped]
    for line in problems:
        print(f"gohome-predict: error: {line}", file=sys.stderr)
    return 2 if problems else 0


if __name__ == "__main__":
    sys.exit(main())
