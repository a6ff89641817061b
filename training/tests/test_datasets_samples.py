"""Windowing, targets, sample ids and ground truth."""
import numpy as np
import pytest

from gohome_training.datasets import WindowSpec, ground_truth, scenario_samples
from gohome_training.datasets.scene import Scenario, Track


def track(tid, steps, cls="vehicle", dt=0.1, valid=None):
    steps = np.asarray(steps)
    t = steps * dt
    xy = np.stack([steps * 1.0, np.zeros(len(steps))], axis=1)
    return Track(tid, cls, t, xy, np.zeros(len(steps)), np.tile([10.0, 0], (len(steps), 1)),
                 np.ones(len(steps), bool) if valid is None else np.asarray(valid))


def test_windows_at_stride():
    # steps 0..49: current steps 9, 19, 29 (29 + 20 future = 49); hist 10, future 20, stride 10
    a = track(1, range(50))
    b = track(2, range(15, 50))                 # full history first at step 24 -> current 29
    p = track(3, range(50), cls="pedestrian")   # not a vehicle
    sc = Scenario("commonroad", "scene", [], [a, b, p], dt=0.1)
    spec = WindowSpec(hist_steps=10, future_steps=20, stride=10)
    got = [(s.sample_id, s.target_id) for s in scenario_samples(sc, spec)]
    assert got == [("scene/1/9", 1), ("scene/1/19", 1), ("scene/1/29", 1), ("scene/2/29", 2)]
    # without the future requirement the windows run to the last step
    got = [s.sample_id for s in scenario_samples(sc, spec, require_future=False)]
    assert got == ["scene/1/9", "scene/1/19", "scene/1/29", "scene/2/29", "scene/1/39", "scene/2/39",
                   "scene/1/49", "scene/2/49"]


def test_invalid_samples_break_history():
    valid = np.ones(40, bool)
    valid[5] = False
    sc = Scenario("scenarionet", "s", [], [track(7, range(40), valid=valid)], dt=0.1)
    spec = WindowSpec(hist_steps=10, future_steps=10, stride=5)
    # candidates 9, 14, 19, 24, 29: the first two have the invalid step 5 in their history
    assert [s.sample_id for s in scenario_samples(sc, spec)] == ["s/7/19", "s/7/24", "s/7/29"]


def test_fixed_current_time_and_given_targets():
    sc = Scenario("av2", "abc", [], [track(1, range(110)), track(2, range(40, 110)), track(3, range(110))],
                  dt=0.1, current_time=4.9, target_ids=[3, 2])
    s = scenario_samples(sc, WindowSpec(hist_steps=50, future_steps=60))
    assert [(x.sample_id, x.target_id, x.t_now) for x in s] == [("abc", 2, pytest.approx(4.9)),
                                                                 ("abc", 3, pytest.approx(4.9))]


def test_ground_truth():
    sc = Scenario("commonroad", "s", [], [track(1, range(20))], dt=0.1)
    s = scenario_samples(sc, WindowSpec(hist_steps=5, future_steps=3, stride=100))[0]
    assert s.t_now == pytest.approx(0.4)
    gt = ground_truth(s, 3)
    np.testing.assert_allclose(gt.xy[:, 0], [5, 6, 7])
    assert ground_truth(s, 16) is None   # steps 5..20, the track ends at 19


def test_evenly_spaced_windows_spread_over_scenarios_in_order():
    from gohome_training.datasets.samples import evenly_spaced_windows
    spec = WindowSpec(hist_steps=10, future_steps=10, stride=1)
    a = Scenario("commonroad", "a", [], [track(1, range(30))], dt=0.1)  # current steps 9..19: 11
    b = Scenario("commonroad", "b", [], [track(2, range(20))], dt=0.1)  # 9: 1 window
    every = [(sc.name, s.sample_id) for sc in (a, b) for s in scenario_samples(sc, spec)]
    assert len(every) == 12
    got = [(sc.name, s.sample_id) for sc, s in evenly_spaced_windows([a, b], spec, 4)]
    # indices round(linspace(0, 11, 4)) = 0, 4, 7, 11: both ends, in order, no repeats
    assert got == [every[i] for i in (0, 4, 7, 11)]
    assert [(sc.name, s.sample_id) for sc, s in evenly_spaced_windows([a, b], spec, 100)] == every
    assert evenly_spaced_windows([a, b], spec, 0) == []
    assert evenly_spaced_windows([], spec, 5) == []
