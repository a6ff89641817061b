"""Dataset-neutral scene records that every reader returns.

Readers (interaction.py, av2.py, commonroad.py, scenarionet.py) turn files into these; the single
conversion to the C++ scene model lives in gohome_training.featurizer (to_core_lanelets, to_core_agents).
World frame, metres, seconds, radians.
"""
from __future__ import annotations

from dataclasses import dataclass, field
from typing import List, Optional

import numpy as np


@dataclass
class Lanelet:
    id: int
    centerline: np.ndarray                 # (N, 2), direction of travel; may be empty if bounds given
    left_bound: Optional[np.ndarray] = None  # (M, 2)
    right_bound: Optional[np.ndarray] = None
    width: float = float("nan")            # used when bounds are absent
    predecessors: List[int] = field(default_factory=list)
    successors: List[int] = field(default_factory=list)
    left_neighbors: List[int] = field(default_factory=list)   # same direction of travel
    right_neighbors: List[int] = field(default_factory=list)


@dataclass
class Track:
    id: int
    cls: str                 # "vehicle", "pedestrian", "cyclist", "motorcycle", "bus", "truck", "unknown"
    t: np.ndarray            # (T,) seconds, ascending
    xy: np.ndarray           # (T, 2)
    yaw: np.ndarray          # (T,)
    vxy: np.ndarray          # (T, 2) world-frame velocity
    valid: np.ndarray        # (T,) bool
    length: float = 4.5
    width: float = 1.8


@dataclass
class Scenario:
    """One recording (or case) with its map."""
    dataset: str             # "interaction", "av2", "commonroad", "scenarionet", "synthetic"
    name: str                # file stem / scenario id
    lanelets: List[Lanelet]
    tracks: List[Track]
    dt: float = 0.1
    # Set by datasets that fix the prediction problem (INTERACTION case files, AV2): the one
    # current time of the scenario, and the tracks to predict there (empty: every vehicle with a
    # full history). None: samples.py windows the recording at a stride.
    current_time: Optional[float] = None
    target_ids: List[int] = field(default_factory=list)


@dataclass
class Sample:
    """One prediction problem: a target track at a current time inside a scenario."""
    scenario: Scenario
    target_id: int
    t_now: float
    sample_id: str           # as written in predictions CSV (see docs/predictions.md)
