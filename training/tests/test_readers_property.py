"""Property tests of the Python readers over malformed input (hypothesis): whatever the rows or
elements hold, a reader returns scenarios and a report or raises DatasetError naming the file,
never another exception, and what it returns passes into the core (check_agents, samples)
without an error. gohome-predict on the same files ends with exit 0 or 2, never a traceback."""
import contextlib
import io
import math
import tempfile
from pathlib import Path

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings, strategies as st

from gohome_training import _core, predict
from gohome_training.datasets import WindowSpec, commonroad, load, scenario_samples
from gohome_training.datasets.lanelet2_osm import read_osm
from gohome_training.datasets.report import DatasetError
from gohome_training.featurizer import to_core_agents, to_core_lanelets, without_bad_tracks

from test_datasets_commonroad import scene as commonroad_scene
from test_datasets_lanelet2_osm import osm

# Overflow in numpy on 1e308-sized inputs is expected here; what matters is what the reader returns.
pytestmark = pytest.mark.filterwarnings("ignore::RuntimeWarning")
SETTINGS = settings(max_examples=120, deadline=None, suppress_health_check=[HealthCheck.too_slow])

# What a number field may hold in a broken file.
TEXT_NUMBERS = st.sampled_from(["", "nan", "NaN", "inf", "-inf", "abc", "1e400", "-1e400", " 3 ", "0x10",
                                "1,5", "1e30", "-0", "9" * 40, "\x00", "1.2.3"])
NUMBERS = st.one_of(
    st.floats(allow_nan=True, allow_infinity=True).map(repr),
    st.integers(-10 ** 30, 10 ** 30).map(str),
    st.floats(-200, 200).map(lambda v: f"{v:.3f}"),
    TEXT_NUMBERS)
SMALL_INTS = st.one_of(st.integers(-3, 60).map(str), TEXT_NUMBERS)
HEADER = "track_id,frame_id,timestamp_ms,agent_type,x,y,vx,vy,psi_rad,length,width"


def clean_row(tid, f):
    return [str(tid), str(f), str(100 * f), "car", f"{0.8 * f:.3f}", "1.5", "8", "0", "0", "4.5", "1.8"]


@st.composite
def interaction_rows(draw):
    """Mostly clean rows of two cars over 30 frames, with some fields replaced by bad values,
    some rows repeated, cut short or given extra fields."""
    rows = [clean_row(tid, f) for tid in (1, 2) for f in range(1, 31)]
    for _ in range(draw(st.integers(0, 8))):
        r = draw(st.integers(0, len(rows) - 1))
        c = draw(st.integers(0, 10))
        rows[r][c] = draw(SMALL_INTS if c in (0, 1, 2) else st.sampled_from(["car", "", "truck", "x,y"]) if c == 3
                          else NUMBERS)
    if draw(st.booleans()):
        rows.append(list(rows[draw(st.integers(0, len(rows) - 1))]))  # duplicate row
    if draw(st.integers(0, 9)) == 0:
        rows[draw(st.integers(0, len(rows) - 1))].pop()  # a short row
    return "\n".join([HEADER] + [",".join(r) for r in rows]) + "\n"


def straight_map(root: Path) -> Path:
    nodes = {1: (-50, 0), 2: (300, 0), 3: (-50, 3), 4: (300, 3)}
    path = root / "DR_T.osm"
    path.write_text(osm(nodes, {10: [3, 4], 11: [1, 2]}, {20: (10, 11, {})}))
    return path


def check_into_the_core(scenarios):
    for sc in scenarios:
        clean, rejected = without_bad_tracks(sc)
        assert not _core.check_agents(to_core_agents(clean.tracks)), "a kept track fails the core's checks"
        for r in rejected:
            assert r.cause_name and isinstance(r.detail, str)
        scenario_samples(clean, WindowSpec(stride=10), require_future=False)


@SETTINGS
@given(text=interaction_rows())
def test_interaction_reader_on_malformed_rows(text):
    with tempfile.TemporaryDirectory() as d:
        root = Path(d)
        track_dir = root / "recorded_trackfiles" / "DR_T"
        track_dir.mkdir(parents=True)
        f = track_dir / "vehicle_tracks_000.csv"
        f.write_text(text)
        m = straight_map(root)
        try:
            scenarios, _ = load("interaction", [str(f)], str(m))
        except DatasetError as e:
            assert str(f) in str(e)
            scenarios = None
        if scenarios is not None:
            check_into_the_core(scenarios)
        err = io.StringIO()
        with contextlib.redirect_stderr(err):
            rc = predict.main(["--format", "interaction", "--input", str(f), "--map", str(m),
                               "--backend", "cv", "--out", str(root / "p.csv")])
        assert rc in (0, 2), err.getvalue()
        assert "Traceback" not in err.getvalue()


XML_VALUES = st.one_of(NUMBERS, st.sampled_from(["<x/>", "&amp;", "]]>", "-1", "1e309"]))


@SETTINGS
@given(data=st.data())
def test_commonroad_reader_on_malformed_values(data):
    """A valid CommonRoad scene with some numbers, ids and refs replaced by bad values."""
    import re
    text = commonroad_scene("2020a")
    spans = [m.span(1) for m in re.finditer(r">([-0-9.]+)<", text)] + \
            [m.span(1) for m in re.finditer(r"(?:id|ref)='([0-9]+)'", text)]
    for _ in range(data.draw(st.integers(1, 6))):
        a, b = spans[data.draw(st.integers(0, len(spans) - 1))]
        value = data.draw(XML_VALUES).replace("'", "")
        text = text[:a] + value + text[b:]
        delta = len(value) - (b - a)
        spans = [(x + delta if x > a else x, y + delta if y > a else y) for x, y in spans]
    with tempfile.TemporaryDirectory() as d:
        f = Path(d) / "scene.xml"
        f.write_text(text)
        try:
            scenario, _ = commonroad.read_file(f)
        except DatasetError as e:
            assert str(f) in str(e)
            return
        check_into_the_core([scenario])


@SETTINGS
@given(coords=st.lists(st.tuples(NUMBERS, NUMBERS), min_size=4, max_size=4),
       refs=st.lists(st.integers(0, 6), min_size=4, max_size=4), latlon=st.tuples(NUMBERS, NUMBERS))
def test_lanelet2_osm_reader_on_malformed_nodes(coords, refs, latlon):
    """Node coordinates and way references from the bad-value pool, lat/lon included."""
    nodes = {i + 1: xy for i, xy in enumerate(coords)}
    text = osm(nodes, {10: [refs[0], refs[1]], 11: [refs[2], refs[3]]}, {20: (10, 11, {})})
    text = text.replace("lat='0' lon='0'", f"lat='{latlon[0]}' lon='{latlon[1]}'", 1)
    with tempfile.TemporaryDirectory() as d:
        f = Path(d) / "m.osm"
        f.write_text(text)
        try:
            lanelets, _ = read_osm(f)
        except DatasetError as e:
            assert str(f) in str(e)
            return
        graph = _core.LaneGraph.build(to_core_lanelets(lanelets), _core.ModelConfig())
        # No silent drop: every lanelet the reader gave is in the graph or named in a warning,
        # and what the graph holds is finite.
        pieces = [graph.piece(i) for i in range(graph.num_pieces)]
        kept = {p.lanelet_id for p in pieces}
        for lane in lanelets:
            assert lane.id in kept or any(f"lanelet {lane.id}" in w for w in graph.warnings), lane.id
        for p in pieces:
            assert np.isfinite(p.points).all() and np.isfinite(p.widths).all()
