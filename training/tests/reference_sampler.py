"""An independent numpy implementation of the greedy sampler, written from docs/architecture.md,
used only to check the C++ GreedySampler that every production path calls."""
from typing import List

import numpy as np

from gohome_training._core import HeatmapGeometry


def reference_greedy_sample(heatmap: np.ndarray, grid: HeatmapGeometry, k: int, radius: float,
                            mean_shift_steps: int = 0) -> List[dict]:
    """The MissRate greedy sampler of the spec, in numpy (an independent reference for tests only).

    heatmap: (rows*cols,) values. Candidates are the pixels non-zero at the start; a candidate's
    score is the current heatmap mass over pixel centres within `radius` (inclusive). Then each
    pick takes `mean_shift_steps` steps to the heatmap-weighted mean of the positive pixels' centres
    within `radius`. Returns at most k dicts {x, y, mass, probability, index} (index: the pick).
    """
    img = np.asarray(heatmap, dtype=np.float64).reshape(grid.rows, grid.cols).copy()
    candidate = img != 0
    reach = int(np.floor(radius / grid.resolution))
    offsets = [(dr, dc) for dr in range(-reach, reach + 1) for dc in range(-reach, reach + 1)
               if (dr * dr + dc * dc) * grid.resolution ** 2 <= radius * radius + 1e-12]

    def disk_sum(src: np.ndarray) -> np.ndarray:
        out = np.zeros_like(src)
        for dr, dc in offsets:
            r0, r1 = max(0, -dr), min(grid.rows, grid.rows - dr)
            c0, c1 = max(0, -dc), min(grid.cols, grid.cols - dc)
            out[r0:r1, c0:c1] += src[r0 + dr:r1 + dr, c0 + dc:c1 + dc]
        return out

    picked = []
    for _ in range(k):
        score = np.where(candidate, disk_sum(img), -np.inf)
        idx = int(np.argmax(score))
        if not np.isfinite(score.flat[idx]) or score.flat[idx] <= 0:
            break
        row, col = divmod(idx, grid.cols)
        cx, cy = grid.center(idx)
        picked.append(dict(index=idx, x=float(cx), y=float(cy), mass=float(score.flat[idx])))
        for dr, dc in offsets:
            rr, cc = row + dr, col + dc
            if 0 <= rr < grid.rows and 0 <= cc < grid.cols:
                img[rr, cc] = 0
    total = sum(p["mass"] for p in picked)
    for p in picked:
        p["probability"] = p["mass"] / total
    values = np.asarray(heatmap, dtype=np.float64).reshape(-1)
    centres = grid.centers().astype(np.float64)
    positive = values > 0
    for p in picked:
        for _ in range(mean_shift_steps):
            d2 = ((centres[:, 0] - p["x"]) ** 2 + (centres[:, 1] - p["y"]) ** 2) / grid.resolution ** 2
            w = np.where(positive & (d2 <= (radius / grid.resolution) ** 2 + 1e-9), values, 0.0)
            if w.sum() <= 0:
                break
            p["x"], p["y"] = float(w @ centres[:, 0] / w.sum()), float(w @ centres[:, 1] / w.sum())
    return picked
