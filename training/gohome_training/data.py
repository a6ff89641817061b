"""Data pipeline: scenario sources, sample enumeration, a cached featurized Dataset, collate.

Sources are named in the training config as `data=<name>[:<argument>]`:
  - `synthetic[:scenes=8,seed=0,layouts=intersection4/curve,agents=10,duration=8]` (built in);
  - a reader format of gohome_training.datasets (interaction, av2, commonroad, scenarionet):
    `interaction:/path/a.csv;/path/folder` or `interaction:inputs=/path/folder,map=/path/maps`,
    with `locations=A+B` to keep only those INTERACTION locations (folder names);
  - `splits:train|val|test[,parts=interaction+commonroad][,locations=A+B]`: the project's
    whole-file splits (datasets/splits.py);
  - any other name: SOURCES (add one with `register_source`), else the module
    `gohome_training.datasets.<name>` with `load_scenarios(argument: str) -> List[Scenario]`.
"""
from __future__ import annotations

import importlib
from typing import Callable, Dict, List, Mapping, Optional, Sequence

import numpy as np
import torch

from . import _core
from .featurizer import Featurizer, scenario_from_core
from .datasets.scene import Sample, Scenario

# ---- sources ---------------------------------------------------------------------------------
SOURCES: Dict[str, Callable[[str], List[Scenario]]] = {}


def register_source(name: str):
    """Decorator: register fn(argument: str) -> List[Scenario] under `name`."""
    def wrap(fn):
        SOURCES[name] = fn
        return fn
    return wrap


def parse_kv(arg: str) -> Dict[str, str]:
    out = {}
    for part in filter(None, (p.strip() for p in arg.split(","))):
        key, sep, value = part.partition("=")
        if not sep:
            raise ValueError(f"source argument '{part}' is not key=value")
        out[key.strip()] = value.strip()
    return out


SYNTHETIC_LAYOUTS = ("intersection4", "intersection_t", "curve", "merge", "straight", "roundabout")


@register_source("synthetic")
def synthetic_source(arg: str = "") -> List[Scenario]:
    """Scenes of gohome::synthetic, layouts cycled: scenes, seed, layouts (a/b/c), agents, duration."""
    kv = parse_kv(arg)
    known = {"scenes", "seed", "layouts", "agents", "duration", "dt"}
    unknown = set(kv) - known
    if unknown:
        raise ValueError(f"synthetic source: unknown keys {sorted(unknown)} (known: {sorted(known)})")
    scenes = int(kv.get("scenes", 8))
    seed = int(kv.get("seed", 0))
    layouts = kv.get("layouts", "/".join(SYNTHETIC_LAYOUTS)).split("/")
    out = []
    for i in range(scenes):
        opt = _core.synthetic.Options()
        opt.layout = _core.synthetic.layout_from_string(layouts[i % len(layouts)])
        opt.seed = seed + i
        opt.num_agents = int(kv.get("agents", 10))
        opt.duration = float(kv.get("duration", 8.0))
        opt.dt = float(kv.get("dt", 0.1))
        scene = _core.synthetic.generate(opt)
        name = f"{layouts[i % len(layouts)]}_{seed + i}"
        out.append(scenario_from_core(scene, "synthetic", name, opt.dt))
    return out


def load_source(spec: str) -> List[Scenario]:
    """`name[:argument]` -> scenarios. Lookup order: SOURCES; a reader format of
    gohome_training.datasets (argument: input files/folders separated by ';', optionally
    `inputs=a;b,map=path`); a module gohome_training.datasets.<name> with load_scenarios(argument)."""
    name, _, arg = spec.partition(":")
    if name in SOURCES:
        return SOURCES[name](arg)
    from . import datasets
    if name in datasets.FORMATS:
        inputs, map_path, locations = _format_arg(spec)
        scenarios, report = datasets.load(name, inputs, map_path, locations)
        return scenarios
    try:
        module = importlib.import_module(f"gohome_training.datasets.{name}")
    except ModuleNotFoundError as e:
        raise ValueError(f"unknown data source '{name}' (registered: {sorted(SOURCES)}, "
                         f"formats: {list(datasets.FORMATS)})") from e
    if not hasattr(module, "load_scenarios"):
        raise ValueError(f"gohome_training.datasets.{name} has no load_scenarios(argument)")
    return module.load_scenarios(arg)


def _format_arg(spec: str):
    name, _, arg = spec.partition(":")
    kv = parse_kv(arg) if "=" in arg else {"inputs": arg}
    unknown = set(kv) - {"inputs", "map", "locations"}
    if unknown:
        raise ValueError(f"data source '{spec}': unknown keys {sorted(unknown)} (inputs, map, locations)")
    inputs = [p for p in kv.get("inputs", "").split(";") if p]
    if not inputs:
        raise ValueError(f"data source '{spec}': no input files (e.g. {name}:/path/to/files)")
    locations = [x for x in kv["locations"].split("+") if x] if "locations" in kv else None
    return inputs, kv.get("map"), locations


def source_files(spec: str, mirror: bool = False):
    """The files behind a data source, for the feature cache: `splits:...` and the reader
    formats; None for sources that are not files (synthetic, registered functions). mirror: each
    file twice, as recorded and mirrored."""
    from dataclasses import replace
    from .datasets import registry, splits
    name, _, arg = spec.partition(":")
    if name == "splits":
        files = splits.source_files_arg(arg)
    elif name in registry.FORMATS and name not in SOURCES:
        inputs, map_path, locations = _format_arg(spec)
        files = registry.source_files(name, inputs, map_path, locations)
    else:
        return None
    if mirror:
        files = files + [replace(f, mirror=True) for f in files]
    return files


# ---- samples ---------------------------------------------------------------------------------
def enumerate_samples(scenarios: Sequence[Scenario], cfg: Mapping, stride: int = 10,
                      classes: Optional[Sequence[str]] = None) -> List[Sample]:
    """Training/evaluation targets of every scenario (datasets.samples rules: full history and
    future at t_now, windowed every `stride` steps unless the scenario fixes its current time).
    classes: default the model's covered classes (cfg["classes"])."""
    from .datasets.samples import WindowSpec, scenario_samples
    spec = WindowSpec(hist_steps=int(cfg["hist_steps"]), future_steps=int(cfg["future_steps"]),
                      stride=int(stride))
    classes = list(classes if classes is not None else cfg["classes"])
    out: List[Sample] = []
    for sc in scenarios:
        out.extend(scenario_samples(sc, spec, require_future=True, classes=classes))
    return out


# ---- dataset ---------------------------------------------------------------------------------
def featurize_usable(featurizer: Featurizer, s: Sample, dropped: Dict[str, int]) -> Optional[dict]:
    """The sample's features without raster cells, or None (counted in dropped by reason) when the
    model cannot serve it: the featurizer rejects it, no lane in range, or the future is missing."""
    try:
        f = featurizer.featurize(s, with_cells=False)
    except _core.InputError:
        reason = "input_error"
    else:
        if len(f["lane_piece"]) == 0:
            reason = "no_lanes"
        elif not f["gt_valid"].all():
            reason = "no_future"
        else:
            return f
    dropped[reason] = dropped.get(reason, 0) + 1
    return None


class SampleDataset(torch.utils.data.Dataset):
    """Featurized samples held in memory (for small sources; file sources train from the on-disk
    feature cache, feature_cache.py). prepare() featurizes every sample once; items add the raster
    cells of every kept lane (with_cells, what evaluation and export feed the model), or carry
    `graph` so that training computes the cells of the top lanes only.

    Samples the model cannot serve (no lane in range, ground truth missing) are dropped.
    """

    def __init__(self, samples: Sequence[Sample], cfg: Mapping, progress: bool = False,
                 with_cells: bool = True):
        self.cfg = dict(cfg)
        self.with_cells = with_cells
        self.featurizer = Featurizer(cfg)
        self.samples: List[Sample] = list(samples)
        self.progress = progress
        self._memory: List[dict] = []
        self.dropped: Dict[str, int] = {}
        self.featurize_calls = 0

    def prepare(self) -> "SampleDataset":
        from tqdm import tqdm
        kept, memory = [], []
        for s in tqdm(self.samples, desc="featurize", disable=not self.progress):
            self.featurize_calls += 1
            feats = featurize_usable(self.featurizer, s, self.dropped)
            if feats is not None:
                kept.append(s)
                memory.append(feats)
        self.samples, self._memory = kept, memory
        self._graph_index: Dict[int, int] = {}
        self._graph_scenarios: List[Scenario] = []
        for smp in self.samples:
            if id(smp.scenario) not in self._graph_index:
                self._graph_index[id(smp.scenario)] = len(self._graph_scenarios)
                self._graph_scenarios.append(smp.scenario)
        return self

    def lane_graph(self, g: int):
        """The core LaneGraph of graph index g (an item's `graph`)."""
        return self.featurizer.scenario(self._graph_scenarios[g]).graph

    def sample_id(self, i: int) -> str:
        return self.samples[i].sample_id

    def vehicle_of(self, i: int) -> str:
        s = self.samples[i]
        return f"{s.scenario.dataset}/{s.scenario.name}/{s.target_id}"

    def __len__(self) -> int:
        return len(self.samples)

    def __getitem__(self, i: int) -> dict:
        f = dict(self._memory[i])
        if self.with_cells:
            f.update(self.featurizer.cells(self.samples[i], f))
        else:
            f["graph"] = self._graph_index[id(self.samples[i].scenario)]
        f["index"] = i
        return f


# ---- collate ----------------------------------------------------------------------------------
def collate(items: Sequence[dict]) -> Dict[str, object]:
    """Pads lanes and agents; relations become flat (dst, src) rows into the B*L lane rows.
    Items with raster cells (cell_geom, cell_pixel) give them for every lane; items without
    (training) carry lane_piece and graph instead, for cells_for_top_lanes."""
    b = len(items)
    n_lanes = max(1, max(len(it["lane_piece"]) for it in items))
    n_agents = max(1, max(len(it["agent_ids"]) for it in items))
    p = items[0]["lane_points"].shape[1]
    th = items[0]["agent_feats"].shape[1]
    with_cells = "cell_geom" in items[0]
    lane_points = torch.zeros(b, n_lanes, p, items[0]["lane_points"].shape[2])
    lane_mask = torch.zeros(b, n_lanes, dtype=torch.bool)
    lane_positive = torch.zeros(b, n_lanes)
    lane_piece = torch.full((b, n_lanes), -1, dtype=torch.int64)
    with_local = "lane_local" in items[0]
    if with_local:
        lane_local = torch.zeros(b, n_lanes, p, items[0]["lane_local"].shape[2])
    agent_feats = torch.zeros(b, n_agents, th, items[0]["agent_feats"].shape[2])
    agent_mask = torch.zeros(b, n_agents, dtype=torch.bool)
    if with_cells:
        hw = items[0]["cell_geom"].shape[1]
        cell_geom = torch.zeros(b, n_lanes, hw, items[0]["cell_geom"].shape[2])
        cell_pixel = torch.full((b, n_lanes, hw), -1, dtype=torch.int64)
    edges: List[List[torch.Tensor]] = [[] for _ in range(4)]
    for i, it in enumerate(items):
        nl, na = len(it["lane_piece"]), len(it["agent_ids"])
        lane_points[i, :nl] = torch.from_numpy(np.asarray(it["lane_points"]))
        lane_mask[i, :nl] = True
        lane_positive[i, :nl] = torch.from_numpy(np.asarray(it["lane_positive"], dtype=np.float32))
        lane_piece[i, :nl] = torch.from_numpy(np.asarray(it["lane_piece"], dtype=np.int64))
        if with_local:
            lane_local[i, :nl] = torch.from_numpy(np.asarray(it["lane_local"]))
        agent_feats[i, :na] = torch.from_numpy(np.asarray(it["agent_feats"]))
        agent_mask[i, :na] = True
        if with_cells:
            cell_geom[i, :nl] = torch.from_numpy(np.asarray(it["cell_geom"]))
            cell_pixel[i, :nl] = torch.from_numpy(np.asarray(it["cell_pixel"], dtype=np.int64))
        for r in range(4):
            rel = torch.as_tensor(np.asarray(it["relations"][r], dtype=np.int64)).reshape(-1, 2)
            edges[r].append(rel.t() + i * n_lanes)
    out = dict(
        lane_points=lane_points, lane_mask=lane_mask, lane_positive=lane_positive, lane_piece=lane_piece,
        edges=[torch.cat(e, dim=1) if e else torch.zeros(2, 0, dtype=torch.int64) for e in edges],
        agent_feats=agent_feats, agent_mask=agent_mask,
        target_hist=torch.stack([torch.from_numpy(np.asarray(it["target_hist"])) for it in items]),
        gt_future=torch.stack([torch.from_numpy(np.asarray(it["gt_future"])) for it in items]),
        gt_pixel=torch.tensor([int(it["gt_pixel"]) for it in items], dtype=torch.int64),
        frame=torch.tensor(np.stack([it["frame"] for it in items])),
        index=torch.tensor([int(it.get("index", -1)) for it in items]),
    )
    if with_cells:
        out.update(cell_geom=cell_geom, cell_pixel=cell_pixel)
    if with_local:
        out["lane_local"] = lane_local
    if "graph" in items[0]:
        out["graph"] = torch.tensor([int(it["graph"]) for it in items], dtype=torch.int64)
    return out
