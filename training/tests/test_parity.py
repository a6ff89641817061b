"""C++ / torch parity: the exported model run by the Eigen core (through the bindings) must give
what the torch model gives, activation by activation (to localise a failure), on synthetic scenes.

Tolerances (the spec's): heatmap max abs difference < 1e-4, the same top-k lanes, end points within
one heatmap cell, trajectories within 1e-3 m."""
import json

import numpy as np
import pytest
import torch

from gohome_training import _core
from gohome_training.featurizer import Featurizer, to_core_config
from gohome_training.data import SampleDataset, collate, enumerate_samples, load_source
from gohome_training.export import (export_weights, golden_sample, scenario_from_record,
                                    torch_reference, write_golden)
from gohome_training.modules.gohome import GOHOME, greedy_sample
from reference_sampler import reference_greedy_sample
from gohome_training.train import TrainStep
from gohome_training.losses import GohomeLoss

ACTIVATIONS = ("lane_enc", "graph1", "agent_enc", "agents", "graph2", "lane_scores")
CELL_ACTIVATIONS = ("cell_geom", "cell_feats", "cell_prob")
ACT_TOL = 1e-4
REPORT = {}


def cpp_run(model_path, featurizer: Featurizer, sample, per_map: bool = False):
    cm = _core.Model.load(str(model_path))
    cs = featurizer.scenario(sample.scenario)
    f = featurizer.core.featurize(cs.graph, cs.agents, cs.index_of[sample.target_id], sample.t_now)
    # The Predictor's straight line: rank, the raster cells of the top-k, heatmap. per_map: the
    # lane encodings of lane_frame "lane" computed once for the map (as the Predictor does).
    ws = _core.Workspace()
    cm.rank(f, ws, cm.encode_pieces(cs.graph) if per_map else None)
    cells = featurizer.core.raster_cells(cs.graph, f, ws.top_lanes)
    cm.heatmap(cells, ws)
    out = cm.activations(f, ws)
    out["cell_geom"], out["cell_pixel"] = cells.geom, cells.pixel
    sampler = _core.GreedySampler(cm.config.sampler_radius, cm.config.sampler_mean_shift_steps)
    ends = sampler.sample(ws.heatmap, cm.config.num_modes)
    out["ends"] = ends
    out["trajectories"] = np.stack(cm.complete(f, ends)) if ends else np.zeros((0, cm.config.future_steps, 2))
    return out, f


def compare(model: GOHOME, path, featurizer, sample, label, per_map: bool = False):
    ref = torch_reference(model, featurizer, sample)
    cpp, f = cpp_run(path, featurizer, sample, per_map)
    diffs = {}
    for name in ACTIVATIONS:
        a, b = ref["activations"][name], cpp[name].reshape(ref["activations"][name].shape)
        diffs[name] = float(np.abs(a - b).max()) if a.size else 0.0
    # The same lanes in the same order first: the cell tensors are only comparable then.
    assert ref["activations"]["top_lanes"].tolist() == cpp["top_lanes"].tolist(), (label, diffs)
    for name in CELL_ACTIVATIONS:
        a = ref["activations"][name].reshape(-1)
        b = cpp[name].reshape(-1)
        diffs[name] = float(np.abs(a - b).max()) if a.size else 0.0
    assert np.array_equal(ref["activations"]["cell_pixel"], cpp["cell_pixel"]), label
    diffs["heatmap"] = float(np.abs(ref["heatmap"] - cpp["heatmap"]).max())
    assert np.array_equal(np.flatnonzero(ref["heatmap"]), cpp["heatmap_support"]), label
    # End points: C++ sampler on the C++ heatmap vs numpy sampler on the torch heatmap.
    res = model.grid.resolution
    t_ends = np.array([[e["x"], e["y"]] for e in ref["end_points"]])
    c_ends = np.array([[e.x, e.y] for e in cpp["ends"]])
    assert t_ends.shape == c_ends.shape, label
    diffs["end_points"] = float(np.abs(t_ends - c_ends).max()) if len(t_ends) else 0.0
    # Trajectories of the same end points.
    with torch.no_grad():
        batch = collate([ref["features"]])
        t_traj = model.complete(batch["target_hist"], torch.tensor(c_ends, dtype=torch.float32)[None])[0].numpy()
    diffs["trajectories_m"] = float(np.abs(t_traj - cpp["trajectories"]).max()) if len(c_ends) else 0.0
    REPORT[label] = diffs
    print(label, json.dumps(diffs))
    for name in ACTIVATIONS + CELL_ACTIVATIONS:
        assert diffs[name] < ACT_TOL, (label, name, diffs)
    assert diffs["heatmap"] < 1e-4, (label, diffs)
    assert diffs["end_points"] <= res + 1e-9, (label, diffs)
    assert diffs["trajectories_m"] < 1e-3, (label, diffs)
    return diffs


@pytest.fixture(scope="module")
def parity_samples(default_cfg):
    scenarios = load_source("synthetic:scenes=3,seed=11,layouts=intersection4/roundabout/merge")
    ds = SampleDataset(enumerate_samples(scenarios, default_cfg, stride=25), default_cfg).prepare()
    # one sample per scenario, the first one
    picked, seen = [], set()
    for s in ds.samples:
        if s.scenario.name not in seen:
            seen.add(s.scenario.name)
            picked.append(s)
    return ds, picked


def exported_random_model(tmp_path, cfg, seed: int, name: str):
    """A torch-initialised GOHOME of cfg (eval mode), its exported weights and a Featurizer."""
    torch.manual_seed(seed)
    model = GOHOME(cfg).eval()
    path = tmp_path / f"{name}.safetensors"
    export_weights(model, str(path))
    return model, path, Featurizer(cfg)


def test_parity_random_init(tmp_path, default_cfg, parity_samples):
    _, picked = parity_samples
    model, path, featurizer = exported_random_model(tmp_path, default_cfg, 0, "random")
    for s in picked:
        compare(model, path, featurizer, s, f"random/{s.sample_id}")


def test_parity_lane_frame(tmp_path, default_cfg, parity_samples):
    """lane_frame "lane": torch against the core, per target (lane_local) and with the lane
    encodings computed once per map (encode_pieces, the Predictor's path)."""
    from gohome_training.featurizer import model_config
    _, picked = parity_samples
    model, path, featurizer = exported_random_model(tmp_path, model_config({"lane_frame": "lane"}), 1, "lane")
    for s in picked:
        compare(model, path, featurizer, s, f"lane/{s.sample_id}")
        compare(model, path, featurizer, s, f"lane-per-map/{s.sample_id}", per_map=True)


@pytest.mark.slow
def test_parity_after_training_steps(tmp_path, default_cfg, parity_samples):
    ds, picked = parity_samples
    torch.manual_seed(0)
    model = GOHOME(default_cfg)
    step = TrainStep(model, GohomeLoss(model.grid), force_positive_lanes=True)
    opt = torch.optim.Adam(model.parameters(), lr=1e-3)
    loader = torch.utils.data.DataLoader(ds, batch_size=8, shuffle=True, collate_fn=collate,
                                         generator=torch.Generator().manual_seed(0))
    for i, batch in zip(range(5), loader):
        losses, _ = step(batch)
        opt.zero_grad()
        losses["loss"].backward()
        opt.step()
    model.eval()
    path = tmp_path / "trained.safetensors"
    export_weights(model, str(path))
    featurizer = Featurizer(default_cfg)
    for s in picked:
        compare(model, path, featurizer, s, f"trained/{s.sample_id}")


def test_numpy_sampler_matches_cpp_sampler(default_cfg, parity_samples):
    _, picked = parity_samples
    torch.manual_seed(0)
    model = GOHOME(default_cfg).eval()
    ref = torch_reference(model, Featurizer(default_cfg), picked[0])
    heat = ref["heatmap"].astype(np.float32)
    geo = _core.HeatmapGeometry.from_config(to_core_config(default_cfg))
    radius = default_cfg["sampler_radius"]
    cpp = _core.GreedySampler(radius).sample(_core.Heatmap.from_dense(geo, heat), 6)
    ours = reference_greedy_sample(heat, model.grid, 6, radius)
    assert [(e.x, e.y) for e in cpp] == [(e["x"], e["y"]) for e in ours]
    np.testing.assert_allclose([e.probability for e in cpp], [e["probability"] for e in ours], rtol=1e-5)
    moved = _core.GreedySampler(radius, 2).sample(_core.Heatmap.from_dense(geo, heat), 6)
    ours_moved = reference_greedy_sample(heat, model.grid, 6, radius, mean_shift_steps=2)
    np.testing.assert_allclose([(e.x, e.y) for e in moved], [(e["x"], e["y"]) for e in ours_moved], atol=1e-6)
    # The steps move the points (else this checks nothing) and keep the picks' probabilities.
    assert max(abs(a.x - b.x) + abs(a.y - b.y) for a, b in zip(moved, cpp)) > 0.05
    np.testing.assert_allclose([e.probability for e in moved], [e.probability for e in cpp], rtol=1e-12)


def test_golden_file_replays_in_the_core(tmp_path, default_cfg):
    torch.manual_seed(2)
    model = GOHOME(default_cfg).eval()
    weights = tmp_path / "g.safetensors"
    export_weights(model, str(weights))
    scenario, sample = golden_sample("synthetic:scenes=1,seed=0,layouts=intersection4", default_cfg)
    golden = tmp_path / "g.golden.json"
    write_golden(model, str(weights), str(golden), scenario, sample)
    g = json.loads(golden.read_text())
    # Rebuild everything from the file alone.
    replay = scenario_from_record(g["scene"])
    from gohome_training.datasets.scene import Sample
    s = Sample(replay, g["target_id"], g["t_now"], "golden")
    cfg = json.loads(_core.WeightsFile.load(str(tmp_path / g["weights"])).config.to_json())
    featurizer = Featurizer(cfg)
    cpp, f = cpp_run(tmp_path / g["weights"], featurizer, s)
    np.testing.assert_allclose(f.lane_points, np.asarray(g["features"]["lane_points"]), atol=1e-6)
    for name in ACTIVATIONS:
        np.testing.assert_allclose(cpp[name], np.asarray(g["activations"][name], dtype=np.float32),
                                   atol=ACT_TOL, err_msg=name)
    assert cpp["top_lanes"].tolist() == g["activations"]["top_lanes"]
    assert cpp["heatmap_support"].tolist() == g["heatmap"]["support"]
    np.testing.assert_allclose(cpp["heatmap"][g["heatmap"]["support"]], g["heatmap"]["values"], atol=1e-4)
    np.testing.assert_allclose(cpp["trajectories"], np.asarray(g["trajectories"]), atol=1e-3)
