"""scripts/gradient_share.py: each loss term's gradient per module."""
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import torch

ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT / "scripts"))
from gradient_share import gradient_share  # noqa: E402


def test_terms_reach_their_modules_and_sample_sum_scales_the_heatmap_term(small_cfg):
    from gohome_training.data import collate
    from gohome_training.losses import GohomeLoss
    from gohome_training.modules.gohome import GOHOME
    from test_model import random_item
    torch.manual_seed(0)
    rng = np.random.default_rng(5)
    model = GOHOME(small_cfg)
    batches = [collate([random_item(rng, small_cfg, n_lanes=n, n_agents=3) for n in (7, 12)]) for _ in range(2)]
    mean = gradient_share(model, GohomeLoss(model.grid), batches, lambda b: None)
    summed = gradient_share(model, GohomeLoss(model.grid, heatmap_reduction="sample_sum"), batches, lambda b: None)
    # The lane score head sees the lane term only; the raster and cell heads the heatmap term only.
    assert mean["lane_score"]["heatmap"] == 0 and mean["lane_score"]["lane"] > 0
    for head in ("raster_long", "cell_out"):
        assert mean[head]["lane"] == 0 and mean[head]["heatmap"] > 0
    assert mean["traj_mlp"]["heatmap"] == mean["traj_mlp"]["lane"] == 0
    # Shared encoders see both; sample_sum multiplies the heatmap term's gradient by the pixels.
    pixels = model.grid.pixels
    for shared in ("lane_enc", "graph1", "graph2"):
        assert mean[shared]["heatmap"] > 0 and mean[shared]["lane"] > 0
        assert summed[shared]["heatmap"] == pytest.approx(pixels * mean[shared]["heatmap"], rel=1e-3)
        assert summed[shared]["lane"] == pytest.approx(mean[shared]["lane"], rel=1e-6)


def test_cli_prints_a_row_per_module():
    weights = ROOT / "models" / "gohome_interaction.safetensors"
    if not weights.exists():
        pytest.skip(f"{weights} is not there")
    run = subprocess.run([sys.executable, str(ROOT / "scripts" / "gradient_share.py"), "--weights", str(weights),
                          "--batches", "1", "data=synthetic:scenes=1,seed=0", "train.batch_size=4"],
                         capture_output=True, text=True, timeout=300, cwd=ROOT / "training")
    assert run.returncode == 0, run.stderr[-2000:]
    rows = [line for line in run.stdout.splitlines() if line.startswith("| ") and "module" not in line]
    assert {r.split("|")[1].strip() for r in rows} >= {"lane_enc", "graph2", "cell_out", "lane_score"}
