"""Format name -> reader: turns input paths (files or folders) into Scenarios with one report.

INTERACTION maps (`map_path`): an .osm file used for every input, or a folder whose
`<scenario name>.osm` is taken for each input (scenario name: the track file's folder, or the case
file's stem without _train/_val/_obs/_test, as in the INTERACTION layout). Without `map_path` the
map is looked for beside the input, in ../maps and ../../maps, and finally as the only .osm file
beside the input. An input without a map is an error (predictions need one).
"""
from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Dict, List, Optional, Sequence, Tuple

from . import av2, commonroad, interaction, scenarionet
from .lanelet2_osm import read_osm
from .report import DatasetError, ReadReport
from .scene import Lanelet, Scenario

FORMATS = ("interaction", "av2", "commonroad", "scenarionet")
_PATTERNS = {"interaction": ("*.csv", "*.csv.xz"), "av2": ("scenario_*.parquet",),
             "commonroad": ("*.xml",), "scenarionet": ("*.pkl",)}


def expand_inputs(fmt: str, inputs: Sequence, locations: Optional[Sequence[str]] = None) -> List[Path]:
    """Files as given; folders searched recursively for the format's files, sorted.
    locations (INTERACTION): keep only the files whose scenario (location folder) is listed."""
    if fmt not in FORMATS:
        raise ValueError(f"unknown format {fmt!r}; one of {', '.join(FORMATS)}")
    out: List[Path] = []
    for p in map(Path, inputs):
        if p.is_dir():
            found = sorted({f for pat in _PATTERNS[fmt] for f in p.rglob(pat)})
            if not found:
                raise DatasetError(p, None, f"no {' or '.join(_PATTERNS[fmt])} files for format {fmt}")
            out.extend(found)
        elif p.exists():
            out.append(p)
        else:
            raise DatasetError(p, None, "no such file or folder")
    if fmt == "interaction":
        by_stem: Dict[Tuple[Path, str], Path] = {}
        for f in out:
            key = (f.parent.resolve(), interaction.file_stem(f))
            if key in by_stem and by_stem[key] != f:
                raise DatasetError(f, None, f"the same recording as {by_stem[key].name}; keep one of them")
            by_stem[key] = f
        if locations is not None:
            known = set(locations)
            out = [f for f in out if interaction.scenario_name_of(f) in known]
            missing = known - {interaction.scenario_name_of(f) for f in out}
            if missing:
                raise DatasetError(inputs[0] if inputs else "", None,
                                   f"no track files of the locations {sorted(missing)}")
    elif locations is not None:
        raise ValueError(f"locations= selects INTERACTION locations, not {fmt} files")
    return out


@dataclass(frozen=True)
class SourceFile:
    """One input file of a reader format, with its map: the unit that the feature cache builds
    one shard of (datasets/cache.py). mirror: the scenario mirrored across y = 0 (training)."""
    fmt: str
    path: Path
    map_path: Optional[Path] = None
    mirror: bool = False


def source_files(fmt: str, inputs: Sequence, map_path=None,
                 locations: Optional[Sequence[str]] = None) -> List[SourceFile]:
    """The files `load` would read, each with the map it would take (INTERACTION: the location's
    map, an error naming the file when there is none)."""
    files = expand_inputs(fmt, inputs, locations)
    out = []
    for f in files:
        m = find_interaction_map(f, map_path) if fmt == "interaction" else (
            Path(map_path) if map_path is not None else None)
        out.append(SourceFile(fmt, f, m))
    return out


def read_source_file(source: SourceFile) -> Tuple[List[Scenario], ReadReport]:
    """The scenarios of one SourceFile (mirrored when it says so)."""
    scenarios, report = load(source.fmt, [source.path], source.map_path)
    if source.mirror:
        from .augment import mirror_scenario
        scenarios = [mirror_scenario(sc) for sc in scenarios]
    return scenarios, report


def find_interaction_map(track_file: Path, map_path: Optional[Path] = None) -> Path:
    name = interaction.scenario_name_of(track_file)
    if map_path is not None:
        map_path = Path(map_path)
        if map_path.is_file():
            return map_path
        cand = map_path / f"{name}.osm"
        if cand.exists():
            return cand
        raise DatasetError(track_file, None, f"no map {name}.osm in {map_path}")
    here = track_file.parent
    for folder in (here, here.parent / "maps", here.parent.parent / "maps"):
        cand = folder / f"{name}.osm"
        if cand.exists():
            return cand
    beside = sorted(here.glob("*.osm"))
    if len(beside) == 1:
        return beside[0]
    raise DatasetError(track_file, None, f"no map {name}.osm beside it or in ../maps; pass --map")


class _MapCache:
    def __init__(self, report: ReadReport):
        self.maps: Dict[Path, List[Lanelet]] = {}
        self.report = report

    def get(self, path: Path) -> List[Lanelet]:
        path = path.resolve()
        if path not in self.maps:
            lanes, rep = read_osm(path)
            self.report.merge(rep, prefix=f"{path.name}: ")
            self.maps[path] = lanes
        return self.maps[path]


def load(fmt: str, inputs: Sequence, map_path=None,
         locations: Optional[Sequence[str]] = None) -> Tuple[List[Scenario], ReadReport]:
    """Reads every input of one format. map_path: INTERACTION .osm file or folder; AV2 map json
    (only with a single input; by default the log_map_archive beside each parquet).
    locations: INTERACTION locations to keep (folder names), None for all."""
    report = ReadReport()
    files = expand_inputs(fmt, inputs, locations)
    scenarios: List[Scenario] = []
    if fmt == "interaction":
        cache = _MapCache(report)
        for f in files:
            lanes = cache.get(find_interaction_map(f, map_path))
            scs, rep = interaction.read(f, lanes)
            report.merge(rep, prefix=f"{f.name}: ")
            scenarios.extend(scs)
    elif fmt == "av2":
        if map_path is not None and len(files) != 1:
            raise ValueError("an AV2 map path needs exactly one scenario input")
        for f in files:
            sc, rep = av2.read_scenario(f, map_path)
            report.merge(rep, prefix=f"{f.name}: ")
            scenarios.append(sc)
    elif fmt == "commonroad":
        for f in files:
            sc, rep = commonroad.read_file(f)
            report.merge(rep, prefix=f"{f.name}: ")
            scenarios.append(sc)
    elif fmt == "scenarionet":
        for f in files:
            sc, rep = scenarionet.read_pickle(f)
            report.merge(rep, prefix=f"{f.name}: ")
            scenarios.append(sc)
    return scenarios, report
