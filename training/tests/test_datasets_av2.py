"""Argoverse 2 reader on a parquet + map the test writes, and on the real samples."""
import json
from pathlib import Path

import numpy as np
import pytest

from gohome_training.datasets import av2, scenario_samples
from gohome_training.datasets.report import DatasetError
from gohome_training.datasets.samples import WindowSpec

from realdata import DATA, need


def pts(*xy):
    return [{"x": x, "y": y, "z": 0.0} for x, y in xy]


def write_scenario(folder: Path, sid="s1", steps=110):
    import pyarrow as pa
    import pyarrow.parquet as pq

    rows = {k: [] for k in av2.COLUMNS}
    tracks = [("10", "vehicle", 3), ("11", "pedestrian", 2), ("12", "vehicle", 1), ("AV", "vehicle", 1)]
    for tid, kind, cat in tracks:
        for ts in range(steps):
            for k, v in (("track_id", tid), ("object_type", kind), ("object_category", cat),
                         ("timestep", ts), ("position_x", ts * 1.0), ("position_y", 0.0),
                         ("heading", 0.0), ("velocity_x", 10.0), ("velocity_y", 0.0),
                         ("scenario_id", sid), ("focal_track_id", "10")):
                rows[k].append(v)
    folder.mkdir(parents=True, exist_ok=True)
    pq.write_table(pa.table(rows), folder / f"scenario_{sid}.parquet")
    lanes = {
        "1": {"id": 1, "lane_type": "VEHICLE", "centerline": pts((0, 0), (50, 0)),
              "left_lane_boundary": pts((0, 2), (50, 2)), "right_lane_boundary": pts((0, -2), (50, -2)),
              "predecessors": [99], "successors": [2], "left_neighbor_id": 3, "right_neighbor_id": None},
        "2": {"id": 2, "lane_type": "BUS", "centerline": pts((50, 0), (100, 0)),
              "left_lane_boundary": pts((50, 2), (100, 2)), "right_lane_boundary": pts((50, -2), (100, -2)),
              "predecessors": [1], "successors": [], "left_neighbor_id": None, "right_neighbor_id": 4},
        "3": {"id": 3, "lane_type": "VEHICLE", "centerline": pts((50, 4), (0, 4)),   # opposite way
              "left_lane_boundary": pts((50, 2), (0, 2)), "right_lane_boundary": pts((50, 6), (0, 6)),
              "predecessors": [], "successors": [], "left_neighbor_id": 1, "right_neighbor_id": None},
        "4": {"id": 4, "lane_type": "BIKE", "centerline": pts((50, -3), (100, -3)),
              "left_lane_boundary": pts((50, -2), (100, -2)), "right_lane_boundary": pts((50, -4), (100, -4)),
              "predecessors": [], "successors": [], "left_neighbor_id": 2, "right_neighbor_id": None},
    }
    (folder / f"log_map_archive_{sid}.json").write_text(json.dumps({"lane_segments": lanes}))
    return folder / f"scenario_{sid}.parquet"


def test_scenario_tracks_targets_and_map(tmp_path):
    sc, rep = av2.read_scenario(write_scenario(tmp_path / "s1"))
    assert sc.name == "s1" and sc.current_time == pytest.approx(4.9)
    assert sc.target_ids == [10, 11]                      # focal first, then scored
    by = {t.id: t for t in sc.tracks}
    assert sorted(by) == [-1, 10, 11, 12]                 # "AV" -> -1
    assert by[11].cls == "pedestrian"
    np.testing.assert_allclose(by[10].t[[0, 49, 109]], [0.0, 4.9, 10.9])
    lanes = {l.id: l for l in sc.lanelets}
    assert sorted(lanes) == [1, 2, 3]
    assert lanes[1].successors == [2] and lanes[2].predecessors == [1]
    assert lanes[1].predecessors == [] and lanes[1].left_neighbors == []     # 99 absent, 3 opposite
    assert lanes[1].width == pytest.approx(4.0)
    assert rep.dropped["map: lane segments not drivable (lane_type BIKE)"] == 1
    assert rep.dropped["map: predecessors links to lanes outside the map or dropped"] == 1
    assert rep.dropped["map: left_neighbor_id links to lanes running the other way"] == 2
    assert rep.dropped["map: right_neighbor_id links to lanes outside the map or dropped"] == 1
    s = scenario_samples(sc, WindowSpec(hist_steps=50, future_steps=60))
    assert [(x.sample_id, x.target_id) for x in s] == [("s1", 10), ("s1", 11)]


def test_test_split_has_no_future(tmp_path):
    sc, _ = av2.read_scenario(write_scenario(tmp_path / "s2", sid="s2", steps=50))
    spec = WindowSpec(hist_steps=50, future_steps=60)
    assert scenario_samples(sc, spec) == []
    assert len(scenario_samples(sc, spec, require_future=False)) == 2


def test_malformed(tmp_path):
    bad = tmp_path / "scenario_x.parquet"
    bad.write_bytes(b"not parquet")
    with pytest.raises(DatasetError, match="scenario_x.parquet: cannot read parquet"):
        av2.read_scenario(bad)
    m = tmp_path / "log_map_archive_x.json"
    m.write_text(json.dumps({"lane_segments": {"5": {"id": 5, "centerline": [{"x": 1}]}}}))
    with pytest.raises(DatasetError, match=r"lane_segments\[5\]"):
        av2.read_map(m)


def test_real_scenarios():
    a = need("av2/0a1e6f0a-1817-4a98-b02e-db8c9327d151/scenario_0a1e6f0a-1817-4a98-b02e-db8c9327d151.parquet")
    sc, rep = av2.read_scenario(a)
    spec = WindowSpec(hist_steps=50, future_steps=60)
    s = scenario_samples(sc, spec)
    assert sc.target_ids[0] == 138951 and len(s) == len(sc.target_ids) == 2
    assert len(sc.lanelets) > 20
    b = need("av2/0a0af725-fbc3-41de-b969-3be718f694e2/scenario_0a0af725-fbc3-41de-b969-3be718f694e2.parquet")
    sc, _ = av2.read_scenario(b)
    assert scenario_samples(sc, spec) == [] and len(scenario_samples(sc, spec, require_future=False)) == 1
