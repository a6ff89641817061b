"""Lanelet2 OSM maps (INTERACTION maps, the Lanelet2 example) -> scene.Lanelet records.

Projection as the INTERACTION tools do it: lanelet2's UtmProjector at an origin (default (0, 0)):
x = UTM easting - easting(origin), y = northing - northing(origin), both in the UTM zone of the
origin (31N for (0, 0)). Nodes that carry local coordinates (attributes `x`/`y` as in INTERACTION's
`.osm_xy` files, or tags `local_x`/`local_y`) are taken as they are.

Lanelets are relations with type=lanelet; their left/right ways give the bounds. The direction of
travel keeps the left bound on the left (a lanelet may run against its ways' node order); a right
bound that runs against the left one is inverted first (both counted in the report). Lanelets with one_way=no are added once more in the reverse direction, with id = -id.
Subtypes that are clearly not drivable (crosswalk, walkway, stairs, bicycle_lane, rail) are skipped
and counted. Topology is derived from geometry-free facts:
- successor: A's left and right bounds end at the nodes where B's left and right bounds start;
- neighbours: A's left way is B's right way, traversed in the same direction.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path
from typing import Dict, List, Optional, Tuple

import numpy as np

from .geometry import bounds_reversed, centerline_from_bounds, left_is_left
from .report import DatasetError, ReadReport, parse_id, parse_xml_root
from .scene import Lanelet

NOT_DRIVABLE = frozenset({"crosswalk", "walkway", "stairs", "bicycle_lane", "rail"})
DRIVABLE = frozenset({"road", "highway", "play_street", "emergency_lane", "bus_lane"})


def utm_zone(lat: float, lon: float) -> Tuple[int, bool]:
    """Standard UTM zone number (no Norway/Svalbard exceptions) and hemisphere of a point."""
    zone = int(math.floor((lon + 180.0) / 6.0)) % 60 + 1
    return zone, lat >= 0.0


class UtmProjector:
    """lat/lon -> local metres, like lanelet2.projection.UtmProjector(Origin(lat0, lon0))."""

    def __init__(self, origin: Tuple[float, float] = (0.0, 0.0)):
        from pyproj import Transformer  # pinned in requirements.txt

        self.origin = (float(origin[0]), float(origin[1]))
        self.zone, north = utm_zone(*self.origin)
        epsg = (32600 if north else 32700) + self.zone
        self._tf = Transformer.from_crs("EPSG:4326", f"EPSG:{epsg}", always_xy=True)
        self.offset = np.array(self._tf.transform(self.origin[1], self.origin[0]))

    def forward(self, lat, lon) -> np.ndarray:
        e, n = self._tf.transform(np.asarray(lon, float), np.asarray(lat, float))
        return np.stack([np.asarray(e) - self.offset[0], np.asarray(n) - self.offset[1]], axis=-1)


@dataclass
class _Directed:
    """One direction of travel of a lanelet relation, in node ids."""
    id: int
    left_nodes: List[int]
    right_nodes: List[int]
    left_way: Tuple[int, bool]    # (way id, traversed reversed?)
    right_way: Tuple[int, bool]
    centerline_nodes: Optional[List[int]] = None


def _tags(el) -> Dict[str, str]:
    return {t.get("k"): t.get("v") for t in el.findall("tag")}


def _read_nodes(root, path, projector: UtmProjector, report: ReadReport) -> Dict[int, np.ndarray]:
    ids, local, geo_ids, lat, lon = [], {}, [], [], []
    for nd in root.iter("node"):
        try:
            nid = int(nd.get("id"))
            tags = _tags(nd)
            if nd.get("x") is not None and nd.get("y") is not None:
                local[nid] = (float(nd.get("x")), float(nd.get("y")))
            elif "local_x" in tags and "local_y" in tags:
                local[nid] = (float(tags["local_x"]), float(tags["local_y"]))
            else:
                la, lo = nd.get("lat"), nd.get("lon")
                if la is None or lo is None:
                    raise ValueError("neither lat/lon nor local x/y")
                geo_ids.append(nid)
                lat.append(float(la))
                lon.append(float(lo))
        except (TypeError, ValueError) as e:
            raise DatasetError(path, f"node id={nd.get('id')!r}", str(e)) from None
        ids.append(nid)
    out: Dict[int, np.ndarray] = {k: np.array(v) for k, v in local.items()}
    if geo_ids:
        xy = projector.forward(np.array(lat), np.array(lon))
        out.update(zip(geo_ids, xy))
    if local and geo_ids:
        report.note(f"{len(local)} nodes carry local x/y, {len(geo_ids)} are projected from lat/lon")
    return out


def read_osm(path, origin: Tuple[float, float] = (0.0, 0.0)) -> Tuple[List[Lanelet], ReadReport]:
    """Reads a lanelet2 OSM file. Returns the drivable lanelets (directed) and the report."""
    path = Path(path)
    report = ReadReport()
    root = parse_xml_root(path, "osm")

    nodes = _read_nodes(root, path, UtmProjector(origin), report)

    ways: Dict[int, List[int]] = {}
    for w in root.iter("way"):
        try:
            wid = int(w.get("id"))
            refs = [int(n.get("ref")) for n in w.findall("nd")]
        except (TypeError, ValueError) as e:
            raise DatasetError(path, f"way id={w.get('id')!r}", str(e)) from None
        missing = [r for r in refs if r not in nodes]
        if missing:
            report.drop("ways referring to missing nodes", item=f"way {wid} (node {missing[0]})")
            continue
        ways[wid] = refs

    directed: List[_Directed] = []
    for rel in root.iter("relation"):
        tags = _tags(rel)
        if tags.get("type") != "lanelet":
            continue
        try:
            rid = parse_id(rel.get("id"))
        except (TypeError, ValueError):
            raise DatasetError(path, f"relation id={rel.get('id')!r}", "id is not a 64-bit integer") from None
        subtype = tags.get("subtype", "road")
        if subtype in NOT_DRIVABLE or tags.get("participant:vehicle") == "no":
            report.drop(f"lanelets not drivable (subtype {subtype})", item=str(rid))
            continue
        if subtype not in DRIVABLE:
            report.note(f"lanelet {rid}: unknown subtype {subtype!r}, kept as drivable")
        members = {}
        for m in rel.findall("member"):
            if m.get("type") == "way" and m.get("role") in ("left", "right", "centerline"):
                try:
                    members[m.get("role")] = int(m.get("ref"))
                except (TypeError, ValueError):
                    raise DatasetError(path, f"relation id={rid}", f"bad member ref {m.get('ref')!r}") from None
        if "left" not in members or "right" not in members:
            report.drop("lanelets without a left or right way", item=str(rid))
            continue
        if members["left"] not in ways or members["right"] not in ways:
            report.drop("lanelets whose bound way is missing", item=str(rid))
            continue
        left = list(ways[members["left"]])
        right = list(ways[members["right"]])
        if len(left) < 2 or len(right) < 2:
            report.drop("lanelets with a bound of fewer than 2 nodes", item=str(rid))
            continue
        lxy = np.array([nodes[n] for n in left])
        rxy = np.array([nodes[n] for n in right])
        left_rev, right_rev = False, bounds_reversed(lxy, rxy)
        if right_rev:
            right, rxy = right[::-1], rxy[::-1]
            report.flag("right bounds inverted to run along the left bound", item=str(rid))
        if not left_is_left(lxy, rxy):
            # the travel direction is the one that keeps the left bound on the left
            left, lxy, right, rxy = left[::-1], lxy[::-1], right[::-1], rxy[::-1]
            left_rev, right_rev = not left_rev, not right_rev
            report.flag("lanelets travelled against their ways' direction", item=str(rid))
        cl = ways.get(members.get("centerline", -1))
        if cl is not None and left_rev:
            cl = cl[::-1]
        directed.append(_Directed(rid, left, right, (members["left"], left_rev),
                                  (members["right"], right_rev), cl))
        if tags.get("one_way", "yes") in ("no", "false"):
            directed.append(_Directed(-rid, right[::-1], left[::-1], (members["right"], not right_rev),
                                      (members["left"], not left_rev), cl[::-1] if cl else None))
            report.flag("two-way lanelets added in reverse as id -id", item=str(rid))

    return _build(directed, nodes), report


def _build(directed: List[_Directed], nodes: Dict[int, np.ndarray]) -> List[Lanelet]:
    by_start: Dict[Tuple[int, int], List[int]] = {}
    for d in directed:
        by_start.setdefault((d.left_nodes[0], d.right_nodes[0]), []).append(d.id)
    # a shared way used with the same traversal direction -> neighbours
    right_of: Dict[Tuple[int, bool], List[int]] = {}
    left_of: Dict[Tuple[int, bool], List[int]] = {}
    for d in directed:
        right_of.setdefault(d.right_way, []).append(d.id)
        left_of.setdefault(d.left_way, []).append(d.id)
    out: List[Lanelet] = []
    preds: Dict[int, List[int]] = {}
    for d in directed:
        succ = [b for b in by_start.get((d.left_nodes[-1], d.right_nodes[-1]), []) if b != d.id]
        for b in succ:
            preds.setdefault(b, []).append(d.id)
        lxy = np.array([nodes[n] for n in d.left_nodes])
        rxy = np.array([nodes[n] for n in d.right_nodes])
        center, width = centerline_from_bounds(lxy, rxy)
        if d.centerline_nodes:
            center = np.array([nodes[n] for n in d.centerline_nodes])
        out.append(Lanelet(
            id=d.id, centerline=center, left_bound=lxy, right_bound=rxy, width=width,
            successors=succ,
            left_neighbors=[b for b in right_of.get(d.left_way, []) if b != d.id],
            right_neighbors=[b for b in left_of.get(d.right_way, []) if b != d.id]))
    for lane in out:
        lane.predecessors = preds.get(lane.id, [])
    return out
