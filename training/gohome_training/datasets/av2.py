"""Argoverse 2 motion forecasting: scenario parquet + log_map_archive json -> scene.Scenario.

110 timesteps at 10 Hz: 50 observed (history, current = timestep 49) and 60 future (absent in the
test split). The targets are the focal track (object_category 3) and the scored tracks (2).
Track ids are strings; numeric ones are kept as integers, the ego vehicle "AV" becomes -1 and any
other non-numeric id a further negative number (noted in the report).
Map: lane_segments with centerline, left/right boundaries, predecessors, successors and
left/right neighbours. BIKE lanes are skipped (not drivable for vehicles); links to lanes outside
the archive are removed; a neighbour running the other way is not a neighbour. All counted.
"""
from __future__ import annotations

import json
from pathlib import Path
from typing import Dict, List, Optional, Tuple

import numpy as np

from .geometry import centerline_from_bounds, mean_direction
from .report import DatasetError, ReadReport, parse_id
from .scene import Lanelet, Scenario, Track

DT = 0.1
CURRENT_STEP = 49
FOCAL, SCORED = 3, 2
CLASSES = {"vehicle": "vehicle", "bus": "bus", "motorcyclist": "motorcycle", "cyclist": "cyclist",
           "pedestrian": "pedestrian"}
SIZES = {"vehicle": (4.5, 1.8), "bus": (12.0, 2.5), "motorcycle": (2.0, 0.8), "cyclist": (1.8, 0.6),
         "pedestrian": (0.5, 0.5), "unknown": (1.0, 1.0)}
COLUMNS = ["track_id", "object_type", "object_category", "timestep", "position_x", "position_y",
           "heading", "velocity_x", "velocity_y", "scenario_id", "focal_track_id"]
DRIVABLE_LANE_TYPES = ("VEHICLE", "BUS")


def _points(seq, path, where) -> np.ndarray:
    try:
        return np.array([[float(p["x"]), float(p["y"])] for p in seq], dtype=float).reshape(-1, 2)
    except (TypeError, KeyError, ValueError) as e:
        raise DatasetError(path, where, f"bad point list: {e}") from None


def read_map(path) -> Tuple[List[Lanelet], ReadReport]:
    path = Path(path)
    report = ReadReport()
    try:
        with open(path, "r", encoding="utf-8") as f:
            data = json.load(f)
    except (OSError, json.JSONDecodeError) as e:
        raise DatasetError(path, None, f"cannot read map JSON: {e}") from None
    segs = data.get("lane_segments") if isinstance(data, dict) else None
    if not isinstance(segs, dict):
        raise DatasetError(path, "lane_segments", "missing or not an object")
    raw = {}
    for key, seg in segs.items():
        where = f"lane_segments[{key}]"
        try:
            lid = parse_id(seg["id"])
            lane_type = seg.get("lane_type", "VEHICLE")
        except (TypeError, KeyError, ValueError) as e:
            raise DatasetError(path, where, f"bad lane segment: {e}") from None
        if lane_type not in DRIVABLE_LANE_TYPES:
            report.drop(f"lane segments not drivable (lane_type {lane_type})", item=str(lid))
            continue
        for k in ("centerline", "left_lane_boundary", "right_lane_boundary"):
            if k not in seg:
                raise DatasetError(path, where, f"missing {k}")
        raw[lid] = seg
    lanes: Dict[int, Lanelet] = {}
    for lid, seg in raw.items():
        where = f"lane_segments[{lid}]"
        c = _points(seg["centerline"], path, where + ".centerline")
        l = _points(seg["left_lane_boundary"], path, where + ".left_lane_boundary")
        r = _points(seg["right_lane_boundary"], path, where + ".right_lane_boundary")
        has_bounds = len(l) >= 2 and len(r) >= 2
        if len(c) < 2 and not has_bounds:
            report.drop("lane segments with fewer than 2 centerline points", item=str(lid))
            continue
        width = float("nan")
        if has_bounds:  # one call gives the width, and the centerline where the file has none
            from_bounds, width = centerline_from_bounds(l, r)
            if len(c) < 2:
                c = from_bounds
        lanes[lid] = Lanelet(id=lid, centerline=c, left_bound=l if len(l) >= 2 else None,
                             right_bound=r if len(r) >= 2 else None, width=width)
    for lid, lane in lanes.items():
        seg = raw[lid]
        for key, attr in (("predecessors", "predecessors"), ("successors", "successors")):
            for other in seg.get(key) or []:
                other = int(other)
                if other in lanes:
                    getattr(lane, attr).append(other)
                else:
                    report.drop(f"{key} links to lanes outside the map or dropped", item=f"{lid}->{other}")
        for key, attr in (("left_neighbor_id", "left_neighbors"), ("right_neighbor_id", "right_neighbors")):
            other = seg.get(key)
            if other is None:
                continue
            other = int(other)
            if other not in lanes:
                report.drop(f"{key} links to lanes outside the map or dropped", item=f"{lid}->{other}")
            elif float(np.dot(mean_direction(lane.centerline), mean_direction(lanes[other].centerline))) <= 0:
                report.drop(f"{key} links to lanes running the other way", item=f"{lid}->{other}")
            else:
                getattr(lane, attr).append(other)
    return list(lanes.values()), report


def _track_ids(ids) -> Tuple[Dict[str, int], List[str]]:
    out, odd = {}, []
    nxt = -2
    for s in ids:
        if s.isdigit():
            out[s] = int(s)
        elif s == "AV":
            out[s] = -1
        else:
            out[s] = nxt
            nxt -= 1
            odd.append(s)
    return out, odd


def find_map(parquet: Path) -> Optional[Path]:
    sid = parquet.stem[len("scenario_"):] if parquet.stem.startswith("scenario_") else parquet.stem
    cand = parquet.parent / f"log_map_archive_{sid}.json"
    if cand.exists():
        return cand
    found = sorted(parquet.parent.glob("log_map_archive_*.json"))
    return found[0] if len(found) == 1 else None


def read_scenario(path, map_path=None) -> Tuple[Scenario, ReadReport]:
    import pyarrow.parquet as pq  # pinned in requirements.txt

    path = Path(path)
    report = ReadReport()
    try:
        table = pq.read_table(path)
    except Exception as e:  # pyarrow raises several types for unreadable files
        raise DatasetError(path, None, f"cannot read parquet: {e}") from None
    missing = [c for c in COLUMNS if c not in table.column_names]
    if missing:
        raise DatasetError(path, "schema", f"missing columns {missing}")
    df = table.select(COLUMNS).to_pandas()
    num = ["object_category", "timestep", "position_x", "position_y", "heading", "velocity_x", "velocity_y"]
    bad = df[num].isna().any(axis=1).to_numpy()
    if bad.any():
        i = int(np.argmax(bad))
        raise DatasetError(path, f"row {i}", f"missing value in {df[num].columns[df[num].iloc[i].isna()].tolist()}")
    sids = df["scenario_id"].unique()
    if len(sids) != 1:
        raise DatasetError(path, "scenario_id", f"expected one scenario, found {len(sids)}")
    focal = str(df["focal_track_id"].iloc[0])
    idmap, odd = _track_ids(df["track_id"].astype(str).unique())
    if odd:
        report.note(f"non-numeric track ids mapped to negative ids: {odd[:5]}")
    tracks, targets = [], []
    dup = df.duplicated(["track_id", "timestep"])
    if dup.any():
        report.drop("duplicate (track_id, timestep) rows", int(dup.sum()))
        df = df[~dup]
    for tid, g in df.sort_values(["track_id", "timestep"]).groupby("track_id", sort=False):
        cls = CLASSES.get(g["object_type"].iloc[0], "unknown")
        length, width = SIZES[cls]
        tr = Track(id=idmap[str(tid)], cls=cls, t=g["timestep"].to_numpy() * DT,
                   xy=g[["position_x", "position_y"]].to_numpy(float), yaw=g["heading"].to_numpy(float),
                   vxy=g[["velocity_x", "velocity_y"]].to_numpy(float),
                   valid=np.ones(len(g), bool), length=length, width=width)
        tracks.append(tr)
        cat = int(g["object_category"].iloc[0])
        if str(tid) == focal or cat == FOCAL:
            targets.insert(0, tr.id)
        elif cat == SCORED:
            targets.append(tr.id)
    if focal not in idmap:
        raise DatasetError(path, "focal_track_id", f"focal track {focal} has no rows")
    lanelets: List[Lanelet] = []
    map_path = Path(map_path) if map_path else find_map(path)
    if map_path is None:
        report.note("no log_map_archive json found: scenario without map")
    else:
        lanelets, mrep = read_map(map_path)
        report.merge(mrep, prefix="map: ")
    return Scenario("av2", str(sids[0]), lanelets, tracks, dt=DT,
                    current_time=round(CURRENT_STEP * DT, 6), target_ids=targets), report
