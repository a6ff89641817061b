"""Samples (prediction problems) from Scenarios.

Where a Scenario fixes its current time (INTERACTION case files, AV2), that time is the only one;
its targets are `scenario.target_ids` (AV2: focal and scored tracks), or, when empty, every vehicle
with a full history there. Otherwise the recording is windowed: current steps
`first + hist_steps - 1 + k * stride` (steps of `scenario.dt` from the scenario's first sample) and,
at each, every vehicle with a full history (`hist_steps` valid samples incl. the current one).
With `require_future` (training, evaluation) a target also needs all `future_steps` future samples.

sample_id (docs/predictions.md):
- fixed current time: the scenario name, i.e. `<csv file stem>/<case_id>` for INTERACTION case
  files and `<scenario_id>` for AV2 (the targets share it and differ by track_id);
- windowed: `<scenario name>/<track id>/<current step>`, i.e. `<location>/<file stem>/<track_id>/<frame_id>`
  for INTERACTION recorded track files (frame_id = timestamp_ms / 100), `<file stem>/<obstacle id>/<time step>`
  for CommonRoad and `<scenario id>/<track id>/<step>` for ScenarioNet.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Dict, Iterable, List, Optional, Sequence, Tuple

import numpy as np

from .. import _core
from .scene import Sample, Scenario, Track

VEHICLE_CLASSES = frozenset({"vehicle", "bus", "truck", "motorcycle"})
TIME_TOL = _core.TIME_MATCH_TOLERANCE  # s: a sample matches a time within 1 ms


@dataclass(frozen=True)
class WindowSpec:
    hist_steps: int = 10
    future_steps: int = 30
    stride: int = 10


def step_of(t: float, dt: float) -> int:
    return int(round(t / dt))


class _TrackSteps:
    """Valid samples of a track indexed by integer step (t = step * dt, within TIME_TOL)."""

    def __init__(self, track: Track, dt: float):
        steps = np.rint(track.t / dt).astype(np.int64)
        on_grid = np.abs(track.t - steps * dt) <= TIME_TOL
        ok = on_grid & track.valid.astype(bool)
        self.index: Dict[int, int] = {int(s): i for i, s in enumerate(steps) if ok[i]}

    def has(self, first: int, last: int) -> bool:
        return all(s in self.index for s in range(first, last + 1))


def index_at(track: Track, t: float) -> int:
    """Index of the valid sample of track at time t (within 1 ms), or -1."""
    if len(track.t) == 0:
        return -1
    i = int(np.argmin(np.abs(track.t - t)))
    return i if abs(track.t[i] - t) <= TIME_TOL and bool(track.valid[i]) else -1


def sample_id(scenario: Scenario, track_id: int, t_now: float) -> str:
    if scenario.current_time is not None:
        return scenario.name
    return f"{scenario.name}/{track_id}/{step_of(t_now, scenario.dt)}"


def scenario_samples(scenario: Scenario, spec: WindowSpec = WindowSpec(),
                      require_future: bool = True,
                      classes: Iterable[str] = VEHICLE_CLASSES) -> List[Sample]:
    dt = scenario.dt
    classes = frozenset(classes)
    steps = {tr.id: _TrackSteps(tr, dt) for tr in scenario.tracks}
    fut = spec.future_steps if require_future else 0
    out: List[Sample] = []

    def full(tr: Track, s_now: int, hist: int) -> bool:
        return steps[tr.id].has(s_now - hist + 1, s_now + fut)

    if scenario.current_time is not None:
        s_now = step_of(scenario.current_time, dt)
        if scenario.target_ids:
            by_id = {tr.id: tr for tr in scenario.tracks}
            targets = [by_id[i] for i in scenario.target_ids if i in by_id and full(by_id[i], s_now, 1)]
        else:
            targets = [tr for tr in scenario.tracks if tr.cls in classes and full(tr, s_now, spec.hist_steps)]
        t_now = s_now * dt
        return [Sample(scenario, tr.id, t_now, sample_id(scenario, tr.id, t_now))
                for tr in sorted(targets, key=lambda tr: tr.id)]

    all_steps = [s for st in steps.values() for s in st.index]
    if not all_steps:
        return out
    first, last = min(all_steps), max(all_steps)
    cands = [tr for tr in scenario.tracks if tr.cls in classes]
    for s_now in range(first + spec.hist_steps - 1, last - fut + 1, spec.stride):
        t_now = s_now * dt
        for tr in sorted(cands, key=lambda tr: tr.id):
            if full(tr, s_now, spec.hist_steps):
                out.append(Sample(scenario, tr.id, t_now, sample_id(scenario, tr.id, t_now)))
    return out


@dataclass
class GroundTruth:
    xy: np.ndarray     # (T, 2) at t_now + (i+1) dt
    yaw: np.ndarray    # (T,)
    vxy: np.ndarray    # (T, 2)


def evenly_spaced_windows(scenarios: Sequence[Scenario], spec: WindowSpec, n: int,
                          classes: Iterable[str] = VEHICLE_CLASSES) -> List[Tuple[Scenario, Sample]]:
    """At most n of the scenarios' windows with a full future, evenly spaced over all of them in
    order (each scenario keeps about its share), as (scenario, sample) pairs."""
    windows = [(sc, s) for sc in scenarios
               for s in scenario_samples(sc, spec, require_future=True, classes=classes)]
    if n <= 0 or not windows:
        return []
    pick = np.unique(np.linspace(0, len(windows) - 1, min(int(n), len(windows))).round().astype(np.int64))
    return [windows[i] for i in pick]


def ground_truth(sample: Sample, future_steps: int) -> Optional[GroundTruth]:
    """The target's future, or None when any of the future_steps samples is missing."""
    sc = sample.scenario
    tr = next((t for t in sc.tracks if t.id == sample.target_id), None)
    if tr is None:
        return None
    st = _TrackSteps(tr, sc.dt)
    s_now = step_of(sample.t_now, sc.dt)
    if not st.has(s_now + 1, s_now + future_steps):
        return None
    idx = [st.index[s] for s in range(s_now + 1, s_now + future_steps + 1)]
    return GroundTruth(tr.xy[idx], tr.yaw[idx], tr.vxy[idx])


def count_by_dataset(samples: List[Sample]) -> Dict[str, int]:
    out: Dict[str, int] = {}
    for s in samples:
        out[s.scenario.dataset] = out.get(s.scenario.dataset, 0) + 1
    return out
