"""scripts/make_results.py: the error breakdown of docs/results.md ("Where the error comes from")."""
import importlib.util
import math
from pathlib import Path

import numpy as np
import pytest

SCRIPT = Path(__file__).resolve().parents[2] / "scripts" / "make_results.py"
spec = importlib.util.spec_from_file_location("make_results", SCRIPT)
make_results = importlib.util.module_from_spec(spec)
spec.loader.exec_module(make_results)


def test_summary_of_per_window_rows():
    # (minFDE, forced, on the training target, in support, lane in top-k, mass within 2 m)
    rows = [(1.0, 1.0, 0.2, 1, 1, 0.5), (3.0, 2.5, 0.1, 0, 1, 0.1), (0.5, 0.5, 0.3, 1, 0, 0.3)]
    s = make_results.summarize_error_rows("part", rows, ["a", "b", "a"])
    assert s["count"] == 3 and s["vehicles"] == 2
    assert s["minFDE"] == pytest.approx(1.5)
    assert s["median"] == pytest.approx(1.0)
    assert s["over_threshold"] == pytest.approx(1 / 3)       # only 3.0 m is beyond 2 m
    assert s["share_over"] == pytest.approx(3.0 / 4.5)       # its share of the summed error
    assert s["forced"] == pytest.approx(4.0 / 3)
    assert s["ideal"] == pytest.approx(0.2)
    assert s["in_support"] == pytest.approx(2 / 3)
    assert s["recall"] == pytest.approx(2 / 3)
    assert s["mass"] == pytest.approx(0.3)
    # Resampling the 2 vehicles can only give: a twice (mean 0.75, no miss), b twice (3.0, all
    # missed) or both (1.5, a third missed); the intervals lie within those extremes.
    lo, hi = s["minFDE_ci"]
    assert 0.75 - 1e-9 <= lo <= 1.5 <= hi <= 3.0 + 1e-9 and lo < hi
    mlo, mhi = s["MR_ci"]
    assert 0.0 <= mlo <= 1 / 3 <= mhi <= 1.0 and mlo < mhi
    assert s == make_results.summarize_error_rows("part", rows, ["a", "b", "a"])  # seeded
    table = make_results.error_table([s], 6)
    assert (f"| part | 3 (2) | 1.500 ({lo:.3f} to {hi:.3f}) | 1.000 | 33.3 % ({100 * mlo:.1f} to "
            f"{100 * mhi:.1f} %) | 67 % | 1.333 | 0.200 | 67 % | 67 % | 30 % |") in table


def test_interval_is_a_point_when_every_vehicle_has_the_same_errors():
    rows = [(1.2, 1.2, 0.1, 1, 1, 0.4)] * 4
    s = make_results.summarize_error_rows("part", rows, ["a", "b", "c", "d"])
    assert s["minFDE_ci"] == pytest.approx((1.2, 1.2))
    assert s["MR_ci"] == pytest.approx((0.0, 0.0))


def test_error_sources_on_synthetic_scenes(tmp_path, small_cfg, synthetic_scenarios):
    from gohome_training.data import SampleDataset, enumerate_samples
    from gohome_training.export import export_weights
    from gohome_training.modules.gohome import GOHOME
    import torch

    torch.manual_seed(0)
    weights = tmp_path / "small.safetensors"
    export_weights(GOHOME(small_cfg), str(weights))
    ds = SampleDataset(enumerate_samples(synthetic_scenarios, small_cfg, stride=10), small_cfg,
                       with_cells=False).prepare()
    rows = make_results.error_sources(weights, {"synthetic": ds}, 40)
    assert len(rows) == 1 and rows[0]["count"] == min(40, len(ds))
    r = rows[0]
    # On the Gaussian target the sampler's first pick is the ground truth's pixel, so the error is at
    # most the distance from a point in a pixel to its centre.
    assert r["ideal"] <= float(small_cfg["heatmap_resolution"]) / math.sqrt(2.0) + 1e-9
    for key in ("over_threshold", "in_support", "recall", "mass"):
        assert 0.0 <= r[key] <= 1.0
    assert np.isfinite(r["minFDE"]) and r["forced"] >= 0.0


def test_nearest_end_distance():
    from gohome_training.modules.gohome import nearest_end_distance
    ends = [{"x": 3.0, "y": 4.0}, {"x": -1.0, "y": 0.0}, {"x": 10.0, "y": 10.0}]
    assert nearest_end_distance(ends, (0.0, 0.0)) == pytest.approx(1.0)
    assert nearest_end_distance(ends, np.array([3.0, 1.0])) == pytest.approx(3.0)
    assert nearest_end_distance([], (0.0, 0.0)) == math.inf


def test_pooled_rows_weight_each_location_by_its_windows():
    def result(n, fde, mr):
        return {"datasets": {"interaction": {"k=1": {"count": n, "minFDE": fde + 1, "MR": mr},
                                             "k=6": {"count": n, "minFDE": fde, "MR": mr}}}}
    p = make_results.pooled([result(10, 1.0, 0.0), result(30, 2.0, 0.2)])
    assert p["k=6"]["count"] == 40
    assert p["k=6"]["minFDE"] == pytest.approx((10 * 1.0 + 30 * 2.0) / 40)
    assert p["k=1"]["minFDE"] == pytest.approx((10 * 2.0 + 30 * 3.0) / 40)
    assert p["k=6"]["MR"] == pytest.approx(0.15)


def test_vehicles_are_counted_per_file_and_track():
    preds = {("interaction", "L/vehicle_tracks_000/5/100", 5): 0, ("interaction", "L/vehicle_tracks_000/5/110", 5): 0,
             ("interaction", "L/vehicle_tracks_001/5/100", 5): 0, ("interaction", "M/vehicle_tracks_000/5/100", 5): 0}
    assert make_results.vehicles_of(preds) == 3
