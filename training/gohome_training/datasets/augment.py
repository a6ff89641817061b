"""Honest augmentation of recorded scenes.

mirror_scenario reflects a whole scenario across the world x axis (y -> -y): lanes, bounds and
tracks together, so the mirrored scene is as physically consistent as the original, only with
left and right exchanged (a right turn becomes a left turn, right-hand traffic left-hand).
Left and right bounds and left and right neighbours swap, so "left" still means left of the
direction of travel. Featurization of the mirrored copy goes through the same C++ featurizer.
"""
from __future__ import annotations

from dataclasses import replace
from typing import List, Optional, Sequence

import numpy as np

from .scene import Lanelet, Scenario, Track

MIRROR_SUFFIX = "~mirror"


def _flip(a: Optional[np.ndarray]) -> Optional[np.ndarray]:
    if a is None:
        return None
    out = np.array(a, dtype=np.float64).reshape(-1, 2)
    out[:, 1] = -out[:, 1]
    return out


def mirror_lanelet(l: Lanelet) -> Lanelet:
    return replace(l, centerline=_flip(l.centerline),
                   left_bound=_flip(l.right_bound), right_bound=_flip(l.left_bound),
                   left_neighbors=list(l.right_neighbors), right_neighbors=list(l.left_neighbors))


def mirror_track(t: Track) -> Track:
    return replace(t, xy=_flip(t.xy), vxy=_flip(t.vxy), yaw=-np.asarray(t.yaw, dtype=np.float64))


def mirror_scenario(sc: Scenario) -> Scenario:
    """The scenario reflected across y = 0; its name gets MIRROR_SUFFIX (keeps cache keys and
    sample ids apart from the original's)."""
    return replace(sc, name=sc.name + MIRROR_SUFFIX,
                   lanelets=[mirror_lanelet(l) for l in sc.lanelets],
                   tracks=[mirror_track(t) for t in sc.tracks],
                   target_ids=list(sc.target_ids))


def with_mirrored(scenarios: Sequence[Scenario]) -> List[Scenario]:
    """The scenarios followed by their mirrored copies."""
    return list(scenarios) + [mirror_scenario(s) for s in scenarios]


def cut_target_history(batch, featurizer, share: float, rng: np.random.Generator) -> int:
    """In place: about `share` of the batch's windows as the windows of young tracks, their target
    keeping only its k most recent states (k uniform in 1 .. hist_steps - 1), through the C++
    featurizer (Featurizer.keep_recent_target_states), so that the model learns what the
    Predictor's min_history rule otherwise hands to the fallback. batch: a collated CPU batch.
    Returns how many windows were cut."""
    th = int(featurizer.config.hist_steps)
    n = int(batch["agent_feats"].shape[0])
    cut = rng.random(n) < share
    keep = np.where(cut, rng.integers(1, th, size=n), th)
    featurizer.keep_recent_target_states(batch["agent_feats"].numpy(), batch["target_hist"].numpy(),
                                         [int(k) for k in keep])
    return int(cut.sum())
