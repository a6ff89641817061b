import math

import pytest
import torch

from gohome_training.losses import focal_loss, gaussian_target, lane_bce
from gohome_training._core import HeatmapGeometry
from gohome_training.resources import config_dir

CONFIGS = config_dir()


def test_focal_loss_three_pixels_by_hand():
    # Y = [1, 0.5, 0], Yhat = [0.8, 0.4, 0.1], P = 3
    #  pixel 0 (Y = 1):   (1-0.8)^2 * log(0.8)                = 0.04 * -0.22314355 = -0.00892574
    #  pixel 1:           (0.5-0.4)^2 * (1-0.5)^4 * log(0.6) = 0.01 * 0.0625 * -0.51082562 = -0.00031927
    #  pixel 2:           (0-0.1)^2 * 1 * log(0.9)           = 0.01 * -0.10536052 = -0.00105361
    #  L = -(sum)/3 = 0.01029862/3 = 0.00343287
    target = torch.tensor([[1.0, 0.5, 0.0]])
    pred = torch.tensor([[0.8, 0.4, 0.1]])
    expected = -(0.04 * math.log(0.8) + 0.01 * 0.0625 * math.log(0.6) + 0.01 * math.log(0.9)) / 3
    assert focal_loss(pred, target).item() == pytest.approx(expected, rel=1e-5)
    assert expected == pytest.approx(0.00343287, abs=1e-7)


def test_focal_loss_lower_for_peaked_than_flat():
    grid = HeatmapGeometry(rows=32, cols=32, resolution=0.5, origin_x=-8.0, origin_y=-8.0)
    centers = torch.as_tensor(grid.centers(), dtype=torch.float32)
    gt = torch.tensor([10 * 32 + 17])
    target = gaussian_target(gt, grid, 1.0, centers)
    assert target[0, gt[0]].item() == 1.0
    assert target.max().item() == 1.0 and (target < 1).sum().item() == grid.pixels - 1
    flat = torch.full_like(target, 0.2)
    peaked = (0.9 * target).clamp(min=1e-3)
    assert focal_loss(peaked, target) < focal_loss(flat, target)
    # A peak at the wrong place is worse than at the right one.
    wrong = (0.9 * gaussian_target(torch.tensor([3 * 32 + 3]), grid, 1.0, centers)).clamp(min=1e-3)
    assert focal_loss(peaked, target) < focal_loss(wrong, target)


def test_gaussian_target_sigma_and_outside():
    grid = HeatmapGeometry(rows=8, cols=8, resolution=0.5, origin_x=-2.0, origin_y=-2.0)
    centers = torch.as_tensor(grid.centers(), dtype=torch.float32)
    y = gaussian_target(torch.tensor([4 * 8 + 4, -1]), grid, 1.0, centers)
    # the pixel two columns away is 1 m from the peak: exp(-1/2)
    assert y[0, 4 * 8 + 6].item() == pytest.approx(math.exp(-0.5), rel=1e-6)
    assert y[1].abs().sum().item() == 0.0


def test_lane_bce_ignores_padding():
    scores = torch.tensor([[0.9, 0.1, 0.5]])
    pos = torch.tensor([[1.0, 0.0, 1.0]])
    mask = torch.tensor([[True, True, False]])
    expected = -(math.log(0.9) + math.log(0.9)) / 2
    assert lane_bce(scores, pos, mask).item() == pytest.approx(expected, rel=1e-5)


# ---- sparse focal loss == dense focal loss ---------------------------------------------------
def _random_sparse_heatmap(gen, batch, pixels, support):
    """Ascending flat indices (sample*pixels + pixel) with values in (0, 1), some near 0 and 1."""
    index = torch.cat([torch.randperm(pixels, generator=gen)[:support].sort().values + i * pixels
                       for i in range(batch)])
    values = torch.rand(index.numel(), generator=gen)
    values[::7] = 1.0 - 1e-8  # clamped to 1 - eps
    values[::11] = 1e-9       # clamped to eps
    return index, values


@pytest.mark.parametrize("sigma", [0.4, 1.0, 2.5])
def test_gaussian_window_holds_the_whole_target(sigma):
    from gohome_training.losses import gaussian_window
    grid = HeatmapGeometry(rows=96, cols=80, resolution=0.5, origin_x=-20.0, origin_y=-24.0)
    centers = torch.as_tensor(grid.centers(), dtype=torch.float32)
    # corners and edges (clipped windows), the middle, and a ground truth outside the heatmap
    gt = torch.tensor([0, grid.cols - 1, grid.pixels - 1, 50 * grid.cols + 40, 3 * grid.cols + 70,
                       -1])
    dense = gaussian_target(gt, grid, sigma, centers)
    index, values = gaussian_window(gt, grid, sigma, centers)
    rebuilt = torch.zeros(gt.numel() * grid.pixels).index_put((index,), values).view_as(dense)
    assert torch.equal(rebuilt, dense)  # bit-identical, and nothing non-zero left outside
    assert index.unique().numel() == index.numel()


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_sparse_focal_loss_equals_dense(seed):
    from gohome_training.losses import focal_loss_sparse, gaussian_window
    gen = torch.Generator().manual_seed(seed)
    grid = HeatmapGeometry(rows=120, cols=100, resolution=0.5, origin_x=-25.0, origin_y=-30.0)
    centers = torch.as_tensor(grid.centers(), dtype=torch.float32)
    b = 5
    index, values = _random_sparse_heatmap(gen, b, grid.pixels, support=3000)
    gt = torch.randint(0, grid.pixels, (b,), generator=gen)
    gt[1] = -1                                        # outside: Y = 0 everywhere
    gt[2] = int(index[2 * 3000 + 5] - 2 * grid.pixels)  # the ground truth pixel in the support
    values = values.requires_grad_(True)
    dense_pred = torch.zeros(b * grid.pixels).index_put((index,), values).view(b, grid.pixels)
    dense = focal_loss(dense_pred, gaussian_target(gt, grid, 1.0, centers))
    t_index, t_values = gaussian_window(gt, grid, 1.0, centers)
    sparse = focal_loss_sparse(index, values, t_index, t_values, b, grid.pixels)
    assert sparse.item() == pytest.approx(dense.item(), rel=1e-5)
    g_dense, = torch.autograd.grad(dense, values)
    g_sparse, = torch.autograd.grad(sparse, values)
    torch.testing.assert_close(g_sparse, g_dense, rtol=1e-5, atol=1e-12)


def test_sparse_focal_loss_empty_heatmap():
    from gohome_training.losses import focal_loss_sparse, gaussian_window
    grid = HeatmapGeometry(rows=64, cols=64, resolution=0.5, origin_x=-16.0, origin_y=-16.0)
    centers = torch.as_tensor(grid.centers(), dtype=torch.float32)
    gt = torch.tensor([1000, -1])
    t_index, t_values = gaussian_window(gt, grid, 1.0, centers)
    empty = torch.zeros(0, dtype=torch.int64)
    sparse = focal_loss_sparse(empty, torch.zeros(0), t_index, t_values, 2, grid.pixels)
    dense = focal_loss(torch.zeros(2, grid.pixels), gaussian_target(gt, grid, 1.0, centers))
    assert sparse.item() == pytest.approx(dense.item(), rel=1e-5)


def test_training_loss_equals_dense_loss_on_the_model(small_cfg):
    """GohomeLoss (sparse) against Eq. 1 on the dense heatmap, value and parameter gradients, on
    random model inputs with the default 384 x 384 heatmap."""
    import numpy as np
    from gohome_training.data import collate
    from gohome_training.losses import GohomeLoss, focal_loss_sparse, gaussian_window
    from gohome_training.modules.gohome import GOHOME
    from test_model import random_item
    torch.manual_seed(0)
    rng = np.random.default_rng(3)
    model = GOHOME(small_cfg)
    items = [random_item(rng, small_cfg, n_lanes=n, n_agents=4) for n in (9, 20, 14)]
    pixels = model.grid.pixels
    items[1]["gt_pixel"] = np.int64(-1)
    items[2]["gt_pixel"] = np.int64(pixels // 2 + 1234)
    batch = collate(items)
    loss_fn = GohomeLoss(model.grid)
    out = model(batch, 2.0 * batch["lane_positive"])
    assert out["heatmap_index"].numel() > 0
    target = gaussian_target(batch["gt_pixel"], model.grid, loss_fn.sigma, loss_fn.centers)
    dense = focal_loss(out["heatmap"], target)
    trained = loss_fn(out, batch, batch["gt_future"])["heatmap"]
    assert trained.item() == pytest.approx(dense.item(), rel=1e-5)
    t_index, t_values = gaussian_window(batch["gt_pixel"], model.grid, loss_fn.sigma,
                                        loss_fn.centers)
    sparse = focal_loss_sparse(out["heatmap_index"], out["heatmap_values"], t_index, t_values,
                               len(items), pixels)
    assert sparse.item() == pytest.approx(dense.item(), rel=1e-5)
    names, params = zip(*model.named_parameters())
    g_sparse = torch.autograd.grad(sparse, params, retain_graph=True, allow_unused=True)
    g_dense = torch.autograd.grad(dense, params, allow_unused=True)
    scale = max(g.abs().max().item() for g in g_dense if g is not None)
    assert scale > 0
    for name, gs, gd in zip(names, g_sparse, g_dense):
        if gd is None:
            assert gs is None, name
            continue
        torch.testing.assert_close(gs, gd, rtol=1e-5, atol=1e-6 * scale, msg=name)


def test_sample_sum_reduction_scales_the_heatmap_term_only(small_cfg):
    """loss.heatmap_reduction=sample_sum: the total's heatmap term is P times the pixel mean (the
    logged `heatmap` stays the pixel mean), the lane and trajectory terms are unchanged, and the
    heatmap head's gradient is P times pixel_mean's. An unknown reduction is refused."""
    import numpy as np
    from gohome_training.data import collate
    from gohome_training.losses import GohomeLoss
    from gohome_training.modules.gohome import GOHOME
    from test_model import random_item
    torch.manual_seed(0)
    rng = np.random.default_rng(4)
    model = GOHOME(small_cfg)
    batch = collate([random_item(rng, small_cfg, n_lanes=n, n_agents=3) for n in (8, 13)])
    out = model(batch, 2.0 * batch["lane_positive"])
    traj = batch["gt_future"] + 0.5
    mean = GohomeLoss(model.grid)(out, batch, traj)
    summed = GohomeLoss(model.grid, heatmap_reduction="sample_sum")(out, batch, traj)
    pixels = model.grid.pixels
    for key in ("heatmap", "lane", "traj"):
        assert summed[key].item() == pytest.approx(mean[key].item(), rel=1e-6), key
    rest = 1e-2 * mean["lane"] + mean["traj"]
    assert mean["loss"].item() == pytest.approx((mean["heatmap"] + rest).item(), rel=1e-5)
    assert summed["loss"].item() == pytest.approx((pixels * mean["heatmap"] + rest).item(), rel=1e-5)
    head = model.cell_out.weight  # reached by the heatmap term only
    g_mean, = torch.autograd.grad(mean["loss"], head, retain_graph=True)
    g_sum, = torch.autograd.grad(summed["loss"], head)
    assert g_mean.abs().max() > 0
    torch.testing.assert_close(g_sum, pixels * g_mean, rtol=1e-4, atol=0.0)
    with pytest.raises(ValueError, match="heatmap_reduction"):
        GohomeLoss(model.grid, heatmap_reduction="mean")


def test_from_config_reads_each_loss_key(small_cfg):
    """GohomeLoss.from_config takes every weight from the run config's loss section: the shipped
    default (pixel_mean) and the summed config differ in heatmap_scale only, and a changed weight
    is read, not defaulted."""
    from gohome_training.losses import GohomeLoss
    from gohome_training.modules.gohome import GOHOME
    from gohome_training.train import load_config
    grid = GOHOME(small_cfg).grid
    default = GohomeLoss.from_config(grid, load_config(str(CONFIGS / "default.yaml"), [])["loss"])
    summed = GohomeLoss.from_config(grid, load_config(str(CONFIGS / "interaction10_summed.yaml"), [])["loss"])
    assert default.heatmap_scale == 1.0
    assert summed.heatmap_scale == float(grid.pixels)
    for key in ("sigma", "lane_weight", "traj_weight"):
        assert getattr(summed, key) == getattr(default, key), key
    changed = load_config(str(CONFIGS / "default.yaml"), ["loss.lane_weight=0.25", "loss.heatmap_sigma=3.5",
                                                  "loss.traj_weight=2.0"])["loss"]
    loss = GohomeLoss.from_config(grid, changed)
    assert (loss.lane_weight, loss.sigma, loss.traj_weight) == (0.25, 3.5, 2.0)
    with pytest.raises(ValueError, match="heatmap_reduction"):
        GohomeLoss.from_config(grid, {**changed, "heatmap_reduction": "sum"})
