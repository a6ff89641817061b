"""Where the package's data lives: the training configs and the bundled model.

Installed from a wheel (`pip install ./training`), both are package data inside
gohome_training/ (configs/, models/). In a checkout (the editable install of `make build`) they
are the repository's own training/configs/ and models/. One lookup for every entry point.
"""
from __future__ import annotations

from pathlib import Path

_PACKAGE = Path(__file__).resolve().parent
_CHECKOUT = _PACKAGE.parents[1]  # the repository root, when the package is not installed


def config_dir() -> Path:
    packaged = _PACKAGE / "configs"
    return packaged if packaged.is_dir() else _CHECKOUT / "training" / "configs"


def models_dir() -> Path:
    packaged = _PACKAGE / "models"
    return packaged if packaged.is_dir() else _CHECKOUT / "models"


def default_weights() -> Path:
    """The bundled model (models/gohome_interaction.safetensors)."""
    return models_dir() / "gohome_interaction.safetensors"
