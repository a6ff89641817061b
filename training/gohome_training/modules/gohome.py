"""The GOHOME network in torch, mirroring the Eigen forward of src/core (docs/architecture.md).

Batched with padding: lanes (B, L) and agents (B, N) carry validity masks; the lane relations are
flat (dst, src) index pairs into the B*L lane rows. Parameter names and shapes are the spec's
safetensors names, so `state_dict()` is what gohome-export writes.
"""
from __future__ import annotations

import math
from typing import Dict, List, Mapping, Optional, Sequence

import numpy as np
import torch
from torch import nn

from .. import _core
from ..layers import GraphEncoder, MultiHeadAttention, SequenceEncoder

# The feature layout is the C++ core's (include/gohome/config.hpp), read through the bindings.
LANE_POINT_DIM = _core.LANE_POINT_DIM
AGENT_STEP_DIM = _core.AGENT_STEP_DIM
TARGET_STEP_DIM = _core.TARGET_STEP_DIM
CELL_GEOM_DIM = _core.CELL_GEOM_DIM


def _core_config(cfg: Mapping) -> "_core.ModelConfig":
    import json
    return _core.ModelConfig.from_json(json.dumps(dict(cfg)))


def raster_rows(cfg: Mapping) -> int:
    """ModelConfig::raster_rows() of the C++ core."""
    return int(_core_config(cfg).raster_rows)


def raster_cols(cfg: Mapping) -> int:
    return int(_core_config(cfg).raster_cols)


def heatmap_geometry(cfg: Mapping) -> "_core.HeatmapGeometry":
    """The C++ core's HeatmapGeometry of a config: rows along +y, columns along +x, flat index
    row*cols+col, target frame (index, center, centers, pixels)."""
    return _core.HeatmapGeometry.from_config(_core_config(cfg))


def pack_rows(mask: torch.Tensor):
    """Rows of a padded (B, M) batch that the per-row stages must compute.

    The valid rows, plus the first padded row of each sample that has padding: a padded row's
    input is all zeros (collate) and no relation reaches it, so its result through those stages is
    that of its sample's first padded row (per sample because ego2lanes mixes in the sample's
    target agent). Returns keep (R,) flat row indices in increasing order, pos (B*M,) the packed
    row that gives each flat row's value, and sample (R,) each kept row's sample.
    """
    b, m = mask.shape
    valid = mask.reshape(-1)
    first_pad = (~mask & ((~mask).long().cumsum(1) == 1)).reshape(-1)
    kept = valid | first_pad
    packed = kept.long().cumsum(0) - 1  # integer cumsum: ONNX has no boolean CumSum
    keep = kept.nonzero().squeeze(1)
    row_sample = torch.arange(b, device=mask.device).repeat_interleave(m)
    pad_row = torch.zeros(b, dtype=packed.dtype, device=mask.device)
    pad_row[row_sample[first_pad]] = packed[first_pad]
    pos = torch.where(valid, packed, pad_row[row_sample])
    return keep, pos, keep // m


class GOHOME(nn.Module):
    def __init__(self, cfg: Mapping):
        super().__init__()
        self.cfg = dict(cfg)
        c = int(cfg["channels"])
        rc = int(cfg["raster_channels"])
        th = int(cfg["hist_steps"])
        self.channels = c
        self.rc = rc
        self.h = raster_rows(cfg)
        self.w = raster_cols(cfg)
        self.top_k = int(cfg["top_k"])
        self.future_steps = int(cfg["future_steps"])
        self.scale = float(cfg["feature_scale"])
        self.grid = heatmap_geometry(cfg)

        self.lane_enc = SequenceEncoder(LANE_POINT_DIM, c)
        self.lane_frame = str(cfg.get("lane_frame", "target"))
        if self.lane_frame == "lane":  # the lane's pose in the target frame, joined with its encoding
            p = int(cfg["lane_points"]) * LANE_POINT_DIM
            self.lane_pose = nn.ModuleList([nn.Linear(p, c), nn.Linear(c, c)])
            self.lane_join = nn.Linear(2 * c, c)
        elif self.lane_frame != "target":
            raise ValueError(f"lane_frame must be 'target' or 'lane', not {self.lane_frame!r}")
        self.traj_enc = SequenceEncoder(AGENT_STEP_DIM, c)
        self.graph1 = GraphEncoder(c)
        self.l2a = MultiHeadAttention(c, int(cfg["num_heads"]))
        self.a2a = MultiHeadAttention(c, int(cfg["num_heads"]))
        self.ego2lanes = nn.Linear(2 * c, c)
        self.graph2 = GraphEncoder(c)
        self.lane_score = nn.Linear(c, 1)
        self.raster_long = nn.Linear(c, self.h * rc)
        self.raster_lat = nn.Linear(c, self.w * rc)
        self.image_proj = nn.Linear(rc + 1, rc)
        self.cell_hidden = nn.Linear(2 * rc + CELL_GEOM_DIM, int(cfg["cell_hidden"]))
        self.cell_out = nn.Linear(int(cfg["cell_hidden"]), 1)
        hidden = int(cfg["mlp_hidden"])
        self.traj_mlp = nn.ModuleList([
            nn.Linear(TARGET_STEP_DIM * th + 2, hidden),
            nn.Linear(hidden, hidden),
            nn.Linear(hidden, 2 * self.future_steps),
        ])

    # ---------------------------------------------------------------------------------------
    def forward(self, batch: Mapping[str, torch.Tensor],
                lane_priority: Optional[torch.Tensor] = None, cells=None) -> Dict[str, torch.Tensor]:
        """rank, then the rasters of the top lanes and the heatmap (the C++ Model::rank and
        Model::heatmap, with the cells of the top lanes in between).

        batch: lane_points (B, L, P, 5), lane_mask (B, L), edges [4 x (2, E)] flat (dst, src),
        agent_feats (B, N, Th, 6), agent_mask (B, N), and the raster cells of every lane,
        cell_geom (B, L, h*w, 6), cell_pixel (B, L, h*w) int64 (-1 outside the heatmap); or,
        without those, cells: a function top_lanes (B, k) -> (geom (B, k, h*w, 6),
        pixel (B, k, h*w)) that gives the cells of the selected lanes only (training).
        lane_priority (B, L): added to the scores for the top-k choice only (training can force
        the ground-truth lanes into the raster stage); None at inference.
        Returns the activations named as in gohome::Workspace, plus heatmap (B, H*W) and its
        support: heatmap_index (U,) ascending flat indices sample*H*W + pixel, heatmap_values (U,).
        """
        ranked = self.rank(batch, lane_priority)
        top_lanes = ranked["top_lanes"]
        if cells is None:
            geom, pixel = self.gather_cells(top_lanes, batch["cell_geom"], batch["cell_pixel"])
        else:
            geom, pixel = cells(top_lanes)
        heat = self.heatmap(ranked["graph2"], top_lanes, geom, pixel)
        heat.update(ranked)
        return heat

    def rank(self, batch: Mapping[str, torch.Tensor],
             lane_priority: Optional[torch.Tensor] = None) -> Dict[str, torch.Tensor]:
        """Encoders, graph and lane ranking: everything before the rasters (steps 1-9)."""
        lane_points = batch["lane_points"]
        lane_mask = batch["lane_mask"]
        agent_mask = batch["agent_mask"]
        b, n_lanes = lane_mask.shape
        n_agents = agent_mask.shape[1]
        c = self.channels

        # The per-lane stages run on the packed rows (see pack_rows): every padded row of a sample
        # holds what its representative holds, so padding costs one row per sample.
        lane_keep, lane_pos, lane_sample = pack_rows(lane_mask)
        edges = [lane_pos[e] for e in batch["edges"]]
        lane_rows = lane_points.reshape(b * n_lanes, *lane_points.shape[2:])
        if self.lane_frame == "lane":
            lane_enc = self.encode_lanes_in_own_frame(batch, lane_rows, lane_keep)
        else:
            lane_enc = self.lane_enc(lane_rows.index_select(0, lane_keep))
        graph1 = self.graph1(lane_enc, edges)
        agent_feats = batch["agent_feats"]
        agent_keep, agent_pos, _ = pack_rows(agent_mask)
        agent_rows = agent_feats.reshape(b * n_agents, *agent_feats.shape[2:])
        agent_enc = self.traj_enc(agent_rows.index_select(0, agent_keep))
        agent_enc = agent_enc.index_select(0, agent_pos).view(b, n_agents, c)
        lanes_b = graph1.index_select(0, lane_pos).view(b, n_lanes, c)
        agents = self.l2a(agent_enc, lanes_b, lane_mask)
        agents = self.a2a(agents, agents, agent_mask)
        ego = agents[:, 0].index_select(0, lane_sample)
        g = torch.relu(self.ego2lanes(torch.cat([graph1, ego], dim=-1)))
        graph2_rows = self.graph2(g, edges)
        graph2 = graph2_rows.index_select(0, lane_pos).view(b, n_lanes, c)
        lane_scores = torch.sigmoid(self.lane_score(graph2_rows)).squeeze(-1)
        lane_scores = lane_scores.index_select(0, lane_pos).view(b, n_lanes)
        top_lanes = self.select_top_lanes(lane_scores, lane_mask, lane_priority)
        return dict(lane_enc=lane_enc.index_select(0, lane_pos).view(b, n_lanes, c), graph1=lanes_b,
                    agent_enc=agent_enc, agents=agents, graph2=graph2, lane_scores=lane_scores,
                    top_lanes=top_lanes)

    def encode_lanes_in_own_frame(self, batch: Mapping[str, torch.Tensor], lane_rows: torch.Tensor,
                                  keep: torch.Tensor) -> torch.Tensor:
        """lane_frame "lane": the lane encoder on each lane's points in its own frame
        (batch["lane_local"] (B, L, P, 5), Featurizer.piece_local_points), joined with an
        embedding of where the lane lies: a two-layer MLP on its lane_points in the target frame,
        flattened (P*5 values; a few thousand multiply-adds against the encoder's 0.6 M). The
        encoding is a function of the piece only, so with batch["graph"] each distinct (graph,
        piece) of the batch is encoded once (the C++ Predictor keeps it per map)."""
        if "lane_local" not in batch:
            raise KeyError("lane_frame 'lane' needs batch['lane_local'] (the Featurizer adds it for "
                           "a config with lane_frame 'lane')")
        local = batch["lane_local"]
        local_rows = local.reshape(-1, *local.shape[2:]).index_select(0, keep)
        if "graph" in batch and local_rows.shape[0] > 0:
            key = (batch["graph"][:, None] * (1 << 32) + batch["lane_piece"]).reshape(-1).index_select(0, keep)
            unique, inverse = torch.unique(key, return_inverse=True)
            rows = torch.arange(key.shape[0], device=key.device)
            first = torch.full((unique.shape[0],), key.shape[0], dtype=rows.dtype, device=key.device)
            first = first.scatter_reduce(0, inverse, rows, reduce="amin")
            enc = self.lane_enc(local_rows.index_select(0, first)).index_select(0, inverse)
        else:
            enc = self.lane_enc(local_rows)
        pose = lane_rows.index_select(0, keep).flatten(1)
        pose = torch.relu(self.lane_pose[1](torch.relu(self.lane_pose[0](pose))))
        return self.lane_join(torch.cat([enc, pose], dim=-1))

    @staticmethod
    def gather_cells(top_lanes: torch.Tensor, cell_geom: torch.Tensor, cell_pixel: torch.Tensor):
        """The cells of the selected lanes out of every lane's: (B, k, h*w, 6), (B, k, h*w)."""
        sel = top_lanes.clamp(min=0)
        hw = cell_geom.shape[2]
        geom = torch.gather(cell_geom, 1, sel[:, :, None, None].expand(-1, -1, hw, cell_geom.shape[-1]))
        pixel = torch.gather(cell_pixel, 1, sel[:, :, None].expand(-1, -1, hw))
        return geom, pixel

    def select_top_lanes(self, scores: torch.Tensor, lane_mask: torch.Tensor,
                         priority: Optional[torch.Tensor] = None) -> torch.Tensor:
        """(B, k') lane indices by descending score, ties to the lower index; -1 past num_lanes."""
        key = scores.detach()
        if priority is not None:
            key = key + priority
        key = key.masked_fill(~lane_mask, float("-inf"))
        k = min(self.top_k, scores.shape[1])
        order = torch.sort(-key, dim=1, stable=True).indices[:, :k]
        rank = torch.arange(k, device=scores.device).expand_as(order)
        return torch.where(rank < lane_mask.sum(1, keepdim=True), order, torch.full_like(order, -1))

    def heatmap(self, graph2: torch.Tensor, top_lanes: torch.Tensor, geom: torch.Tensor,
                  pixel: torch.Tensor) -> Dict[str, torch.Tensor]:
        """Steps 10-13: lane rasters of the top lanes, image connection, cell head, heatmap.
        geom (B, k, h*w, 6), pixel (B, k, h*w): the cells of the top lanes, in top_lanes' order."""
        b, k = top_lanes.shape
        hw = self.h * self.w
        rc = self.rc
        sel_valid = top_lanes >= 0
        sel = top_lanes.clamp(min=0)
        g_sel = torch.gather(graph2, 1, sel.unsqueeze(-1).expand(-1, -1, graph2.shape[-1]))
        long = self.raster_long(g_sel).view(b, k, self.h, 1, rc)
        lat = self.raster_lat(g_sel).view(b, k, 1, self.w, rc)
        cell_feats = torch.relu(long + lat).reshape(b, k, hw, rc)
        pixel = torch.where(sel_valid[:, :, None], pixel, torch.full_like(pixel, -1))

        # Image connection over the cells that land in the heatmap, per sample. Cells outside it
        # share one extra group (key past every pixel) instead of being masked out: no boolean
        # indexing, whose backward is a dense accumulate. One sentinel key of that group is always
        # appended, so the group is always the last one and is dropped by a fixed slice: no
        # data-dependent Python value, so the function traces (ONNX export) as it runs.
        pixels = self.grid.pixels
        flat_pixel = pixel.reshape(-1)
        inside = flat_pixel >= 0
        sample_of_cell = torch.arange(b, device=pixel.device).repeat_interleave(k * hw)
        outside_key = b * pixels
        key = torch.where(inside, sample_of_cell * pixels + flat_pixel, outside_key)
        keys, inverse = torch.unique(torch.cat([key, key.new_full((1,), outside_key)]), return_inverse=True)
        inverse = inverse[:-1]
        u = keys.shape[0]
        feats = cell_feats.reshape(-1, rc)
        count = feats.new_zeros(u).scatter_add(0, inverse, torch.ones_like(inverse, dtype=feats.dtype))
        count = count.clamp(min=1.0)  # the sentinel's group may hold no cell
        img = feats.new_zeros(u, rc).scatter_add(0, inverse.unsqueeze(1).expand(-1, rc), feats) / count.unsqueeze(1)
        img2 = torch.relu(self.image_proj(torch.cat([img, count.unsqueeze(1)], dim=1)))
        back = torch.where(inside.unsqueeze(1), img2.index_select(0, inverse), 0.0)

        x = torch.cat([feats, back, geom.reshape(-1, geom.shape[-1])], dim=1)
        cell_prob = torch.sigmoid(self.cell_out(torch.relu(self.cell_hidden(x)))).squeeze(1)
        prob_sum = cell_prob.new_zeros(u).scatter_add(0, inverse, cell_prob)
        keys = keys[:-1]
        values = (prob_sum / count)[:-1]
        heatmap = torch.zeros(b * pixels, dtype=cell_prob.dtype, device=cell_prob.device)
        heatmap = heatmap.index_put((keys,), values).view(b, pixels)
        return dict(cell_feats=cell_feats, cell_pixel=pixel, cell_geom=geom,
                    cell_prob=cell_prob.view(b, k, hw), heatmap=heatmap,
                    heatmap_index=keys, heatmap_values=values)

    # ---------------------------------------------------------------------------------------
    def complete(self, target_hist: torch.Tensor, ends: torch.Tensor) -> torch.Tensor:
        """Trajectory completion. target_hist (B, Th*3) scaled; ends (B, M, 2) metres, target
        frame. Returns (B, M, T, 2) metres; the last point is the end point itself."""
        b, m, _ = ends.shape
        x = torch.cat([target_hist.unsqueeze(1).expand(b, m, -1), ends * self.scale], dim=-1)
        for i, layer in enumerate(self.traj_mlp):
            x = layer(x)
            if i + 1 < len(self.traj_mlp):
                x = torch.relu(x)
        traj = x.view(b, m, self.future_steps, 2) / self.scale
        return torch.cat([traj[:, :, :-1], ends.unsqueeze(2)], dim=2)


# ---------------------------------------------------------------------------------------------
def greedy_sample(heatmap: np.ndarray, grid: "_core.HeatmapGeometry", k: int, radius: float,
                  mean_shift_steps: int) -> List[dict]:
    """The MissRate greedy sampler: the C++ core's GreedySampler (one implementation for training,
    evaluation and the vehicle), with its mean-shift steps (a model's `sampler_mean_shift_steps`).
    heatmap: (rows*cols,) values. Returns at most k dicts {index, x, y, mass, probability}, target
    frame; index is the pixel holding (x, y)."""
    values = np.ascontiguousarray(np.asarray(heatmap, dtype=np.float32).reshape(-1))
    sampler = _core.GreedySampler(float(radius), int(mean_shift_steps))
    ends = sampler.sample(_core.Heatmap.from_dense(grid, values), int(k))
    return [dict(index=int(grid.index(e.x, e.y)), x=float(e.x), y=float(e.y), mass=float(e.mass),
                 probability=float(e.probability)) for e in ends]


def model_end_points(model: "GOHOME", heatmap: np.ndarray) -> List[dict]:
    """greedy_sample at the model's own settings: num_modes, sampler_radius and
    sampler_mean_shift_steps of model.cfg (the ones the C++ Predictor reads from the file)."""
    cfg = model.cfg
    return greedy_sample(heatmap, model.grid, int(cfg["num_modes"]), float(cfg["sampler_radius"]),
                         int(cfg["sampler_mean_shift_steps"]))


def nearest_end_distance(ends: Sequence[Mapping], gt) -> float:
    """Distance (m) from the point gt (x, y) to the nearest end point of greedy_sample's output:
    the minFDE of the end points; inf when there is none."""
    return min((math.hypot(e["x"] - gt[0], e["y"] - gt[1]) for e in ends), default=math.inf)
