#!/usr/bin/env python3
"""Per-target latency of the C++ Predictor against torch eager, TorchScript and ONNX Runtime.

Same weights, same targets, one process, one thread each, alternating (the order of the
backends rotates), so that a change of machine load falls on all of them alike:
- `--alternate target` (default): backend after backend on each target, so every call finds the
  caches holding the other backends' weights and buffers: the cold-cache figure;
- `--alternate pass`: each backend predicts all targets of a scene in a row, then the next one,
  as the nodelet predicts all targets of a tracks message: the warm-cache figure.
Every backend runs the whole prediction of one target: featurize, rank the lanes, the raster
cells of the top-k, the heatmap, the greedy sampler, trajectory completion and the world
transform. The steps that are not the network (featurizer, raster cells, sampler, frames) are
the C++ core's for every backend, through the bindings: the backends differ in the network.

- "C++ Predictor": `Predictor.predict` for one target (what the nodelet calls).
- "torch eager": the training module (modules/gohome.py) under `torch.inference_mode`.
- "TorchScript": the same three stages traced with `torch.jit.trace` and frozen
  (`torch.jit.freeze`); not `torch.compile`, whose dynamic-shape recompiles make one target's
  latency meaningless.
- "ONNX Runtime": the three stages exported with `torch.onnx.export` (TorchScript-based
  exporter, opset 17, dynamic lane/agent/edge/support axes), CPU execution provider, one
  intra-op and one inter-op thread, all graph optimisations.

Before timing, every backend's modes (world coordinates) and probabilities are compared with
the C++ Predictor's on every target; the bench stops with exit status 1 when one differs by more
than the tolerance. Targets on which the C++ Predictor takes its physics fallback (parked, far
from every lane) are left out: the network does not run there.

Scenes: INTERACTION validation files of several locations (../shared/data or $GOHOME_DATA;
skipped with a message when absent) and the synthetic paper-size scene (grid 2x1, 10 agents,
as bench_pipeline's 2x1:10). `make bench` runs it after bench_pipeline. Results of a run are
recorded in docs/benchmarks.md.
"""
from __future__ import annotations

import os

for _var in ("OMP_NUM_THREADS", "MKL_NUM_THREADS", "OPENBLAS_NUM_THREADS"):
    os.environ[_var] = "1"  # before torch and onnxruntime load their thread pools

import argparse  # noqa: E402
import json  # noqa: E402
import platform  # noqa: E402
import sys  # noqa: E402
import tempfile  # noqa: E402
import time  # noqa: E402
from dataclasses import dataclass  # noqa: E402
from pathlib import Path  # noqa: E402
from typing import Dict, List, Sequence, Tuple  # noqa: E402

import numpy as np  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
DEFAULT_WEIGHTS = ROOT / "models" / "gohome_interaction.safetensors"
DEFAULT_LOCATIONS = ("DR_USA_Intersection_MA", "DR_USA_Roundabout_FT", "DR_DEU_Merging_MT",
                     "DR_CHN_Roundabout_LN")
CPU_FLAGS = ("sse4_2", "avx", "avx2", "fma", "avx512f", "avx512bw", "avx512vl", "avx512_bf16",
             "avx512_vnni", "amx_tile")
POINT_TOLERANCE_M = 1e-3   # modes: float32 network, float64 frames
NEAR_TIE_SHARE = 0.05  # of a scene's targets (check_equal)
PROB_TOLERANCE = 1e-4


def cpu_description() -> Tuple[str, List[str]]:
    model, flags = platform.processor() or "unknown CPU", set()
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            key, _, value = line.partition(":")
            if key.strip() == "model name" and model in ("unknown CPU", platform.processor()):
                model = value.strip()
            elif key.strip() == "flags":
                flags = set(value.split())
                break
    except OSError:
        pass
    return model, [f for f in CPU_FLAGS if f in flags]


# ---- the network's three stages with plain tensor inputs (B = 1, nothing padded) ------------
def stage_modules(model):
    import torch
    from torch import nn

    class Rank(nn.Module):
        """Model::rank: lane scores (L,) and graph2 (L, C) of one target's features."""

        def __init__(self):
            super().__init__()
            self.m = model

        def forward(self, lane_points, agent_feats, e0, e1, e2, e3, *lane_local):
            # lane_local: lane_frame "lane" models only, each lane in its own frame (L, P, 5);
            # these backends encode it per target, the C++ Predictor once per map.
            n_lanes, n_agents = lane_points.shape[0], agent_feats.shape[0]
            batch = dict(lane_points=lane_points.unsqueeze(0), agent_feats=agent_feats.unsqueeze(0),
                         lane_mask=torch.ones(1, n_lanes, dtype=torch.bool),
                         agent_mask=torch.ones(1, n_agents, dtype=torch.bool), edges=[e0, e1, e2, e3])
            if lane_local:
                batch["lane_local"] = lane_local[0].unsqueeze(0)
            out = self.m.rank(batch)
            return out["lane_scores"][0], out["graph2"][0]

    class Heat(nn.Module):
        """Model::heatmap: the support (ascending pixel indices) and its values."""

        def __init__(self):
            super().__init__()
            self.m = model

        def forward(self, graph2, top, geom, pixel):
            out = self.m.heatmap(graph2.unsqueeze(0), top.unsqueeze(0), geom.unsqueeze(0), pixel.unsqueeze(0))
            return out["heatmap_index"], out["heatmap_values"]

    class Complete(nn.Module):
        """Model::complete: (M, T, 2) target-frame trajectories through the M end points."""

        def __init__(self):
            super().__init__()
            self.m = model

        def forward(self, target_hist, ends):
            return self.m.complete(target_hist.unsqueeze(0), ends.unsqueeze(0))[0]

    return Rank().eval(), Heat().eval(), Complete().eval()


@dataclass
class Target:
    scene: str
    graph: object      # the Predictor's LaneGraph
    agents: object     # _core.AgentList
    index: int
    agent_id: int
    t_now: float


class NetworkBackend:
    """featurize -> rank -> cells of the top-k -> heatmap -> sampler -> complete -> world, with
    the network stages of one runtime (run_rank, run_heat, run_complete on numpy arrays)."""

    def __init__(self, core, cfg):
        self.core = core
        self.featurizer = core.Featurizer(core.ModelConfig.from_json(json.dumps(cfg)))
        self.grid = core.HeatmapGeometry.from_config(core.ModelConfig.from_json(json.dumps(cfg)))
        self.sampler = core.GreedySampler(float(cfg["sampler_radius"]), int(cfg["sampler_mean_shift_steps"]))
        self.top_k, self.modes = int(cfg["top_k"]), int(cfg["num_modes"])
        self.lane_frame = cfg.get("lane_frame") == "lane"

    def rank_inputs(self, f):
        """The rank stage's numpy inputs of one target's features."""
        rel = [np.ascontiguousarray(np.asarray(r, dtype=np.int64).reshape(-1, 2).T) for r in f.relations]
        extra = [np.asarray(f.lane_local, np.float32)] if self.lane_frame else []
        return [np.asarray(f.lane_points, np.float32), np.asarray(f.agent_feats, np.float32), *rel, *extra]

    def predict(self, t: Target):
        f = self.featurizer.featurize(t.graph, t.agents, t.index, t.t_now)
        scores, graph2 = self.run_rank(self.rank_inputs(f))
        top = np.argsort(-scores, kind="stable")[: self.top_k].astype(np.int64)
        pieces = np.asarray(f.lane_piece)[top]
        geom, pixel = self.featurizer.raster_cells_for(t.graph, f.frame, [int(p) for p in pieces])
        index, values = self.run_heat(graph2, top, np.asarray(geom, np.float32), np.asarray(pixel, np.int64))
        ends = self.sampler.sample(self.core.Heatmap.from_support(self.grid, index, values), self.modes)
        xy = np.array([[e.x, e.y] for e in ends], np.float32).reshape(-1, 2)
        local = self.run_complete(np.asarray(f.target_hist, np.float32), xy)
        world = f.frame.to_world(np.asarray(local, np.float64).reshape(-1, 2)).reshape(len(ends), -1, 2)
        return world, np.array([e.probability for e in ends])


class TorchBackend(NetworkBackend):
    def __init__(self, core, cfg, stages, name):
        super().__init__(core, cfg)
        import torch
        self.torch, self.name = torch, name
        self.rank, self.heat, self.complete = stages

    def run_rank(self, inputs):
        with self.torch.inference_mode():
            s, g = self.rank(*[self.torch.from_numpy(a) for a in inputs])
        return s.numpy(), g

    def run_heat(self, graph2, top, geom, pixel):
        t = self.torch
        with t.inference_mode():
            i, v = self.heat(graph2, t.from_numpy(top), t.from_numpy(geom), t.from_numpy(pixel))
        return i.numpy(), v.numpy()

    def run_complete(self, target_hist, ends):
        with self.torch.inference_mode():
            return self.complete(self.torch.from_numpy(target_hist), self.torch.from_numpy(ends)).numpy()


class OnnxBackend(NetworkBackend):
    name = "ONNX Runtime"

    def __init__(self, core, cfg, paths):
        super().__init__(core, cfg)
        import onnxruntime as ort
        opts = ort.SessionOptions()
        opts.intra_op_num_threads = 1
        opts.inter_op_num_threads = 1
        opts.execution_mode = ort.ExecutionMode.ORT_SEQUENTIAL
        opts.graph_optimization_level = ort.GraphOptimizationLevel.ORT_ENABLE_ALL
        self.sessions = [ort.InferenceSession(str(p), opts, providers=["CPUExecutionProvider"]) for p in paths]

    def run_rank(self, inputs):
        names = stage_io(self.lane_frame)[0][0]
        s, g = self.sessions[0].run(None, dict(zip(names, inputs)))
        return s, g

    def run_heat(self, graph2, top, geom, pixel):
        return self.sessions[1].run(None, dict(graph2=graph2, top=top, geom=geom, pixel=pixel))

    def run_complete(self, target_hist, ends):
        return self.sessions[2].run(None, dict(target_hist=target_hist, ends=ends))[0]


class CppBackend:
    name = "C++ Predictor"

    def __init__(self, predictor):
        self.predictor = predictor

    def predict(self, t: Target):
        p = self.predictor.predict(t.agents, t.t_now, [t.agent_id])[0]
        return (np.stack([np.asarray(m.points, float) for m in p.modes]),
                np.array([float(m.probability) for m in p.modes]), bool(p.fallback))


# ---- export of the stages ------------------------------------------------------------------
def example_inputs(eager: TorchBackend, t: Target):
    """Inputs of the three stages for one target; every relation gets at least one edge, so that
    no relation's branch is traced away."""
    import torch
    f = eager.featurizer.featurize(t.graph, t.agents, t.index, t.t_now)
    rel = []
    for r in f.relations:
        e = np.asarray(r, dtype=np.int64).reshape(-1, 2)
        rel.append(torch.from_numpy(np.ascontiguousarray((e if len(e) else np.array([[0, 0]])).T)))
    lane_points = torch.from_numpy(np.asarray(f.lane_points, np.float32))
    agent_feats = torch.from_numpy(np.asarray(f.agent_feats, np.float32))
    extra = [torch.from_numpy(np.asarray(f.lane_local, np.float32))] if eager.lane_frame else []
    with torch.inference_mode():
        scores, graph2 = eager.rank(lane_points, agent_feats, *rel, *extra)
    top = np.argsort(-scores.numpy(), kind="stable")[: eager.top_k].astype(np.int64)
    geom, pixel = eager.featurizer.raster_cells_for(t.graph, f.frame, [int(p) for p in np.asarray(f.lane_piece)[top]])
    heat = (graph2.clone(), torch.from_numpy(top), torch.from_numpy(np.asarray(geom, np.float32)),
            torch.from_numpy(np.asarray(pixel, np.int64)))
    complete = (torch.from_numpy(np.asarray(f.target_hist, np.float32)), torch.zeros(eager.modes, 2))
    return (lane_points, agent_feats, *rel, *extra), heat, complete


def stage_io(lane_frame: bool = False):
    """ONNX input names, output names and dynamic axes of the three stages."""
    rank_in = ["lane_points", "agent_feats", "edges0", "edges1", "edges2", "edges3"]
    rank_axes = {"lane_points": {0: "lanes"}, "agent_feats": {0: "agents"}, "edges0": {1: "e0"},
                 "edges1": {1: "e1"}, "edges2": {1: "e2"}, "edges3": {1: "e3"},
                 "lane_scores": {0: "lanes"}, "graph2": {0: "lanes"}}
    if lane_frame:
        rank_in.append("lane_local")
        rank_axes["lane_local"] = {0: "lanes"}
    return (
        (rank_in, ["lane_scores", "graph2"], rank_axes),
        (["graph2", "top", "geom", "pixel"], ["heatmap_index", "heatmap_values"],
         {"graph2": {0: "lanes"}, "top": {0: "k"}, "geom": {0: "k"}, "pixel": {0: "k"},
          "heatmap_index": {0: "support"}, "heatmap_values": {0: "support"}}),
        (["target_hist", "ends"], ["trajectories"], {"ends": {0: "modes"}, "trajectories": {0: "modes"}}),
    )


def build_torchscript(stages, examples):
    import warnings
    import torch
    out = []
    with warnings.catch_warnings(), torch.no_grad():
        warnings.simplefilter("ignore")  # the tracer's notes on shape-derived Python values
        for module, example in zip(stages, examples):
            traced = torch.jit.trace(module, example, check_trace=False)
            out.append(torch.jit.freeze(traced.eval()))
    return out


def export_onnx(stages, examples, folder: Path, lane_frame: bool = False) -> List[Path]:
    import warnings
    import torch
    paths = []
    for (inputs, outputs, axes), module, example, name in zip(stage_io(lane_frame), stages, examples,
                                                               ("rank", "heatmap", "complete")):
        path = folder / f"{name}.onnx"
        with warnings.catch_warnings(), torch.no_grad():
            warnings.simplefilter("ignore")  # the tracer's notes on shape-derived Python values
            torch.onnx.export(module, example, str(path), dynamo=False, opset_version=17,
                              input_names=inputs, output_names=outputs, dynamic_axes=axes)
        paths.append(path)
    return paths


# ---- scenes ---------------------------------------------------------------------------------
def real_targets(cfg, locations: Sequence[str], per_location: int) -> Dict[str, List[Target]]:
    from gohome_training import featurizer as conv
    from gohome_training.datasets.samples import WindowSpec, scenario_samples
    from gohome_training.datasets.splits import data_root, load_split
    root = data_root()
    if not (root / "interaction").is_dir():
        print(f"[compare] no INTERACTION data under {root}: real scenes skipped", file=sys.stderr)
        return {}
    spec = WindowSpec(hist_steps=int(cfg["hist_steps"]), future_steps=int(cfg["future_steps"]), stride=10)
    out = {}
    for loc in locations:
        scenarios = load_split("val", parts=("interaction",), locations=[loc])
        if not scenarios:
            print(f"[compare] {loc}: no validation file, skipped", file=sys.stderr)
            continue
        sc = scenarios[0]
        agents = conv.to_core_agents(sc.tracks)
        index_of = {int(tr.id): i for i, tr in enumerate(sc.tracks)}
        samples = scenario_samples(sc, spec)
        picked = samples[::max(1, len(samples) // per_location)][:per_location]
        targets = [Target(loc, None, agents, index_of[int(s.target_id)], int(s.target_id), float(s.t_now))
                   for s in picked]
        out[loc] = (targets, conv.to_core_lanelets(sc.lanelets))
    return out


def synthetic_targets(core, cfg) -> Tuple[List[Target], object]:
    opt = core.synthetic.Options()
    opt.seed = 1
    opt.num_agents = 10
    scene = core.synthetic.generate_grid(2, 1, opt)
    fz = core.Featurizer(core.ModelConfig.from_json(json.dumps(cfg)))
    targets = []
    for j, a in enumerate(scene.agents):
        if core.agent_class_name(a.cls) == "vehicle" and fz.state_at(a, scene.current_time) is not None:
            targets.append(Target("synthetic 2x1:10", None, scene.agents, j, int(a.id), float(scene.current_time)))
    return targets, scene.lanelets


# ---- run ------------------------------------------------------------------------------------
def percentiles(us: Sequence[float]) -> Dict[str, float]:
    a = np.asarray(us, float)
    return dict(n=int(a.size), median=float(np.median(a)), p90=float(np.percentile(a, 90)),
                p99=float(np.percentile(a, 99)))


def check_equal(cpp, others, targets: List[Target]) -> Tuple[List[Target], Dict[str, dict]]:
    """The targets the network runs on (no C++ fallback), after checking that every backend's
    modes and probabilities are the C++ Predictor's there.

    A sampler near-tie is let through: two end points whose disks hold the same mass to within
    PROB_TOLERANCE, one chosen on a heatmap that differs in its last bits. Every backend then has
    the C++ Predictor's probabilities but one mode elsewhere; the greedy sampler is the C++ core's
    for every backend, so only the network can cause it. Such targets are counted and reported;
    more than NEAR_TIE_SHARE of a scene's targets, or any other difference, stops the bench."""
    kept = []
    worst = {b.name: dict(points_m=0.0, probability=0.0, near_ties=0) for b in others}
    for t in targets:
        modes, probs, fallback = cpp.predict(t)
        if fallback:
            continue
        kept.append(t)
        for b in others:
            m, p = b.predict(t)
            if m.shape != modes.shape:
                raise SystemExit(f"[compare] {b.name} gives {len(m)} modes for target {t.agent_id} of "
                                 f"{t.scene} at t={t.t_now}, the C++ Predictor {len(modes)}")
            w = worst[b.name]
            points, prob = float(np.abs(m - modes).max()), float(np.abs(p - probs).max())
            w["probability"] = max(w["probability"], prob)
            if points > POINT_TOLERANCE_M and prob <= PROB_TOLERANCE:
                w["near_ties"] += 1
                print(f"[compare] {b.name}: sampler near-tie on target {t.agent_id} of {t.scene} at "
                      f"t={t.t_now}: a mode {points:.3g} m away, probabilities within {prob:.2g}",
                      file=sys.stderr)
                continue
            w["points_m"] = max(w["points_m"], points)
    for name, w in worst.items():
        if (w["points_m"] > POINT_TOLERANCE_M or w["probability"] > PROB_TOLERANCE
                or w["near_ties"] > NEAR_TIE_SHARE * max(1, len(kept))):
            raise SystemExit(f"[compare] {name} differs from the C++ Predictor: modes by up to "
                             f"{w['points_m']:.3g} m, probabilities by {w['probability']:.3g}, "
                             f"{w['near_ties']} near-ties in {len(kept)} targets (tolerances "
                             f"{POINT_TOLERANCE_M} m, {PROB_TOLERANCE}, {NEAR_TIE_SHARE:.0%} near-ties)")
    return kept, worst


ALTERNATE = ("target", "pass")


def timing_order(n_backends: int, n_targets: int, reps: int, alternate: str) -> List[Tuple[int, int]]:
    """(backend index, target index) in the order they are timed: every backend on every target
    once per rep, the backends' order rotating (by target and rep for "target", by rep for
    "pass", where a backend runs all targets in a row)."""
    if alternate not in ALTERNATE:
        raise ValueError(f"alternate must be one of {ALTERNATE}, not {alternate!r}")
    order = []
    for rep in range(reps):
        if alternate == "pass":
            for k in range(n_backends):
                order += [((rep + k) % n_backends, i) for i in range(n_targets)]
        else:
            for i in range(n_targets):
                order += [((rep + i + k) % n_backends, i) for k in range(n_backends)]
    return order


def time_backends(backends, targets: List[Target], reps: int, alternate: str = "target") -> Dict[str, List[float]]:
    us = {b.name: [] for b in backends}
    for t in targets:  # warm-up: every buffer and every shape seen once
        for b in backends:
            b.predict(t)
    for k, i in timing_order(len(backends), len(targets), reps, alternate):
        b = backends[k]
        t0 = time.perf_counter_ns()
        b.predict(targets[i])
        us[b.name].append((time.perf_counter_ns() - t0) / 1e3)
    return us


def markdown_table(results: Dict[str, Dict[str, dict]], names: Sequence[str]) -> str:
    lines = ["| scenes | targets | backend | median [us] | p90 [us] | p99 [us] | median / C++ |",
             "|---|---:|---|---:|---:|---:|---:|"]
    for scene, by_backend in results.items():
        base = by_backend[names[0]]["median"]
        for name in names:
            r = by_backend[name]
            lines.append(f"| {scene} | {r['targets']} | {name} | {r['median']:.0f} | {r['p90']:.0f} | "
                         f"{r['p99']:.0f} | {r['median'] / base:.2f} |")
    return "\n".join(lines)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0],
                                 formatter_class=argparse.RawDescriptionHelpFormatter,
                                 epilog="\n".join(__doc__.split("\n")[2:]))
    ap.add_argument("--weights", type=Path, default=DEFAULT_WEIGHTS, help="safetensors weights (default: the bundled model)")
    ap.add_argument("--locations", nargs="*", default=list(DEFAULT_LOCATIONS),
                    help="INTERACTION locations (their first validation file); none: synthetic scene only")
    ap.add_argument("--targets", type=int, default=40, help="targets per location, spread over the file (default 40)")
    ap.add_argument("--reps", type=int, default=5, help="timed passes over the targets (default 5)")
    ap.add_argument("--alternate", choices=ALTERNATE, default="target",
                    help="target: backend after backend on each target (cold caches, default); pass: each "
                         "backend runs all targets of a scene in a row (warm caches, as in the nodelet)")
    ap.add_argument("--no-synthetic", action="store_true", help="skip the synthetic paper-size scene")
    ap.add_argument("--json", type=Path, help="also write the results here")
    args = ap.parse_args(argv)
    if not args.weights.is_file():
        ap.error(f"no weights file {args.weights}")
    try:
        import onnxruntime  # noqa: F401
        import torch
        from gohome_training import _core as core
        from gohome_training.export import load_weights
    except ImportError as e:
        print(f"[compare] {e}: run 'make setup' (torch, onnx and onnxruntime come from "
              "training/requirements.txt)", file=sys.stderr)
        return 2
    torch.set_num_threads(1)
    if torch.get_num_interop_threads() != 1:  # settable once per process (a second main() in tests)
        torch.set_num_interop_threads(1)

    model_name, flags = cpu_description()
    print(f"[compare] cpu: {model_name} [{' '.join(flags)}]; {os.cpu_count()} cores; C++ core built for "
          f"{core.core_build_level()}, product kernel {core.product_kernel()}; torch {torch.__version__}, onnxruntime {onnxruntime.__version__}, one thread each; "
          f"alternating by {args.alternate}")
    model = load_weights(str(args.weights)).eval()
    cfg = dict(model.cfg)
    predictor = core.Predictor([str(args.weights)], [])
    scenes: Dict[str, Tuple[List[Target], object]] = {}
    if args.locations:
        scenes.update(real_targets(cfg, args.locations, args.targets))
    if not args.no_synthetic:
        scenes["synthetic 2x1:10"] = synthetic_targets(core, cfg)
    if not scenes:
        ap.error("no scenes: give --locations with data present, or drop --no-synthetic")

    stages = stage_modules(model)
    eager = TorchBackend(core, cfg, stages, "torch eager")
    cpp = CppBackend(predictor)
    results, equality = {}, {}
    with tempfile.TemporaryDirectory() as tmp:
        backends = None
        for scene, (targets, lanelets) in scenes.items():
            predictor.set_map(lanelets)
            for t in targets:
                t.graph = predictor.graph
            if backends is None:  # trace and export once, on the first scene's first target
                examples = example_inputs(eager, targets[0])
                script = TorchBackend(core, cfg, build_torchscript(stages, examples), "TorchScript")
                onnx = OnnxBackend(core, cfg, export_onnx(stages, examples, Path(tmp), cfg.get("lane_frame") == "lane"))
                backends = [cpp, eager, script, onnx]
            kept, worst = check_equal(cpp, backends[1:], targets)
            equality[scene] = worst
            print(f"[compare] {scene}: {len(kept)} of {len(targets)} targets run the network; largest "
                  "difference from the C++ Predictor: " +
                  ", ".join(f"{n} {w['points_m']:.1e} m / p {w['probability']:.1e}" for n, w in worst.items()),
                  flush=True)
            if not kept:
                continue
            us = time_backends(backends, kept, args.reps, args.alternate)
            results[scene] = {n: dict(percentiles(v), targets=len(kept)) for n, v in us.items()}
    names = [b.name for b in backends]
    real = [s for s in results if not s.startswith("synthetic")]
    print()
    print(markdown_table(results, names))
    if args.json:
        args.json.write_text(json.dumps(dict(cpu=model_name, flags=flags, kernel=core.product_kernel(),
                                             torch=torch.__version__, onnxruntime=onnxruntime.__version__,
                                             reps=args.reps, alternate=args.alternate, results=results, equality=equality,
                                             real_scenes=real), indent=1))
    return 0


if __name__ == "__main__":
    sys.exit(main())
