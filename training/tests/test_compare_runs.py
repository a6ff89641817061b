"""scripts/compare_runs.py: two runs' metrics.jsonl side by side."""
import importlib.util
import json
from pathlib import Path

import pytest

SCRIPT = Path(__file__).resolve().parents[2] / "scripts" / "compare_runs.py"
spec = importlib.util.spec_from_file_location("compare_runs", SCRIPT)
compare_runs = importlib.util.module_from_spec(spec)
spec.loader.exec_module(compare_runs)


def _run(folder: Path, rows):
    folder.mkdir()
    (folder / "metrics.jsonl").write_text("".join(json.dumps(r) + "\n" for r in rows))
    return folder


def test_epochs_side_by_side_with_missing_ones_dashed(tmp_path, capsys):
    a = _run(tmp_path / "a", [{"epoch": 1, "val/minFDE6": 1.5, "val/MR6": 0.2, "val/heatmap": 2.5e-5,
                               "train/seconds": 300.4},
                              {"epoch": 2, "val/minFDE6": 1.25, "val/MR6": 0.105, "val/heatmap": 2e-5,
                               "train/seconds": 310}])
    b = _run(tmp_path / "b", [{"epoch": 1, "val/minFDE6": 1.4, "val/MR6": 0.15, "val/heatmap": 2.4e-5,
                               "train/seconds": 500}])
    assert compare_runs.main([str(a), "A", str(b), "B"]) == 0
    lines = capsys.readouterr().out.splitlines()
    assert lines[0].startswith("| epoch | minFDE6, A | minFDE6, B | MR6, A | MR6, B |")
    assert lines[2] == "| 1 | 1.500 m | 1.400 m | 20.0 % | 15.0 % | 2.500e-5 | 2.400e-5 | 300 | 500 |"
    assert lines[3] == "| 2 | 1.250 m | - | 10.5 % | - | 2.000e-5 | - | 310 | - |"
    assert len(lines) == 4


def test_missing_run_and_bad_line_are_named(tmp_path):
    with pytest.raises(SystemExit, match="metrics.jsonl: no such file"):
        compare_runs.main([str(tmp_path), "A", str(tmp_path), "B"])
    bad = tmp_path / "bad"
    bad.mkdir()
    (bad / "metrics.jsonl").write_text('{"epoch": 1}\nnot json\n')
    with pytest.raises(SystemExit, match=r"metrics.jsonl:2: not JSON"):
        compare_runs.main([str(bad), "A", str(bad), "B"])
