"""Bad input at the border: gohome-predict and the Python API reject it by the core's checks,
name the item and the cause, serve the rest unchanged, and exit 2 without a traceback."""
import json
import math

import numpy as np
import pytest

from gohome_training import _core, evaluate, predict

from test_predict_eval import HEADER, write_layout


def add_car(cases, tid, y, bad=None):
    """Appends car `tid` along y at 6 m/s, 5 m behind car 1; bad = (frame, column, value)."""
    rows = []
    for f in range(1, 41):
        x = -5.0 + 0.6 * (f - 1)
        vals = dict(x=f"{x:.3f}", y=f"{y}", vx="6", vy="0", psi_rad="0", length="4", width="1.8")
        if bad and bad[0] == f:
            vals[bad[1]] = bad[2]
        rows.append(f"1,{tid},{f},{100 * f},car,{vals['x']},{vals['y']},{vals['vx']},{vals['vy']},"
                    f"{vals['psi_rad']},{vals['length']},{vals['width']}")
    with open(cases, "a") as fh:
        fh.write("\n".join(rows) + "\n")


def run(cases, out, capsys, *extra):
    rc = predict.main(["--format", "interaction", "--input", str(cases), "--out", str(out), *extra])
    return rc, capsys.readouterr().err


@pytest.mark.parametrize("backend", ["cpp", "torch"])
@pytest.mark.parametrize("column,value,cause", [
    ("x", "inf", "non-finite value"),
    ("y", "nan", "non-finite value"),
    ("x", "1e30", "value beyond the input bounds"),
    ("vx", "900", "value beyond the input bounds"),
])
def test_a_bad_track_is_named_and_changes_no_other_prediction(tmp_path, capsys, backend, column, value, cause):
    alone = write_layout(tmp_path / "alone")
    rc, _ = run(alone, tmp_path / "alone.csv", capsys, "--backend", backend)
    assert rc == 0
    expected = evaluate.read_predictions(tmp_path / "alone.csv")

    good = write_layout(tmp_path / "good")
    add_car(good, 4, 1.5)
    rc, _ = run(good, tmp_path / "good.csv", capsys, "--backend", backend)
    assert rc == 0
    with_good = evaluate.read_predictions(tmp_path / "good.csv")
    # The neighbour matters when it is good (car 1 has it right behind), so the test can fail.
    key = next(k for k in expected if k[2] == 1)
    assert not np.allclose(with_good[key][0], expected[key][0], atol=1e-3) or \
        not np.allclose(with_good[key][1], expected[key][1], atol=1e-5)

    bad = write_layout(tmp_path / "bad")
    add_car(bad, 4, 1.5, bad=(7, column, value))
    rc, err = run(bad, tmp_path / "bad.csv", capsys, "--backend", backend)
    assert rc == 2, err
    assert "Traceback" not in err
    lines = [l for l in err.splitlines() if "rejected" in l]
    assert len(lines) == 1, err
    assert f"rejected 1 agent(s): {cause}" in lines[0] and "track 4" in lines[0] and f"{column} = " in lines[0]
    got = evaluate.read_predictions(tmp_path / "bad.csv")
    assert got.keys() == expected.keys()  # car 4 is not predicted, cars 1 and 2 are
    for k in expected:
        np.testing.assert_array_equal(got[k][0], expected[k][0])
        np.testing.assert_array_equal(got[k][1], expected[k][1])
    # gohome-eval leaves the same track out of the ground truth, and says so.
    rc = evaluate.main(["--predictions", str(tmp_path / "bad.csv"), "--format", "interaction",
                        "--input", str(bad), "--out", str(tmp_path / "report.json")])
    out = capsys.readouterr()
    assert rc == 2 and f"rejected 1 agent(s): {cause}" in out.err
    report = json.loads((tmp_path / "report.json").read_text())
    assert [(r["track_id"], r["cause"]) for r in report["rejected_tracks"]] == [(4, cause)]
    assert report["targets_without_prediction"] == {}


def test_a_map_without_usable_lanelets_is_skipped_with_exit_2(tmp_path, capsys):
    cases = write_layout(tmp_path)
    (tmp_path / "maps" / "DR_T.osm").write_text("<osm/>")
    rc, err = run(cases, tmp_path / "p.csv", capsys)
    assert rc == 2
    assert "skipped scenario" in err and "map has no usable lanelet" in err and "Traceback" not in err
    # The constant-velocity baseline needs no map: it serves the same file.
    rc, err = run(cases, tmp_path / "cv.csv", capsys, "--backend", "cv")
    assert rc == 0, err


def test_a_header_only_file_is_a_clear_error(tmp_path, capsys):
    cases = write_layout(tmp_path)
    cases.write_text(HEADER + "\n")
    rc, err = run(cases, tmp_path / "p.csv", capsys)
    assert rc == 2 and "no rows after the header" in err and "Traceback" not in err


def test_python_api_strict_and_serving_predict():
    o = _core.synthetic.Options()
    o.seed, o.num_agents = 5, 6
    scene = _core.synthetic.generate(o)
    p = _core.Predictor([str(predict.DEFAULT_WEIGHTS)])
    p.set_map(scene.lanelets)
    agents = list(scene.agents)
    fz = _core.Featurizer(p.config)
    ids = [a.id for a in agents if fz.state_at(a, 3.0) is not None][:3]
    assert len(ids) == 3
    bad = agents[0]
    h = bad.arrays()
    h["xy"][2, 0] = math.inf
    broken = _core.Agent.from_arrays(int(bad.id), "vehicle", bad.length, bad.width, h["t"], h["xy"], h["yaw"],
                                     h["vxy"], h["valid"])
    scene_bad = [broken] + agents[1:]
    with pytest.raises(_core.InputError, match=rf"agent {bad.id}: non-finite value \(x = inf"):
        p.predict(scene_bad, 3.0, ids)
    preds, rejected = p.predict_or_reject(scene_bad, 3.0, ids)
    assert [(r.agent_id, r.cause) for r in rejected] == [(bad.id, _core.InputFault.NonFinite)]
    expected = p.predict(agents[1:], 3.0, [i for i in ids if i != bad.id])
    assert [q.agent_id for q in preds] == [q.agent_id for q in expected]
    for a, b in zip(preds, expected):
        for ma, mb in zip(a.modes, b.modes):
            assert ma.probability == mb.probability
            np.testing.assert_array_equal(ma.points, mb.points)
    assert _core.check_agent(broken).cause == _core.InputFault.NonFinite
    assert _core.check_agent(agents[1]) is None
