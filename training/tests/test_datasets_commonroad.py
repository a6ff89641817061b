"""CommonRoad 2018b/2020a reader on files the test writes, and on the real NGSIM scenes."""
import math
from pathlib import Path

import numpy as np
import pytest

from gohome_training.datasets import commonroad, load, scenario_samples
from gohome_training.datasets.report import DatasetError

from realdata import DATA, need


def bound(tag, pts):
    return f"<{tag}>" + "".join(f"<point><x>{x}</x><y>{y}</y></point>" for x, y in pts) + f"</{tag}>"


def state(tag, step, x, y, yaw, v):
    return (f"<{tag}><position><point><x>{x}</x><y>{y}</y></point></position>"
            f"<orientation><exact>{yaw}</exact></orientation><time><exact>{step}</exact></time>"
            f"<velocity><exact>{v}</exact></velocity></{tag}>")


def scene(version, dt=0.2, obstacle_tag="dynamicObstacle", bad_state=False):
    lanes = (
        "<lanelet id='1'>" + bound("leftBound", [(0, 3), (50, 3)]) + bound("rightBound", [(0, 0), (50, 0)]) +
        "<successor ref='2'/><adjacentLeft ref='3' drivingDir='same'/>"
        "<adjacentRight ref='4' drivingDir='opposite'/></lanelet>"
        "<lanelet id='2'>" + bound("leftBound", [(50, 3), (90, 3)]) + bound("rightBound", [(50, 0), (90, 0)]) +
        "<predecessor ref='1'/></lanelet>"
        "<lanelet id='3'>" + bound("leftBound", [(0, 6), (50, 6)]) + bound("rightBound", [(0, 3), (50, 3)]) +
        "<adjacentRight ref='1' drivingDir='same'/></lanelet>")
    role = "<role>dynamic</role>" if obstacle_tag == "obstacle" else ""
    states = "".join(state("state", k, 1.0 + k, 1.5, 0.0 if not (bad_state and k == 3) else "x", 5.0)
                     for k in range(1, 30))
    ob = (f"<{obstacle_tag} id='7'>{role}<type>car</type><shape><rectangle><length>4.2</length>"
          f"<width>1.9</width></rectangle></shape>" + state("initialState", 0, 1.0, 1.5, 0.5, 5.0) +
          f"<trajectory>{states}</trajectory></{obstacle_tag}>")
    return (f"<?xml version='1.0'?><commonRoad commonRoadVersion='{version}' timeStepSize='{dt}' "
            f"benchmarkID='X'>{lanes}{ob}</commonRoad>")


@pytest.mark.parametrize("version,tag", [("2020a", "dynamicObstacle"), ("2018b", "obstacle")])
def test_lanelets_and_obstacles(tmp_path, version, tag):
    f = tmp_path / "USA_X-1_1_T-1.xml"
    f.write_text(scene(version, obstacle_tag=tag))
    sc, rep = commonroad.read_file(f)
    assert sc.name == "USA_X-1_1_T-1" and sc.dt == pytest.approx(0.2)
    lanes = {l.id: l for l in sc.lanelets}
    np.testing.assert_allclose(lanes[1].centerline[[0, -1]], [[0, 1.5], [50, 1.5]])
    assert lanes[1].width == pytest.approx(3.0)
    assert lanes[1].successors == [2] and lanes[2].predecessors == [1]
    assert lanes[1].left_neighbors == [3] and lanes[3].right_neighbors == [1]
    assert lanes[1].right_neighbors == []          # opposite direction
    assert rep.dropped["adjacentRight with drivingDir=opposite (not neighbours)"] == 1
    tr = sc.tracks[0]
    assert tr.id == 7 and tr.cls == "vehicle" and (tr.length, tr.width) == (4.2, 1.9)
    np.testing.assert_allclose(tr.t[:3], [0.0, 0.2, 0.4])
    np.testing.assert_allclose(tr.vxy[0], [5 * math.cos(0.5), 5 * math.sin(0.5)])
    s = scenario_samples(sc)
    assert [x.sample_id for x in s] == []            # 30 steps < 10 + 30
    from gohome_training.datasets import WindowSpec
    s = scenario_samples(sc, WindowSpec(hist_steps=5, future_steps=10, stride=10))
    assert [x.sample_id for x in s] == ["USA_X-1_1_T-1/7/4", "USA_X-1_1_T-1/7/14"]


def test_malformed_state_names_obstacle(tmp_path):
    f = tmp_path / "bad.xml"
    f.write_text(scene("2020a", bad_state=True))
    with pytest.raises(DatasetError, match=r"bad\.xml: obstacle 7 trajectory state 2 orientation"):
        commonroad.read_file(f)
    f.write_text("<commonRoad timeStepSize='0.1'><lanelet id='a'/></commonRoad>")
    with pytest.raises(DatasetError, match="lanelet id='a'"):
        commonroad.read_file(f)


def test_real_ngsim():
    folder = need("commonroad/ngsim")
    scs, rep = load("commonroad", [folder])
    n = sum(len(scenario_samples(sc)) for sc in scs)
    print(f"CommonRoad NGSIM: {len(scs)} scenes, {sum(len(s.tracks) for s in scs)} vehicles, {n} windows")
    assert len(scs) == 64 and 6500 <= n <= 9000          # README: about 7700
    assert sum(len(s.tracks) for s in scs) == pytest.approx(2400, rel=0.05)
    assert all(len(s.lanelets) > 0 for s in scs)


def test_real_2018b():
    scs, rep = load("commonroad", [need("commonroad/commonroad_io_tests")])
    assert len(scs) == 4 and all(s.tracks for s in scs)
