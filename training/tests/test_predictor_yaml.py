"""config/predictor.yaml (the ROS parameters) against the core's PredictOptions defaults.

The three per-target fallback rules are both a core option (include/gohome/predictor.hpp, for
library users) and a ROS parameter (the nodelet requires each from the YAML, with no default of
its own). Both places declare the value, so this test keeps them from drifting apart.
"""
from pathlib import Path

import yaml

from gohome_training import _core

YAML = Path(__file__).resolve().parents[2] / "config" / "predictor.yaml"


def test_fallback_rules_match_the_core_defaults():
    params = yaml.safe_load(YAML.read_text())
    core = _core.PredictOptions()
    for key in ("max_lane_distance", "parked_speed", "min_history"):
        assert key in params, f"{YAML} lacks {key}"
        assert params[key] == getattr(core, key), (
            f"{key}: {YAML.name} says {params[key]}, PredictOptions {getattr(core, key)}")
