"""Dataset files -> ROS messages, shared by map_loader, scenario_player and the rostests.

The readers are the training package's (training/gohome_training/datasets/), returning the records
of datasets/scene.py; this module only picks the reader by format and converts records to
messages. No ROS node in here.
"""
from __future__ import annotations

import math
import os
import sys
from pathlib import Path

try:
    # The readers: the editable install in .venv (make build), the install space's copy
    # (catkin_make install), or `pip install ./training`.
    import gohome_training  # noqa: F401
except ImportError as e:
    sys.exit(f"gohome: the Python package gohome_training is not importable ({e}); run `make build` "
             "in the repository, source the install space's setup.bash, or `pip install ./training`")

MAP_FORMATS = ("lanelet2", "av2", "commonroad")
SCENARIO_FORMATS = ("interaction", "av2", "commonroad")


def guess_map_format(path: str) -> str:
    p = path.lower()
    if p.endswith(".osm") or p.endswith(".osm_xy"):
        return "lanelet2"
    if p.endswith(".json"):
        return "av2"
    if p.endswith(".xml"):
        return "commonroad"
    raise ValueError(f"{path}: cannot tell the map format from the extension; set ~format "
                     f"to one of {', '.join(MAP_FORMATS)}")


def guess_scenario_format(path: str) -> str:
    p = path.lower()
    if p.endswith(".csv"):
        return "interaction"
    if p.endswith(".parquet") or os.path.isdir(path):
        return "av2"
    if p.endswith(".xml"):
        return "commonroad"
    raise ValueError(f"{path}: cannot tell the scenario format from the extension; set ~format "
                     f"to one of {', '.join(SCENARIO_FORMATS)}")


def load_lanelets(path: str, fmt: str = "auto", origin=(0.0, 0.0)):
    """Returns (lanelets, report) for a map file of any supported format (the training readers)."""
    from gohome_training.datasets import av2, commonroad, lanelet2_osm
    fmt = guess_map_format(path) if fmt == "auto" else fmt
    if fmt == "lanelet2":
        return lanelet2_osm.read_osm(path, origin=tuple(origin))
    if fmt == "av2":
        return av2.read_map(path)
    if fmt == "commonroad":
        scenario, report = commonroad.read_file(path)
        return scenario.lanelets, report
    raise ValueError(f"unknown map format {fmt!r}; expected one of {', '.join(MAP_FORMATS)}")


def load_scenario(path: str, fmt: str = "auto", index: int = 0, map_path: str = "",
                  map_format: str = "auto", origin=(0.0, 0.0)):
    """Returns (scenario, report): scenario `index` of a recording of any supported format."""
    from gohome_training.datasets import av2, commonroad, interaction
    fmt = guess_scenario_format(path) if fmt == "auto" else fmt
    lanelets = load_lanelets(map_path, map_format, origin)[0] if map_path else None
    if fmt == "interaction":
        scenarios, rep = interaction.read(path, lanelets)
    elif fmt == "av2":
        if os.path.isdir(path):
            found = sorted(Path(path).glob("scenario_*.parquet"))
            if not found:
                raise ValueError(f"{path}: no scenario_*.parquet in this folder")
            path = str(found[0])
        scenario, rep = av2.read_scenario(path, map_path or None)
        scenarios = [scenario]
    elif fmt == "commonroad":
        scenario, rep = commonroad.read_file(path)
        scenarios = [scenario]
    else:
        raise ValueError(f"unknown scenario format {fmt!r}; expected one of "
                         f"{', '.join(SCENARIO_FORMATS)}")
    if not 0 <= index < len(scenarios):
        raise ValueError(f"{path}: scenario index {index} out of range (file has {len(scenarios)})")
    return scenarios[index], rep


def _points(arr):
    from geometry_msgs.msg import Point
    if arr is None:
        return []
    return [Point(x=float(p[0]), y=float(p[1]), z=0.0) for p in arr]


def lanelets_to_msg(lanelets, frame_id: str, source: str, stamp=None):
    from gohome.msg import LaneletMap, MapLanelet
    import rospy
    msg = LaneletMap()
    msg.header.frame_id = frame_id
    msg.header.stamp = stamp if stamp is not None else rospy.Time(0)
    msg.source = source
    for l in lanelets:
        m = MapLanelet()
        m.id = int(l.id)
        m.centerline = _points(l.centerline)
        m.left_bound = _points(l.left_bound)
        m.right_bound = _points(l.right_bound)
        m.width = float(l.width)
        m.predecessors = [int(i) for i in l.predecessors]
        m.successors = [int(i) for i in l.successors]
        m.left_neighbors = [int(i) for i in l.left_neighbors]
        m.right_neighbors = [int(i) for i in l.right_neighbors]
        msg.lanelets.append(m)
    return msg


def class_values() -> dict:
    """Class name -> gohome/ObjectClass value, from the message's own constants."""
    from gohome.msg import ObjectClass
    return {k.lower(): v for k, v in vars(ObjectClass).items() if k.isupper() and isinstance(v, int)}


def object_class(name: str):
    """A gohome/ObjectClass for a dataset's class name; names it does not know are UNKNOWN."""
    from gohome.msg import ObjectClass
    return ObjectClass(value=class_values().get(name.lower(), ObjectClass.UNKNOWN))


def yaw_quaternion(yaw: float):
    from geometry_msgs.msg import Quaternion
    return Quaternion(x=0.0, y=0.0, z=math.sin(yaw / 2.0), w=math.cos(yaw / 2.0))


def quaternion_yaw(q) -> float:
    return math.atan2(2.0 * (q.w * q.z + q.x * q.y), 1.0 - 2.0 * (q.y * q.y + q.z * q.z))


class Planar:
    """A planar rigid transform `parent <- child`: p_parent = R(yaw) p_child + (x, y)."""

    def __init__(self, x: float, y: float, yaw: float):
        self.x, self.y, self.yaw = float(x), float(y), float(yaw)

    def inverse(self) -> "Planar":
        c, s = math.cos(self.yaw), math.sin(self.yaw)
        return Planar(-(c * self.x + s * self.y), -(-s * self.x + c * self.y), -self.yaw)

    def point(self, x, y):
        c, s = math.cos(self.yaw), math.sin(self.yaw)
        return c * x - s * y + self.x, s * x + c * y + self.y

    def vector(self, x, y):
        c, s = math.cos(self.yaw), math.sin(self.yaw)
        return c * x - s * y, s * x + c * y


def states_at(scenario, t: float, tol: float = 1e-3):
    """(track, index) of every track with a valid state at time t."""
    import numpy as np
    out = []
    for tr in scenario.tracks:
        i = int(np.searchsorted(tr.t, t - tol))
        if i < len(tr.t) and abs(tr.t[i] - t) <= tol and bool(tr.valid[i]):
            out.append((tr, i))
    return out


def timestamps(scenario):
    """Sorted distinct times of a scenario (rounded to the microsecond)."""
    import numpy as np
    ts = np.unique(np.round(np.concatenate([tr.t for tr in scenario.tracks]), 6))
    return [float(t) for t in ts]


def node_help(doc: str) -> bool:
    """Prints a node's docstring and returns True when --help or -h is on its command line."""
    if any(a in ("-h", "--help") for a in sys.argv[1:]):
        print(doc.strip())
        return True
    return False


def required_param(rospy, name: str, what: str):
    """A private parameter that has no default: a one-line fatal error and exit 2 when unset."""
    if not rospy.has_param(name):
        rospy.logfatal("%s: parameter %s (%s) is required, e.g. _%s:=...", rospy.get_name(), name, what,
                       name.lstrip("~"))
        sys.exit(2)
    return rospy.get_param(name)
