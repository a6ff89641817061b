"""Mirroring augmentation: a reflected scene must featurize to the reflected features."""
import numpy as np

from gohome_training.featurizer import Featurizer
from gohome_training.data import enumerate_samples
from gohome_training.datasets.augment import MIRROR_SUFFIX, mirror_scenario, with_mirrored


def test_mirror_twice_is_identity(synthetic_scenarios):
    sc = synthetic_scenarios[0]
    back = mirror_scenario(mirror_scenario(sc))
    for a, b in zip(sc.lanelets, back.lanelets):
        np.testing.assert_array_equal(a.centerline, b.centerline)
        assert (a.left_neighbors, a.right_neighbors) == (b.left_neighbors, b.right_neighbors)
    for a, b in zip(sc.tracks, back.tracks):
        np.testing.assert_array_equal(a.xy, b.xy)
        np.testing.assert_array_equal(a.yaw, b.yaw)


def test_mirror_swaps_sides(synthetic_scenarios):
    sc = synthetic_scenarios[0]
    m = mirror_scenario(sc)
    assert m.name == sc.name + MIRROR_SUFFIX
    for a, b in zip(sc.lanelets, m.lanelets):
        assert b.left_neighbors == a.right_neighbors and b.right_neighbors == a.left_neighbors
        if a.left_bound is not None:
            np.testing.assert_array_equal(b.right_bound[:, 1], -a.left_bound[:, 1])
    assert len(with_mirrored([sc])) == 2


def test_mirrored_sample_features_are_reflected(synthetic_scenarios, default_cfg):
    """Independent check through the C++ featurizer: in the target frame, every y-like feature
    flips sign and everything else is unchanged (frames, lanes, neighbours, ground truth)."""
    sc = synthetic_scenarios[0]
    m = mirror_scenario(sc)
    samples = enumerate_samples([sc], default_cfg, stride=20)
    mirrored = {(s.target_id, round(s.t_now, 3)): s for s in enumerate_samples([m], default_cfg, stride=20)}
    assert len(samples) == len(mirrored) > 3
    fz = Featurizer(default_cfg)
    for s in samples[:6]:
        a = fz.featurize(s, with_cells=False)
        b = fz.featurize(mirrored[(s.target_id, round(s.t_now, 3))], with_cells=False)
        flip = np.array([1, -1, 1, -1, 1], dtype=np.float32)   # [x, y, tx, ty, width]
        np.testing.assert_allclose(b["lane_points"], a["lane_points"] * flip, atol=1e-4)
        np.testing.assert_array_equal(b["lane_piece"], a["lane_piece"])
        # left (index 2) and right (index 3) relations exchange
        for ra, rb in ((0, 0), (1, 1), (2, 3), (3, 2)):
            assert sorted(map(tuple, a["relations"][ra])) == sorted(map(tuple, b["relations"][rb]))
        np.testing.assert_allclose(b["gt_future"], a["gt_future"] * [1, -1], atol=1e-4)
        hist = np.tile([1, -1, 1], len(a["target_hist"]) // 3)
        np.testing.assert_allclose(b["target_hist"], a["target_hist"] * hist, atol=1e-5)
        afl = np.array([1, -1, 1, 1, -1, 1], dtype=np.float32)  # [x, y, speed, cos, sin, valid]
        np.testing.assert_allclose(b["agent_feats"], a["agent_feats"] * afl, atol=1e-4)
        np.testing.assert_array_equal(b["lane_positive"], a["lane_positive"])
        np.testing.assert_allclose(b["frame"], a["frame"] * [1, -1, -1], atol=1e-9)


def test_cut_target_history_clears_only_the_targets_older_steps(small_dataset, small_cfg):
    """On a collated batch (agent_feats (B, A, Th, 6), target_hist (B, Th*3)): item i keeps the
    last keep_i steps of agent 0 and target_hist, and every other value is untouched. That the
    result equals the features of a younger track is the C++ test
    Featurizer.KeepRecentTargetStatesEqualsAYoungerTrack."""
    import pytest
    import torch
    from gohome_training import _core
    from gohome_training.data import collate
    from gohome_training.datasets.augment import cut_target_history

    from gohome_training.featurizer import to_core_config

    batch = collate([small_dataset[i] for i in range(6)])
    fz = _core.Featurizer(to_core_config(small_cfg))
    th = fz.config.hist_steps
    before = {k: batch[k].clone() for k in ("agent_feats", "target_hist")}
    assert torch.all(before["target_hist"].view(6, th, 3)[:, :, 2] == 1)  # full histories to cut
    n = cut_target_history(batch, fz, 1.0, np.random.default_rng(3))
    assert n == 6
    af, hist = batch["agent_feats"], batch["target_hist"].view(6, th, 3)
    for i in range(6):
        keep = int(hist[i, :, 2].sum())
        assert 1 <= keep < th
        assert torch.all(af[i, 0, :th - keep] == 0) and torch.all(hist[i, :th - keep] == 0)
        assert torch.equal(af[i, 0, th - keep:], before["agent_feats"][i, 0, th - keep:])
        assert torch.equal(hist[i, th - keep:], before["target_hist"].view(6, th, 3)[i, th - keep:])
    assert torch.equal(af[:, 1:], before["agent_feats"][:, 1:])
    # The same generator state cuts the same windows; share 0 cuts none.
    again = collate([small_dataset[i] for i in range(6)])
    cut_target_history(again, fz, 1.0, np.random.default_rng(3))
    assert torch.equal(again["agent_feats"], af)
    untouched = collate([small_dataset[i] for i in range(6)])
    assert cut_target_history(untouched, fz, 0.0, np.random.default_rng(3)) == 0
    assert torch.equal(untouched["agent_feats"], before["agent_feats"])
    # Layouts it cannot cut in place are refused, not copied and silently dropped.
    with pytest.raises(_core.InputError, match="float32"):
        fz.keep_recent_target_states(before["agent_feats"].double().numpy(), before["target_hist"].numpy(), [th] * 6)
    with pytest.raises(_core.InputError, match="batch"):
        fz.keep_recent_target_states(before["agent_feats"].numpy(), before["target_hist"].numpy(), [th] * 5)
    with pytest.raises(_core.InputError, match="outside"):
        fz.keep_recent_target_states(before["agent_feats"].numpy(), before["target_hist"].numpy(), [0] * 6)
