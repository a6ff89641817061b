"""The data splits of the bundled model: which real files train it, which validate it, and the
small test split looked at only once a model is final. `data=splits:train`, `val_data=splits:val`,
`splits:test` in a training config. Every split is made of whole recording files, so no window of
a validation or test file shares a moment of traffic with a training file.

- INTERACTION, the recorded track files of every location under
  interaction/recorded_trackfiles/<LOCATION>/ (.csv or .csv.xz), sorted by name per location:
  test = the last file of each location with at least TEST_MIN_FILES files;
  val = every VAL_EVERY-th of the other files, starting with the first (at least one per location);
  train = the rest. DR_USA_Intersection_EP0's vehicle_tracks_000.csv (the first 180 s of its
  recording, the old validation scene) is that location's first file, so it validates.
- CommonRoad NGSIM: whole files; every 5th file (sorted by name, starting with the first) is
  validation, the rest train.
- ScenarioNet Waymo: all train (too few scenes to split).
`docs/data.md` lists the files of each split (scripts/data_report.py writes it).
The data root is ../shared/data beside the repository, or $GOHOME_DATA.
"""
from __future__ import annotations

import os
from dataclasses import replace
from pathlib import Path
from typing import Dict, List, Optional, Sequence, Tuple

import numpy as np

from .registry import SourceFile, read_source_file, source_files
from .scene import Scenario, Track

INTERACTION_TRACKS = "interaction/recorded_trackfiles"
INTERACTION_MAPS = "interaction/maps"
VAL_EVERY = 7
TEST_MIN_FILES = 15
# The old validation scene, kept for continuity of the results: the last 20 % of the 180 s
# EP0 sample (it lies in the validation file).
EP0_TRACKS = "interaction/recorded_trackfiles/DR_USA_Intersection_EP0/vehicle_tracks_000.csv"
EP0_MAP = "interaction/maps/DR_USA_Intersection_EP0.osm"
EP0_VAL_START = 144.0
COMMONROAD_DIR = "commonroad/ngsim"
COMMONROAD_VAL_EVERY = 5
SCENARIONET_DIR = "scenarionet/waymo"
SPLITS = ("train", "val", "test")
PARTS = ("interaction", "commonroad", "scenarionet")


def data_root() -> Path:
    env = os.environ.get("GOHOME_DATA")
    if env:
        return Path(env)
    return Path(__file__).resolve().parents[3].parent / "shared" / "data"


def crop_track(track: Track, t_min: float, t_max: float) -> Optional[Track]:
    keep = (track.t >= t_min - 1e-6) & (track.t <= t_max + 1e-6)
    if not keep.any():
        return None
    return replace(track, t=track.t[keep], xy=track.xy[keep], yaw=track.yaw[keep],
                   vxy=track.vxy[keep], valid=track.valid[keep])


def crop_scenario(sc: Scenario, t_min: float, t_max: float, suffix: str) -> Scenario:
    tracks = [c for c in (crop_track(t, t_min, t_max) for t in sc.tracks) if c is not None]
    return replace(sc, name=f"{sc.name}{suffix}", tracks=tracks)


def interaction_split(files: Sequence[Path]) -> Dict[str, List[Path]]:
    """The rule above on the track files of one location."""
    files = sorted(files, key=lambda f: f.name)
    test = [files[-1]] if len(files) >= TEST_MIN_FILES else []
    rest = [f for f in files if f not in test]
    val = rest[::VAL_EVERY]
    return dict(train=[f for f in rest if f not in val], val=val, test=test)


def interaction_files(root: Path, which: str,
                      locations: Optional[Sequence[str]] = None) -> List[SourceFile]:
    """The INTERACTION track files of one split, each with its location's map."""
    from .interaction import scenario_name_of
    tree = root / INTERACTION_TRACKS
    if not tree.is_dir():
        raise FileNotFoundError(f"no INTERACTION track files at {tree}")
    all_files = source_files("interaction", [tree], root / INTERACTION_MAPS, locations)
    by_location: Dict[str, List[SourceFile]] = {}
    for sf in all_files:
        by_location.setdefault(scenario_name_of(sf.path), []).append(sf)
    out: List[SourceFile] = []
    for loc in sorted(by_location):
        chosen = set(interaction_split([sf.path for sf in by_location[loc]])[which])
        out.extend(sf for sf in by_location[loc] if sf.path in chosen)
    return out


def commonroad_files(root: Path) -> Tuple[List[Path], List[Path]]:
    files = sorted((root / COMMONROAD_DIR).glob("*.xml"))
    val = files[::COMMONROAD_VAL_EVERY]
    train = [f for f in files if f not in val]
    return train, val


def split_files(which: str, root: Optional[Path] = None, parts: Sequence[str] = PARTS,
                locations: Optional[Sequence[str]] = None) -> List[SourceFile]:
    """The files of a split, in a fixed order. locations: INTERACTION locations to keep."""
    if which not in SPLITS:
        raise ValueError(f"split must be one of {SPLITS}, not {which!r}")
    unknown = set(parts) - set(PARTS)
    if unknown:
        raise ValueError(f"unknown split parts {sorted(unknown)} (known: {PARTS})")
    root = Path(root) if root is not None else data_root()
    if not root.exists():
        raise FileNotFoundError(f"no data at {root} (set GOHOME_DATA or place ../shared/data)")
    out: List[SourceFile] = []
    if "interaction" in parts:
        out.extend(interaction_files(root, which, locations))
    if "commonroad" in parts and which != "test":
        train, val = commonroad_files(root)
        out.extend(SourceFile("commonroad", f) for f in (train if which == "train" else val))
    if "scenarionet" in parts and which == "train":
        out.extend(SourceFile("scenarionet", f) for f in sorted((root / SCENARIONET_DIR).glob("*.pkl")))
    return out


def load_split(which: str, root: Optional[Path] = None, parts: Sequence[str] = PARTS,
               locations: Optional[Sequence[str]] = None) -> List[Scenario]:
    out: List[Scenario] = []
    for sf in split_files(which, root, parts, locations):
        scs, _ = read_source_file(sf)
        out.extend(scs)
    return out


def load_ep0_validation(root: Optional[Path] = None) -> List[Scenario]:
    """The old validation scene (EP0 sample, t >= 144 s), for the continuity rows of the results."""
    from .registry import load
    root = Path(root) if root is not None else data_root()
    scs, _ = load("interaction", [root / EP0_TRACKS], root / EP0_MAP)
    return [crop_scenario(sc, EP0_VAL_START, np.inf, "") for sc in scs]


def parse_split_arg(argument: str):
    """`train`, `val,parts=interaction+commonroad`, `test,locations=DR_USA_Intersection_GL` ->
    (which, parts, locations)."""
    which, _, rest = argument.partition(",")
    parts: Sequence[str] = PARTS
    locations = None
    for item in filter(None, (p.strip() for p in rest.split(","))):
        key, sep, value = item.partition("=")
        if key == "parts" and sep:
            parts = tuple(p for p in value.split("+") if p)
        elif key == "locations" and sep:
            locations = [p for p in value.split("+") if p]
        else:
            raise ValueError(f"splits source: unknown option {item!r} (parts=..., locations=...)")
    return which.strip() or "train", parts, locations


def load_scenarios(argument: str) -> List[Scenario]:
    """`splits:train`, `splits:val`, optionally `splits:val,parts=interaction+commonroad` or
    `splits:val,locations=DR_USA_Roundabout_FT+DR_USA_Intersection_GL`."""
    which, parts, locations = parse_split_arg(argument)
    return load_split(which, parts=parts, locations=locations)


def source_files_arg(argument: str) -> List[SourceFile]:
    which, parts, locations = parse_split_arg(argument)
    return split_files(which, parts=parts, locations=locations)
