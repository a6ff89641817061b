"""The single conversion from scene.py records to the bound C++ core, and featurization.

Model config: the defaults are those of gohome::ModelConfig (C++), read through the bindings;
training configs only list overrides. Everything in the features comes from the C++ Featurizer.
"""
from __future__ import annotations

import json
from dataclasses import dataclass, field, replace
from typing import Dict, List, Mapping, Optional, Sequence, Tuple

import numpy as np

from . import _core
from .datasets.scene import Lanelet, Sample, Scenario, Track


# ---- model config ----------------------------------------------------------------------------
def default_model_config() -> dict:
    """gohome::ModelConfig defaults as a dict (the keys of the weights file's gohome_config)."""
    return json.loads(_core.ModelConfig().to_json())


def model_config(overrides: Optional[Mapping] = None) -> dict:
    """Defaults + overrides, validated by the C++ reader (unknown keys raise ConfigError)."""
    cfg = default_model_config()
    cfg.update(overrides or {})  # the C++ reader names an unknown key (optional keys are not in the defaults)
    return json.loads(to_core_config(cfg).to_json())


def to_core_config(cfg: Mapping) -> "_core.ModelConfig":
    return _core.ModelConfig.from_json(json.dumps(dict(cfg)))


# ---- scene records -> core -------------------------------------------------------------------
def _polyline(a) -> np.ndarray:
    if a is None:
        return np.zeros((0, 2))
    return np.asarray(a, dtype=np.float64).reshape(-1, 2)


def to_core_lanelets(lanelets: Sequence[Lanelet]) -> List["_core.Lanelet"]:
    out = []
    for l in lanelets:
        c = _core.Lanelet()
        c.id = int(l.id)
        c.centerline = _polyline(l.centerline)
        c.left_bound = _polyline(l.left_bound)
        c.right_bound = _polyline(l.right_bound)
        c.width = float(l.width)
        c.predecessors = [int(i) for i in l.predecessors]
        c.successors = [int(i) for i in l.successors]
        c.left_neighbors = [int(i) for i in l.left_neighbors]
        c.right_neighbors = [int(i) for i in l.right_neighbors]
        out.append(c)
    return out


def to_core_agents(tracks: Sequence[Track]) -> "_core.AgentList":
    agents = _core.AgentList()
    for tr in tracks:
        agents.append(_core.Agent.from_arrays(
            int(tr.id), str(tr.cls), float(tr.length), float(tr.width),
            np.asarray(tr.t, dtype=np.float64), np.asarray(tr.xy, dtype=np.float64).reshape(-1, 2),
            np.asarray(tr.yaw, dtype=np.float64), np.asarray(tr.vxy, dtype=np.float64).reshape(-1, 2),
            np.asarray(tr.valid, dtype=bool)))
    return agents


def without_bad_tracks(scenario: Scenario) -> Tuple[Scenario, List["_core.Rejection"]]:
    """The scenario less its tracks that fail the core's input checks (_core.check_agents:
    non-finite or out-of-bound values, times not increasing, bad sizes, repeated ids), and the
    core's Rejection of each. The scenario itself is returned when every track passes."""
    rejected = list(_core.check_agents(to_core_agents(scenario.tracks)))
    if not rejected:
        return scenario, []
    bad = {int(r.agent_id) for r in rejected}
    return replace(scenario, tracks=[t for t in scenario.tracks if int(t.id) not in bad]), rejected


def scenario_from_core(scene: "_core.Scene", dataset: str, name: str, dt: float) -> Scenario:
    """Core scene (e.g. gohome::synthetic::generate) -> scene.py records."""
    lanelets = []
    for c in scene.lanelets:
        lanelets.append(Lanelet(
            id=int(c.id), centerline=c.centerline,
            left_bound=c.left_bound if len(c.left_bound) else None,
            right_bound=c.right_bound if len(c.right_bound) else None,
            width=float(c.width), predecessors=list(c.predecessors), successors=list(c.successors),
            left_neighbors=list(c.left_neighbors), right_neighbors=list(c.right_neighbors)))
    tracks = []
    for a in scene.agents:
        h = a.arrays()
        tracks.append(Track(id=int(a.id), cls=_core.agent_class_name(a.cls), t=h["t"], xy=h["xy"],
                            yaw=h["yaw"], vxy=h["vxy"], valid=h["valid"], length=float(a.length),
                            width=float(a.width)))
    return Scenario(dataset=dataset, name=name, lanelets=lanelets, tracks=tracks, dt=dt)


@dataclass
class CoreScenario:
    """A scenario converted once: its lane graph and agents in the core's types."""

    graph: "_core.LaneGraph"
    agents: "_core.AgentList"
    index_of: Dict[int, int] = field(default_factory=dict)  # track id -> agent index

    @staticmethod
    def build(scenario: Scenario, cfg: Mapping) -> "CoreScenario":
        graph = _core.LaneGraph.build(to_core_lanelets(scenario.lanelets), to_core_config(cfg))
        agents = to_core_agents(scenario.tracks)
        return CoreScenario(graph, agents, {int(t.id): i for i, t in enumerate(scenario.tracks)})


class Featurizer:
    """Featurizes Samples of any Scenario; converts each scenario once (kept by identity)."""

    def __init__(self, cfg: Mapping):
        self.cfg = dict(cfg)
        self.core = _core.Featurizer(to_core_config(cfg))
        self._scenarios: Dict[int, CoreScenario] = {}

    def scenario(self, scenario: Scenario) -> CoreScenario:
        key = id(scenario)
        cs = self._scenarios.get(key)
        if cs is None:
            cs = CoreScenario.build(scenario, self.cfg)
            self._scenarios[key] = cs
        return cs

    def featurize(self, sample: Sample, with_cells: bool = True) -> Dict[str, np.ndarray]:
        """Model inputs and training targets of one sample, as numpy arrays.

        Keys: lane_points (L, P, 5), lane_piece (L), relations [4 x (E, 2)] (dst, src),
        agent_feats (N, Th, 6), agent_ids (N), target_hist (Th*3), frame (3) [x, y, yaw],
        gt_future (T, 2) target frame metres, gt_valid (T), gt_pixel (), lane_positive (L);
        with_cells: cell_geom (L, h*w, 6), cell_pixel (L, h*w).
        """
        cs = self.scenario(sample.scenario)
        if sample.target_id not in cs.index_of:
            raise _core.InputError(f"sample {sample.sample_id}: target {sample.target_id} not in scenario")
        idx = cs.index_of[sample.target_id]
        f = self.core.featurize(cs.graph, cs.agents, idx, float(sample.t_now))
        frame = f.frame
        out: Dict[str, np.ndarray] = dict(
            lane_points=f.lane_points, lane_piece=f.lane_piece,
            relations=[np.ascontiguousarray(r, dtype=np.int64) for r in f.relations],
            agent_feats=f.agent_feats, agent_ids=f.agent_ids, target_hist=f.target_hist,
            frame=np.array([frame.x, frame.y, frame.yaw]))
        if self.cfg.get("lane_frame") == "lane":
            out["lane_local"] = self.core.piece_local_points(cs.graph, list(f.lane_piece))
        # Ground truth: the target's future at t_now + (i+1) dt, interpolated as the featurizer does.
        steps = int(self.cfg["future_steps"])
        times = sample.t_now + self.cfg["dt"] * np.arange(1, steps + 1)
        states = self.core.states_at(cs.agents[idx], times)
        valid = states[:, 5] > 0
        world = states[:, :2]
        local = frame.to_local(world) if len(world) else world
        out["gt_future"] = np.where(valid[:, None], local, 0.0).astype(np.float32)
        out["gt_valid"] = valid
        end_world = world[-1]
        end_local = local[-1]
        out["gt_pixel"] = np.int64(self.core.pixel_index(float(end_local[0]), float(end_local[1]))
                                   if valid[-1] else -1)
        positive = np.zeros(f.num_lanes, dtype=bool)
        if valid[-1]:
            containing = set(cs.graph.pieces_containing(float(end_world[0]), float(end_world[1])))
            positive = np.array([int(p) in containing for p in out["lane_piece"]], dtype=bool)
        out["lane_positive"] = positive
        if with_cells:
            out.update(self.cells(sample, out))
        return out

    def cells(self, sample: Sample, feats: Mapping[str, np.ndarray]) -> Dict[str, np.ndarray]:
        """Raster cell geometry of every kept lane (the model picks its top-k among them)."""
        cs = self.scenario(sample.scenario)
        x, y, yaw = (float(v) for v in feats["frame"])
        geom, pixel = self.core.raster_cells_for(cs.graph, _core.Pose2(x, y, yaw),
                                                 [int(p) for p in feats["lane_piece"]])
        return dict(cell_geom=geom, cell_pixel=pixel)


def featurize(sample: Sample, cfg: Mapping) -> Dict[str, np.ndarray]:
    """One-off featurization (builds the scenario's lane graph; use Featurizer for many samples)."""
    return Featurizer(cfg).featurize(sample)
