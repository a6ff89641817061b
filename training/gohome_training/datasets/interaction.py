"""INTERACTION track files -> scene.Scenario.

Two layouts (10 Hz, timestamp_ms = 100 * frame_id):
- recorded track files `<LOCATION>/vehicle_tracks_*.csv` (or `.csv.xz`, read as they stream):
  `track_id,frame_id,timestamp_ms,agent_type,x,y,vx,vy,psi_rad,length,width`; one Scenario per
  file, named `<LOCATION>/<file stem>`, windowed by samples.py;
- v1.2 case files (`case_id` first, then the same columns, 40 frames per case, 10 of history incl.
  the current frame 10): one Scenario per case, named `<file stem>/<case_id>`, current time at the
  10th frame (1.0 s). Where the file has the challenge's `track_to_predict` column, those tracks
  are the case's targets; otherwise every vehicle with the full history.

What is trusted: yaw = psi_rad (vehicles; empty psi_rad, as for pedestrians, takes the heading of
the velocity), velocity = (vx, vy) as given. Velocities that run against the track's own motion
(e.g. the INTERACTION tools' test fixture, track 2: drives -x, reports vx = +10) are kept and
flagged in the report, per track.
"""
from __future__ import annotations

from pathlib import Path
from typing import List, Optional, Sequence, Tuple

import lzma
import numpy as np
import pandas as pd

from .report import DatasetError, ReadReport
from .scene import Lanelet, Scenario, Track

TRACK_COLUMNS = ["track_id", "frame_id", "timestamp_ms", "agent_type", "x", "y", "vx", "vy",
                 "psi_rad", "length", "width"]
REQUIRED_NUMERIC = ["track_id", "frame_id", "timestamp_ms", "x", "y", "vx", "vy"]
INTEGER_COLUMNS = ["case_id", "track_id", "frame_id", "timestamp_ms"]   # ids and times: whole, finite
OPTIONAL_NUMERIC = ["psi_rad", "length", "width"]
CLASSES = {"car": "vehicle", "truck": "truck", "bus": "bus", "motorcycle": "motorcycle",
           "pedestrian/bicycle": "pedestrian", "pedestrian": "pedestrian", "bicycle": "cyclist"}
DT = 0.1
CASE_HIST_FRAMES = 10   # frames of history incl. the current one in a v1.2 case
CASE_SUFFIXES = ("_train", "_val", "_obs", "_test")


TRACK_FILE_SUFFIXES = (".csv", ".csv.xz")


def file_stem(path) -> str:
    """The name without .csv or .csv.xz (`vehicle_tracks_000.csv.xz` -> `vehicle_tracks_000`)."""
    name = Path(path).name
    for suf in sorted(TRACK_FILE_SUFFIXES, key=len, reverse=True):
        if name.endswith(suf):
            return name[: -len(suf)]
    return Path(path).stem


def is_recorded_track_file(path) -> bool:
    name = Path(path).name
    return name.startswith(("vehicle_tracks_", "pedestrian_tracks_")) and name.endswith(TRACK_FILE_SUFFIXES)


def scenario_name_of(path) -> str:
    """The INTERACTION scenario (map) name a track or case file belongs to: the location folder of
    a recorded track file, the case file's stem without _train/_val/_obs/_test."""
    path = Path(path)
    if is_recorded_track_file(path):
        return path.parent.name
    stem = file_stem(path)
    for suf in CASE_SUFFIXES:
        if stem.endswith(suf):
            return stem[: -len(suf)]
    return stem


def _load(path: Path, extra: Sequence[str]) -> pd.DataFrame:
    # pandas decompresses .xz while it reads (compression inferred from the name): no temporary file.
    try:
        df = pd.read_csv(path, dtype=str, keep_default_na=False)
    except (OSError, EOFError, lzma.LZMAError, pd.errors.ParserError, pd.errors.EmptyDataError,
            UnicodeDecodeError) as e:
        raise DatasetError(path, None, f"cannot read CSV: {e}") from None
    missing = [c for c in list(extra) + TRACK_COLUMNS if c not in df.columns]
    if missing:
        raise DatasetError(path, "header", f"missing columns {missing}")
    out = pd.DataFrame({"agent_type": df["agent_type"].str.strip()})
    for col in list(extra) + REQUIRED_NUMERIC + OPTIONAL_NUMERIC:
        raw = df[col].str.strip()
        val = pd.to_numeric(raw, errors="coerce")
        # A literal NaN is a number, if not a finite one: it is kept for the core's input checks,
        # which reject the track it is in (optional columns: missing, like an empty field).
        nan_text = raw.str.lower().isin(["nan", "+nan", "-nan"])
        bad = val.isna() & ~nan_text & ((raw != "") | (col in REQUIRED_NUMERIC or col in extra))
        if bad.any():
            i = int(np.argmax(bad.to_numpy()))
            raise DatasetError(path, f"row {i + 2}", f"column {col}: {df[col].iloc[i]!r} is not a number")
        if col in INTEGER_COLUMNS:
            v = val.to_numpy(dtype=float)
            not_int = ~np.isfinite(v) | (np.abs(v) > 2 ** 53) | (v != np.round(v))
            if not_int.any():
                i = int(np.argmax(not_int))
                raise DatasetError(path, f"row {i + 2}", f"column {col}: {df[col].iloc[i]!r} is not a whole number")
        out[col] = val
    return out


def _tracks(df: pd.DataFrame, path: Path, report: ReadReport, where: str = "") -> List[Track]:
    order = np.lexsort((df["timestamp_ms"].to_numpy(), df["track_id"].to_numpy()))
    col = {c: df[c].to_numpy()[order] for c in REQUIRED_NUMERIC + OPTIONAL_NUMERIC + ["agent_type"]}
    tid_all, frame = col["track_id"], col["frame_id"]
    dup = np.zeros(len(tid_all), bool)
    dup[1:] = (tid_all[1:] == tid_all[:-1]) & (frame[1:] == frame[:-1])
    if dup.any():
        report.drop("duplicate (track_id, frame_id) rows", int(dup.sum()),
                    item=f"{where}track {int(tid_all[np.argmax(dup)])} frame {int(frame[np.argmax(dup)])}")
        col = {c: v[~dup] for c, v in col.items()}
        tid_all = col["track_id"]
    if "case_id" not in df.columns:
        bad_ts = np.abs(col["timestamp_ms"] - 100 * col["frame_id"]) > 1
        if bad_ts.any():
            report.flag("rows whose timestamp_ms is not 100 * frame_id (timestamp_ms used)", int(bad_ts.sum()))
    starts = np.flatnonzero(np.r_[True, tid_all[1:] != tid_all[:-1]])
    tracks = []
    for a, b in zip(starts, np.r_[starts[1:], len(tid_all)]):
        tid = int(tid_all[a])
        t = col["timestamp_ms"][a:b] / 1000.0
        xy = np.stack([col["x"][a:b], col["y"][a:b]], axis=1).astype(float)
        vxy = np.stack([col["vx"][a:b], col["vy"][a:b]], axis=1).astype(float)
        yaw = col["psi_rad"][a:b].astype(float)
        no_yaw = np.isnan(yaw)
        if no_yaw.any():
            yaw = np.where(no_yaw, np.arctan2(vxy[:, 1], vxy[:, 0]), yaw)
            report.flag("tracks without psi_rad (yaw from velocity)", item=f"{where}track {tid}")
        kind = col["agent_type"][a]
        cls = CLASSES.get(kind, "unknown")
        if cls == "unknown":
            report.flag(f"agents of unknown type {kind!r}", item=f"{where}track {tid}")
        ln, wd = col["length"][a:b].astype(float), col["width"][a:b].astype(float)
        length = float(np.nanmedian(ln)) if np.isfinite(ln).any() else 4.5
        width = float(np.nanmedian(wd)) if np.isfinite(wd).any() else 1.8
        tr = Track(id=tid, cls=cls, t=t, xy=xy, yaw=yaw, vxy=vxy,
                   valid=np.ones(len(t), bool), length=length, width=width)
        if velocity_opposes_motion(tr):
            report.flag("tracks whose (vx, vy) runs against their motion (kept as given)",
                        item=f"{where}track {tid}")
        tracks.append(tr)
    return tracks


def velocity_opposes_motion(track: Track, min_speed: float = 1.0) -> bool:
    """True when, over most moving steps, the reported velocity points against the displacement."""
    if len(track.t) < 2:
        return False
    d = np.diff(track.xy, axis=0) / np.maximum(np.diff(track.t), 1e-6)[:, None]
    v = 0.5 * (track.vxy[1:] + track.vxy[:-1])
    moving = (np.linalg.norm(d, axis=1) > min_speed) & (np.linalg.norm(v, axis=1) > min_speed)
    if not moving.any():
        return False
    return float(np.mean(np.sum(d[moving] * v[moving], axis=1) < 0)) > 0.5


def recording_name(path) -> str:
    """The scenario name of a track file: `<location>/<file stem>` for a recorded track file
    (vehicle_tracks_NNN in its location's folder: every location numbers its files from 000, so
    the stem alone is not unique), the file stem otherwise."""
    path = Path(path)
    if is_recorded_track_file(path):
        return f"{scenario_name_of(path)}/{file_stem(path)}"
    return file_stem(path)


def read_tracks(path, lanelets: Optional[List[Lanelet]] = None) -> Tuple[Scenario, ReadReport]:
    """A recorded track file (.csv or .csv.xz): one Scenario named by recording_name()."""
    path = Path(path)
    report = ReadReport()
    df = _load(path, [])
    if len(df) == 0:
        raise DatasetError(path, None, "no rows after the header")
    tracks = _tracks(df, path, report)
    return Scenario("interaction", recording_name(path), list(lanelets or []), tracks, dt=DT), report


def read_cases(path, lanelets: Optional[List[Lanelet]] = None) -> Tuple[List[Scenario], ReadReport]:
    """A v1.2 case file: one Scenario per case, current time at frame 10 of the case."""
    path = Path(path)
    report = ReadReport()
    df = _load(path, ["case_id"])
    if len(df) == 0:
        raise DatasetError(path, None, "no rows after the header")
    raw_cols = pd.read_csv(path, nrows=0).columns
    if "track_to_predict" in raw_cols:
        flags = pd.to_numeric(pd.read_csv(path, usecols=["track_to_predict"])["track_to_predict"],
                              errors="coerce").fillna(0).to_numpy()
        df["track_to_predict"] = flags
    out = []
    lanes = list(lanelets or [])
    case = df["case_id"].to_numpy()
    order = np.argsort(case, kind="stable")
    bounds = np.flatnonzero(np.r_[True, case[order][1:] != case[order][:-1]])
    for a, b in zip(bounds, np.r_[bounds[1:], len(order)]):
        g = df.iloc[order[a:b]]
        cid_i = int(case[order[a]])
        tracks = _tracks(g, path, report, where=f"case {cid_i} ")
        t0 = float(g["timestamp_ms"].min()) / 1000.0
        targets = []
        if "track_to_predict" in g.columns:
            targets = sorted({int(t) for t in g["track_id"][g["track_to_predict"] == 1]})
        out.append(Scenario("interaction", f"{file_stem(path)}/{cid_i}", lanes, tracks, dt=DT,
                            current_time=round(t0 + (CASE_HIST_FRAMES - 1) * DT, 6),
                            target_ids=targets))
    return out, report


def _open_text(path: Path):
    return lzma.open(path, "rt", encoding="utf-8") if str(path).endswith(".xz") else \
        open(path, "r", encoding="utf-8")


def is_case_file(path) -> bool:
    try:
        with _open_text(Path(path)) as f:
            header = f.readline()
    except (OSError, EOFError, lzma.LZMAError, UnicodeDecodeError) as e:
        raise DatasetError(path, None, f"cannot read: {e}") from None
    return header.strip().split(",")[0].strip() == "case_id"


def read(path, lanelets: Optional[List[Lanelet]] = None) -> Tuple[List[Scenario], ReadReport]:
    """Either layout, told apart by the first column of the header."""
    if is_case_file(path):
        return read_cases(path, lanelets)
    sc, rep = read_tracks(path, lanelets)
    return [sc], rep
