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


def test_config_base_chain(tmp_path):
    """`base: FILE` builds a config on another (relative to its own folder): the nearer file wins
    key by key, sections merge, the base key is dropped, overrides come last; a loop, a missing
    base and a non-mapping file are refused with the file named."""
    (tmp_path / "sub").mkdir()
    (tmp_path / "a.yaml").write_text("seed: 3\ntrain:\n  epochs: 7\n  lr: 0.5\n")
    (tmp_path / "sub" / "b.yaml").write_text("base: ../a.yaml\ntrain:\n  lr: 0.25\n")
    (tmp_path / "c.yaml").write_text("base: sub/b.yaml\nloss:\n  heatmap_reduction: sample_sum\n")
    default = load_config(None)
    cfg = load_config(str(tmp_path / "c.yaml"), ["train.epochs=9"])
    assert "base" not in cfg
    assert (cfg["seed"], cfg["train"]["epochs"], cfg["train"]["lr"]) == (3, 9, 0.25)
    assert cfg["loss"]["heatmap_reduction"] == "sample_sum"
    assert cfg["train"]["batch_size"] == default["train"]["batch_size"]  # from default.yaml
    assert cfg["loss"]["lane_weight"] == default["loss"]["lane_weight"]
    (tmp_path / "loop1.yaml").write_text("base: loop2.yaml\n")
    (tmp_path / "loop2.yaml").write_text("base: loop1.yaml\n")
    with pytest.raises(ValueError, match="loops"):
        load_config(str(tmp_path / "loop1.yaml"))
    (tmp_path / "orphan.yaml").write_text("base: nowhere.yaml\n")
    with pytest.raises(ValueError, match="orphan.yaml.*nowhere.yaml"):
        load_config(str(tmp_path / "orphan.yaml"))
    (tmp_path / "list.yaml").write_text("- 1\n- 2\n")
    with pytest.raises(ValueError, match="list.yaml.*mapping"):
        load_config(str(tmp_path / "list.yaml"))


def test_shipped_stage_configs_build_on_stage_one():
    """The configs that name interaction10.yaml as base differ from it only where they say."""
    from gohome_training.resources import config_dir
    stage1 = load_config(str(config_dir() / "interaction10.yaml"))
    summed = load_config(str(config_dir() / "interaction10_summed.yaml"))
    assert summed["loss"]["heatmap_reduction"] == "sample_sum"
    summed["loss"]["heatmap_reduction"] = stage1["loss"]["heatmap_reduction"]
    assert summed == stage1
    balanced = load_config(str(config_dir() / "interaction10_balanced.yaml"))
    assert balanced["data"] == stage1["data"] and balanced["val_data"] == stage1["val_data"]
    assert balanced["samples"] == stage1["samples"] and balanced["eval"] == stage1["eval"]
    assert balanced["train"]["epochs"] == 6 and balanced["train"]["batch_size"] == 32


@pytest.mark.slow
def test_loss_goes_down(tmp_path, small_dataset):
    cfg = small_train_cfg(tmp_path, "train.epochs=100", "train.max_steps=40", "train.lr_milestones=[1000]")
    summary = run(cfg, datasets=(small_dataset, None))
    losses = summary["step_losses"]
    assert len(losses) == 40 and all(np.isfinite(losses))
    first, last = np.mean(losses[:5]), np.mean(losses[-5:])
    assert last < 0.8 * first, (first, last)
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
    assert [h["epoch"] for h in summary["history"]] == [1, 2]  # epoch 1 read back from metrics.jsonl
    assert summary["global_step"] == 2 * steps_per_epoch
    # lr halved after epoch 1 (milestone 1), restored through the scheduler state
    assert summary["history"][1]["train/lr"] == pytest.approx(0.5e-3)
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
    # How the map becomes lanes may change (lane_max_width: wide lanelets split), nothing else.
    cfg4 = small_train_cfg(tmp_path / "fourth", "train.max_steps=1", f"init_from={first / 'checkpoint_last.pt'}")
    cfg4["model"]["lane_max_width"] = 6.0
    assert run(cfg4, datasets=(small_dataset, None))["global_step"] == 1


def test_device_choice(monkeypatch):
    import torch
    from gohome_training.train import resolve_device
    assert resolve_device("cpu") == torch.device("cpu")
    monkeypatch.setattr(torch.cuda, "is_available", lambda: False)
    assert resolve_device("auto") == torch.device("cpu")
    with pytest.raises(RuntimeError, match="no CUDA device"):
        resolve_device("cuda")
    with pytest.raises(ValueError, match="expected cpu, cuda"):
        resolve_device("gpu0")
    with pytest.raises(ValueError, match="only cpu and cuda"):
        resolve_device("meta")
    monkeypatch.setattr(torch.cuda, "is_available", lambda: True)
    monkeypatch.setattr(torch.cuda, "device_count", lambda: 1)
    assert resolve_device("auto") == torch.device("cuda")
    with pytest.raises(RuntimeError, match="only 1 CUDA"):
        resolve_device("cuda:1")
    with pytest.raises(ValueError, match="one process"):
        resolve_device("cuda", world=2)
    # The run refuses an unusable device before it loads any data.
    monkeypatch.setattr(torch.cuda, "is_available", lambda: False)
    with pytest.raises(RuntimeError, match="no CUDA device"):
        run(load_config(None, ["train.device=cuda", "data=synthetic:scenes=1"]))


def test_to_device_moves_every_tensor(small_dataset):
    # "meta" stands in for a GPU here: it shows that nothing in a batch (the edge lists included)
    # stays behind on the CPU.
    import torch
    from gohome_training.data import collate
    from gohome_training.train import to_device
    batch = collate([small_dataset[i] for i in range(3)])
    moved = to_device(batch, torch.device("meta"))
    assert moved.keys() == batch.keys()
    flat = [t for v in moved.values() for t in (v if isinstance(v, list) else [v])]
    assert flat and all(t.device.type == "meta" for t in flat)
    assert all(a.shape == b.shape for a, b in zip(flat, [t for v in batch.values()
                                                           for t in (v if isinstance(v, list) else [v])]))


@pytest.mark.skipif(not __import__("torch").cuda.is_available(), reason="no CUDA device")
def test_cuda_step_matches_cpu(tmp_path, small_dataset):
    # The same first step on CPU and GPU: equal losses up to float reassociation.
    cpu = run(small_train_cfg(tmp_path / "cpu", "train.max_steps=1", "train.epochs=1"),
              datasets=(small_dataset, None))
    gpu = run(small_train_cfg(tmp_path / "gpu", "train.max_steps=1", "train.epochs=1", "train.device=cuda"),
              datasets=(small_dataset, None))
    assert gpu["device"].startswith("cuda")
    assert gpu["step_losses"][0] == pytest.approx(cpu["step_losses"][0], rel=1e-4)


def _weights(path):
    import torch
    return torch.load(path, weights_only=False)["model"]


@pytest.mark.parametrize("workers", [0, 1])
def test_resume_continues_exactly(tmp_path, small_dataset, workers):
    """Stopped after epoch 2 and resumed, a run ends with the weights of the uninterrupted run:
    the resumed epochs draw the same random windows (the sampler's state is in the checkpoint)."""
    import torch
    args = ("train.epochs=3", "train.samples_per_epoch=16", "train.lr_milestones=[1]",
            f"train.num_workers={workers}")
    whole = run(small_train_cfg(tmp_path / "whole", *args), datasets=(small_dataset, None))
    part = small_train_cfg(tmp_path / "part", *args)
    part["train"]["epochs"] = 2
    run(part, datasets=(small_dataset, None))
    resumed = run(small_train_cfg(tmp_path / "part", *args, "resume=auto"), datasets=(small_dataset, None))
    assert resumed["global_step"] == whole["global_step"] == 6
    # The windows of epoch 3: without the restored state they repeat epoch 1's draw, and the
    # losses of the resumed epoch differ from the uninterrupted run's.
    assert resumed["step_losses"] == whole["step_losses"][4:]
    a, b = _weights(tmp_path / "whole" / "checkpoint_last.pt"), _weights(tmp_path / "part" / "checkpoint_last.pt")
    assert a.keys() == b.keys() and all(torch.equal(a[k], b[k]) for k in a)
    lines = (tmp_path / "part" / "metrics.jsonl").read_text().splitlines()
    assert [json.loads(l)["epoch"] for l in lines] == [1, 2, 3]


def test_history_cut_changes_training_and_resumes_exactly(tmp_path, small_dataset):
    """samples.history_cut reaches the step (the losses differ from an uncut run) and draws its
    cuts from the step number, so a resumed run still ends with the uninterrupted run's weights."""
    import torch
    args = ("train.epochs=3", "train.samples_per_epoch=16", "train.lr_milestones=[1]")
    plain = run(small_train_cfg(tmp_path / "plain", *args), datasets=(small_dataset, None))
    whole = run(small_train_cfg(tmp_path / "whole", *args, "samples.history_cut=0.5"), datasets=(small_dataset, None))
    assert whole["step_losses"][0] != plain["step_losses"][0]
    part = small_train_cfg(tmp_path / "part", *args, "samples.history_cut=0.5")
    part["train"]["epochs"] = 2
    run(part, datasets=(small_dataset, None))
    resumed = run(small_train_cfg(tmp_path / "part", *args, "samples.history_cut=0.5", "resume=auto"),
                  datasets=(small_dataset, None))
    assert resumed["step_losses"] == whole["step_losses"][4:]
    a, b = _weights(tmp_path / "whole" / "checkpoint_last.pt"), _weights(tmp_path / "part" / "checkpoint_last.pt")
    assert all(torch.equal(a[k], b[k]) for k in a)
    with pytest.raises(ValueError, match="history_cut"):
        run(small_train_cfg(tmp_path / "bad", *args, "samples.history_cut=1.5"), datasets=(small_dataset, None))


def test_a_checkpoint_from_before_a_key_was_added_resumes_under_its_neutral_value(tmp_path, small_dataset):
    """A run checkpointed before samples.history_cut existed resumes with it at 0 (what the run
    did), and is refused with any other value."""
    import torch
    from gohome_training.train import _load_resume
    run(small_train_cfg(tmp_path, "train.epochs=1", "train.max_steps=1"), datasets=(small_dataset, None))
    path = tmp_path / "checkpoint_last.pt"
    ckpt = torch.load(path, weights_only=False)
    del ckpt["config"]["samples"]["history_cut"]
    torch.save(ckpt, path)
    assert _load_resume(small_train_cfg(tmp_path, "resume=auto"), tmp_path) is not None
    with pytest.raises(ValueError, match=r"samples\.history_cut: 0\.0 -> 0\.5"):
        _load_resume(small_train_cfg(tmp_path, "resume=auto", "samples.history_cut=0.5"), tmp_path)


def test_resume_refuses_another_config_and_skips_a_finished_run(tmp_path, small_dataset):
    cfg = small_train_cfg(tmp_path, "train.epochs=1", "train.max_steps=1")
    run(cfg, datasets=(small_dataset, None))
    # Another learning rate in the same out_dir: refused, naming the key.
    other = small_train_cfg(tmp_path, "train.epochs=2", "train.lr=5.0e-4", "resume=auto")
    with pytest.raises(ValueError, match=r"train\.lr: 0\.001 -> 0\.0005"):
        run(other, datasets=(small_dataset, None))
    # Another heatmap loss reduction is another run too.
    summed = small_train_cfg(tmp_path, "train.epochs=2", "loss.heatmap_reduction=sample_sum", "resume=auto")
    with pytest.raises(ValueError, match=r"loss\.heatmap_reduction: 'pixel_mean' -> 'sample_sum'"):
        run(summed, datasets=(small_dataset, None))
    # The same run again: nothing to train, and no dataset needed to find that out; where its
    # first weights came from (init_from) does not matter to a resumed run.
    again = run(small_train_cfg(tmp_path, "train.epochs=1", "train.max_steps=1", "resume=auto",
                                "init_from=/elsewhere/first.pt"), datasets=None)
    assert again["global_step"] == 1 and [h["epoch"] for h in again["history"]] == [1]
    # A checkpoint written before loss.heatmap_reduction existed resumes as pixel_mean, its behaviour.
    import torch
    ckpt = torch.load(tmp_path / "checkpoint_last.pt", map_location="cpu", weights_only=False)
    del ckpt["config"]["loss"]["heatmap_reduction"]
    torch.save(ckpt, tmp_path / "checkpoint_last.pt")
    assert run(small_train_cfg(tmp_path, "train.epochs=1", "train.max_steps=1", "resume=auto"),
               datasets=None)["global_step"] == 1
    with pytest.raises(ValueError, match=r"loss\.heatmap_reduction: 'pixel_mean' -> 'sample_sum'"):
        run(summed, datasets=(small_dataset, None))
    # A checkpoint cut short (a run killed while writing it, before saves were atomic) is named.
    (tmp_path / "checkpoint_last.pt").write_bytes(b"PK\x03\x04 truncated")
    with pytest.raises(RuntimeError, match="cannot read the checkpoint"):
        run(small_train_cfg(tmp_path, "train.epochs=2", "resume=auto"), datasets=(small_dataset, None))


class _RunsOnLoad:
    def __reduce__(self):
        import os
        return (os.system, ("touch /tmp/gohome_ckpt_pwned",))


def test_a_crafted_checkpoint_is_refused_without_running_it(tmp_path):
    import pickle
    from pathlib import Path

    import torch
    from gohome_training.train import _load_resume, read_checkpoint

    marker = Path("/tmp/gohome_ckpt_pwned")
    marker.unlink(missing_ok=True)
    bad = tmp_path / "checkpoint_last.pt"
    torch.save({"model": {}, "x": _RunsOnLoad()}, bad)
    with pytest.raises(pickle.UnpicklingError):
        read_checkpoint(bad)
    with pytest.raises(RuntimeError, match="cannot read the checkpoint"):
        _load_resume({"resume": "auto"}, tmp_path)
    assert not marker.exists(), "the refused checkpoint ran its payload"
    # What a real checkpoint holds (tensors, numbers, the numpy RNG state) still loads.
    import numpy as np
    good = tmp_path / "good.pt"
    torch.save({"model": {"w": torch.ones(2)}, "rng": {"numpy": np.random.get_state()}}, good)
    assert read_checkpoint(good)["rng"]["numpy"][0] == "MT19937"
