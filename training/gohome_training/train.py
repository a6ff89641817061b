"""gohome-train: train GOHOME on scenario sources.

    gohome-train [--config training/configs/default.yaml] [key=value ...]
    torchrun --nproc_per_node 2 -m gohome_training.train train.batch_size=16   # DDP, gloo, CPU
    gohome-train train.device=cuda ...                                           # one GPU

Adam, lr halved at the configured epochs; tqdm; a checkpoint per epoch and every
train.checkpoint_minutes within one; TensorBoard scalars in out_dir/tb and a metrics.jsonl.
File sources (splits:..., a reader format) train from the on-disk feature cache
(samples.cache_dir, default $GOHOME_CACHE_DIR or ~/.cache/gohome/features; feature_cache.py),
built where missing; gohome-cache builds it ahead.

resume=auto picks up out_dir/checkpoint_last.pt when it exists: model, optimizer, schedule, the
position in the epoch and the random state, so the resumed run ends with the weights of an
uninterrupted one, mid-epoch too, in one process or several. It refuses a checkpoint written
with another config (only epochs, max_steps, budget, device, threads, workers, progress and paths
may change), and a run that is already complete returns at once.
train.budget_minutes: stop cleanly when it is spent (checkpoint written; exit status 75), so a
long run goes on over several sessions by running the same command again.
"""
from __future__ import annotations

import argparse
import copy
import json
import math
import os
import random
import sys
import time
from pathlib import Path
from typing import Dict, List, Mapping, Optional, Sequence, Tuple

import numpy as np
import torch
import torch.distributed as dist
import yaml
from torch import nn

from .featurizer import model_config
from .data import SampleDataset, collate, enumerate_samples, load_source
from .losses import GohomeLoss
from .resources import config_dir
from .modules.gohome import GOHOME, model_end_points, nearest_end_distance

EXIT_BUDGET_SPENT = 75  # train.budget_minutes ran out: checkpoint written, run the command again
DEFAULT_CONFIG = config_dir() / "default.yaml"


# ---- config ----------------------------------------------------------------------------------
def apply_override(cfg: dict, item: str) -> None:
    """key=value, dotted keys for sections; the value is parsed as YAML. Keys must exist in the
    config, except under `model` (checked against gohome::ModelConfig when the model is built)."""
    key, sep, value = item.partition("=")
    if not sep:
        raise ValueError(f"override '{item}' is not key=value")
    parts = key.strip().split(".")
    node = cfg
    for p in parts[:-1]:
        if not isinstance(node.get(p), dict):
            if node is cfg and p == "model":
                node[p] = {}
            else:
                raise KeyError(f"override '{key}': '{p}' is not a section")
        node = node[p]
    leaf = parts[-1]
    if parts[0] != "model" and leaf not in node:
        raise KeyError(f"override '{key}': unknown key (see {DEFAULT_CONFIG.name})")
    parsed = yaml.safe_load(value) if value.strip() else None
    if isinstance(parsed, (dict, list)) and not value.lstrip().startswith(("{", "[")):
        parsed = value  # e.g. data=interaction:/path: a plain string, not a YAML mapping
    node[leaf] = parsed


def load_config(path: Optional[str] = None, overrides: Sequence[str] = ()) -> dict:
    """A run config: default.yaml, then the file at path (which lists only what it changes, and may
    name another config to build on with `base: FILE`, relative to its own folder), then the
    key=value overrides."""
    with open(DEFAULT_CONFIG) as f:
        cfg = yaml.safe_load(f)
    if path and Path(path).resolve() != DEFAULT_CONFIG:
        cfg = _merge(cfg, _read_config_file(Path(path), ()))
    for item in overrides:
        apply_override(cfg, item)
    cfg["model"] = cfg.get("model") or {}
    return cfg


def _read_config_file(path: Path, chain: Sequence[Path]) -> dict:
    """A config file with its `base:` chain merged under it (the base key itself dropped)."""
    path = path.resolve()
    if path in chain:
        raise ValueError(f"config {path}: `base:` loops: {' -> '.join(map(str, (*chain, path)))}")
    with open(path) as f:
        cfg = yaml.safe_load(f) or {}
    if not isinstance(cfg, dict):
        raise ValueError(f"config {path}: expected a mapping of keys, got {type(cfg).__name__}")
    base = cfg.pop("base", None)
    if base is None:
        return cfg
    if not isinstance(base, str) or not base:
        raise ValueError(f"config {path}: `base:` must name a config file, got {base!r}")
    base_path = path.parent / base
    if not base_path.is_file():
        raise ValueError(f"config {path}: base {base!r} not found (looked at {base_path})")
    return _merge(_read_config_file(base_path, (*chain, path)), cfg)


def _merge(base: dict, over: Mapping) -> dict:
    out = copy.deepcopy(base)
    for k, v in over.items():
        out[k] = _merge(out[k], v) if isinstance(v, Mapping) and isinstance(out.get(k), dict) else v
    return out


# ---- helpers ---------------------------------------------------------------------------------
def seed_everything(seed: int) -> None:
    random.seed(seed)
    np.random.seed(seed)
    torch.manual_seed(seed)


def _worker_init(worker_id: int) -> None:
    s = torch.initial_seed() % 2**32
    np.random.seed(s)
    random.seed(s)


def resolve_device(name: str, world: int = 1) -> torch.device:
    """train.device: "cpu", "cuda", "cuda:N", or "auto" (the first GPU when torch sees one)."""
    name = str(name).strip().lower()
    if name == "auto":
        name = "cuda" if torch.cuda.is_available() else "cpu"
    try:
        device = torch.device(name)
    except RuntimeError as e:
        raise ValueError(f"train.device={name!r}: expected cpu, cuda, cuda:N or auto ({e})") from None
    if device.type not in ("cpu", "cuda"):
        raise ValueError(f"train.device={name!r}: only cpu and cuda are supported")
    if device.type == "cuda":
        if not torch.cuda.is_available():
            raise RuntimeError(f"train.device={name!r}, but torch sees no CUDA device (torch "
                               f"{torch.__version__}, CUDA build {torch.version.cuda}); use "
                               "train.device=cpu or auto")
        if device.index is not None and device.index >= torch.cuda.device_count():
            raise RuntimeError(f"train.device={name!r}: only {torch.cuda.device_count()} CUDA "
                               "device(s) visible")
        if world > 1:
            raise ValueError("train.device=cuda supports one process; several processes "
                             "(torchrun) train on CPU with gloo")
    return device


def to_device(batch: Mapping[str, object], device: torch.device) -> Dict[str, object]:
    """Moves a collated batch (tensors and lists of tensors, e.g. edges) to device."""
    if device.type == "cpu":
        return dict(batch)
    move = lambda v: v.to(device, non_blocking=True)  # noqa: E731
    return {k: (move(v) if torch.is_tensor(v) else [move(t) for t in v] if isinstance(v, list) else v)
            for k, v in batch.items()}


class TrainStep(nn.Module):
    """Forward + completion + loss in one module, so DDP synchronises every gradient."""

    def __init__(self, model: GOHOME, loss_fn: GohomeLoss, force_positive_lanes: bool):
        super().__init__()
        self.model = model
        self.loss_fn = loss_fn
        self.force_positive_lanes = force_positive_lanes

    def forward(self, batch: Mapping[str, torch.Tensor], cells=None):
        priority = 2.0 * batch["lane_positive"] if self.force_positive_lanes else None
        out = self.model(batch, priority, cells)
        traj = self.model.complete(batch["target_hist"], batch["gt_future"][:, -1:]).squeeze(1)
        return self.loss_fn(out, batch, traj), out


def _dist_info():
    world = int(os.environ.get("WORLD_SIZE", "1"))
    if world > 1 and not dist.is_initialized():
        dist.init_process_group("gloo")
    rank = dist.get_rank() if dist.is_initialized() else 0
    return rank, (dist.get_world_size() if dist.is_initialized() else 1)


class TopLaneCells:
    """cells for GOHOME.forward: the raster cells of the top lanes of one batch, computed by the
    C++ featurizer from each item's lane graph (dataset.lane_graph), on the batch's device."""

    def __init__(self, dataset, cfg: Mapping):
        from . import _core
        from .featurizer import to_core_config
        self.dataset = dataset
        self.featurizer = _core.Featurizer(to_core_config(cfg))

    def __call__(self, cpu_batch: Mapping, device: torch.device):
        from .feature_cache import cells_for_top_lanes

        def cells(top_lanes: torch.Tensor):
            geom, pixel = cells_for_top_lanes(self.featurizer, self.dataset.lane_graph, cpu_batch, top_lanes)
            return geom.to(device), pixel.to(device)
        return None if "cell_geom" in cpu_batch else cells


@torch.no_grad()
def evaluate(model: GOHOME, loader, loss_fn: GohomeLoss, max_samples: int, miss_threshold: float,
             device: torch.device = torch.device("cpu"), cells: Optional[TopLaneCells] = None) -> Dict[str, float]:
    """Validation losses (true top-k, no forcing) and sampler metrics on up to max_samples, at the
    model's own sampler settings. cells: for batches without raster cells (TopLaneCells). When
    the loader's dataset tells each window's group (CachedDataset.group_of: the dataset, and the
    INTERACTION location), minFDE is given per group too (`minFDE6/interaction/DR_...`)."""
    num_modes = int(model.cfg["num_modes"])
    model.eval()
    sums: Dict[str, float] = {}
    n_batches = 0
    fde, miss, recall = [], [], []
    base = _base_dataset(loader.dataset)
    group_of = getattr(base, "group_of", None)
    by_group: Dict[str, List[float]] = {}
    for cpu_batch in loader:
        batch = to_device(cpu_batch, device)
        out = model(batch, None, cells(cpu_batch, device) if cells is not None else None)
        traj = model.complete(batch["target_hist"], batch["gt_future"][:, -1:]).squeeze(1)
        losses = loss_fn(out, batch, traj)
        for k, v in losses.items():
            sums[k] = sums.get(k, 0.0) + float(v)
        n_batches += 1
        heat = out["heatmap"].cpu().numpy()
        top_lanes = out["top_lanes"].cpu()
        for i in range(heat.shape[0]):
            pos = cpu_batch["lane_positive"][i] > 0
            if pos.any():
                top = top_lanes[i]
                recall.append(float(pos[top[top >= 0]].any()))
            if len(fde) >= max_samples:
                continue
            ends = model_end_points(model, heat[i])
            gt = cpu_batch["gt_future"][i, -1].numpy().astype(np.float64)
            d = nearest_end_distance(ends, gt)
            fde.append(d)
            miss.append(float(d > miss_threshold))
            if group_of is not None and math.isfinite(d):
                by_group.setdefault(group_of(int(cpu_batch["index"][i])), []).append(d)
    model.train()
    metrics = {k: v / max(1, n_batches) for k, v in sums.items()}
    if fde:
        finite = [d for d in fde if math.isfinite(d)]
        metrics[f"minFDE{num_modes}"] = float(np.mean(finite)) if finite else float("nan")
        metrics[f"MR{num_modes}"] = float(np.mean(miss))
    if recall:
        metrics["lane_recall"] = float(np.mean(recall))
    for group, values in sorted(by_group.items()):
        metrics[f"minFDE{num_modes}/{group}"] = float(np.mean(values))
    return metrics


# Model config keys a fine-tuning run may change from its init_from weights: they change how a
# map becomes lanes, not one parameter's shape or meaning.
_INIT_FREE_KEYS = frozenset({"lane_max_width"})


def _init_weights(model: GOHOME, path: str, mcfg: Mapping) -> None:
    """Starts from the weights of a checkpoint (.pt) or an exported .safetensors file, with a
    fresh optimizer and schedule (fine-tuning); the model config must be the same."""
    from .export import load_model
    source = load_model(path)
    other = dict(source.cfg)
    diff = {k: (other.get(k), v) for k, v in mcfg.items() if k not in _INIT_FREE_KEYS and other.get(k) != v}
    if diff:
        raise ValueError(f"init_from {path}: model config differs (key: (file, run)): {diff}")
    model.load_state_dict(source.state_dict())


# ---- training --------------------------------------------------------------------------------
def _dataset(spec: str, mcfg: Mapping, samples_cfg: Mapping, mirror: bool, progress: bool):
    """A source as a training dataset without raster cells: file sources from the feature cache
    (samples.cache_dir, default $GOHOME_CACHE_DIR or ~/.cache/gohome/features), others
    featurized in memory."""
    from .data import source_files
    from .feature_cache import cached_dataset
    stride = int(samples_cfg["stride"])
    files = source_files(spec, mirror=mirror)
    if files is not None:
        workers = int(samples_cfg.get("cache_workers") or os.cpu_count() or 1)
        return cached_dataset(files, mcfg, samples_cfg.get("cache_dir"), stride, workers, progress)
    scenarios = load_source(spec)
    if mirror:
        from .datasets.augment import with_mirrored
        scenarios = with_mirrored(scenarios)
    samples = enumerate_samples(scenarios, mcfg, stride=stride)
    return SampleDataset(samples, mcfg, progress=progress, with_cells=False).prepare()


def evenly_spaced(dataset, n: Optional[int]):
    """At most n windows of dataset, evenly spaced over it (every file keeps its share)."""
    from .feature_cache import evenly_spaced_indices
    if n is None or int(n) >= len(dataset):
        return dataset
    return torch.utils.data.Subset(dataset, evenly_spaced_indices(len(dataset), n))


def build_datasets(cfg: Mapping, mcfg: Mapping, progress: bool):
    scfg = cfg["samples"]
    train = _dataset(cfg["data"], mcfg, scfg, bool(scfg.get("mirror")), progress)
    val = None
    if cfg.get("val_data"):  # validation is never mirrored
        val = _dataset(cfg["val_data"], mcfg, scfg, False, progress)
        val = evenly_spaced(val, cfg.get("eval", {}).get("windows"))
    return train, val


def _base_dataset(ds):
    return ds.dataset if isinstance(ds, torch.utils.data.Subset) else ds


class WindowOrder(torch.utils.data.Sampler):
    """The order in which training visits the windows: an endless stream of passes, each a fresh
    permutation seeded by (seed, pass); epoch e is positions [e*P, (e+1)*P) of that stream, with
    P = samples_per_epoch (or every window). Rank r of W ranks takes every W-th position (P is
    rounded down to a multiple of W, so every rank takes as many steps). The order depends on
    nothing else, so a run resumed at any step draws what the uninterrupted run draws:
    set_epoch(e, skip) starts epoch e after `skip` of this rank's windows."""

    def __init__(self, n: int, seed: int, per_epoch: Optional[int] = None, rank: int = 0, world: int = 1):
        self.n, self.seed, self.rank, self.world = int(n), int(seed), int(rank), int(world)
        per = min(int(per_epoch), self.n) if per_epoch else self.n
        self.per_epoch = max(self.world, per - per % self.world)
        self.epoch, self.skip = 0, 0
        self._pass_cache: Dict[int, torch.Tensor] = {}

    def set_epoch(self, epoch: int, skip: int = 0) -> None:
        self.epoch, self.skip = int(epoch), int(skip)

    def _pass(self, p: int) -> torch.Tensor:
        if p not in self._pass_cache:
            g = torch.Generator().manual_seed(self.seed * 1_000_003 + p)
            self._pass_cache = {p: torch.randperm(self.n, generator=g)}
        return self._pass_cache[p]

    def __len__(self) -> int:
        return self.per_epoch // self.world - self.skip

    def __iter__(self):
        start = self.epoch * self.per_epoch
        for k in range(self.rank + self.skip * self.world, self.per_epoch, self.world):
            pos = start + k
            yield int(self._pass(pos // self.n)[pos % self.n])


# Keys that may differ between a run and its resumption: they change where, how fast or how
# long it runs, not what one epoch computes (init_from: a resumed run takes its weights from the
# checkpoint, not from there).
_RESUME_FREE_KEYS = {"resume", "out_dir", "train.epochs", "train.max_steps", "train.progress",
                     "train.device", "train.num_workers", "train.threads", "train.log_every",
                     "train.budget_minutes", "train.checkpoint_minutes", "samples.cache_dir",
                     "samples.cache_workers", "init_from"}
# Keys added after runs were checkpointed, with the value that behaves as before: a checkpoint
# without the key resumes under that value.
_ADDED_KEY_DEFAULTS = {"samples.history_cut": 0.0, "loss.heatmap_reduction": "pixel_mean"}


def _flat(cfg: Mapping, prefix: str = "") -> Dict[str, object]:
    out: Dict[str, object] = {}
    for k, v in cfg.items():
        if isinstance(v, Mapping) and k != "model":
            out.update(_flat(v, f"{prefix}{k}."))
        else:
            out[f"{prefix}{k}"] = v
    return out


def read_checkpoint(path) -> dict:
    """A training checkpoint, unpickled by torch's weights-only loader: tensors, containers and
    numbers, plus the numpy types of the RNG state. Anything else in the file (a crafted pickle
    that would run code) is refused."""
    try:
        from numpy._core.multiarray import _reconstruct
    except ImportError:  # numpy < 2
        from numpy.core.multiarray import _reconstruct
    allowed = [np.ndarray, np.dtype, _reconstruct, type(np.dtype("uint32"))]
    with torch.serialization.safe_globals(allowed):
        return torch.load(path, map_location="cpu", weights_only=True)


def _load_resume(cfg: Mapping, out_dir: Path) -> Optional[dict]:
    """The checkpoint to resume from (resume: a path, or "auto" for out_dir/checkpoint_last.pt
    when it exists), after checking that it belongs to this run's config."""
    resume = cfg.get("resume")
    if resume == "auto":
        resume = str(out_dir / "checkpoint_last.pt") if (out_dir / "checkpoint_last.pt").exists() else None
    if not resume:
        return None
    try:
        ckpt = read_checkpoint(resume)
    except Exception as e:  # a truncated or foreign file
        raise RuntimeError(f"resume={resume}: cannot read the checkpoint ({e}); delete it or "
                           "choose another out_dir") from None
    old, new = _flat(ckpt.get("config") or {}), _flat(cfg)
    old = {**_ADDED_KEY_DEFAULTS, **old}
    new = {**_ADDED_KEY_DEFAULTS, **new}
    diff = sorted(k for k in set(old) | set(new)
                  if k not in _RESUME_FREE_KEYS and old.get(k) != new.get(k))
    if diff:
        shown = ", ".join(f"{k}: {old.get(k)!r} -> {new.get(k)!r}" for k in diff[:6])
        raise ValueError(f"resume={resume}: the checkpoint was written by a run with another config "
                         f"({shown}); use another out_dir, or delete the old run")
    return ckpt


def _resume_point(ckpt: Mapping) -> Tuple[int, int]:
    """(epoch, windows of this rank already done in it) where a checkpoint goes on."""
    if "next_epoch" in ckpt:
        return int(ckpt["next_epoch"]), int(ckpt["next_skip"])
    return int(ckpt["epoch"]) + 1, 0  # an epoch-end checkpoint of an older version


def _run_complete(ckpt: Mapping, tcfg: Mapping) -> bool:
    epoch, skip = _resume_point(ckpt)
    if epoch >= int(tcfg["epochs"]):
        return True
    max_steps = tcfg.get("max_steps")
    return max_steps is not None and int(ckpt["global_step"]) >= int(max_steps)


def _read_history(out_dir: Path, last_epoch: int) -> List[dict]:
    """The metrics.jsonl records of epochs 1..last_epoch."""
    path = out_dir / "metrics.jsonl"
    if not path.exists():
        return []
    records = [json.loads(line) for line in path.read_text().splitlines() if line.strip()]
    return [r for r in records if int(r["epoch"]) <= last_epoch]


def _write_history(out_dir: Path, history: Sequence[Mapping]) -> None:
    tmp = out_dir / "metrics.jsonl.tmp"
    tmp.write_text("".join(json.dumps(r) + "\n" for r in history))
    os.replace(tmp, out_dir / "metrics.jsonl")


def _save_atomic(obj, path: Path) -> None:
    """torch.save through a temporary file: a run killed while saving leaves the previous file."""
    tmp = path.with_name(path.name + ".tmp")
    torch.save(obj, tmp)
    os.replace(tmp, path)


def _write_summary(out_dir: Path, summary: Mapping, rank: int) -> None:
    """summary.json: the run's state for scripts (complete: false when the budget stopped it)."""
    if rank == 0:
        tmp = out_dir / "summary.json.tmp"
        tmp.write_text(json.dumps({k: v for k, v in summary.items() if not k.startswith("step_")}, indent=1))
        os.replace(tmp, out_dir / "summary.json")


class _Clock:
    """When to write a mid-epoch checkpoint and when the budget is spent; rank 0 decides and the
    other ranks follow, so that all stop at the same step."""

    def __init__(self, tcfg: Mapping, world: int):
        self.start = time.time()
        self.last_save = self.start
        self.every = float(tcfg.get("checkpoint_minutes") or 0) * 60.0
        budget = tcfg.get("budget_minutes")
        self.deadline = self.start + float(budget) * 60.0 if budget is not None else None
        self.world = world

    def poll(self) -> Tuple[bool, bool]:
        now = time.time()
        flags = torch.tensor([float(self.every > 0 and now - self.last_save >= self.every),
                              float(self.deadline is not None and now >= self.deadline)])
        if self.world > 1:
            dist.broadcast(flags, 0)
        return bool(flags[0]), bool(flags[1])


class _Trainer:
    """One training run, in the steps run() takes: set up, restore, train epoch by epoch, sum up.
    Its fields are the run's state, which a checkpoint saves and restores."""

    def __init__(self, cfg: Mapping):
        self.cfg = cfg
        self.rank, self.world = _dist_info()
        self.tcfg, self.lcfg = cfg["train"], cfg["loss"]
        if self.tcfg.get("threads"):
            torch.set_num_threads(int(self.tcfg["threads"]))
        self.device = resolve_device(self.tcfg.get("device", "cpu"), self.world)
        seed_everything(int(cfg["seed"]) + self.rank)
        self.mcfg = model_config(cfg.get("model"))
        self.out_dir = Path(cfg["out_dir"])
        if self.rank == 0:
            self.out_dir.mkdir(parents=True, exist_ok=True)
        self.progress = bool(self.tcfg.get("progress", True)) and self.rank == 0
        self.clock = _Clock(self.tcfg, self.world)
        self.history_cut = float(cfg.get("samples", {}).get("history_cut") or 0.0)
        if not 0.0 <= self.history_cut <= 1.0:
            raise ValueError(f"samples.history_cut must be a share in [0, 1], not {self.history_cut}")
        self.resume_ckpt = _load_resume(cfg, self.out_dir)
        if self.resume_ckpt is not None and int(self.resume_ckpt.get("world", self.world)) != self.world:
            raise ValueError(f"resume: {self.out_dir} was trained by {self.resume_ckpt['world']} process(es), "
                             f"this run has {self.world}; the window order and the batch per step depend on "
                             "it, so resume it with as many (torchrun --nproc_per_node), or use another out_dir")
        # Run state (saved in checkpoints).
        self.start_epoch, self.skip, self.global_step, self.samples_seen = 0, 0, 0, 0
        self.sums: Dict[str, float] = {}
        self.n_steps, self.epoch_seconds = 0, 0.0
        self.history: List[dict] = []
        self.step_losses: List[float] = []
        self.step_components: List[Dict[str, float]] = []
        self.writer = None

    def finished_summary(self) -> Optional[dict]:
        """The summary of a run the checkpoint already completed, else None."""
        ckpt = self.resume_ckpt
        if ckpt is None or not _run_complete(ckpt, self.tcfg):
            return None
        # Nothing left to train: a resumable recipe re-enters finished stages at no cost.
        print(f"gohome-train: {self.out_dir} already holds the whole run (epoch {_resume_point(ckpt)[0]}, "
              f"step {int(ckpt['global_step'])}); nothing to do", file=sys.stderr)
        summary = dict(rank=self.rank, world=self.world, device=str(self.device),
                       global_step=int(ckpt["global_step"]), step_losses=[], step_components=[],
                       history=_read_history(self.out_dir, _resume_point(ckpt)[0]),
                       checkpoint=str(self.out_dir / "checkpoint_last.pt"), train_samples=None,
                       samples_seen=int(ckpt.get("samples_seen", 0)), complete=True)
        _write_summary(self.out_dir, summary, self.rank)
        if self.world > 1:
            dist.destroy_process_group()
        return summary

    def build(self, datasets=None) -> None:
        """Datasets and loaders, the model, its loss, optimizer and schedule."""
        cfg, tcfg, lcfg, mcfg = self.cfg, self.tcfg, self.lcfg, self.mcfg
        self.train_ds, val_ds = datasets if datasets is not None else build_datasets(cfg, mcfg, self.progress)
        if len(self.train_ds) == 0:
            raise RuntimeError(f"no training samples (dropped: {getattr(self.train_ds, 'dropped', {})})")
        batch_size = int(tcfg["batch_size"])
        self.order = WindowOrder(len(self.train_ds), int(cfg["seed"]), tcfg.get("samples_per_epoch"),
                                 self.rank, self.world)
        self.loader = torch.utils.data.DataLoader(
            self.train_ds, batch_size=batch_size, shuffle=False, sampler=self.order,
            num_workers=int(tcfg["num_workers"]), collate_fn=collate, worker_init_fn=_worker_init,
            persistent_workers=False, drop_last=False, pin_memory=self.device.type == "cuda")
        self.val_loader = None
        if val_ds is not None and len(val_ds) and self.rank == 0:
            self.val_loader = torch.utils.data.DataLoader(val_ds, batch_size=batch_size,
                                                          shuffle=False, num_workers=0, collate_fn=collate)
        self.train_cells = TopLaneCells(_base_dataset(self.train_ds), mcfg)
        self.val_cells = TopLaneCells(_base_dataset(val_ds), mcfg) if self.val_loader is not None else None

        torch.manual_seed(int(cfg["seed"]))  # same initial weights on every rank
        self.model = GOHOME(mcfg)
        self.loss_fn = GohomeLoss.from_config(self.model.grid, lcfg)
        self.step_module: nn.Module = TrainStep(self.model, self.loss_fn,
                                                bool(lcfg["force_positive_lanes"])).to(self.device)
        if self.world > 1:  # every parameter takes part in every step
            self.step_module = nn.parallel.DistributedDataParallel(self.step_module)
        self.optimizer = torch.optim.Adam(self.model.parameters(), lr=float(tcfg["lr"]))
        self.scheduler = torch.optim.lr_scheduler.MultiStepLR(
            self.optimizer, milestones=[int(m) for m in tcfg["lr_milestones"]], gamma=float(tcfg["lr_gamma"]))
        if cfg.get("init_from"):
            _init_weights(self.model, str(cfg["init_from"]), mcfg)

    def restore(self) -> None:
        """The resume checkpoint's state (weights, optimizer, schedule, position, RNGs), if any."""
        ckpt = self.resume_ckpt
        if ckpt is not None:
            self.model.load_state_dict(ckpt["model"])
            self.optimizer.load_state_dict(ckpt["optimizer"])
            self.scheduler.load_state_dict(ckpt["scheduler"])
            self.start_epoch, self.skip = _resume_point(ckpt)
            self.global_step = int(ckpt["global_step"])
            self.samples_seen = int(ckpt.get("samples_seen", 0))
            partial = ckpt.get("partial_epoch") or {}
            if self.skip and partial:
                self.sums, self.n_steps = dict(partial["sums"]), int(partial["steps"])
                self.epoch_seconds = float(partial["seconds"])
            if "rng" in ckpt:
                torch.set_rng_state(ckpt["rng"]["torch"])
                np.random.set_state(ckpt["rng"]["numpy"])
                random.setstate(ckpt["rng"]["python"])
            if self.rank == 0:
                self.history = _read_history(self.out_dir, self.start_epoch)
        if self.rank == 0:
            # A fresh run starts metrics.jsonl anew; a resumed one drops the records of an epoch
            # whose checkpoint was never written.
            _write_history(self.out_dir, self.history)
            from torch.utils.tensorboard import SummaryWriter
            self.writer = SummaryWriter(str(self.out_dir / "tb"))

    def save(self, epoch: int, next_epoch: int, next_skip: int, tag: Optional[str]) -> None:
        if self.rank != 0:
            return
        rng = dict(torch=torch.get_rng_state(), numpy=np.random.get_state(), python=random.getstate())
        partial = dict(sums=self.sums, steps=self.n_steps, seconds=self.epoch_seconds) if next_skip else None
        ckpt = dict(model=self.model.state_dict(), optimizer=self.optimizer.state_dict(),
                    scheduler=self.scheduler.state_dict(), epoch=epoch, next_epoch=next_epoch,
                    next_skip=next_skip, global_step=self.global_step, samples_seen=self.samples_seen,
                    world=self.world, partial_epoch=partial, model_config=self.mcfg, config=dict(self.cfg),
                    rng=rng)
        if tag:
            _save_atomic(ckpt, self.out_dir / tag)
        _save_atomic(ckpt, self.out_dir / "checkpoint_last.pt")

    def step(self, batch) -> Dict[str, float]:
        """One optimizer step on a batch; the losses as floats."""
        if self.history_cut > 0:
            from .datasets.augment import cut_target_history
            # Keyed on the step, so a resumed run cuts the same windows as an uninterrupted one.
            rng = np.random.default_rng((int(self.cfg["seed"]), self.rank, self.global_step))
            cut_target_history(batch, self.train_cells.featurizer, self.history_cut, rng)
        losses, _ = self.step_module(to_device(batch, self.device), self.train_cells(batch, self.device))
        self.optimizer.zero_grad(set_to_none=True)
        losses["loss"].backward()
        if self.tcfg.get("grad_clip"):
            nn.utils.clip_grad_norm_(self.model.parameters(), float(self.tcfg["grad_clip"]))
        self.optimizer.step()
        return {k: float(v.detach()) for k, v in losses.items()}

    def train_epoch(self, epoch: int) -> bool:
        """The rest of one epoch (after a resume: from its skip). True when the budget stopped it."""
        from tqdm import tqdm

        tcfg, max_steps = self.tcfg, self.tcfg.get("max_steps")
        step_times = os.environ.get("GOHOME_STEP_TIMES") == "1" and self.rank == 0
        release_every = 50  # steps between dropping the feature cache's mapped pages (RSS)
        self.order.set_epoch(epoch, self.skip)
        done_in_epoch = self.skip  # windows of this rank
        self.skip = 0
        if done_in_epoch == 0:
            self.sums, self.n_steps, self.epoch_seconds = {}, 0, 0.0
        t0 = time.time()
        bar = tqdm(self.loader, desc=f"epoch {epoch + 1}/{int(tcfg['epochs'])}", disable=not self.progress,
                   leave=False)
        t_step = time.time()
        for batch in bar:
            values = self.step(batch)
            if step_times:  # bench/train_throughput.py reads these
                print(f"step_time {time.time() - t_step:.6f}", file=sys.stderr, flush=True)
                t_step = time.time()
            self.global_step += 1
            self.n_steps += 1
            done_in_epoch += len(batch["index"])
            self.samples_seen += len(batch["index"]) * self.world
            for k, v in values.items():
                self.sums[k] = self.sums.get(k, 0.0) + v
            self.step_losses.append(values["loss"])
            self.step_components.append(values)
            bar.set_postfix(loss=f"{values['loss']:.4f}")
            if self.writer is not None and self.global_step % int(tcfg.get("log_every", 20)) == 0:
                self.writer.add_scalar("step/loss", values["loss"], self.global_step)
                self.writer.add_scalar("step/samples_seen", self.samples_seen, self.global_step)
            if self.global_step % release_every == 0 and hasattr(_base_dataset(self.train_ds), "release"):
                _base_dataset(self.train_ds).release()
            if max_steps is not None and self.global_step >= int(max_steps):
                break
            if done_in_epoch >= self.order.per_epoch // self.world:
                continue  # the epoch's end writes the checkpoint
            save_now, out_of_time = self.clock.poll()
            if out_of_time or save_now:
                self.epoch_seconds += time.time() - t0
                t0 = time.time()
                self.save(epoch, epoch, done_in_epoch, None)
                self.clock.last_save = time.time()
                if out_of_time:
                    return True
        self.epoch_seconds += time.time() - t0
        return False

    def end_epoch(self, epoch: int) -> None:
        """Epoch metrics (training means, validation), the schedule's step, the epoch checkpoint."""
        metrics = {f"train/{k}": v / max(1, self.n_steps) for k, v in self.sums.items()}
        metrics["train/lr"] = self.optimizer.param_groups[0]["lr"]
        metrics["train/seconds"] = self.epoch_seconds
        metrics["train/samples_seen"] = self.samples_seen
        self.scheduler.step()
        if self.rank == 0:
            if self.val_loader is not None:
                ecfg = self.cfg.get("eval", {})
                val = evaluate(self.model, self.val_loader, self.loss_fn, int(ecfg.get("max_samples", 200)),
                               float(ecfg.get("miss_threshold", 2.0)), self.device, self.val_cells)
                metrics.update({f"val/{k}": v for k, v in val.items()})
            for k, v in metrics.items():
                self.writer.add_scalar(k, v, epoch + 1)
            self.writer.flush()
            record = dict(epoch=epoch + 1, global_step=self.global_step, **metrics)
            self.history.append(record)
            with open(self.out_dir / "metrics.jsonl", "a") as f:
                f.write(json.dumps(record) + "\n")
        self.save(epoch, epoch + 1, 0, f"checkpoint_epoch{epoch + 1:03d}.pt")
        self.clock.last_save = time.time()
        if self.world > 1:
            dist.barrier()

    def train(self) -> dict:
        """Epochs from the resume point to the end, the budget or max_steps; the run's summary."""
        max_steps = self.tcfg.get("max_steps")
        stopped = False
        for epoch in range(self.start_epoch, int(self.tcfg["epochs"])):
            stopped = self.train_epoch(epoch)
            if stopped:
                if self.rank == 0:
                    print(f"gohome-train: budget of {self.tcfg.get('budget_minutes')} min spent at epoch "
                          f"{epoch + 1}, step {self.global_step}; checkpoint written, the same command goes on",
                          file=sys.stderr)
                break
            self.end_epoch(epoch)
            if max_steps is not None and self.global_step >= int(max_steps):
                break
        if self.writer is not None:
            self.writer.close()
        complete = not stopped and (self.global_step >= int(max_steps) if max_steps is not None else True)
        summary = dict(rank=self.rank, world=self.world, device=str(self.device), global_step=self.global_step,
                       step_losses=self.step_losses, step_components=self.step_components, history=self.history,
                       checkpoint=str(self.out_dir / "checkpoint_last.pt"), train_samples=len(self.train_ds),
                       samples_seen=self.samples_seen, complete=complete)
        _write_summary(self.out_dir, summary, self.rank)
        if self.world > 1:
            dist.destroy_process_group()
        return summary


def run(cfg: Mapping, datasets=None) -> dict:
    """Trains per cfg. datasets: optional (train, val) datasets (tests). Returns a summary."""
    trainer = _Trainer(cfg)
    finished = trainer.finished_summary()
    if finished is not None:
        return finished
    trainer.build(datasets)
    trainer.restore()
    return trainer.train()


def main(argv: Optional[Sequence[str]] = None) -> int:
    parser = argparse.ArgumentParser(prog="gohome-train", description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--config", default=None, help=f"YAML config (default {DEFAULT_CONFIG})")
    parser.add_argument("--threads", type=int, default=None, help="same as train.threads=N")
    parser.add_argument("overrides", nargs="*", help="key=value (dotted keys: train.epochs=2)")
    args = parser.parse_args(argv)
    overrides = list(args.overrides) + ([f"train.threads={args.threads}"] if args.threads else [])
    cfg = load_config(args.config, overrides)
    summary = run(cfg)
    if summary["rank"] == 0:
        print(json.dumps({k: v for k, v in summary.items() if not k.startswith("step_") and k != "history"}))
    return 0 if summary["complete"] else EXIT_BUDGET_SPENT


if __name__ == "__main__":
    sys.exit(main())
