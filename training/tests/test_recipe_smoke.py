"""scripts/train_default_model.sh at toy scale (GOHOME_RECIPE_SMOKE=1, one INTERACTION location):
the feature cache, the budgeted training in 2 processes, the tuning, the choice, the export and the
docs, into a temporary directory, through both stages (the second from the first's weights, with
wide lanelets split into sub-lanes); the bundled files in the repository stay untouched. A run cut
by its budget exits 75 and the same command finishes it, with the weights of an uninterrupted run.
A few minutes on 2 cores."""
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
RUN = "interaction10_laneframe"  # the recipe's stage 1 run folder
RUN2 = "interaction10_sublanes"  # stage 2: the model it exports
BUNDLED = sorted((ROOT / "models").glob("*.safetensors")) + [ROOT / "docs" / "tuning.md",
                                                            ROOT / "docs" / "results.md"]


def sha(path: Path) -> str:
    return hashlib.sha256(path.read_bytes()).hexdigest()


def recipe(out: Path, env, *args):
    return subprocess.run(["bash", str(SCRIPT), *args, str(out)], env=env, capture_output=True,
                          text=True, timeout=1500)


def test_recipe_runs_end_to_end_at_toy_scale(tmp_path):
    need("interaction/recorded_trackfiles/DR_USA_Roundabout_EP")
    need("commonroad/ngsim")
    before = {p: sha(p) for p in BUNDLED if p.exists()}
    env = dict(os.environ, GOHOME_RECIPE_SMOKE="1", GOHOME_CACHE_DIR=str(tmp_path / "cache"))

    # A budget of 0 minutes: one step, a checkpoint, exit 75; then the same command without a
    # budget finishes the run.
    out = tmp_path / "runs"
    first = recipe(out, env, "--budget", "0")
    assert first.returncode == 75, first.stdout[-3000:] + first.stderr[-3000:]
    assert "Run the same command again to go on" in first.stderr
    ckpt = torch.load(out / RUN / "checkpoint_last.pt", map_location="cpu", weights_only=False)
    assert ckpt["global_step"] == 1
    assert not (out / RUN2).exists()  # stage 2 waits for stage 1
    assert not list((out / "install" / "models").glob("*.safetensors"))
    done = recipe(out, env)
    assert done.returncode == 0, done.stdout[-3000:] + done.stderr[-3000:]
    assert {p: sha(p) for p in before} == before, "the smoke run wrote into the repository"

    # Uninterrupted, into another folder: the same final weights.
    whole = tmp_path / "whole"
    again = recipe(whole, env)
    assert again.returncode == 0, again.stdout[-3000:] + again.stderr[-3000:]
    for run in (RUN, RUN2):
        a = torch.load(out / run / "checkpoint_last.pt", map_location="cpu", weights_only=False)
        b = torch.load(whole / run / "checkpoint_last.pt", map_location="cpu", weights_only=False)
        assert a["global_step"] == b["global_step"] == 4  # 2 epochs of 32 windows, batch 8, 2 processes
        for name, value in b["model"].items():
            np.testing.assert_array_equal(a["model"][name].numpy(), value.numpy(), err_msg=f"{run} {name}")
    final = torch.load(out / RUN2 / "checkpoint_last.pt", map_location="cpu", weights_only=False)
    first = torch.load(out / RUN / "checkpoint_last.pt", map_location="cpu", weights_only=False)
    # stage 2 started from stage 1's weights: it moved them a little, not from scratch
    name = next(iter(first["model"]))
    assert not torch.equal(first["model"][name], final["model"][name])
    assert final["config"]["init_from"].endswith(f"{RUN}/checkpoint_last.pt")
    # the recipe's model: lanes in their own frame, the heatmap loss summed per sample, wide
    # lanelets split, windows every 0.5 s
    assert final["config"]["model"]["lane_frame"] == "lane"
    assert final["config"]["model"]["lane_max_width"] == 8.0
    assert final["config"]["loss"]["heatmap_reduction"] == "sample_sum"
    assert final["config"]["samples"]["stride"] == 5
    assert sorted(p.name for p in out.iterdir() if p.is_dir()) == ["install", RUN, RUN2]

    # The choice the script installed is the one choose_settings.py makes from the tuning table.
    choice = subprocess.run([sys.executable, str(ROOT / "scripts" / "choose_settings.py"), str(out / "tuning.json")],
                            capture_output=True, text=True, check=True).stdout.split()
    _, top_k, radius, steps = choice
    models = out / "install" / "models"
    default_file = models / "gohome_interaction.safetensors"
    assert [p.name for p in models.glob("*.safetensors")] == [default_file.name]
    cfg = _core.WeightsFile.load(str(default_file)).config  # the C++ reader accepts the file
    assert (cfg.top_k, cfg.sampler_radius, cfg.sampler_mean_shift_steps) == (int(top_k), float(radius), int(steps))
    tensors = load_file(str(default_file))
    assert set(tensors) == set(final["model"])
    for name, value in final["model"].items():
        np.testing.assert_array_equal(tensors[name], value.numpy(), err_msg=name)
    rows = json.loads((out / "tuning.json").read_text())
    assert {r["mean_shift_steps"] for r in rows} == {0, 3}  # the smoke grid reached tune_sampler
    tuning = (out / "install" / "docs" / "tuning.md").read_text()
    assert f"top_k {top_k}, radius {radius} m, {steps} mean-shift steps" in tuning
    results = (out / "install" / "docs" / "results.md").read_text()
    assert "| DR_USA_Roundabout_EP |" in results and "all locations, pooled" in results
    assert "constant velocity" in results and "previous model" in results
    assert (out / "install" / "docs" / "img" / "training_curves.png").stat().st_size > 0
    for run in (RUN, RUN2):  # a record per epoch (stage 1's over 2 calls)
        lines = (out / run / "metrics.jsonl").read_text().splitlines()
        assert [json.loads(l)["epoch"] for l in lines] == [1, 2], run
    assert cfg.lane_frame == "lane" and cfg.lane_max_width == 8.0  # and the exported file says so
