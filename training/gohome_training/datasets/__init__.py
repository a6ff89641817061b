"""Dataset readers: files -> scene.Scenario records (see scene.py), and Samples from them.

    from gohome_training.datasets import load, scenario_samples
    scenarios, report = load("interaction", ["vehicle_tracks_000.csv"])
"""
from .registry import FORMATS, expand_inputs, load
from .report import DatasetError, ReadReport
from .samples import WindowSpec, ground_truth, sample_id, scenario_samples
from .scene import Lanelet, Sample, Scenario, Track

__all__ = ["FORMATS", "load", "expand_inputs", "DatasetError", "ReadReport", "WindowSpec",
           "scenario_samples", "ground_truth", "sample_id", "Lanelet", "Sample", "Scenario", "Track"]
