import numpy as np
import torch

from gohome_training.data import SampleDataset, collate, enumerate_samples, load_source


def test_synthetic_samples_and_features(small_dataset, small_cfg):
    assert len(small_dataset) >= 20
    item = small_dataset[0]
    nl = len(item["lane_piece"])
    hw = int(small_cfg["raster_length"] / small_cfg["raster_resolution"] + 0.5) * int(
        small_cfg["raster_width"] / small_cfg["raster_resolution"] + 0.5)
    assert item["lane_points"].shape == (nl, small_cfg["lane_points"], 5)
    assert item["cell_geom"].shape == (nl, hw, 6) and item["cell_pixel"].shape == (nl, hw)
    assert item["gt_future"].shape == (small_cfg["future_steps"], 2)
    # Target frame: the target is at the origin heading +x, so its last history step is (0, 0).
    assert np.allclose(item["target_hist"][-3:], [0.0, 0.0, 1.0], atol=1e-6)
    # Ground-truth end point: its pixel is the featurizer's and some lane holds it on most samples.
    with_pos = sum(bool(small_dataset[i]["lane_positive"].any()) for i in range(len(small_dataset)))
    assert with_pos >= 0.8 * len(small_dataset)


def test_epoch_two_does_not_featurize(small_dataset):
    calls = small_dataset.featurize_calls
    loader = torch.utils.data.DataLoader(small_dataset, batch_size=8, collate_fn=collate)
    for _ in range(2):
        for _ in loader:
            pass
    assert small_dataset.featurize_calls == calls


def test_collate_offsets_relations(small_dataset):
    items = [small_dataset[0], small_dataset[1]]
    batch = collate(items)
    n_lanes = batch["lane_mask"].shape[1]
    for r in range(4):
        e0 = torch.as_tensor(items[0]["relations"][r]).reshape(-1, 2).t()
        e1 = torch.as_tensor(items[1]["relations"][r]).reshape(-1, 2).t() + n_lanes
        assert torch.equal(batch["edges"][r], torch.cat([e0, e1], dim=1))
    assert batch["lane_mask"].sum().item() == len(items[0]["lane_piece"]) + len(items[1]["lane_piece"])
    assert (batch["cell_pixel"][~batch["lane_mask"]] == -1).all()


def test_unknown_source_is_a_clear_error():
    import pytest
    with pytest.raises(ValueError, match="unknown data source 'nosuch'"):
        load_source("nosuch:x")
