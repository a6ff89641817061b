from .gohome import GOHOME, greedy_sample, heatmap_geometry

__all__ = ["GOHOME", "greedy_sample", "heatmap_geometry"]
