"""On-disk feature cache: featurize once, train many epochs.

One shard per source file (datasets.registry.SourceFile): the C++ Featurizer's output for every
training window of that file, as plain `.npy` arrays that training opens memory-mapped
(`np.load(mmap_mode="r")`), ragged per-sample rows concatenated with offset tables. The raster
cell geometry is not stored (it is most of a sample's bytes, and it follows from the lanes): the
training step computes it for the top-k lanes only (`cells_for_top_lanes`), from the lane graph,
whose lanelets each shard keeps (`map_<j>.npz`).

A shard's folder is named by a key over FEATURE_VERSION, the model config, the window stride,
mirroring, and the sha256 of the source file and of its map file, so a change of any of them
builds a new shard; stale shards stay until `gohome-cache --prune` (or deleting the folder).
A shard is written to a temporary folder and renamed into place, so a killed build leaves no
half shard. Shards of different files are built in parallel processes.
"""
from __future__ import annotations

import argparse
import hashlib
import json
import mmap
import os
import resource
import shutil
import sys
import time
from pathlib import Path
from typing import Dict, List, Mapping, Optional, Sequence, Tuple

import numpy as np
import torch

from . import _core
from .featurizer import Featurizer, to_core_config, to_core_lanelets
from .datasets.registry import SourceFile, read_source_file
from .datasets.scene import Lanelet

# Bump when what a shard holds, or how it is computed, changes (2: sample ids name the location;
# 3: the readers' centerlines from bounds follow the core's rule, a point every 0.5 m).
FEATURE_VERSION = 3

_SAMPLE_ARRAYS = ("target_hist", "frame", "gt_future", "gt_pixel", "target_id", "t_now",
                  "sample_map", "lane_offsets", "agent_offsets", "rel_offsets")
# Model config keys that change the network but not one cached array (lane_frame: the lane-local
# points are computed from the map when a batch is read).
NETWORK_ONLY_KEYS = frozenset({"lane_frame"})
_ROW_ARRAYS = ("lane_points", "lane_piece", "lane_positive", "agent_feats", "agent_ids", "edges")


def file_sha256(path: Path) -> str:
    h = hashlib.sha256()
    with open(path, "rb") as f:
        for block in iter(lambda: f.read(1 << 20), b""):
            h.update(block)
    return h.hexdigest()


def shard_key(source: SourceFile, cfg: Mapping, stride: int) -> str:
    # Keys of the network alone are left out: the cached features do not depend on them.
    feature_cfg = {k: v for k, v in cfg.items() if k not in NETWORK_ONLY_KEYS}
    ident = dict(version=FEATURE_VERSION, cfg=feature_cfg, stride=int(stride), fmt=source.fmt,
                 mirror=bool(source.mirror), file=source.path.name, sha=file_sha256(source.path),
                 map_sha=file_sha256(source.map_path) if source.map_path and source.map_path.is_file() else None)
    return hashlib.sha256(json.dumps(ident, sort_keys=True).encode()).hexdigest()[:24]


# ---- lanelets <-> arrays ---------------------------------------------------------------------
def _ragged(items: Sequence[np.ndarray], dtype, width: Optional[int] = None):
    offsets = np.zeros(len(items) + 1, np.int64)
    offsets[1:] = np.cumsum([len(a) for a in items])
    shape = (0, width) if width else (0,)
    flat = np.concatenate([np.asarray(a, dtype).reshape((-1,) + shape[1:]) for a in items]) \
        if items else np.zeros(shape, dtype)
    return flat.astype(dtype), offsets


def lanelets_to_arrays(lanelets: Sequence[Lanelet]) -> Dict[str, np.ndarray]:
    none = np.zeros((0, 2))
    out = dict(ids=np.array([l.id for l in lanelets], np.int64),
               width=np.array([l.width for l in lanelets], np.float64))
    for name, get in (("centerline", lambda l: l.centerline), ("left_bound", lambda l: l.left_bound),
                      ("right_bound", lambda l: l.right_bound)):
        pts = [none if get(l) is None else np.asarray(get(l), np.float64).reshape(-1, 2) for l in lanelets]
        out[name], out[name + "_offsets"] = _ragged(pts, np.float64, 2)
        out[name + "_present"] = np.array([get(l) is not None for l in lanelets], bool)
    for name in ("predecessors", "successors", "left_neighbors", "right_neighbors"):
        out[name], out[name + "_offsets"] = _ragged([np.asarray(getattr(l, name), np.int64) for l in lanelets],
                                                    np.int64)
    return out


def lanelets_from_arrays(a: Mapping[str, np.ndarray]) -> List[Lanelet]:
    def part(name, i):
        o = a[name + "_offsets"]
        return a[name][o[i]:o[i + 1]]
    out = []
    for i in range(len(a["ids"])):
        bounds = {n: (part(n, i).copy() if a[n + "_present"][i] else None)
                  for n in ("centerline", "left_bound", "right_bound")}
        out.append(Lanelet(id=int(a["ids"][i]), centerline=bounds["centerline"],
                           left_bound=bounds["left_bound"], right_bound=bounds["right_bound"],
                           width=float(a["width"][i]),
                           **{n: [int(x) for x in part(n, i)] for n in
                              ("predecessors", "successors", "left_neighbors", "right_neighbors")}))
    return out


# ---- building one shard ----------------------------------------------------------------------
def _distinct_maps(scenarios) -> Tuple[List[Dict[str, np.ndarray]], Dict[int, int]]:
    """The scenarios' maps as arrays, each distinct map once (a file's scenarios share one), and
    the index of each scenario's map, by id(scenario)."""
    map_index: Dict[int, int] = {}
    maps: List[Dict[str, np.ndarray]] = []
    for sc in scenarios:
        arrays = lanelets_to_arrays(sc.lanelets)
        digest = hashlib.sha256(b"".join(np.ascontiguousarray(v).tobytes() for _, v in sorted(arrays.items()))).hexdigest()
        known = next((j for j, m in enumerate(maps) if m["_digest"] == digest), None)
        if known is None:
            arrays["_digest"] = digest
            maps.append(arrays)
            known = len(maps) - 1
        map_index[id(sc)] = known
    return maps, map_index


def _featurize_windows(featurizer, samples, map_index: Dict[int, int]):
    """Per-row lists (lanes, agents, edges), per-window lists, the kept sample ids and the counts
    of windows dropped by cause."""
    from .data import featurize_usable
    rows: Dict[str, list] = {k: [] for k in _ROW_ARRAYS}
    per: Dict[str, list] = {k: [] for k in ("target_hist", "frame", "gt_future", "gt_pixel", "target_id",
                                            "t_now", "sample_map", "n_lanes", "n_agents", "n_edges")}
    sample_ids: List[str] = []
    dropped: Dict[str, int] = {}
    for s in samples:
        f = featurize_usable(featurizer, s, dropped)
        if f is None:
            continue
        rows["lane_points"].append(f["lane_points"])
        rows["lane_piece"].append(np.asarray(f["lane_piece"], np.int32))
        rows["lane_positive"].append(np.asarray(f["lane_positive"], bool))
        rows["agent_feats"].append(f["agent_feats"])
        rows["agent_ids"].append(np.asarray(f["agent_ids"], np.int64))
        rels = [np.asarray(r, np.int32).reshape(-1, 2) for r in f["relations"]]
        rows["edges"].extend(rels)
        per["n_edges"].append([len(r) for r in rels])
        per["n_lanes"].append(len(f["lane_piece"]))
        per["n_agents"].append(len(f["agent_ids"]))
        per["target_hist"].append(f["target_hist"])
        per["frame"].append(f["frame"])
        per["gt_future"].append(f["gt_future"])
        per["gt_pixel"].append(int(f["gt_pixel"]))
        per["target_id"].append(int(s.target_id))
        per["t_now"].append(float(s.t_now))
        per["sample_map"].append(map_index[id(s.scenario)])
        sample_ids.append(s.sample_id)
    return rows, per, sample_ids, dropped


def _shard_arrays(rows: Dict[str, list], per: Dict[str, list], n: int, cfg: Mapping) -> Dict[str, np.ndarray]:
    """The shard's arrays: rows concatenated, windows stacked, offsets from the per-window counts."""
    p, th, t = int(cfg["lane_points"]), int(cfg["hist_steps"]), int(cfg["future_steps"])

    def cat(items, shape, dtype):
        return np.concatenate(items).astype(dtype) if items else np.zeros((0,) + shape, dtype)

    return dict(
        lane_points=cat(rows["lane_points"], (p, 5), np.float32),
        lane_piece=cat(rows["lane_piece"], (), np.int32),
        lane_positive=cat(rows["lane_positive"], (), bool),
        agent_feats=cat(rows["agent_feats"], (th, 6), np.float32),
        agent_ids=cat(rows["agent_ids"], (), np.int64),
        edges=cat(rows["edges"], (2,), np.int32),
        target_hist=np.asarray(per["target_hist"], np.float32).reshape(n, th * 3),
        frame=np.asarray(per["frame"], np.float64).reshape(n, 3),
        gt_future=np.asarray(per["gt_future"], np.float32).reshape(n, t, 2),
        gt_pixel=np.asarray(per["gt_pixel"], np.int64).reshape(n),
        target_id=np.asarray(per["target_id"], np.int64).reshape(n),
        t_now=np.asarray(per["t_now"], np.float64).reshape(n),
        sample_map=np.asarray(per["sample_map"], np.int32).reshape(n),
        lane_offsets=np.concatenate([[0], np.cumsum(per["n_lanes"], dtype=np.int64)]),
        agent_offsets=np.concatenate([[0], np.cumsum(per["n_agents"], dtype=np.int64)]),
        rel_offsets=np.concatenate([[0], np.cumsum(np.asarray(per["n_edges"], np.int64).reshape(-1))]),
    )


def build_shard(source: SourceFile, cfg: Mapping, stride: int, folder: Path) -> dict:
    """Featurizes every window of one file into `folder` (written through a temporary folder, so
    that a shard is complete or absent)."""
    from .data import enumerate_samples
    t0 = time.time()
    scenarios, report = read_source_file(source)
    samples = enumerate_samples(scenarios, cfg, stride=stride)
    maps, map_index = _distinct_maps(scenarios)
    rows, per, sample_ids, dropped = _featurize_windows(Featurizer(cfg), samples, map_index)
    arrays = _shard_arrays(rows, per, len(sample_ids), cfg)
    tmp = folder.with_name(folder.name + f".tmp{os.getpid()}")
    shutil.rmtree(tmp, ignore_errors=True)
    tmp.mkdir(parents=True)
    for k, v in arrays.items():
        np.save(tmp / f"{k}.npy", v)
    digests = []
    for j, m in enumerate(maps):
        digests.append(m.pop("_digest"))
        np.savez(tmp / f"map_{j}.npz", **m)
    meta = dict(version=FEATURE_VERSION, source=str(source.path), fmt=source.fmt, mirror=source.mirror,
                map=str(source.map_path) if source.map_path else None, stride=int(stride),
                samples=len(sample_ids), dropped=dropped, map_digests=digests, sample_ids=sample_ids,
                bytes=int(sum(v.nbytes for v in arrays.values())), seconds=time.time() - t0,
                read_report=report.summary() if hasattr(report, "summary") else None)
    (tmp / "meta.json").write_text(json.dumps(meta))
    shutil.rmtree(folder, ignore_errors=True)
    os.replace(tmp, folder)
    return meta


def _build_job(job) -> dict:
    source, cfg, stride, folder = job
    torch.set_num_threads(1)
    return build_shard(source, cfg, stride, Path(folder))


class Shard:
    """One built shard, its arrays opened memory-mapped on first use."""

    def __init__(self, folder: Path):
        self.folder = Path(folder)
        self.meta = json.loads((self.folder / "meta.json").read_text())
        self.n = int(self.meta["samples"])
        self._arrays: Optional[Dict[str, np.ndarray]] = None

    @property
    def arrays(self) -> Dict[str, np.ndarray]:
        if self._arrays is None:
            self._arrays = {k: np.load(self.folder / f"{k}.npy", mmap_mode="r")
                            for k in _SAMPLE_ARRAYS + _ROW_ARRAYS}
        return self._arrays

    def release(self) -> None:
        """Drops this process's mapping of the pages read so far (they stay in the page cache):
        an epoch over the whole cache would otherwise count every page in the RSS."""
        if self._arrays is None:
            return
        for a in self._arrays.values():
            mm = getattr(a, "_mmap", None)
            if mm is not None and hasattr(mm, "madvise") and len(mm):
                mm.madvise(mmap.MADV_DONTNEED)

    def lanelets(self, j: int) -> List[Lanelet]:
        with np.load(self.folder / f"map_{j}.npz") as z:
            return lanelets_from_arrays({k: z[k] for k in z.files})

    def sample(self, i: int) -> dict:
        a = self.arrays
        l0, l1 = int(a["lane_offsets"][i]), int(a["lane_offsets"][i + 1])
        n0, n1 = int(a["agent_offsets"][i]), int(a["agent_offsets"][i + 1])
        e = a["rel_offsets"][4 * i:4 * i + 5]
        edges = np.asarray(a["edges"][int(e[0]):int(e[4])], np.int64)
        rel = [edges[int(e[r] - e[0]):int(e[r + 1] - e[0])] for r in range(4)]
        # Copies: nothing handed out refers to the mapped pages (release() drops them).
        return dict(lane_points=np.array(a["lane_points"][l0:l1]),
                    lane_piece=np.array(a["lane_piece"][l0:l1], np.int64),
                    lane_positive=np.array(a["lane_positive"][l0:l1]),
                    agent_feats=np.array(a["agent_feats"][n0:n1]),
                    agent_ids=np.array(a["agent_ids"][n0:n1]),
                    relations=rel, target_hist=np.array(a["target_hist"][i]),
                    frame=np.array(a["frame"][i]), gt_future=np.array(a["gt_future"][i]),
                    gt_valid=np.ones(a["gt_future"].shape[1], bool), gt_pixel=np.int64(a["gt_pixel"][i]))


def raise_open_file_limit() -> None:
    """Every shard keeps a dozen mapped files open; lift the soft limit to the hard one."""
    soft, hard = resource.getrlimit(resource.RLIMIT_NOFILE)
    if hard == resource.RLIM_INFINITY or soft < hard:
        resource.setrlimit(resource.RLIMIT_NOFILE, (hard, hard))


class FeatureCache:
    """The shards of a list of source files under `root`, built where missing."""

    def __init__(self, root, cfg: Mapping, stride: int):
        self.root = Path(root).expanduser()
        self.cfg = dict(cfg)
        self.stride = int(stride)

    def folder(self, source: SourceFile) -> Path:
        return self.root / f"{source.path.stem.split('.')[0]}-{shard_key(source, self.cfg, self.stride)}"

    def ensure(self, sources: Sequence[SourceFile], workers: int = 1, progress: bool = False) -> List[Shard]:
        from tqdm import tqdm
        self.root.mkdir(parents=True, exist_ok=True)
        folders = [self.folder(s) for s in sources]
        todo = [(s, self.cfg, self.stride, str(f)) for s, f in zip(sources, folders)
                if not (f / "meta.json").exists()]
        if todo:
            bar = tqdm(total=len(todo), desc=f"feature cache ({len(sources) - len(todo)} of {len(sources)} "
                       "shards built)", unit="file", disable=not progress)
            if workers > 1 and len(todo) > 1:
                import multiprocessing as mp
                with mp.get_context("forkserver").Pool(workers, maxtasksperchild=8) as pool:
                    for _ in pool.imap_unordered(_build_job, todo):
                        bar.update(1)
            else:
                for job in todo:
                    _build_job(job)
                    bar.update(1)
            bar.close()
        raise_open_file_limit()
        return [Shard(f) for f in folders]

    def prune(self, keep: Sequence[Path]) -> List[Path]:
        """Deletes every shard folder under root that is not in keep; returns them."""
        keep = {Path(k).resolve() for k in keep}
        gone = []
        for f in sorted(self.root.iterdir()) if self.root.exists() else []:
            if f.is_dir() and f.resolve() not in keep:
                shutil.rmtree(f)
                gone.append(f)
        return gone


class CachedDataset(torch.utils.data.Dataset):
    """Training windows read from feature-cache shards. Items are the Featurizer's arrays without
    the raster cells, plus `graph` (an index into lane_graph()) and `index`."""

    def __init__(self, shards: Sequence[Shard], cfg: Mapping):
        self.shards = list(shards)
        self.cfg = dict(cfg)
        counts = np.array([s.n for s in self.shards], np.int64)
        self.starts = np.concatenate([[0], np.cumsum(counts)])
        # Global graph index per (shard, map): one graph per distinct map.
        self._graph_of: List[List[int]] = []
        self._graph_source: List[Tuple[int, int]] = []
        by_digest: Dict[str, int] = {}
        for si, s in enumerate(self.shards):
            ids = []
            for j, d in enumerate(s.meta["map_digests"]):
                if d not in by_digest:
                    by_digest[d] = len(self._graph_source)
                    self._graph_source.append((si, j))
                ids.append(by_digest[d])
            self._graph_of.append(ids)
        self._graphs: Dict[int, object] = {}
        self._local: Dict[int, np.ndarray] = {}
        self._core_cfg = None
        self._featurizer = None
        self.dropped: Dict[str, int] = {}
        for s in self.shards:
            for k, v in s.meta["dropped"].items():
                self.dropped[k] = self.dropped.get(k, 0) + int(v)

    def __len__(self) -> int:
        return int(self.starts[-1])

    def locate(self, i: int) -> Tuple[int, int]:
        si = int(np.searchsorted(self.starts, i, side="right") - 1)
        return si, i - int(self.starts[si])

    def __getitem__(self, i: int) -> dict:
        si, li = self.locate(int(i))
        shard = self.shards[si]
        f = shard.sample(li)
        f["graph"] = self._graph_of[si][int(shard.arrays["sample_map"][li])]
        f["index"] = int(i)
        if self.cfg.get("lane_frame") == "lane":  # a function of the map: not in the cache
            f["lane_local"] = self.piece_local_table(f["graph"])[np.asarray(f["lane_piece"], np.int64)]
        return f

    def sample_id(self, i: int) -> str:
        si, li = self.locate(int(i))
        return self.shards[si].meta["sample_ids"][li]

    def source_of(self, i: int) -> str:
        return self.shards[self.locate(int(i))[0]].meta["source"]

    def vehicle_of(self, i: int) -> str:
        """The window's vehicle: source file and track id (windows of one vehicle are correlated)."""
        si, li = self.locate(int(i))
        return f"{self.shards[si].meta['source']}/{int(self.shards[si].arrays['target_id'][li])}"

    def group_of(self, i: int) -> str:
        """The window's dataset, and for INTERACTION its location: `interaction/DR_USA_Roundabout_FT`."""
        meta = self.shards[self.locate(int(i))[0]].meta
        if meta["fmt"] == "interaction":
            return f"interaction/{Path(meta['source']).parent.name}"
        return meta["fmt"]

    def lane_graph(self, g: int):
        """The core LaneGraph of global graph index g (built on first use, then kept)."""
        graph = self._graphs.get(g)
        if graph is None:
            if self._core_cfg is None:
                self._core_cfg = to_core_config(self.cfg)
            si, j = self._graph_source[g]
            graph = _core.LaneGraph.build(to_core_lanelets(self.shards[si].lanelets(j)), self._core_cfg)
            self._graphs[g] = graph
        return graph

    def piece_local_table(self, g: int) -> np.ndarray:
        """Featurizer.piece_local_points of every piece of graph g, (pieces, lane_points, 5):
        computed once per graph, so an item only gathers its lanes' rows."""
        table = self._local.get(g)
        if table is None:
            if self._featurizer is None:
                self._featurizer = _core.Featurizer(to_core_config(self.cfg))
            graph = self.lane_graph(g)
            table = self._featurizer.piece_local_points(graph, list(range(graph.num_pieces)))
            self._local[g] = table
        return table

    def release(self) -> None:
        for s in self.shards:
            s.release()

    def nbytes(self) -> int:
        return int(sum(s.meta["bytes"] for s in self.shards))


def cells_for_top_lanes(featurizer: "_core.Featurizer", graph_of, batch: Mapping, top_lanes: torch.Tensor):
    """Raster cell geometry and pixels of the selected lanes only: (B, k, h*w, 6), (B, k, h*w).
    graph_of(g) gives the core LaneGraph of batch["graph"][i]; top_lanes (B, k) lane indices, -1
    for none (its cells get pixel -1, so they reach no pixel)."""
    top = top_lanes.detach().cpu().numpy()
    b, k = top.shape
    pieces = batch["lane_piece"]
    frames = batch["frame"].numpy()
    graphs = batch["graph"].tolist()
    cells = None
    geom_out = pixel_out = None
    for i in range(b):
        sel = top[i][top[i] >= 0]
        chosen = [int(p) for p in pieces[i][sel]]
        x, y, yaw = (float(v) for v in frames[i])
        geom, pixel = featurizer.raster_cells_for(graph_of(graphs[i]), _core.Pose2(x, y, yaw), chosen)
        if geom_out is None:
            cells = geom.shape[1]
            geom_out = np.zeros((b, k, cells, geom.shape[2]), np.float32)
            pixel_out = np.full((b, k, cells), -1, np.int64)
        n = len(chosen)
        geom_out[i, :n] = geom
        pixel_out[i, :n] = pixel
    return torch.from_numpy(geom_out), torch.from_numpy(pixel_out)


def window_batches(dataset, indices: Sequence[int], batch_size: int = 32):
    """Yields (indices, collated cpu batch) over these windows of a dataset, batch_size at a time."""
    from .data import collate
    for a in range(0, len(indices), batch_size):
        idx = list(indices[a:a + batch_size])
        yield idx, collate([dataset[i] for i in idx])


def heatmap_of(model, fz, dataset, batch, autocast: bool = False) -> np.ndarray:
    """(B, H*W) float32 numpy heatmap of one model on a collated batch of a dataset without
    raster cells, with the cells of the model's own top lanes (fz: a Featurizer of its config).
    autocast: the forward under torch.autocast("cpu", bfloat16)."""
    with torch.no_grad(), torch.autocast("cpu", dtype=torch.bfloat16, enabled=autocast):
        out = model(batch, None, lambda top: cells_for_top_lanes(fz, dataset.lane_graph, batch, top))
    return out["heatmap"].float().numpy()


def batched_heatmaps(models, dataset, indices: Sequence[int], batch_size: int = 32):
    """Yields (indices, heatmaps (B, H*W) float32 numpy averaged over models, cpu batch) for
    windows of a dataset without raster cells (CachedDataset, SampleDataset(with_cells=False)),
    each model with the cells of its own top lanes (models may differ in top_k only)."""
    fz = _core.Featurizer(to_core_config(models[0].cfg))
    for idx, batch in window_batches(dataset, indices, batch_size):
        heat = sum(heatmap_of(m, fz, dataset, batch) for m in models)
        yield idx, heat / len(models), batch


def evenly_spaced_indices(n_total: int, n: Optional[int]) -> List[int]:
    """At most n indices of range(n_total), evenly spaced (every file keeps its share)."""
    if n is None or int(n) >= n_total:
        return list(range(n_total))
    return np.unique(np.linspace(0, n_total - 1, int(n)).round().astype(np.int64)).tolist()


def cached_dataset(files: Sequence[SourceFile], cfg: Mapping, cache_dir=None, stride: int = 10,
                   workers: int = 1, progress: bool = False) -> "CachedDataset":
    """The windows of these files as a CachedDataset; the cache is $GOHOME_CACHE_DIR or
    ~/.cache/gohome/features unless given, and is built where missing."""
    root = cache_dir or default_cache_dir()
    shards = FeatureCache(root, cfg, stride).ensure(files, workers=workers, progress=progress)
    return CachedDataset(shards, cfg)


def cached_split(spec: str, cfg: Mapping, cache_dir=None, stride: int = 10, workers: int = 1) -> "CachedDataset":
    """A file source (e.g. splits:val) as a CachedDataset (cached_dataset)."""
    from .data import source_files
    files = source_files(spec)
    if files is None:
        raise ValueError(f"{spec} is not a file source")
    return cached_dataset(files, cfg, cache_dir, stride, workers)


def default_cache_dir() -> Path:
    env = os.environ.get("GOHOME_CACHE_DIR")
    return Path(env) if env else Path.home() / ".cache" / "gohome" / "features"


# ---- command line ----------------------------------------------------------------------------
def main(argv: Optional[Sequence[str]] = None) -> int:
    """gohome-cache: build the feature cache of a training config's data (samples.cache_dir, or
    $GOHOME_CACHE_DIR, or ~/.cache/gohome/features), where it is missing or stale."""
    from .featurizer import model_config
    from .data import source_files
    from .train import load_config
    ap = argparse.ArgumentParser(prog="gohome-cache", description=main.__doc__)
    ap.add_argument("--config", default=None)
    ap.add_argument("--workers", type=int, default=os.cpu_count() or 1)
    ap.add_argument("--prune", action="store_true", help="delete shards that this config does not use")
    ap.add_argument("overrides", nargs="*", help="key=value, as for gohome-train")
    args = ap.parse_args(argv)
    cfg = load_config(args.config, args.overrides)
    cache_dir = cfg["samples"].get("cache_dir") or default_cache_dir()
    mcfg = model_config(cfg.get("model"))
    cache = FeatureCache(cache_dir, mcfg, int(cfg["samples"]["stride"]))
    used = []
    for key in ("data", "val_data"):
        if not cfg.get(key):
            continue
        files = source_files(cfg[key], mirror=bool(cfg["samples"].get("mirror")) and key == "data")
        if files is None:
            print(f"gohome-cache: {key}={cfg[key]} is not a file source; nothing to cache", file=sys.stderr)
            continue
        t0 = time.time()
        ds = cached_dataset(files, mcfg, cache.root, cache.stride, args.workers, progress=True)
        used += [s.folder for s in ds.shards]
        print(json.dumps({key: cfg[key], "files": len(files), "windows": len(ds), "dropped": ds.dropped,
                          "bytes": ds.nbytes(), "seconds": round(time.time() - t0, 1)}))
    if args.prune:
        for f in cache.prune(used):
            print(f"gohome-cache: removed {f}", file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main())
