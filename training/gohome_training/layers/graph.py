"""Lanelet graph convolution: F' = ReLU(LN(F W_self^T + b + sum_r scatter_add_dst(F[src] W_r^T)))."""
from __future__ import annotations

from typing import Sequence

import torch
from torch import nn

from .. import _core

RELATIONS = tuple(_core.RELATION_NAMES)  # the order of Features.relations


class GraphConv(nn.Module):
    def __init__(self, channels: int):
        super().__init__()
        # "self" is the spec's tensor name (graph1.0.self.weight); add_module keeps it legal.
        self.add_module("self", nn.Linear(channels, channels))
        for r in RELATIONS:
            self.add_module(r, nn.Linear(channels, channels, bias=False))
        self.norm = nn.LayerNorm(channels, eps=1e-5)

    def forward(self, x: torch.Tensor, edges: Sequence[torch.Tensor]) -> torch.Tensor:
        """x: (M, C) flat lane features; edges[r]: (2, E) int64 rows (dst, src) into x."""
        out = self._modules["self"](x)
        for r, e in zip(RELATIONS, edges):
            msg = self._modules[r](x.index_select(0, e[1]))
            out = out.scatter_add(0, e[0].unsqueeze(1).expand(-1, out.shape[1]), msg)
        return torch.relu(self.norm(out))


class GraphEncoder(nn.ModuleList):
    """Four graph convolutions in sequence (graph1.{0..3}, graph2.{0..3})."""

    def __init__(self, channels: int, depth: int = 4):
        super().__init__([GraphConv(channels) for _ in range(depth)])

    def forward(self, x: torch.Tensor, edges: Sequence[torch.Tensor]) -> torch.Tensor:
        for conv in self:
            x = conv(x, edges)
        return x
