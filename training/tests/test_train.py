import json

import numpy as np
import pytest

from gohome_training.train import load_config, run

from conftest import SMALL_MODEL


def small_train_cfg(tmp_path, *extra):
    cfg = load_config(None, [f"out_dir={tmp_path}", "train.batch_size=8", "train.num_workers=0",
                             "train.progress=false", "val_data=null", "eval.max_samples=8", *extra])
    cfg["model"] = dict(SMALL_MODEL)
    return cfg


def test_config_overrides():
    cfg = load_config(None, ["train.epochs=3", "data=synthetic:scenes=2,seed=5", "model.channels=32",
                             "train.lr_milestones=[1, 2]"])
    assert cfg["train"]["epochs"] == 3
    assert cfg["data"] == "synthetic:scenes=2,seed=5"
    assert cfg["model"]["channels"] == 32
    assert cfg["train"]["lr_milestones"] == [1, 2]
    with pytest.raises(KeyError):
        load_config(None, ["train.epoch=3"])


@pytest.mark.slow
def test_loss_goes_down(tmp_path, small_dataset):
    cfg = small_train_cfg(tmp_path, "train.epochs=100", "train.max_steps=40", "train.lr_milestones=[1000]")
    summary = run(cfg, datasets=(small_dataset, None))
    losses = summary["step_losses"]
    assert len(losses) == 40 and all(np.isfinite(losses))
    first, last = np.mean(losses[:5]), np.mean(losses[-5:])
    assert last < 0.7 * first, (first, last)
    heat = [c["heatmap"] for c in summary["step_components"]]
    assert np.mean(heat[-5:]) < np.mean(heat[:5]), (heat[:5], heat[-5:])


@pytest.mark.slow
def test_checkpoint_resume_and_tensorboard(tmp_path, small_dataset):
    steps_per_epoch = -(-len(small_dataset) // 8)
    cfg = small_train_cfg(tmp_path, "train.epochs=1", "train.lr_milestones=[1]")
    run(cfg, datasets=(small_dataset, small_dataset))
    assert (tmp_path / "checkpoint_last.pt").exists()
    cfg2 = small_train_cfg(tmp_path, "train.epochs=2", "train.lr_milestones=[1]", "resume=auto")
    summary = run(cfg2, datasets=(small_dataset, small_dataset))
    assert [h["epoch"] for h in summary["history"]] == [2]
    assert summary["global_step"] == 2 * steps_per_epoch
    # lr halved after epoch 1 (milestone 1), restored through the scheduler state
    assert summary["history"][0]["train/lr"] == pytest.approx(0.5e-3)
    lines = [json.loads(l) for l in (tmp_path / "metrics.jsonl").read_text().splitlines()]
    assert [l["epoch"] for l in lines] == [1, 2]
    assert {"train/loss", "val/loss", "val/MR6", "val/minFDE6", "val/lane_recall"} <= set(lines[1])
    assert list((tmp_path / "tb").glob("events.out.tfevents.*"))


def test_samples_per_epoch_and_init_from(tmp_path, small_dataset):
    import torch
    first = tmp_path / "first"
    cfg = small_train_cfg(first, "train.epochs=1", "train.samples_per_epoch=16")
    summary = run(cfg, datasets=(small_dataset, None))
    assert len(small_dataset) > 16
    assert summary["global_step"] == 2  # 16 random windows in batches of 8
    # Fine-tuning start: with lr 0 the weights stay those of init_from.
    second = tmp_path / "second"
    cfg2 = small_train_cfg(second, "train.epochs=1", "train.max_steps=1", "train.lr=0.0",
                           f"init_from={first / 'checkpoint_last.pt'}")
    run(cfg2, datasets=(small_dataset, None))
    a = torch.load(first / "checkpoint_last.pt", weights_only=False)["model"]
    b = torch.load(second / "checkpoint_last.pt", weights_only=False)["model"]
    assert a.keys() == b.keys() and all(torch.equal(a[k], b[k]) for k in a)
    # A different model config is refused, naming the key.
    cfg3 = small_train_cfg(tmp_path / "third", "train.max_steps=1", f"init_from={first / 'checkpoint_last.pt'}")
    cfg3["model"]["channels"] = 8
    with pytest.raises(ValueError, match="channels"):
        run(cfg3, datasets=(small_dataset, None))
