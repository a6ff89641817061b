"""Polyline helpers shared by the readers (numpy, and the core's bounds)."""
from __future__ import annotations

import math
from typing import Dict, List, Tuple

import numpy as np


def arc_length(poly: np.ndarray) -> np.ndarray:
    """Cumulative arc length (N,) of a polyline (N, 2), starting at 0."""
    if len(poly) == 0:
        return np.zeros(0)
    seg = np.linalg.norm(np.diff(poly, axis=0), axis=1)
    return np.concatenate([[0.0], np.cumsum(seg)])


def resample(poly: np.ndarray, n: int) -> np.ndarray:
    """n points evenly spaced in arc length along poly, both ends included."""
    poly = np.asarray(poly, dtype=float)
    if len(poly) == 1 or n == 1:
        return np.repeat(poly[:1], n, axis=0)
    s = arc_length(poly)
    if s[-1] <= 0:
        return np.repeat(poly[:1], n, axis=0)
    q = np.linspace(0.0, s[-1], n)
    return np.stack([np.interp(q, s, poly[:, 0]), np.interp(q, s, poly[:, 1])], axis=1)


def centerline_from_bounds(left: np.ndarray, right: np.ndarray) -> Tuple[np.ndarray, float]:
    """The centerline (N, 2) of a lanelet given by its bounds, and its mean width: the core's rule
    (gohome::centerline_from_bounds, the one LaneGraph::build applies to a lanelet without a
    centerline). Empty (0, 2) when a bound has fewer than 2 distinct points or a non-finite
    coordinate: the core then names the bound's fault when it skips the lanelet."""
    from .. import _core
    center, width = _core.centerline_from_bounds(np.asarray(left, dtype=np.float64).reshape(-1, 2),
                                                 np.asarray(right, dtype=np.float64).reshape(-1, 2))
    return center, float(width)


def bounds_reversed(left: np.ndarray, right: np.ndarray) -> bool:
    """True when the right bound runs against the left one (its start is nearer left's end)."""
    same = np.linalg.norm(left[0] - right[0]) + np.linalg.norm(left[-1] - right[-1])
    flipped = np.linalg.norm(left[0] - right[-1]) + np.linalg.norm(left[-1] - right[0])
    return flipped < same


def left_is_left(left: np.ndarray, right: np.ndarray) -> bool:
    """True when the left bound lies to the left of the direction of travel (mean cross product)."""
    n = max(len(left), len(right), 2)
    l, r = resample(left, n), resample(right, n)
    c = 0.5 * (l + r)
    d = np.gradient(c, axis=0)
    off = l - c
    return float(np.sum(d[:, 0] * off[:, 1] - d[:, 1] * off[:, 0])) >= 0.0


def lanelet_polygon(left: np.ndarray, right: np.ndarray) -> np.ndarray:
    """Closed outline of a lanelet: the left bound, then the right bound backwards."""
    return np.concatenate([left, right[::-1]], axis=0)


def points_in_polygon(points: np.ndarray, polygon: np.ndarray) -> np.ndarray:
    """Even-odd rule: (P,) bool for points (P, 2) inside polygon (M, 2) (implicitly closed)."""
    x, y = points[:, 0][:, None], points[:, 1][:, None]
    x1, y1 = polygon[:, 0][None, :], polygon[:, 1][None, :]
    x2, y2 = np.roll(polygon[:, 0], -1)[None, :], np.roll(polygon[:, 1], -1)[None, :]
    crosses = (y1 > y) != (y2 > y)
    with np.errstate(divide="ignore", invalid="ignore"):
        xint = x1 + (y - y1) * (x2 - x1) / (y2 - y1)
    return np.sum(crosses & (x < xint), axis=1) % 2 == 1


def heading_at_ends(poly: np.ndarray, reach: float = 2.0) -> Tuple[float, float]:
    """Heading (rad) at the start and end of a polyline, over the first/last `reach` metres."""
    s = arc_length(poly)
    i1 = int(np.searchsorted(s, min(reach, s[-1]), side="left"))
    i1 = max(1, min(i1, len(poly) - 1))
    j0 = int(np.searchsorted(s, max(s[-1] - reach, 0.0), side="right")) - 1
    j0 = min(max(0, j0), len(poly) - 2)
    a, b = poly[i1] - poly[0], poly[-1] - poly[j0]
    return math.atan2(a[1], a[0]), math.atan2(b[1], b[0])


def wrap_angle(a):
    return (np.asarray(a) + np.pi) % (2 * np.pi) - np.pi


def rebuild_successors(centerlines: Dict[int, np.ndarray], max_gap: float = 1.0,
                       max_heading_deg: float = 30.0) -> Dict[int, List[int]]:
    """Successor links from geometry: B follows A when B's start lies within max_gap of A's end
    and their headings there differ by at most max_heading_deg."""
    ids = [i for i, c in centerlines.items() if len(c) >= 2]
    if not ids:
        return {}
    starts = np.array([centerlines[i][0] for i in ids])
    ends = np.array([centerlines[i][-1] for i in ids])
    heads = np.array([heading_at_ends(centerlines[i]) for i in ids])
    tol = math.radians(max_heading_deg)
    succ: Dict[int, List[int]] = {i: [] for i in ids}
    for a, ia in enumerate(ids):
        d = np.linalg.norm(starts - ends[a], axis=1)
        dh = np.abs(wrap_angle(heads[:, 0] - heads[a, 1]))
        for b in np.nonzero((d <= max_gap) & (dh <= tol))[0]:
            if b != a:
                succ[ia].append(ids[b])
    return succ


def mean_direction(poly: np.ndarray) -> np.ndarray:
    d = poly[-1] - poly[0]
    n = np.linalg.norm(d)
    return d / n if n > 0 else d
