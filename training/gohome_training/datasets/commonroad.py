"""CommonRoad XML (2018b and 2020a) -> scene.Scenario.

Lanelet network: leftBound/rightBound points (centerline = mean of the bounds resampled to
matching arc length), predecessor, successor, adjacentLeft/adjacentRight; only adjacencies with
drivingDir="same" become neighbours (the others are counted). Dynamic obstacles (2020a
<dynamicObstacle>, 2018b <obstacle> with <role>dynamic</role>): initialState + trajectory states,
each with an integer <time> step; t = step * timeStepSize. CommonRoad gives a scalar velocity
along the orientation, so vxy = v (cos, sin)(orientation). Interval values (intervalStart/End)
take the midpoint (counted).
"""
from __future__ import annotations

import math
from pathlib import Path
from typing import Dict, List, Tuple

import numpy as np

from .geometry import centerline_from_bounds
from .report import DatasetError, ReadReport, parse_id, parse_xml_root
from .scene import Lanelet, Scenario, Track

CLASSES = {"car": "vehicle", "truck": "truck", "bus": "bus", "motorcycle": "motorcycle",
           "bicycle": "cyclist", "pedestrian": "pedestrian", "priorityVehicle": "vehicle",
           "taxi": "vehicle", "parkedVehicle": "vehicle"}


class _Ctx:
    def __init__(self, path: Path, report: ReadReport):
        self.path, self.report = path, report

    def err(self, where: str, msg: str) -> DatasetError:
        return DatasetError(self.path, where, msg)


def _value(el, ctx: _Ctx, where: str) -> float:
    """<exact>v</exact>, or the midpoint of <intervalStart>/<intervalEnd>."""
    if el is None:
        raise ctx.err(where, "missing element")
    ex = el.find("exact")
    try:
        if ex is not None:
            return float(ex.text)
        lo, hi = el.find("intervalStart"), el.find("intervalEnd")
        if lo is not None and hi is not None:
            ctx.report.flag("interval values replaced by their midpoint", item=where)
            return 0.5 * (float(lo.text) + float(hi.text))
        if el.text and el.text.strip():
            return float(el.text)
    except (TypeError, ValueError):
        raise ctx.err(where, "value is not a number") from None
    raise ctx.err(where, "neither <exact> nor an interval")


def _points(el, ctx: _Ctx, where: str) -> np.ndarray:
    pts = []
    for i, p in enumerate(el.findall("point")):
        try:
            pts.append((float(p.findtext("x")), float(p.findtext("y"))))
        except (TypeError, ValueError):
            raise ctx.err(f"{where} point {i}", "x/y missing or not a number") from None
    return np.array(pts, dtype=float).reshape(-1, 2)


def _refs(el, tag: str, ctx: _Ctx, where: str) -> List[int]:
    out = []
    for r in el.findall(tag):
        try:
            out.append(parse_id(r.get("ref")))
        except (TypeError, ValueError):
            raise ctx.err(where, f"<{tag}> without a 64-bit integer ref") from None
    return out


def _lanelets(root, ctx: _Ctx) -> List[Lanelet]:
    lanes: Dict[int, Lanelet] = {}
    for el in root.findall("lanelet"):
        try:
            lid = parse_id(el.get("id"))
        except (TypeError, ValueError):
            raise ctx.err(f"lanelet id={el.get('id')!r}", "id is not a 64-bit integer") from None
        where = f"lanelet {lid}"
        lb, rb = el.find("leftBound"), el.find("rightBound")
        if lb is None or rb is None:
            raise ctx.err(where, "missing leftBound or rightBound")
        left, right = _points(lb, ctx, where + " leftBound"), _points(rb, ctx, where + " rightBound")
        if len(left) < 2 or len(right) < 2:
            ctx.report.drop("lanelets with a bound of fewer than 2 points", item=str(lid))
            continue
        center, width = centerline_from_bounds(left, right)
        lane = Lanelet(id=lid, centerline=center, left_bound=left, right_bound=right, width=width,
                       predecessors=_refs(el, "predecessor", ctx, where),
                       successors=_refs(el, "successor", ctx, where))
        for tag, attr in (("adjacentLeft", "left_neighbors"), ("adjacentRight", "right_neighbors")):
            for adj in el.findall(tag):
                try:
                    ref = parse_id(adj.get("ref"))
                except (TypeError, ValueError):
                    raise ctx.err(where, f"<{tag}> without a 64-bit integer ref") from None
                if adj.get("drivingDir", "same") == "same":
                    getattr(lane, attr).append(ref)
                else:
                    ctx.report.drop(f"{tag} with drivingDir={adj.get('drivingDir')} (not neighbours)")
        lanes[lid] = lane
    for lane in lanes.values():
        for attr in ("predecessors", "successors", "left_neighbors", "right_neighbors"):
            keep = [r for r in getattr(lane, attr) if r in lanes]
            if len(keep) != len(getattr(lane, attr)):
                ctx.report.drop("links to lanelets not in the file", len(getattr(lane, attr)) - len(keep),
                                item=f"lanelet {lane.id}")
            setattr(lane, attr, keep)
    return list(lanes.values())


def _state(st, ctx: _Ctx, where: str) -> Tuple[int, float, float, float, float]:
    pos = st.find("position")
    if pos is None:
        raise ctx.err(where, "missing <position>")
    pt = pos.find("point")
    if pt is None:
        raise ctx.err(where, "position is not a <point> (shapes are not supported)")
    try:
        x, y = float(pt.findtext("x")), float(pt.findtext("y"))
    except (TypeError, ValueError):
        raise ctx.err(where, "position x/y missing or not a number") from None
    step = _value(st.find("time"), ctx, where + " time")
    if not math.isfinite(step) or abs(step) > 2 ** 31 or abs(step - round(step)) > 1e-6:
        raise ctx.err(where, f"time step {step} is not an integer")
    yaw = _value(st.find("orientation"), ctx, where + " orientation")
    vel = st.find("velocity")
    v = _value(vel, ctx, where + " velocity") if vel is not None else float("nan")
    return int(round(step)), x, y, yaw, v


def _tracks(root, dt: float, ctx: _Ctx) -> List[Track]:
    obstacles = list(root.findall("dynamicObstacle"))
    for ob in root.findall("obstacle"):   # 2018b
        if (ob.findtext("role") or "").strip() == "dynamic":
            obstacles.append(ob)
        else:
            ctx.report.drop("static obstacles (not tracks)")
    tracks = []
    for ob in obstacles:
        try:
            oid = parse_id(ob.get("id"))
        except (TypeError, ValueError):
            raise ctx.err(f"obstacle id={ob.get('id')!r}", "id is not a 64-bit integer") from None
        where = f"obstacle {oid}"
        kind = (ob.findtext("type") or "").strip()
        cls = CLASSES.get(kind, "unknown")
        if cls == "unknown":
            ctx.report.flag(f"obstacles of unknown type {kind!r}", item=str(oid))
        rect = ob.find("shape/rectangle")
        length, width = 4.5, 1.8
        if rect is not None:
            try:
                length, width = float(rect.findtext("length")), float(rect.findtext("width"))
            except (TypeError, ValueError):
                raise ctx.err(where + " shape", "rectangle length/width not a number") from None
        init = ob.find("initialState")
        if init is None:
            raise ctx.err(where, "missing <initialState>")
        states = [_state(init, ctx, where + " initialState")]
        for i, st in enumerate(ob.findall("trajectory/state")):
            states.append(_state(st, ctx, f"{where} trajectory state {i}"))
        states.sort()
        steps = np.array([s[0] for s in states])
        if np.any(np.diff(steps) == 0):
            ctx.report.drop("repeated time steps of an obstacle", int(np.sum(np.diff(steps) == 0)), item=str(oid))
            keep = np.concatenate([[True], np.diff(steps) != 0])
            states = [s for s, k in zip(states, keep) if k]
            steps = steps[keep]
        arr = np.array([s[1:] for s in states], dtype=float)
        yaw, v = arr[:, 2], arr[:, 3]
        if np.isnan(v).any():
            # no velocity given: from finite differences of the positions
            ctx.report.flag("states without velocity (speed from positions)", item=str(oid))
            d = np.gradient(arr[:, :2], steps * dt, axis=0) if len(steps) > 1 else np.zeros((1, 2))
            v = np.where(np.isnan(v), np.linalg.norm(d, axis=1), v)
        vxy = np.stack([v * np.cos(yaw), v * np.sin(yaw)], axis=1)
        tracks.append(Track(id=oid, cls=cls, t=steps * dt, xy=arr[:, :2], yaw=yaw, vxy=vxy,
                            valid=np.ones(len(steps), bool), length=length, width=width))
    return tracks


def read_file(path) -> Tuple[Scenario, ReadReport]:
    path = Path(path)
    report = ReadReport()
    ctx = _Ctx(path, report)
    root = parse_xml_root(path, "commonRoad")
    version = root.get("commonRoadVersion", "")
    if version not in ("2018b", "2020a"):
        report.note(f"commonRoadVersion {version!r} not tested (2018b, 2020a are)")
    try:
        dt = float(root.get("timeStepSize"))
    except (TypeError, ValueError):
        raise DatasetError(path, "<commonRoad timeStepSize>", "missing or not a number") from None
    if not (dt > 0 and math.isfinite(dt)):
        raise DatasetError(path, "<commonRoad timeStepSize>", f"must be positive, got {dt}")
    lanelets = _lanelets(root, ctx)
    tracks = _tracks(root, dt, ctx)
    return Scenario("commonroad", path.stem, lanelets, tracks, dt=dt), report
