"""scripts/train_default_model.sh at toy scale (GOHOME_RECIPE_SMOKE=1): every stage, the tuning,
the choice, the export and the docs run end to end, into a temporary directory, and the bundled
files in the repository stay untouched; run again after an interruption, it finishes with the
same files. About 3 minutes on 2 cores."""
import hashlib
import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import torch
from safetensors.numpy import load_file

from gohome_training import _core
from realdata import need

ROOT = Path(__file__).resolve().parents[2]
SCRIPT = ROOT / "scripts" / "train_default_model.sh"
BUNDLED = sorted((ROOT / "models").glob("*.safetensors")) + [ROOT / "docs" / "tuning.md",
                                                            ROOT / "docs" / "results.md"]


def sha(path: Path) -> str:
    return hashlib.sha256(path.read_bytes()).hexdigest()


def test_recipe_runs_end_to_end_at_toy_scale(tmp_path):
    need("interaction/recorded_trackfiles/DR_USA_Intersection_EP0/vehicle_tracks_000.csv")
    need("commonroad/ngsim")
    before = {p: sha(p) for p in BUNDLED if p.exists()}
    out = tmp_path / "runs"
    env = dict(os.environ, GOHOME_RECIPE_SMOKE="1")
    run = subprocess.run(["bash", str(SCRIPT), str(out)], env=env, capture_output=True, text=True,
                         timeout=1200)
    assert run.returncode == 0, run.stdout[-3000:] + run.stderr[-3000:]
    assert {p: sha(p) for p in before} == before, "the smoke run wrote into the repository"

    # The choice the script installed is the one choose_settings.py makes from the tuning tables.
    choice = subprocess.run([sys.executable, str(ROOT / "scripts" / "choose_settings.py"),
                             str(out / "tuning_s0.json"), str(out / "tuning_s1.json")],
                            capture_output=True, text=True, check=True).stdout.split()
    default, top_k, radius, steps, other, other_top_k = choice
    install = out / "install"
    models = install / "models"
    default_file = models / "gohome_interaction.safetensors"
    other_file = models / f"gohome_interaction_seed{other}.safetensors"
    assert sorted(p.name for p in models.glob("*.safetensors")) == sorted([default_file.name, other_file.name])
    for path, seed, k in ((default_file, default, top_k), (other_file, other, other_top_k)):
        cfg = _core.WeightsFile.load(str(path)).config  # the C++ reader accepts the file
        assert (cfg.top_k, cfg.sampler_radius, cfg.sampler_mean_shift_steps) == (int(k), float(radius), int(steps))
        # The weights are those of that seed's stage-3 checkpoint.
        state = torch.load(out / f"stage3_s{seed}" / "checkpoint_last.pt", map_location="cpu",
                           weights_only=False)["model"]
        tensors = load_file(str(path))
        assert set(tensors) == set(state)
        for name, value in state.items():
            np.testing.assert_array_equal(tensors[name], value.numpy(), err_msg=name)

    tuning = (install / "docs" / "tuning.md").read_text()
    assert (f"Default model (gohome_interaction.safetensors): seed {default}, top_k {top_k}, "
            f"radius {radius} m, {steps} mean-shift steps.") in tuning
    rows = json.loads((out / f"tuning_s{default}.json").read_text())
    assert {r["mean_shift_steps"] for r in rows} == {0, 3}  # the smoke grid reached tune_sampler
    results = (install / "docs" / "results.md").read_text()
    assert "GOHOME C++ `gohome_interaction.safetensors`" in results and "ensemble of 2" in results
    assert (install / "docs" / "img" / "training_curves.png").stat().st_size > 0
    for run_name in ("stage1", "finetune_s0", "finetune_s1", "stage3_s0", "stage3_s1"):
        lines = (models / "runs" / run_name / "metrics.jsonl").read_text().splitlines()
        assert lines and json.loads(lines[-1])["global_step"] == 2  # train.max_steps of the smoke

    # Interrupted before stage 3 of seed 0 finished: the same command again trains only that stage
    # (the others resume as complete) and installs byte-identical models.
    installed = {p.name: sha(p) for p in models.glob("*.safetensors")}
    first_state = torch.load(out / "stage3_s0" / "checkpoint_last.pt", map_location="cpu",
                             weights_only=False)["model"]
    first_tuning = [json.loads((out / f"tuning_s{s}.json").read_text()) for s in (0, 1)]
    for f in (out / "stage3_s0").glob("checkpoint_*.pt"):
        f.unlink()
    rerun = subprocess.run(["bash", str(SCRIPT), str(out)], env=env, capture_output=True, text=True,
                           timeout=1200)
    assert rerun.returncode == 0, rerun.stdout[-3000:] + rerun.stderr[-3000:]
    # Stage 1 logs to the script's stderr, the parallel stages to their own files.
    logs = {"stage1": rerun.stderr}
    logs.update({name: (out / f"{name}.log").read_text()
                 for name in ("finetune_s0", "finetune_s1", "stage3_s0", "stage3_s1")})
    skipped = {name for name, text in logs.items() if "nothing to do" in text}
    assert skipped == {"stage1", "finetune_s0", "finetune_s1", "stage3_s1"}, logs["stage3_s0"][-2000:]
    state = torch.load(out / "stage3_s0" / "checkpoint_last.pt", map_location="cpu",
                       weights_only=False)["model"]
    for name, value in first_state.items():
        np.testing.assert_array_equal(state[name].numpy(), value.numpy(), err_msg=name)
    assert [json.loads((out / f"tuning_s{s}.json").read_text()) for s in (0, 1)] == first_tuning
    assert {p.name: sha(p) for p in models.glob("*.safetensors")} == installed
    lines = (models / "runs" / "stage3_s0" / "metrics.jsonl").read_text().splitlines()
    assert len(lines) == 1  # trained anew, not appended to the first run's record
