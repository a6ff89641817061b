"""bench/compare_backends.py: the exported network (TorchScript, ONNX Runtime) predicts what the
C++ Predictor predicts, and the bench's equality check stops on a backend that does not."""
import importlib.util
import json
import sys
from pathlib import Path

import numpy as np
import pytest

ROOT = Path(__file__).resolve().parents[2]
WEIGHTS = ROOT / "models" / "gohome_interaction.safetensors"

pytest.importorskip("onnxruntime", reason="onnxruntime is in training/requirements.txt; run make setup")


def load_bench():
    spec = importlib.util.spec_from_file_location("compare_backends", ROOT / "bench" / "compare_backends.py")
    mod = importlib.util.module_from_spec(spec)
    sys.modules[spec.name] = mod  # dataclasses look their module up
    spec.loader.exec_module(mod)
    return mod


@pytest.mark.skipif(not WEIGHTS.is_file(), reason="no bundled model")
def test_every_backend_matches_the_cpp_predictor(tmp_path):
    bench = load_bench()
    out = tmp_path / "compare.json"
    # Synthetic scene only: 9 targets with different lane and agent counts, so the traced and
    # exported graphs run on shapes other than the one they were made from.
    assert bench.main(["--locations", "--reps", "1", "--json", str(out)]) == 0
    res = json.loads(out.read_text())
    scene = res["results"]["synthetic 2x1:10"]
    assert set(scene) == {"C++ Predictor", "torch eager", "TorchScript", "ONNX Runtime"}
    assert all(r["targets"] >= 5 and r["median"] > 0 for r in scene.values())
    for name, worst in res["equality"]["synthetic 2x1:10"].items():
        assert worst["points_m"] <= bench.POINT_TOLERANCE_M, name
        assert worst["probability"] <= bench.PROB_TOLERANCE, name


def test_a_lane_frame_model_runs_on_every_backend(tmp_path):
    """lane_frame "lane" (random weights): the torch, TorchScript and ONNX stages take lane_local
    per target and predict what the C++ Predictor predicts from its per-map encodings."""
    import torch
    from gohome_training.export import export_weights
    from gohome_training.featurizer import model_config
    from gohome_training.modules.gohome import GOHOME
    bench = load_bench()
    torch.manual_seed(0)
    weights = tmp_path / "lane.safetensors"
    export_weights(GOHOME(model_config({"top_k": 12, "lane_frame": "lane"})), str(weights))
    out = tmp_path / "compare.json"
    assert bench.main(["--weights", str(weights), "--locations", "--reps", "1", "--json", str(out)]) == 0
    res = json.loads(out.read_text())
    for name, worst in res["equality"]["synthetic 2x1:10"].items():
        assert worst["points_m"] <= bench.POINT_TOLERANCE_M, name
        assert worst["probability"] <= bench.PROB_TOLERANCE, name


def test_check_equal_stops_on_a_backend_that_differs():
    bench = load_bench()

    class Fixed:
        def __init__(self, name, shift):
            self.name, self.shift = name, shift

        def predict(self, t):
            modes = np.zeros((6, 30, 2)) + self.shift
            return modes, np.full(6, 1 / 6)

    class Cpp(Fixed):
        def predict(self, t):
            modes, probs = super().predict(t)
            return modes, probs, False

    targets = [bench.Target("s", None, None, 0, 1, 0.0)]
    kept, worst = bench.check_equal(Cpp("C++", 0.0), [Fixed("same", 1e-5)], targets)
    assert kept == targets and worst["same"]["points_m"] == pytest.approx(1e-5)
    with pytest.raises(SystemExit, match="off differs from the C\\+\\+ Predictor"):
        bench.check_equal(Cpp("C++", 0.0), [Fixed("off", 0.01)], targets)


def test_check_equal_lets_a_rare_sampler_near_tie_through():
    """One target of 40 with one mode elsewhere but the same probabilities: counted, not fatal;
    the same on 3 of 40 (above NEAR_TIE_SHARE) stops the bench."""
    bench = load_bench()

    class Cpp:
        name = "C++"

        def predict(self, t):
            return np.zeros((6, 30, 2)), np.full(6, 1 / 6), False

    class Flips:
        name = "flips"

        def __init__(self, flipped):
            self.flipped = flipped

        def predict(self, t):
            modes = np.zeros((6, 30, 2))
            if t.agent_id in self.flipped:
                modes[2] += 0.3
            return modes, np.full(6, 1 / 6)

    targets = [bench.Target("s", None, None, 0, i, 0.0) for i in range(40)]
    kept, worst = bench.check_equal(Cpp(), [Flips({7})], targets)
    assert len(kept) == 40 and worst["flips"]["near_ties"] == 1 and worst["flips"]["points_m"] == 0.0
    with pytest.raises(SystemExit, match="3 near-ties in 40 targets"):
        bench.check_equal(Cpp(), [Flips({1, 2, 3})], targets)


def test_timing_order_times_every_backend_on_every_target_once_a_rep():
    bench = load_bench()
    for alternate in bench.ALTERNATE:
        order = bench.timing_order(4, 5, 3, alternate)
        assert len(order) == 4 * 5 * 3
        for rep in range(3):
            chunk = order[rep * 20:(rep + 1) * 20]
            assert sorted(chunk) == [(k, i) for k in range(4) for i in range(5)], alternate
    # target: the four backends back to back on each target, the first one rotating
    target = bench.timing_order(4, 5, 1, "target")
    assert [i for _, i in target[:8]] == [0, 0, 0, 0, 1, 1, 1, 1]
    assert [k for k, _ in target[:8]] == [0, 1, 2, 3, 1, 2, 3, 0]
    # pass: one backend over all targets, then the next; the first backend rotates by rep
    passes = bench.timing_order(4, 5, 2, "pass")
    assert passes[:6] == [(0, 0), (0, 1), (0, 2), (0, 3), (0, 4), (1, 0)]
    assert passes[20] == (1, 0)
    with pytest.raises(ValueError, match="alternate must be one of"):
        bench.timing_order(4, 5, 1, "scene")
