"""GOHOME training: torch model, losses, data pipeline, training loop and export.

The scene-to-features conversion and the inference reference live in the C++ core; they are
reached through the pybind11 module `gohome_training._core` (built by cmake/python.cmake).
"""
__version__ = "0.1.0"

try:
    from . import _core  # noqa: F401  (every part of the package featurizes through it)
except ImportError as e:  # say how to get it instead of a bare "No module named"
    raise ImportError(
        f"gohome_training needs its C++ extension gohome_training._core, which did not load ({e}). "
        "It is built with the package: `pip install ./training` (or `make build` in the repository, "
        "whose editable install builds it under training/build/), then import again.") from e
