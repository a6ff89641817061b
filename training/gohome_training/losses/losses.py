"""Losses.

Heatmap target (choice, the paper says only "a Gaussian centered around the ground truth"):
Y_p = exp(-|c_p - c_gt|^2 / (2 sigma^2)) where c_p is pixel p's centre and c_gt the centre of the
pixel containing the ground-truth end point, so that this pixel is exactly 1 (the positive of
Eq. 1). sigma defaults to 1.0 m (2 pixels at 0.5 m); `loss.heatmap_sigma` in the training config.
A ground truth outside the heatmap gives Y = 0 everywhere.

Focal loss (Eq. 1): L = -1/P sum_p (Y_p - Yhat_p)^2 f(Y_p, Yhat_p), f = log(Yhat) if Y = 1,
(1 - Y)^4 log(1 - Yhat) otherwise, P = H*W pixels, averaged over the batch. Yhat is clamped to
[eps, 1 - eps] so that pixels no lane raster reaches (Yhat = 0) stay finite.
Training computes it sparsely (focal_loss_sparse, same value): a pixel with Y = 0 and Yhat = 0
contributes the constant eps^2 log(1 - eps) and no gradient, so only the heatmap support and the
pixels where the float32 Gaussian is non-zero (a window around the ground truth) are evaluated.

Heatmap loss reduction (`loss.heatmap_reduction`): `pixel_mean` is Eq. 1 as written (1/P, P = H*W).
Its gradient is then about 1/P of a per-pixel term: measured on the 10-location model
(docs/training.md, "The heatmap loss's share of the gradient"), the lane BCE at weight 1e-2 gave
the shared encoders 13 to 27 times the heatmap loss's gradient, so the auxiliary loss drove them
(the heatmap heads' gradients were 3e-8 to 5e-7 an element, 3 to 50 times Adam's eps of 1e-8).
`sample_sum` sums over each sample's pixels instead (CenterNet's focal loss, which Eq. 1 follows,
divides by the number of objects, here one per sample): the same minimum, P times the gradient.
The `heatmap` value logged stays the pixel mean either way, so runs compare.

Lane BCE: positives are the kept lanes whose piece polygon contains the ground-truth end point
(LaneGraph.pieces_containing), mean over valid lanes, weight 1e-2 (paper).

Trajectory completion: smooth L1 (beta 1 m) in metres between the completed trajectory from the
ground-truth end point and the ground-truth future, mean over points and coordinates.
"""
from __future__ import annotations

import math
from typing import Dict, Mapping, Tuple

import torch
import torch.nn.functional as F

from .. import _core

DEFAULT_HEATMAP_SIGMA = 1.0  # metres
FOCAL_EPS = 1e-6
# exp(-x) is exactly 0 in float32 for x > 103.98 (half the smallest subnormal); a margin on top.
GAUSSIAN_ZERO_EXPONENT = 105.0


def gaussian_target(gt_pixel: torch.Tensor, grid: _core.HeatmapGeometry, sigma: float,
                    centers: torch.Tensor) -> torch.Tensor:
    """gt_pixel (B,) int64 flat index (-1 outside); centers (P, 2). Returns Y (B, P)."""
    row = gt_pixel.clamp(min=0) // grid.cols
    col = gt_pixel.clamp(min=0) % grid.cols
    gx = grid.origin_x + (col.to(centers.dtype) + 0.5) * grid.resolution
    gy = grid.origin_y + (row.to(centers.dtype) + 0.5) * grid.resolution
    d2 = (centers[None, :, 0] - gx[:, None]) ** 2 + (centers[None, :, 1] - gy[:, None]) ** 2
    y = torch.exp(-d2 / (2.0 * sigma * sigma))
    y = torch.where(gt_pixel[:, None] >= 0, y, torch.zeros_like(y))
    # Exactly 1 at the ground-truth pixel (exp(0) is 1, but keep it explicit).
    y = y.scatter(1, gt_pixel.clamp(min=0)[:, None],
                  (gt_pixel[:, None] >= 0).to(y.dtype))
    return y


def gaussian_window(gt_pixel: torch.Tensor, grid: _core.HeatmapGeometry, sigma: float,
                    centers: torch.Tensor) -> Tuple[torch.Tensor, torch.Tensor]:
    """The pixels where gaussian_target can be non-zero, with its values there (the same float32
    arithmetic, so the same numbers). Returns flat indices sample*P + pixel (ascending) and Y."""
    # Outside the window a pixel is >= (radius + 1) cells away along a row or a column.
    reach = sigma * math.sqrt(2.0 * GAUSSIAN_ZERO_EXPONENT) / grid.resolution
    radius = max(0, math.ceil(reach) - 1)
    offsets = torch.arange(-radius, radius + 1, device=gt_pixel.device)
    inside = gt_pixel >= 0
    samples = inside.nonzero().squeeze(1)
    gt = gt_pixel[samples]
    rows = (gt // grid.cols)[:, None] + offsets  # (S, 2r+1)
    cols = (gt % grid.cols)[:, None] + offsets
    ok = (((rows >= 0) & (rows < grid.rows))[:, :, None]
          & ((cols >= 0) & (cols < grid.cols))[:, None, :])
    pixel = rows[:, :, None] * grid.cols + cols[:, None, :]  # (S, 2r+1, 2r+1), row-major
    sample = samples[:, None, None].expand_as(pixel)[ok]
    pixel = pixel[ok]
    gt_of = gt_pixel[sample]
    gx = grid.origin_x + ((gt_of % grid.cols).to(centers.dtype) + 0.5) * grid.resolution
    gy = grid.origin_y + ((gt_of // grid.cols).to(centers.dtype) + 0.5) * grid.resolution
    c = centers[pixel]
    d2 = (c[:, 0] - gx) ** 2 + (c[:, 1] - gy) ** 2
    y = torch.exp(-d2 / (2.0 * sigma * sigma))
    y = torch.where(pixel == gt_of, torch.ones_like(y), y)
    return sample * grid.pixels + pixel, y


def _focal_terms(pred: torch.Tensor, target: torch.Tensor, eps: float) -> torch.Tensor:
    """Per-pixel (Y - Yhat)^2 f(Y, Yhat) of Eq. 1 (not negated)."""
    p = pred.clamp(eps, 1.0 - eps)
    positive = target >= 1.0
    f = torch.where(positive, torch.log(p), (1.0 - target) ** 4 * torch.log(1.0 - p))
    return (target - p) ** 2 * f


def focal_loss(pred: torch.Tensor, target: torch.Tensor, eps: float = FOCAL_EPS) -> torch.Tensor:
    """Eq. 1 of the paper. pred, target (B, P); returns the batch mean of the per-sample loss."""
    return -(_focal_terms(pred, target, eps).sum(dim=1) / pred.shape[1]).mean()


def focal_loss_sparse(index: torch.Tensor, values: torch.Tensor, target_index: torch.Tensor,
                      target_values: torch.Tensor, batch: int, pixels: int,
                      eps: float = FOCAL_EPS) -> torch.Tensor:
    """focal_loss of the dense heatmap (values at index, 0 elsewhere) against the dense target
    (target_values at target_index, 0 elsewhere), without building either.

    index, target_index: flat sample*pixels + pixel, each without repeats; index ascending
    (the model's heatmap_index). Every pixel outside both supports has Y = Yhat = 0 and adds the
    same constant term, counted analytically.
    """
    device = values.device
    # Target pixels that the heatmap support also holds.
    pos = torch.searchsorted(index, target_index).clamp(max=max(index.numel() - 1, 0))
    if index.numel():
        hit = index[pos] == target_index
    else:
        hit = torch.zeros_like(target_index, dtype=torch.bool)
    y_on_support = torch.zeros_like(values).index_put((pos[hit],), target_values[hit])
    terms_support = _focal_terms(values, y_on_support, eps)
    terms_target = _focal_terms(torch.zeros_like(target_values[~hit]), target_values[~hit], eps)
    background = _focal_terms(values.new_zeros(1), values.new_zeros(1), eps)[0]

    per_sample = torch.zeros(batch, dtype=values.dtype, device=device)
    per_sample = per_sample.index_add(0, index // pixels, terms_support)
    missed = target_index[~hit] // pixels
    per_sample = per_sample.index_add(0, missed, terms_target)
    touched = torch.zeros(batch, dtype=values.dtype, device=device)
    touched = touched.index_add(0, index // pixels, torch.ones_like(values))
    touched = touched.index_add(0, missed, torch.ones_like(terms_target))
    per_sample = per_sample + (pixels - touched) * background
    return -(per_sample / pixels).mean()


def lane_bce(scores: torch.Tensor, positives: torch.Tensor, lane_mask: torch.Tensor) -> torch.Tensor:
    """scores, positives (B, L) in [0, 1]; mean BCE over valid lanes."""
    s = scores.clamp(FOCAL_EPS, 1.0 - FOCAL_EPS)
    bce = F.binary_cross_entropy(s, positives.to(s.dtype), reduction="none")
    m = lane_mask.to(s.dtype)
    return (bce * m).sum() / m.sum().clamp(min=1.0)


def trajectory_loss(pred: torch.Tensor, gt: torch.Tensor) -> torch.Tensor:
    """pred, gt (B, T, 2) metres."""
    return F.smooth_l1_loss(pred, gt, beta=1.0)


HEATMAP_REDUCTIONS = ("pixel_mean", "sample_sum")


class GohomeLoss(torch.nn.Module):
    def __init__(self, grid: _core.HeatmapGeometry, sigma: float = DEFAULT_HEATMAP_SIGMA,
                 lane_weight: float = 1e-2, traj_weight: float = 1.0,
                 heatmap_reduction: str = "pixel_mean"):
        super().__init__()
        if heatmap_reduction not in HEATMAP_REDUCTIONS:
            raise ValueError(f"loss.heatmap_reduction must be one of {sorted(HEATMAP_REDUCTIONS)}, "
                             f"not {heatmap_reduction!r}")
        self.grid = grid
        self.heatmap_scale = float(grid.pixels) if heatmap_reduction == "sample_sum" else 1.0
        self.sigma = float(sigma)
        self.lane_weight = float(lane_weight)
        self.traj_weight = float(traj_weight)
        self.register_buffer("centers", torch.as_tensor(grid.centers(), dtype=torch.float32),
                             persistent=False)

    @classmethod
    def from_config(cls, grid: _core.HeatmapGeometry, lcfg: Mapping) -> "GohomeLoss":
        """From a run config's loss section (heatmap_sigma, lane_weight, traj_weight,
        heatmap_reduction)."""
        return cls(grid, sigma=float(lcfg["heatmap_sigma"]), lane_weight=float(lcfg["lane_weight"]),
                   traj_weight=float(lcfg["traj_weight"]), heatmap_reduction=str(lcfg["heatmap_reduction"]))

    def terms(self, out: Mapping[str, torch.Tensor],
              batch: Mapping[str, torch.Tensor]) -> Dict[str, torch.Tensor]:
        """The heatmap focal loss (pixel mean, Eq. 1) and the lane BCE, unweighted, with their graphs."""
        target_index, target_values = gaussian_window(batch["gt_pixel"], self.grid, self.sigma,
                                                      self.centers)
        heat = focal_loss_sparse(out["heatmap_index"], out["heatmap_values"], target_index,
                                 target_values, batch["gt_pixel"].shape[0], self.grid.pixels)
        lane = lane_bce(out["lane_scores"], batch["lane_positive"], batch["lane_mask"])
        return dict(heatmap=heat, lane=lane)

    def forward(self, out: Mapping[str, torch.Tensor], batch: Mapping[str, torch.Tensor],
                trajectories: torch.Tensor) -> Dict[str, torch.Tensor]:
        """out: model forward; trajectories (B, T, 2) completed from the ground-truth end points."""
        t = self.terms(out, batch)
        heat, lane = t["heatmap"], t["lane"]
        traj = trajectory_loss(trajectories, batch["gt_future"])
        total = self.heatmap_scale * heat + self.lane_weight * lane + self.traj_weight * traj
        return dict(loss=total, heatmap=heat.detach(), lane=lane.detach(), traj=traj.detach())
