"""scripts/eval_test_split.py: the test split's table, on the test files of splits.py and no other."""
import re
import subprocess
import sys
from pathlib import Path

from gohome_training.datasets.splits import data_root, interaction_files
from realdata import need

ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT / "scripts"))
from make_results import PREVIOUS_MODELS  # noqa: E402


def test_eval_test_split_reports_the_test_files_per_location_and_pooled(tmp_path):
    need("interaction/recorded_trackfiles")
    out = tmp_path / "test_split.md"
    run = subprocess.run([sys.executable, str(ROOT / "scripts" / "eval_test_split.py"), "--stride", "300",
                          "--out", str(out)], capture_output=True, text=True, timeout=600)
    assert run.returncode == 0, run.stdout[-2000:] + run.stderr[-2000:]
    text = out.read_text()
    test_files = interaction_files(data_root(), "test")
    others = {f.path for f in interaction_files(data_root(), "train") + interaction_files(data_root(), "val")}
    assert test_files and not {f.path for f in test_files} & others
    listed = re.search(r"Files: (.*)\.$", text, re.M).group(1).split(", ")
    assert listed == [f"{f.path.parent.name}/{f.path.name}" for f in test_files]
    rows = [line.split("|")[1:-1] for line in text.splitlines() if line.startswith("| DR_") or "pooled" in line]
    locations = sorted({f.path.parent.name for f in test_files})
    gohome = {r[0].strip(): int(r[2]) for r in rows if "GOHOME" in r[3]}
    assert sorted(k for k in gohome if k.startswith("DR_")) == locations
    # The pooled row counts the windows of every location, once.
    assert gohome["all locations, pooled"] == sum(gohome[loc] for loc in locations) > 0
    previous = [p for p in PREVIOUS_MODELS if p.exists()]  # each a row of its own
    assert previous
    for backend in [f"previous model `{p.name}`" for p in previous] + ["constant velocity", "lane following"]:
        assert sum(r[3].strip() == backend for r in rows) == len(locations) + 1, backend
