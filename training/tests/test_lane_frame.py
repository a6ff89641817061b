"""lane_frame "lane": each lane encoded in its own frame (a function of the map), joined with its
pose in the target frame (modules/gohome.py: encode_lanes_in_own_frame)."""
import json

import numpy as np
import pytest
import torch

from gohome_training import _core
from gohome_training.data import SampleDataset, collate, enumerate_samples
from gohome_training.featurizer import model_config
from gohome_training.modules.gohome import GOHOME

from conftest import SMALL_MODEL


@pytest.fixture(scope="module")
def lane_cfg():
    return model_config({**SMALL_MODEL, "lane_frame": "lane"})


def test_weights_match_the_core_spec(lane_cfg):
    model = GOHOME(lane_cfg)
    ours = {k: tuple(v.shape) for k, v in model.state_dict().items()}
    spec = {name: tuple(shape) for name, shape in _core.expected_tensors(_core.ModelConfig.from_json(json.dumps(lane_cfg)))}
    assert ours == spec
    assert {"lane_pose.0.weight", "lane_pose.1.weight", "lane_join.weight"} <= set(ours)
    target = GOHOME(model_config(dict(SMALL_MODEL)))
    assert not any(k.startswith(("lane_pose", "lane_join")) for k in target.state_dict())
    with pytest.raises(_core.ConfigError, match="lane_frame"):
        model_config({**SMALL_MODEL, "lane_frame": "world"})


def test_lane_local_is_the_same_for_a_piece_seen_by_two_targets(synthetic_scenarios, lane_cfg):
    """The featurizer's lane_local rows depend on the piece only; lane_points (target frame) do not."""
    samples = enumerate_samples(synthetic_scenarios[:1], lane_cfg, stride=10)
    ds = SampleDataset(samples, lane_cfg, with_cells=False).prepare()
    by_target = {}
    for i in range(len(ds)):
        item = ds[i]
        by_target.setdefault(int(ds.samples[i].target_id), item)
        if len(by_target) == 2:
            break
    a, b = by_target.values()
    shared = sorted(set(a["lane_piece"].tolist()) & set(b["lane_piece"].tolist()))
    assert shared, "the two targets share no lane piece"
    moved = 0
    for piece in shared:
        ia = a["lane_piece"].tolist().index(piece)
        ib = b["lane_piece"].tolist().index(piece)
        np.testing.assert_allclose(a["lane_local"][ia], b["lane_local"][ib], rtol=0, atol=1e-6)
        moved += not np.allclose(a["lane_points"][ia], b["lane_points"][ib], atol=1e-3)
    assert moved > 0
    # Its first point is the origin, its first tangent +x.
    np.testing.assert_allclose(a["lane_local"][:, 0, :4], np.tile([0, 0, 1, 0], (len(a["lane_piece"]), 1)), atol=1e-6)


def _batch_with_shared_pieces(rng, cfg):
    from test_model import random_item
    p = cfg["lane_points"]
    table = rng.normal(size=(40, p, 5)).astype(np.float32)  # one row per piece of one map
    items = []
    for n, start in ((12, 0), (20, 5), (9, 3)):
        it = random_item(rng, cfg, n_lanes=n, n_agents=4)
        it["lane_piece"] = np.arange(start, start + n)
        it["lane_local"] = table[it["lane_piece"]]
        it["graph"] = 0
        it.pop("cell_geom"), it.pop("cell_pixel")
        items.append(it)
    return collate(items)


def test_each_piece_encoded_once_gives_what_every_row_gives(lane_cfg):
    """With batch["graph"], each (graph, piece) is encoded once; without, every row is: the same
    activations and gradients."""
    torch.manual_seed(0)
    model = GOHOME(lane_cfg)
    batch = _batch_with_shared_pieces(np.random.default_rng(1), lane_cfg)
    plain = {k: v for k, v in batch.items() if k != "graph"}
    calls = []
    hook = model.lane_enc.register_forward_hook(lambda m, i, o: calls.append(i[0].shape[0]))
    a = model.rank(batch)
    b = model.rank(plain)
    hook.remove()
    # 41 lanes in the batch over 25 distinct pieces, plus the padded rows (one per padded sample).
    assert calls[0] < calls[1]
    assert calls[0] == 25 + 1 and calls[1] == 41 + 2  # dedup: the padded rows share one key
    for key in ("lane_enc", "graph1", "graph2", "lane_scores"):
        torch.testing.assert_close(a[key], b[key], rtol=0, atol=1e-6, msg=key)
    params = [p for n, p in model.named_parameters() if n.startswith(("lane_enc", "lane_pose", "lane_join"))]
    ga = torch.autograd.grad(a["lane_scores"][batch["lane_mask"]].sum(), params)
    gb = torch.autograd.grad(b["lane_scores"][batch["lane_mask"]].sum(), params)
    for x, y in zip(ga, gb):
        torch.testing.assert_close(x, y, rtol=1e-5, atol=1e-6)
    assert max(float(g.abs().max()) for g in ga) > 0


def test_pose_reaches_the_scores(lane_cfg):
    """The same lane_local, another pose (lane_points[:, :, 0]): other scores. Without the pose the
    encoding could not tell where a lane is."""
    torch.manual_seed(0)
    model = GOHOME(lane_cfg).eval()
    batch = _batch_with_shared_pieces(np.random.default_rng(2), lane_cfg)
    moved = dict(batch)
    moved["lane_points"] = batch["lane_points"].clone()
    moved["lane_points"][:, :, 0, :2] += 1.5
    with torch.no_grad():
        a, b = model.rank(batch), model.rank(moved)
    assert (a["lane_scores"] - b["lane_scores"])[batch["lane_mask"]].abs().max() > 1e-4
    with pytest.raises(KeyError, match="lane_local"):
        model.rank({k: v for k, v in batch.items() if k != "lane_local"})


def test_the_predictor_encodes_the_map_once_and_predicts_as_the_model_does(tmp_path, synthetic_scenarios, lane_cfg):
    """The Predictor keeps the lane encodings per map (set_map); its heatmap is the Model's, which
    encodes each target's lane_local instead."""
    from gohome_training.export import export_weights, load_weights
    from gohome_training.featurizer import Featurizer, to_core_agents, to_core_lanelets
    torch.manual_seed(0)
    path = tmp_path / "lane.safetensors"
    export_weights(GOHOME(lane_cfg), str(path))
    assert load_weights(str(path)).cfg["lane_frame"] == "lane"  # the file keeps it
    sc = synthetic_scenarios[0]
    sample = enumerate_samples([sc], lane_cfg, stride=10)[0]
    pred = _core.Predictor([str(path)])
    pred.set_map(to_core_lanelets(sc.lanelets))
    opts = _core.PredictOptions()
    opts.min_history = 1
    opts.return_heatmap = True
    p = pred.predict(to_core_agents(sc.tracks), sample.t_now, [sample.target_id], opts)[0]
    assert not p.fallback, p.fallback_reason
    fz = Featurizer(lane_cfg)
    cs = fz.scenario(sc)
    f = fz.core.featurize(cs.graph, cs.agents, cs.index_of[sample.target_id], sample.t_now)
    assert f.lane_local.shape == (f.num_lanes, lane_cfg["lane_points"], 5)
    cm, ws = _core.Model.load(str(path)), _core.Workspace()
    cm.rank(f, ws)
    cm.heatmap(fz.core.raster_cells(cs.graph, f, ws.top_lanes), ws)
    np.testing.assert_allclose(np.asarray(p.heatmap.values), np.asarray(ws.heatmap.values), rtol=0, atol=1e-5)
    with pytest.raises(_core.InputError, match="piece"):
        cm.rank(f, ws, np.zeros((1, lane_cfg["channels"]), np.float32))  # encodings of another map
    target = tmp_path / "target.safetensors"
    export_weights(GOHOME(model_config(dict(SMALL_MODEL))), str(target))
    with pytest.raises(_core.ConfigError, match="lane_frame"):
        _core.Model.load(str(target)).encode_pieces(cs.graph)


def test_the_feature_cache_key_ignores_it(tmp_path):
    from gohome_training.datasets.registry import SourceFile
    from gohome_training.feature_cache import shard_key
    f = tmp_path / "vehicle_tracks_000.csv"
    f.write_text("track_id\n")
    src = SourceFile("interaction", f)
    target = model_config(dict(SMALL_MODEL))
    lane = model_config({**SMALL_MODEL, "lane_frame": "lane"})
    assert shard_key(src, target, 10) == shard_key(src, lane, 10)
    assert shard_key(src, target, 10) != shard_key(src, model_config({**SMALL_MODEL, "lane_points": 12}), 10)
    # A config without the key (checkpoints before it) keys the same shards.
    old = {k: v for k, v in target.items() if k != "lane_frame"}
    assert shard_key(src, old, 10) == shard_key(src, target, 10)


def test_a_short_training_run_moves_the_pose_weights(tmp_path):
    from gohome_training.train import load_config, run
    cfg = load_config(None, [f"out_dir={tmp_path}", "train.batch_size=8", "train.num_workers=0",
                             "train.progress=false", "val_data=null", "eval.max_samples=8",
                             "data=synthetic:scenes=1,seed=3", "train.epochs=1", "train.max_steps=4"])
    cfg["model"] = {**SMALL_MODEL, "lane_frame": "lane"}
    torch.manual_seed(0)
    start = GOHOME(model_config(cfg["model"])).state_dict()
    run(cfg)
    from gohome_training.export import load_checkpoint
    end = load_checkpoint(str(tmp_path / "checkpoint_last.pt"))
    assert end.cfg["lane_frame"] == "lane"
    for name in ("lane_pose.0.weight", "lane_join.weight"):
        assert not torch.equal(start[name], end.state_dict()[name]), name
    lines = [json.loads(x) for x in (tmp_path / "metrics.jsonl").read_text().splitlines()]
    assert lines and all(np.isfinite(x["train/loss"]) for x in lines)
