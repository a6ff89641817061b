import json

import numpy as np
import pytest
import torch
from safetensors import safe_open

from gohome_training import _core
from gohome_training.export import export_weights, load_weights, main as export_main
from gohome_training.modules.gohome import GOHOME


def test_export_round_trip(tmp_path, small_cfg):
    torch.manual_seed(1)
    model = GOHOME(small_cfg)
    path = tmp_path / "m.safetensors"
    export_weights(model, str(path))
    with safe_open(str(path), framework="pt") as f:
        meta = f.metadata()
    assert meta["format_version"] == "1"
    assert json.loads(meta["gohome_config"]) == small_cfg
    # The C++ reader accepts it, with the same config and tensors.
    wf = _core.WeightsFile.load(str(path))
    assert json.loads(wf.config.to_json()) == small_cfg
    tensors = wf.tensors()
    state = model.state_dict()
    assert set(tensors) == set(state)
    for name, value in state.items():
        np.testing.assert_array_equal(tensors[name], value.numpy(), err_msg=name)
    # And back into torch.
    again = load_weights(str(path))
    for name, value in again.state_dict().items():
        assert torch.equal(value, state[name]), name
    # The same weights give the same bytes (safetensors' own writer orders its header by hash, so
    # two of its files of one model differ), and nothing is left beside the file.
    second = tmp_path / "again.safetensors"
    export_weights(again, str(second))
    assert second.read_bytes() == path.read_bytes()
    assert sorted(p.name for p in tmp_path.iterdir()) == ["again.safetensors", "m.safetensors"]


def test_export_refuses_weights_the_core_cannot_load(tmp_path, small_cfg):
    model = GOHOME(small_cfg)
    model.cfg = dict(small_cfg, channels=small_cfg["channels"] * 2)  # config and tensors disagree
    path = tmp_path / "m.safetensors"
    with pytest.raises(_core.WeightsError):
        export_weights(model, str(path))
    assert not list(tmp_path.iterdir())


def test_export_rejects_bad_metadata(tmp_path, small_cfg):
    from safetensors.torch import save_file
    model = GOHOME(small_cfg)
    cfg = dict(small_cfg)
    del cfg["top_k"]
    path = tmp_path / "bad.safetensors"
    save_file({k: v.contiguous() for k, v in model.state_dict().items()}, str(path),
              metadata={"format_version": "1", "gohome_config": json.dumps(cfg)})
    with pytest.raises(_core.WeightsError, match="top_k"):
        _core.WeightsFile.load(str(path))


def test_cli_writes_weights_and_golden(tmp_path):
    out = tmp_path / "tiny.safetensors"
    golden = tmp_path / "tiny.golden.json"
    assert export_main(["--random-seed", "0", "--model", "channels=16", "top_k=8",
                        "--out", str(out), "--golden", str(golden)]) == 0
    g = json.loads(golden.read_text())
    assert g["weights"] == "tiny.safetensors"
    assert g["config"]["channels"] == 16
    acts = g["activations"]
    nl = len(g["features"]["lane_piece"])
    assert np.asarray(acts["lane_enc"]).shape == (nl, 16)
    assert np.asarray(acts["graph2"]).shape == (nl, 16)
    assert len(acts["top_lanes"]) == min(8, nl)
    assert len(g["end_points"]) >= 1
    assert np.asarray(g["trajectories"]).shape == (len(g["end_points"]), g["config"]["future_steps"], 2)
    assert len(g["heatmap"]["support"]) == len(g["heatmap"]["values"]) > 0


def test_cli_set_writes_inference_settings(tmp_path):
    base = tmp_path / "base.safetensors"
    tuned = tmp_path / "tuned.safetensors"
    assert export_main(["--random-seed", "3", "--model", "channels=16", "--out", str(base)]) == 0
    assert export_main(["--random-seed", "3", "--model", "channels=16", "--set", "sampler_radius=1.4",
                        "top_k=12", "--out", str(tuned)]) == 0
    a, b = _core.WeightsFile.load(str(base)), _core.WeightsFile.load(str(tuned))
    ca, cb = json.loads(a.config.to_json()), json.loads(b.config.to_json())
    assert cb["sampler_radius"] == 1.4 and cb["top_k"] == 12
    assert {k: v for k, v in ca.items() if k not in ("sampler_radius", "top_k")} == \
        {k: v for k, v in cb.items() if k not in ("sampler_radius", "top_k")}
    ta, tb = a.tensors(), b.tensors()
    assert all(np.array_equal(ta[k], tb[k]) for k in ta)
    with pytest.raises(SystemExit):
        export_main(["--random-seed", "3", "--set", "channels=8", "--out", str(tmp_path / "x.safetensors")])


def test_checkpoint_from_before_the_mean_shift_key_exports_with_it(tmp_path, small_cfg):
    # Checkpoints written before sampler_mean_shift_steps existed ran the sampler without it (0);
    # --set chooses it at export, and the C++ reader gets every key.
    torch.manual_seed(3)
    model = GOHOME(small_cfg)
    old_cfg = {k: v for k, v in small_cfg.items() if k != "sampler_mean_shift_steps"}
    ckpt = tmp_path / "old.pt"
    torch.save({"model_config": old_cfg, "model": model.state_dict()}, ckpt)
    plain, tuned = tmp_path / "plain.safetensors", tmp_path / "tuned.safetensors"
    assert export_main(["--checkpoint", str(ckpt), "--out", str(plain)]) == 0
    assert export_main(["--checkpoint", str(ckpt), "--set", "sampler_mean_shift_steps=3",
                        "--out", str(tuned)]) == 0
    assert _core.WeightsFile.load(str(plain)).config.sampler_mean_shift_steps == 0
    assert _core.WeightsFile.load(str(tuned)).config.sampler_mean_shift_steps == 3
    # A checkpoint missing any other key is still refused, naming it.
    del old_cfg["top_k"]
    torch.save({"model_config": old_cfg, "model": model.state_dict()}, ckpt)
    with pytest.raises(Exception, match="top_k"):
        export_main(["--checkpoint", str(ckpt), "--out", str(plain)])
