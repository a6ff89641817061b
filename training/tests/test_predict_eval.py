"""gohome-predict and gohome-eval end to end on files the test writes, and on real data."""
import csv
import json
from pathlib import Path

import numpy as np
import pytest

from gohome_training import evaluate, predict

from realdata import DATA, need
HEADER = "case_id,track_id,frame_id,timestamp_ms,agent_type,x,y,vx,vy,psi_rad,length,width"


def write_layout(root: Path):
    """INTERACTION layout: cases/DR_T_val.csv and maps/DR_T.osm (one straight lane along +x).
    Case 1: cars 1 (8 m/s) and 2 (4 m/s) along y = 1.5; car 3 appears at frame 5 (no full history)."""
    (root / "maps").mkdir(parents=True)
    (root / "cases").mkdir()
    nodes = {1: (-50, 0), 2: (300, 0), 3: (-50, 3), 4: (300, 3)}
    osm = ["<osm>"] + [f"<node id='{i}' lat='0' lon='0'><tag k='local_x' v='{x}'/><tag k='local_y' v='{y}'/></node>"
                       for i, (x, y) in nodes.items()]
    osm += ["<way id='10'><nd ref='3'/><nd ref='4'/></way>", "<way id='11'><nd ref='1'/><nd ref='2'/></way>",
            "<relation id='20'><member type='way' ref='10' role='left'/><member type='way' ref='11' role='right'/>"
            "<tag k='type' v='lanelet'/><tag k='subtype' v='road'/></relation>", "</osm>"]
    (root / "maps" / "DR_T.osm").write_text("\n".join(osm))
    rows = []
    for tid, v, x0, first in ((1, 8.0, 0.0, 1), (2, 4.0, 20.0, 1), (3, 4.0, 60.0, 5)):
        for f in range(first, 41):
            rows.append(f"1,{tid},{f},{100 * f},car,{x0 + v * 0.1 * (f - 1):.3f},1.5,{v},0,0,4,1.8")
    (root / "cases" / "DR_T_val.csv").write_text("\n".join([HEADER] + rows) + "\n")
    return root / "cases" / "DR_T_val.csv"


def read_csv(path):
    with open(path, newline="") as f:
        return list(csv.DictReader(f))


def test_cv_predict_then_eval_is_exact(tmp_path, capsys):
    cases = write_layout(tmp_path)
    out = tmp_path / "pred.csv"
    assert predict.main(["--format", "interaction", "--input", str(cases), "--backend", "cv",
                         "--out", str(out)]) == 0
    rows = read_csv(out)
    assert list(rows[0]) == predict.HEADER
    assert {(r["sample_id"], r["track_id"]) for r in rows} == {("DR_T_val/1", "1"), ("DR_T_val/1", "2")}
    assert len(rows) == 2 * 30
    r = next(r for r in rows if r["track_id"] == "1" and r["step"] == "30")
    # frame 10 at x = 0 + 8 * 0.9 = 7.2; 30 steps of 0.8 m later: 31.2
    assert (float(r["x"]), float(r["y"]), r["mode"], float(r["probability"])) == (31.2, 1.5, "0", 1.0)
    report = tmp_path / "report.json"
    assert evaluate.main(["--predictions", str(out), "--format", "interaction", "--input", str(cases),
                          "--k", "1", "6", "--out", str(report)]) == 0
    table = capsys.readouterr().out
    assert "| interaction | 6 | 2 |" in table
    res = json.loads(report.read_text())
    m = res["datasets"]["interaction"]["k=6"]
    assert m["count"] == 2 and m["minFDE"] == pytest.approx(0, abs=1e-3) and m["MR"] == 0


def test_eval_of_hand_made_predictions(tmp_path):
    cases = write_layout(tmp_path)
    out = tmp_path / "pred.csv"
    rows = [predict.HEADER]
    # car 1: true step i at x = 7.2 + 0.8 i, y = 1.5. Mode 0 (p .7) 1 m left, mode 1 (p .3) 3 m left
    for mode, (dy, p) in enumerate(((1.0, 0.7), (3.0, 0.3))):
        for i in range(1, 31):
            rows.append(["interaction", "DR_T_val/1", 1, mode, p, i, 7.2 + 0.8 * i, 1.5 + dy])
    rows += [["interaction", "DR_T_val/9", 1, 0, 1.0, i, 0, 0] for i in range(1, 31)]   # no such sample
    with open(out, "w", newline="") as f:
        csv.writer(f).writerows(rows)
    from gohome_training.datasets import load
    scs, _ = load("interaction", [cases])
    res = evaluate.evaluate(evaluate.read_predictions(out), scs, [1, 2])
    k1, k2 = res["datasets"]["interaction"]["k=1"], res["datasets"]["interaction"]["k=2"]
    assert (k1["minADE"], k1["minFDE"], k1["MR"], k1["brier_minFDE"]) == pytest.approx((1, 1, 0, 1))
    assert k2["brier_minFDE"] == pytest.approx(1 + 0.3 ** 2)
    assert k1["MR_interaction"] == 0          # 1 m lateral is on the threshold, not above
    assert res["predictions_without_target"] == 1
    assert res["targets_without_prediction"] == {"interaction": 1}   # car 2


def test_bad_predictions_and_weights_are_clear_errors(tmp_path, capsys):
    cases = write_layout(tmp_path)
    bad = tmp_path / "bad.csv"
    bad.write_text(",".join(predict.HEADER) + "\ninteraction,DR_T_val/1,1,0,1.0,1,abc,0\n")
    assert evaluate.main(["--predictions", str(bad), "--format", "interaction", "--input", str(cases)]) == 2
    assert "bad.csv: row 2" in capsys.readouterr().err
    bad.write_text(",".join(predict.HEADER) + "\ninteraction,DR_T_val/1,1,0,1.0,2,0,0\n")
    assert evaluate.main(["--predictions", str(bad), "--format", "interaction", "--input", str(cases)]) == 2
    assert "steps must be 1..T" in capsys.readouterr().err
    assert predict.main(["--format", "interaction", "--input", str(cases), "--backend", "cpp",
                         "--weights", str(tmp_path / "none.safetensors"), "--out", str(tmp_path / "p.csv")]) == 2
    assert "none.safetensors not found" in capsys.readouterr().err
    assert predict.main(["--format", "interaction", "--input", str(cases), "--backend", "cv",
                         "--map", str(tmp_path / "nomaps"), "--out", str(tmp_path / "p.csv")]) == 2
    assert "no map DR_T.osm" in capsys.readouterr().err


def test_lane_baseline_follows_the_lane(tmp_path):
    cases = write_layout(tmp_path)
    out = tmp_path / "pred.csv"
    assert predict.main(["--format", "interaction", "--input", str(cases), "--map", str(tmp_path / "maps"),
                         "--backend", "lane", "--out", str(out)]) == 0
    rows = [r for r in read_csv(out) if r["track_id"] == "2"]
    last = [r for r in rows if r["step"] == "30"]
    assert len(last) == 1                                  # one lane, one mode
    # frame 10: x = 20 + 4 * 0.9 = 23.6; +12 m along the centerline y = 1.5
    assert float(last[0]["x"]) == pytest.approx(35.6, abs=1e-3)
    assert float(last[0]["y"]) == pytest.approx(1.5, abs=1e-3)


@pytest.mark.parametrize("fmt,rel", [
    ("interaction", "interaction/cases/DR_USA_Intersection_EP0_train.csv"),
    ("av2", "av2"),
    ("commonroad", "commonroad/commonroad_io_tests"),
    ("scenarionet", "scenarionet/waymo/sd_training.tfrecord-00000-of-01000_2a1e44d405a6833f.pkl"),
])
def test_real_data_lane_baseline(tmp_path, fmt, rel, capsys):
    src = need(rel)
    out, rep = tmp_path / "p.csv", tmp_path / "r.json"
    assert predict.main(["--format", fmt, "--input", str(src), "--backend", "lane", "--out", str(out)]) == 0
    preds = evaluate.read_predictions(out)
    assert preds and all(abs(p.sum() - 1) < 1e-4 and len(p) <= 6 for _, p in preds.values())
    assert evaluate.main(["--predictions", str(out), "--format", fmt, "--input", str(src),
                          "--out", str(rep)]) == 0
    res = json.loads(rep.read_text())
    print(fmt, capsys.readouterr().out)
    m = res["datasets"][fmt]["k=6"]
    assert m["count"] > 0 and m["minFDE"] < 20


def _tiny_weights(tmp_path):
    from gohome_training import export
    w = tmp_path / "tiny.safetensors"
    if export.main(["--random-seed", "0", "--model", "channels=16", "--out", str(w)]) != 0:
        pytest.skip("gohome-export could not write a random model")
    return w


def test_cpp_and_torch_backends_agree(tmp_path):
    w = _tiny_weights(tmp_path)
    cases = write_layout(tmp_path)
    got = {}
    for backend in ("cpp", "torch"):
        out = tmp_path / f"{backend}.csv"
        assert predict.main(["--format", "interaction", "--input", str(cases), "--backend", backend,
                             "--weights", str(w), "--out", str(out)]) == 0
        got[backend] = evaluate.read_predictions(out)
    assert got["cpp"].keys() == got["torch"].keys()
    for key, (modes, probs) in got["cpp"].items():
        tm, tp = got["torch"][key]
        assert modes.shape == tm.shape
        np.testing.assert_allclose(modes, tm, atol=2e-2)
        np.testing.assert_allclose(probs, tp, atol=1e-3)


def test_backends_share_the_cores_fallback_off_the_map(tmp_path):
    """With the map moved 5 km away no lane is in range: both backends give the core's physics
    fallback, counted as such, with the same modes."""
    from dataclasses import replace

    from gohome_training.data import load_source
    from gohome_training.datasets import WindowSpec, scenario_samples

    w = _tiny_weights(tmp_path)
    sc = load_source("synthetic:scenes=1,seed=3")[0]
    away = lambda a: None if a is None else np.asarray(a, float) + np.array([5000.0, 0.0])
    far = replace(sc, lanelets=[replace(l, centerline=away(l.centerline), left_bound=away(l.left_bound),
                                        right_bound=away(l.right_bound)) for l in sc.lanelets])
    samples = scenario_samples(far, WindowSpec(stride=20), require_future=False)[:5]
    assert samples
    cpp = predict.CppBackend([w], [])
    torch_backend = predict.TorchBackend([w], [])
    a, b = cpp.predict(far, samples), torch_backend.predict(far, samples)
    assert cpp.fallbacks == torch_backend.fallbacks == len(samples)
    for pa, pb in zip(a, b):
        assert pa.modes.shape == pb.modes.shape == (6, 30, 2)
        np.testing.assert_allclose(pa.modes, pb.modes, atol=1e-9)
        np.testing.assert_allclose(pa.probs, pb.probs, atol=1e-12)


def test_ensemble_of_identical_models_equals_one(tmp_path):
    w = _tiny_weights(tmp_path)
    cases = write_layout(tmp_path)
    single, ens = tmp_path / "one.csv", tmp_path / "two.csv"
    base = ["--format", "interaction", "--input", str(cases), "--backend", "cpp"]
    assert predict.main(base + ["--weights", str(w), "--out", str(single)]) == 0
    assert predict.main(base + ["--weights", str(w), "--weights", str(w), "--ensemble-weights", "0.3", "0.7",
                                "--out", str(ens)]) == 0
    a, b = evaluate.read_predictions(single), evaluate.read_predictions(ens)
    for key in a:
        np.testing.assert_allclose(a[key][0], b[key][0], atol=1e-6)
    assert predict.main(base + ["--weights", str(w), "--ensemble-weights", "1", "2",
                                "--out", str(ens)]) == 2


def test_real_av2_cpp_backend(tmp_path):
    src = need("av2")
    w = _tiny_weights(tmp_path)
    out = tmp_path / "p.csv"
    assert predict.main(["--format", "av2", "--input", str(src), "--backend", "cpp", "--weights", str(w),
                         "--out", str(out)]) == 0
    preds = evaluate.read_predictions(out)
    assert len(preds) == 3                          # 2 targets with ground truth + the test split's focal
    assert all(m.shape[1:] == (30, 2) and abs(p.sum() - 1) < 1e-4 for m, p in preds.values())
