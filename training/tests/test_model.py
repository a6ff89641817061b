import json

import numpy as np
import torch

from gohome_training.data import collate
from gohome_training.modules.gohome import GOHOME, raster_cols, raster_rows


def random_item(rng, cfg, n_lanes, n_agents):
    p, th = cfg["lane_points"], cfg["hist_steps"]
    hw = raster_rows(cfg) * raster_cols(cfg)
    rel = []
    for _ in range(4):
        e = rng.integers(0, n_lanes, size=(2 * n_lanes, 2))
        rel.append(e[e[:, 0] != e[:, 1]].astype(np.int64))
    pixels = cfg["heatmap_rows"] * cfg["heatmap_cols"]
    # cells cluster around the centre so that lanes overlap (the image connection averages)
    pix = rng.integers(pixels // 2 - 3000, pixels // 2 + 3000, size=(n_lanes, hw))
    pix[rng.random((n_lanes, hw)) < 0.1] = -1
    return dict(
        lane_points=rng.normal(size=(n_lanes, p, 5)).astype(np.float32),
        lane_piece=np.arange(n_lanes), relations=rel,
        agent_feats=rng.normal(size=(n_agents, th, 6)).astype(np.float32),
        agent_ids=np.arange(n_agents), target_hist=rng.normal(size=3 * th).astype(np.float32),
        frame=np.zeros(3), gt_future=rng.normal(size=(cfg["future_steps"], 2)).astype(np.float32),
        gt_pixel=np.int64(pixels // 2), lane_positive=rng.random(n_lanes) < 0.2,
        cell_geom=rng.normal(size=(n_lanes, hw, 6)).astype(np.float32),
        cell_pixel=pix.astype(np.int32))


def test_weights_match_the_core_spec(default_cfg):
    from gohome_training import _core
    model = GOHOME(default_cfg)
    ours = {k: tuple(v.shape) for k, v in model.state_dict().items()}
    spec = {name: tuple(shape) for name, shape in _core.expected_tensors(_core.ModelConfig.from_json(
        __import__("json").dumps(default_cfg)))}
    assert ours == spec


def test_forward_shapes_and_padding_invariance(small_cfg):
    torch.manual_seed(0)
    rng = np.random.default_rng(0)
    model = GOHOME(small_cfg).eval()
    a = random_item(rng, small_cfg, n_lanes=12, n_agents=3)
    b = random_item(rng, small_cfg, n_lanes=30, n_agents=7)
    with torch.no_grad():
        alone = model(collate([a]))
        both = model(collate([a, b]))
    k = min(small_cfg["top_k"], 30)
    hw = model.h * model.w
    assert both["heatmap"].shape == (2, small_cfg["heatmap_rows"] * small_cfg["heatmap_cols"])
    assert both["lane_scores"].shape == (2, 30)
    assert both["top_lanes"].shape == (2, k)
    assert both["cell_prob"].shape == (2, k, hw)
    assert both["agents"].shape == (2, 7, small_cfg["channels"])
    # Padding (lanes 12..29, agents 3..6 of sample a) changes nothing.
    torch.testing.assert_close(both["lane_scores"][0, :12], alone["lane_scores"][0], rtol=0, atol=1e-6)
    torch.testing.assert_close(both["agents"][0, :3], alone["agents"][0], rtol=0, atol=1e-6)
    assert torch.equal(both["top_lanes"][0, :alone["top_lanes"].shape[1]], alone["top_lanes"][0])
    torch.testing.assert_close(both["heatmap"][0], alone["heatmap"][0], rtol=0, atol=1e-6)
    assert both["heatmap"].min() >= 0 and both["heatmap"].max() <= 1
    assert (both["heatmap"][0] > 0).any() and (both["heatmap"][1] > 0).any()
    # Top-k is sorted by descending score.
    s = both["lane_scores"][1][both["top_lanes"][1]]
    assert (s[:-1] >= s[1:]).all()


def test_top_k_ties_go_to_lower_index(small_cfg):
    model = GOHOME(small_cfg)
    scores = torch.tensor([[0.5, 0.7, 0.5, 0.7, 0.1]])
    mask = torch.tensor([[True, True, True, True, False]])
    model.top_k = 5
    top = model.select_top_lanes(scores, mask)
    assert top.tolist() == [[1, 3, 0, 2, -1]]
    # A priority (training) pulls the ground-truth lane in.
    top = model.select_top_lanes(scores, mask, torch.tensor([[0, 0, 2.0, 0, 0]]))
    assert top.tolist() == [[2, 1, 3, 0, -1]]


def test_completion_ends_at_the_end_point(small_cfg):
    model = GOHOME(small_cfg)
    ends = torch.tensor([[[3.0, -1.5], [10.0, 2.0]]])
    traj = model.complete(torch.zeros(1, 3 * small_cfg["hist_steps"]), ends)
    assert traj.shape == (1, 2, small_cfg["future_steps"], 2)
    torch.testing.assert_close(traj[0, :, -1], ends[0])


def test_ugru_equals_the_grucell_recurrence():
    """The UGRU (input gates precomputed for all steps) against the spec's step loop written with
    nn.GRUCell: states and parameter gradients."""
    from gohome_training.layers import UGRU
    torch.manual_seed(0)
    ugru = UGRU(16)
    x = torch.randn(37, 7, 16, requires_grad=True)

    def reference(x):
        h = x.new_zeros(x.shape[0], 16)
        back = [None] * x.shape[1]
        for t in range(x.shape[1] - 1, -1, -1):
            h = ugru.bwd(x[:, t], h)
            back[t] = h
        f = x.new_zeros(x.shape[0], 16)
        for t in range(x.shape[1]):
            f = ugru.fwd(torch.cat([x[:, t], back[t]], dim=-1), f)
        return f

    ours, ref = ugru(x), reference(x)
    torch.testing.assert_close(ours, ref, rtol=0, atol=1e-6)
    g = torch.randn_like(ref)
    params = [x] + list(ugru.parameters())
    for a, b in zip(torch.autograd.grad(ours, params, g), torch.autograd.grad(ref, params, g)):
        torch.testing.assert_close(a, b, rtol=1e-5, atol=1e-6)


def test_packed_lanes_give_every_row_the_unpacked_value(small_cfg):
    """The encoders run on the valid rows plus one padded row per sample; every row of the
    padded batch, padding included, still holds what running the encoder on it gives."""
    torch.manual_seed(0)
    rng = np.random.default_rng(1)
    model = GOHOME(small_cfg).eval()
    sizes = ((5, 2), (17, 6), (11, 1))  # (lanes, agents): padding in both
    batch = collate([random_item(rng, small_cfg, n_lanes=n, n_agents=a) for n, a in sizes])
    with torch.no_grad():
        out = model(batch)
        lanes = batch["lane_points"].reshape(-1, *batch["lane_points"].shape[2:])
        agents = batch["agent_feats"].reshape(-1, *batch["agent_feats"].shape[2:])
        lane_enc = model.lane_enc(lanes).view_as(out["lane_enc"])
        agent_enc = model.traj_enc(agents).view_as(out["agent_enc"])
        graph1 = model.graph1(lane_enc.reshape(-1, lane_enc.shape[-1]), batch["edges"])
    torch.testing.assert_close(out["lane_enc"], lane_enc, rtol=0, atol=1e-6)
    torch.testing.assert_close(out["agent_enc"], agent_enc, rtol=0, atol=1e-6)
    torch.testing.assert_close(out["graph1"], graph1.view_as(out["graph1"]), rtol=0, atol=1e-6)
    assert not torch.equal(out["lane_enc"][0, 5], out["lane_enc"][0, 0])  # padding is not a copy


def test_python_constants_are_the_cores():
    """Facts the C++ core owns reach Python through the bindings: if one were restated in Python
    and drifted, this fails."""
    from gohome_training import _core
    from gohome_training.datasets import samples
    from gohome_training.layers import graph
    from gohome_training.modules import gohome

    assert samples.TIME_TOL == _core.TIME_MATCH_TOLERANCE == 1e-3
    assert graph.RELATIONS == tuple(_core.RELATION_NAMES) == ("pred", "succ", "left", "right")
    assert len(graph.RELATIONS) == _core.NUM_RELATIONS
    assert (gohome.LANE_POINT_DIM, gohome.AGENT_STEP_DIM, gohome.TARGET_STEP_DIM, gohome.CELL_GEOM_DIM) == (
        _core.LANE_POINT_DIM, _core.AGENT_STEP_DIM, _core.TARGET_STEP_DIM, _core.CELL_GEOM_DIM)
    cfg = dict(json.loads(_core.ModelConfig().to_json()))
    model = gohome.GOHOME(cfg)
    core_cfg = _core.ModelConfig.from_json(json.dumps(cfg))
    assert model.grid == _core.HeatmapGeometry.from_config(core_cfg)
    assert (model.h, model.w) == (core_cfg.raster_rows, core_cfg.raster_cols)
    # The torch model's weight names are the core's expected tensors, shapes included.
    expected = {name: list(shape) for name, shape in _core.expected_tensors(core_cfg)}
    assert {k: list(v.shape) for k, v in model.state_dict().items()} == expected
