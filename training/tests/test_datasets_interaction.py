"""INTERACTION track and case files; real files when present."""
from pathlib import Path

import numpy as np
import pytest

from gohome_training.datasets import interaction, load, scenario_samples
from gohome_training.datasets.report import DatasetError

from realdata import DATA, need
HEADER = "track_id,frame_id,timestamp_ms,agent_type,x,y,vx,vy,psi_rad,length,width"


def track_rows(tid, frames, x0, vx, psi, kind="car"):
    return [f"{tid},{f},{100 * f},{kind},{x0 + vx * 0.1 * (f - 1):.3f},2.5,{vx},0,{psi},4,1.8" for f in frames]


def test_track_file_fields_and_flagged_velocity(tmp_path):
    f = tmp_path / "vehicle_tracks_007.csv"
    rows = track_rows(1, range(1, 6), 0.0, 10.0, 0.0)
    # track 2 moves -x with psi = pi but reports vx = +10 (like the INTERACTION tools' fixture)
    rows += [f"2,{k},{100 * k},car,{50 - (k - 1):.1f},5.5,10,0,3.1415,4,1.8" for k in range(1, 6)]
    rows += ["3,1,100,pedestrian/bicycle,1,1,0.5,0.5,,,"]
    f.write_text("\n".join([HEADER] + rows) + "\n")
    sc, rep = interaction.read_tracks(f)
    assert sc.name == f"{tmp_path.name}/vehicle_tracks_007" and sc.dt == 0.1 and sc.current_time is None
    by = {t.id: t for t in sc.tracks}
    np.testing.assert_allclose(by[1].t, [0.1, 0.2, 0.3, 0.4, 0.5])
    np.testing.assert_allclose(by[1].xy[:, 0], [0, 1, 2, 3, 4])
    assert by[2].yaw[0] == pytest.approx(3.1415)            # psi_rad trusted for yaw
    np.testing.assert_allclose(by[2].vxy[0], [10, 0])        # velocity kept as given ...
    assert rep.examples["tracks whose (vx, vy) runs against their motion (kept as given)"] == ["track 2"]
    assert by[3].cls == "pedestrian" and by[3].yaw[0] == pytest.approx(np.pi / 4)  # from velocity
    assert rep.flagged["tracks without psi_rad (yaw from velocity)"] == 1
    assert rep.total_dropped == 0


def test_case_file_one_scenario_per_case(tmp_path):
    f = tmp_path / "DR_X_train.csv"
    rows = []
    for case in (1, 2):
        for tid in (1, 2):
            rows += [f"{case}.0," + r for r in track_rows(tid, range(1, 41), 10.0 * tid, 5.0, 0.0)]
    f.write_text("\n".join(["case_id," + HEADER] + rows) + "\n")
    scs, rep = interaction.read_cases(f)
    assert [s.name for s in scs] == ["DR_X_train/1", "DR_X_train/2"]
    assert all(s.current_time == pytest.approx(1.0) for s in scs)
    samples = [s for sc in scs for s in scenario_samples(sc)]
    assert [(s.sample_id, s.target_id) for s in samples] == [
        ("DR_X_train/1", 1), ("DR_X_train/1", 2), ("DR_X_train/2", 1), ("DR_X_train/2", 2)]
    assert interaction.scenario_name_of(f) == "DR_X"


def test_case_file_track_to_predict_selects_targets(tmp_path):
    f = tmp_path / "DR_X_obs.csv"
    rows = []
    for tid in (1, 2, 3):
        rows += [f"1,{r},{1 if tid != 2 else 0}" for r in track_rows(tid, range(1, 11), 10.0 * tid, 5.0, 0.0)]
    f.write_text("\n".join(["case_id," + HEADER + ",track_to_predict"] + rows) + "\n")
    scs, _ = interaction.read_cases(f)
    assert scs[0].target_ids == [1, 3]
    got = [(s.sample_id, s.target_id) for s in scenario_samples(scs[0], require_future=False)]
    assert got == [("DR_X_obs/1", 1), ("DR_X_obs/1", 3)]


def test_malformed_rows_name_file_and_row(tmp_path):
    f = tmp_path / "vehicle_tracks_000.csv"
    rows = track_rows(1, range(1, 4), 0.0, 1.0, 0.0)
    rows[1] = rows[1].replace(",2.5,", ",abc,")
    f.write_text("\n".join([HEADER] + rows) + "\n")
    with pytest.raises(DatasetError, match=r"vehicle_tracks_000\.csv: row 3: column y: 'abc'"):
        interaction.read_tracks(f)
    f.write_text("track_id,frame_id,x\n1,1,0\n")
    with pytest.raises(DatasetError, match="header: missing columns"):
        interaction.read_tracks(f)


def test_duplicates_are_counted(tmp_path):
    f = tmp_path / "vehicle_tracks_000.csv"
    rows = track_rows(1, range(1, 4), 0.0, 1.0, 0.0)
    f.write_text("\n".join([HEADER] + rows + rows[:1]) + "\n")
    sc, rep = interaction.read_tracks(f)
    assert len(sc.tracks[0].t) == 3 and rep.dropped["duplicate (track_id, frame_id) rows"] == 1


def test_real_recorded_ep0():
    f = need("interaction/recorded_trackfiles/DR_USA_Intersection_EP0/vehicle_tracks_000.csv")
    scs, rep = load("interaction", [f])        # map found in ../../maps
    sc = scs[0]
    assert len(sc.tracks) == 47 and len(sc.lanelets) == 59
    samples = scenario_samples(sc)
    print(f"EP0 recorded: {len(samples)} windows of 1 s + 3 s at a 1 s stride")
    assert 600 <= len(samples) <= 720     # README: about 680
    assert samples[0].sample_id == (f"DR_USA_Intersection_EP0/vehicle_tracks_000/{samples[0].target_id}/"
                                    f"{round(samples[0].t_now * 10)}")


def test_real_cases_ep0():
    f = need("interaction/cases/DR_USA_Intersection_EP0_train.csv")
    scs, rep = load("interaction", [f])
    samples = [s for sc in scs for s in scenario_samples(sc)]
    print(f"EP0 cases: {len(scs)} cases, {len(samples)} fully observed vehicles")
    assert len(scs) == 176 and len(samples) == 664   # README numbers


def test_real_fixture_flags_track_2():
    scs, rep = load("interaction", [need("interaction/fixture/vehicle_tracks_000.csv")])
    assert rep.examples["vehicle_tracks_000.csv: tracks whose (vx, vy) runs against their motion (kept as given)"] == ["track 2"]
    assert len(scs[0].lanelets) == 2     # the only .osm beside the file
