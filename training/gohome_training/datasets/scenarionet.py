"""ScenarioNet pickles (Waymo, nuScenes conversions) -> scene.Scenario.

Pickles are loaded with a restricted unpickler that admits only numpy array reconstruction
(plus collections.defaultdict and builtins.int); anything else is refused with an error naming
the class. Plain pickle.load would run arbitrary code from the file.

Map: features whose type starts with LANE_ (bike lanes skipped, counted) become lanelets with the
feature's polyline as centerline, entry/exit lanes as predecessors/successors and the
left/right_neighbor feature ids as neighbours; width = mean of the two half widths summed.
Where no lane has any entry/exit link (nuScenes conversions), successors are rebuilt from geometry:
B follows A when B starts within 1 m of A's end with a heading within 30 degrees.
Tracks: every object track, positions/heading/velocity with its valid mask; t = step * 0.1 s.
"""
from __future__ import annotations

import io
import pickle
from pathlib import Path
from typing import Dict, List, Tuple

import numpy as np

from .geometry import rebuild_successors
from .report import DatasetError, ReadReport
from .scene import Lanelet, Scenario, Track

DT = 0.1
ALLOWED = frozenset({
    ("numpy.core.multiarray", "_reconstruct"),
    ("numpy._core.multiarray", "_reconstruct"),
    ("numpy", "ndarray"),
    ("numpy", "dtype"),
    ("collections", "defaultdict"),
    ("builtins", "int"),
})
CLASSES = {"VEHICLE": "vehicle", "PEDESTRIAN": "pedestrian", "CYCLIST": "cyclist"}
SKIPPED_LANE_TYPES = ("LANE_BIKE_LANE",)


class RestrictedUnpickler(pickle.Unpickler):
    def find_class(self, module, name):
        if (module, name) in ALLOWED:
            return super().find_class(module, name)
        raise pickle.UnpicklingError(f"refused to load {module}.{name}: only numpy arrays are allowed")


def load_pickle(path):
    path = Path(path)
    try:
        with open(path, "rb") as f:
            return RestrictedUnpickler(io.BufferedReader(f)).load()
    except pickle.UnpicklingError as e:
        raise DatasetError(path, None, str(e)) from None
    except (OSError, EOFError, ValueError, TypeError, AttributeError, ImportError) as e:
        raise DatasetError(path, None, f"cannot unpickle: {e}") from None


def _int_id(key, odd: Dict[str, int]) -> int:
    s = str(key)
    if s.lstrip("-").isdigit():
        return int(s)
    if s not in odd:
        odd[s] = -1 - len(odd)
    return odd[s]


def _lanes(features: dict, path: Path, report: ReadReport) -> List[Lanelet]:
    lanes: Dict[int, Lanelet] = {}
    links = {}
    odd: Dict[str, int] = {}
    for key, feat in features.items():
        where = f"map_features[{key!r}]"
        if not isinstance(feat, dict) or "type" not in feat:
            raise DatasetError(path, where, "not a feature with a type")
        kind = str(feat["type"])
        if not kind.startswith("LANE"):
            continue
        if kind in SKIPPED_LANE_TYPES:
            report.drop(f"lanes not drivable ({kind})", item=str(key))
            continue
        poly = np.asarray(feat.get("polyline", []), dtype=float)
        if poly.ndim != 2 or poly.shape[1] < 2:
            raise DatasetError(path, where + ".polyline", f"expected (N, 2|3) points, got {poly.shape}")
        if len(poly) < 2:
            report.drop("lanes with fewer than 2 points", item=str(key))
            continue
        width = float("nan")
        w = feat.get("width")
        if w is not None:
            w = np.asarray(w, dtype=float)
            full = w.sum(axis=1) if w.ndim == 2 else w
            if full.size and np.all(np.isfinite(full)) and np.mean(full) > 0:
                width = float(np.mean(full))
        lid = _int_id(key, odd)
        lanes[lid] = Lanelet(id=lid, centerline=poly[:, :2].copy(), width=width)
        links[lid] = (
            [_int_id(x, odd) for x in feat.get("entry_lanes", []) or []],
            [_int_id(x, odd) for x in feat.get("exit_lanes", []) or []],
            [_int_id(n["feature_id"], odd) for n in feat.get("left_neighbor", []) or []],
            [_int_id(n["feature_id"], odd) for n in feat.get("right_neighbor", []) or []],
        )
    if odd:
        report.note(f"non-numeric lane ids mapped to negative ids: {list(odd)[:5]}")
    for lid, lane in lanes.items():
        for attr, refs in zip(("predecessors", "successors", "left_neighbors", "right_neighbors"), links[lid]):
            keep = [r for r in refs if r in lanes and r != lid]
            if len(keep) != len(refs):
                report.drop(f"{attr} links to features that are not kept lanes", len(refs) - len(keep),
                            item=str(lid))
            setattr(lane, attr, list(dict.fromkeys(keep)))
    if lanes and not any(l.predecessors or l.successors for l in lanes.values()):
        succ = rebuild_successors({i: l.centerline for i, l in lanes.items()})
        for lid, lane in lanes.items():
            lane.successors = succ.get(lid, [])
        for lid, lane in lanes.items():
            for s in lane.successors:
                lanes[s].predecessors.append(lid)
        report.note(f"no lane connectivity in the file: {sum(len(v) for v in succ.values())} "
                    "successor links rebuilt from geometry (1 m, 30 deg)")
    return list(lanes.values())


def _tracks(tracks: dict, path: Path, report: ReadReport, length: int) -> List[Track]:
    out = []
    odd: Dict[str, int] = {}
    for key, tr in tracks.items():
        where = f"tracks[{key!r}]"
        try:
            st = tr["state"]
            pos = np.asarray(st["position"], dtype=float)
            yaw = np.asarray(st["heading"], dtype=float).reshape(-1)
            vel = np.asarray(st["velocity"], dtype=float)
            valid = np.asarray(st["valid"]).astype(bool).reshape(-1)
        except (KeyError, TypeError, ValueError) as e:
            raise DatasetError(path, where, f"bad track state: {e}") from None
        n = len(valid)
        if pos.shape[0] != n or yaw.shape[0] != n or vel.shape[0] != n or pos.ndim != 2 or vel.ndim != 2:
            raise DatasetError(path, where, f"state arrays disagree in length (valid has {n})")
        if n != length:
            report.flag("tracks whose length differs from the scenario's", item=str(key))
        if not valid.any():
            report.drop("tracks without any valid state", item=str(key))
            continue
        bad = valid & ~(np.isfinite(pos[:, :2]).all(axis=1) & np.isfinite(yaw) & np.isfinite(vel[:, :2]).all(axis=1))
        if bad.any():
            report.drop("valid states with non-finite values (marked invalid)", int(bad.sum()), item=str(key))
            valid = valid & ~bad
        cls = CLASSES.get(str(tr.get("type", "")), "unknown")

        def size(name, default):
            a = np.asarray(st.get(name, []), dtype=float).reshape(-1)
            a = a[: n][valid[: len(a)]] if a.size else a
            a = a[np.isfinite(a) & (a > 0)]
            return float(np.median(a)) if a.size else default

        out.append(Track(id=_int_id(key, odd), cls=cls, t=np.arange(n) * DT, xy=pos[:, :2].copy(),
                         yaw=yaw.copy(), vxy=vel[:, :2].copy(), valid=valid,
                         length=size("length", 4.5), width=size("width", 1.8)))
    if odd:
        report.note(f"non-numeric track ids mapped to negative ids: {list(odd)[:5]}")
    return out


def read_pickle(path) -> Tuple[Scenario, ReadReport]:
    path = Path(path)
    report = ReadReport()
    data = load_pickle(path)
    if not isinstance(data, dict):
        raise DatasetError(path, None, f"expected a dict, got {type(data).__name__}")
    for k in ("tracks", "map_features"):
        if not isinstance(data.get(k), dict):
            raise DatasetError(path, k, "missing or not a dict")
    meta = data.get("metadata") or {}
    sid = str(meta.get("scenario_id") or data.get("id") or path.stem)
    length = int(data.get("length") or meta.get("track_length") or 0)
    ts = meta.get("ts")
    if ts is not None and len(ts):
        dev = float(np.max(np.abs(np.asarray(ts, float) - np.arange(len(ts)) * DT)))
        if dev > 5e-3:
            report.note(f"timestamps deviate from step * {DT} s by up to {dev * 1000:.1f} ms (steps used)")
    lanelets = _lanes(data["map_features"], path, report)
    tracks = _tracks(data["tracks"], path, report, length)
    return Scenario("scenarionet", sid, lanelets, tracks, dt=DT), report
