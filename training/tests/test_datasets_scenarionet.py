"""ScenarioNet reader: restricted unpickling, lanes, rebuilt connectivity, tracks; real pickles."""
import os
import pickle
from collections import defaultdict
from pathlib import Path

import numpy as np
import pytest

from gohome_training.datasets import load, scenarionet, scenario_samples
from gohome_training.datasets.report import DatasetError

from realdata import DATA, need


def lane(poly, entry=(), exit_=(), left=(), kind="LANE_SURFACE_STREET"):
    poly = np.asarray(poly, np.float32)
    return {"type": kind, "polyline": np.concatenate([poly, np.zeros((len(poly), 1), np.float32)], 1),
            "entry_lanes": list(entry), "exit_lanes": list(exit_),
            "left_neighbor": [{"feature_id": str(i)} for i in left], "right_neighbor": [],
            "width": np.full((len(poly), 2), 1.75, np.float32)}


def scenario(links=True, n=40):
    valid = np.ones(n, bool)
    valid[0] = False
    st = {"position": np.stack([np.arange(n) * 1.0, np.zeros(n), np.zeros(n)], 1).astype(np.float32),
          "heading": np.zeros(n, np.float32), "velocity": np.tile([10.0, 0.0], (n, 1)).astype(np.float32),
          "valid": valid, "length": np.full(n, 4.0, np.float32), "width": np.full(n, 2.0, np.float32)}
    feats = {"1": lane([(0, 0), (20, 0)], exit_=[2] if links else [], left=[3] if links else []),
             "2": lane([(20.5, 0.2), (40, 0)], entry=[1] if links else []),
             "3": lane([(0, 3.5), (20, 3.5)]),
             "4": lane([(20, -5), (20, -25)]),                       # starts at 1's end, turned 90 deg
             "5": lane([(0, 9), (9, 9)], kind="LANE_BIKE_LANE"),
             "9": {"type": "ROAD_EDGE_BOUNDARY", "polyline": np.zeros((2, 3), np.float32)}}
    return {"id": "abc", "length": n, "tracks": {"8": {"type": "VEHICLE", "state": st}},
            "map_features": feats, "metadata": {"scenario_id": "abc", "ts": np.arange(n) * 0.1},
            "extra": defaultdict(int)}


def write(tmp_path, data, name="sd_x.pkl"):
    f = tmp_path / name
    f.write_bytes(pickle.dumps(data, protocol=4))
    return f


def test_reads_lanes_and_tracks(tmp_path):
    sc, rep = scenarionet.read_pickle(write(tmp_path, scenario()))
    assert sc.name == "abc" and sc.dataset == "scenarionet"
    lanes = {l.id: l for l in sc.lanelets}
    assert sorted(lanes) == [1, 2, 3, 4]
    assert lanes[1].successors == [2] and lanes[2].predecessors == [1] and lanes[1].left_neighbors == [3]
    assert lanes[1].width == pytest.approx(3.5)
    assert rep.dropped["lanes not drivable (LANE_BIKE_LANE)"] == 1
    tr = sc.tracks[0]
    assert tr.id == 8 and not tr.valid[0] and (tr.length, tr.width) == (4.0, 2.0)
    s = scenario_samples(sc)
    assert [x.sample_id for x in s] == []                    # 39 valid steps < 40
    from gohome_training.datasets import WindowSpec
    s = scenario_samples(sc, WindowSpec(hist_steps=10, future_steps=10, stride=10))
    assert [x.sample_id for x in s] == ["abc/8/10", "abc/8/20"]   # step 0 is invalid


def test_rebuilds_connectivity_when_absent(tmp_path):
    sc, rep = scenarionet.read_pickle(write(tmp_path, scenario(links=False)))
    lanes = {l.id: l for l in sc.lanelets}
    # 2 starts 0.54 m from 1's end with a heading of -0.6 deg: a successor; 4 turns by 90 deg: not
    assert lanes[1].successors == [2] and lanes[2].predecessors == [1]
    assert lanes[4].predecessors == [] and lanes[3].successors == []
    assert any("rebuilt from geometry" in n for n in rep.notes)


class Evil:
    def __reduce__(self):
        return (os.system, ("echo pwned",))


def test_refuses_anything_but_numpy(tmp_path):
    f = write(tmp_path, {"tracks": {}, "map_features": {}, "x": Evil()})
    with pytest.raises(DatasetError, match=r"refused to load (posix|os|nt)\.system"):
        scenarionet.read_pickle(f)
    import collections
    f = write(tmp_path, {"tracks": {}, "map_features": {}, "x": collections.OrderedDict()})
    with pytest.raises(DatasetError, match="refused to load collections.OrderedDict"):
        scenarionet.read_pickle(f)


class EvalOnLoad:
    def __reduce__(self):
        return (eval, ("__import__('os').system('touch /tmp/gohome_pwned')",))


class EvilArray(np.ndarray):
    """A subclass of an allowed class: pickled as _reconstruct(EvilArray, ...), an allowed call
    whose first argument names a class that is not allowed."""

    def __reduce__(self):
        return (os.system, ("touch /tmp/gohome_pwned",))


def crafted(tmp_path, name, module, attr, arg="x"):
    """A protocol-4 pickle that calls module.attr(arg) through STACK_GLOBAL and REDUCE."""
    def short(s):
        b = s.encode()
        return b"\x8c" + bytes([len(b)]) + b
    body = b"\x80\x04" + short(module) + short(attr) + b"\x93" + short(arg) + b"\x85R."
    f = tmp_path / name
    f.write_bytes(body)
    return f


def test_crafted_pickles_are_refused_before_anything_runs(tmp_path):
    marker = Path("/tmp/gohome_pwned")
    marker.unlink(missing_ok=True)
    cases = [
        (write(tmp_path, {"x": EvalOnLoad()}, "eval.pkl"), r"refused to load builtins\.eval"),
        (write(tmp_path, {"x": np.zeros(3).view(EvilArray)}, "sub.pkl"), r"refused to load (posix|os|nt)\.system"),
        (crafted(tmp_path, "getattr.pkl", "builtins", "getattr"), r"refused to load builtins\.getattr"),
        # A dotted name reaches attributes of an allowed object (protocol 4): refused as well.
        (crafted(tmp_path, "dotted.pkl", "builtins", "int.__subclasses__"),
         r"refused to load builtins\.int\.__subclasses__"),
        (crafted(tmp_path, "np_attr.pkl", "numpy", "ndarray.__reduce__"),
         r"refused to load numpy\.ndarray\.__reduce__"),
        (crafted(tmp_path, "loader.pkl", "numpy", "load"), r"refused to load numpy\.load"),
    ]
    for f, pattern in cases:
        with pytest.raises(DatasetError, match=pattern):
            scenarionet.read_pickle(f)
    assert not marker.exists(), "a refused pickle still ran its payload"


def test_ndarray_subclass_through_the_allowed_reconstruct_is_refused(tmp_path):
    """The default ndarray pickle is _reconstruct(cls, ...): allowed, but cls is not."""
    class Sub(np.ndarray):
        pass

    Sub.__module__, Sub.__qualname__ = "test_datasets_scenarionet", "Sub"
    globals()["Sub"] = Sub
    f = write(tmp_path, {"tracks": {}, "map_features": {}, "x": np.zeros(3).view(Sub)}, "sub2.pkl")
    with pytest.raises(DatasetError, match=r"refused to load test_datasets_scenarionet\.Sub"):
        scenarionet.read_pickle(f)


def test_malformed_track(tmp_path):
    data = scenario()
    data["tracks"]["8"]["state"]["heading"] = np.zeros(3, np.float32)
    with pytest.raises(DatasetError, match=r"sd_x\.pkl: tracks\['8'\]: state arrays disagree"):
        scenarionet.read_pickle(write(tmp_path, data))


def test_real_waymo_pickles():
    scs, rep = load("scenarionet", [need("scenarionet/waymo")])
    n = {sc.name: len(scenario_samples(sc)) for sc in scs}
    print(f"ScenarioNet Waymo: {sum(len(s.tracks) for s in scs)} tracks, windows per scenario {n}")
    assert len(scs) == 4 and sum(len(s.tracks) for s in scs) == pytest.approx(500, rel=0.1)
    assert all(len(s.lanelets) > 50 for s in scs)
    assert all(sum(bool(l.successors) for l in s.lanelets) > len(s.lanelets) / 2 for s in scs)
    assert sum(n.values()) > 300
