"""Running mean/std normalisation of observations and goals (baselines' HER `Normalizer`).

Inputs are normalised with statistics of everything seen so far and clipped to +- clip (5 in
baselines), so that positions in metres, sines and cosines reach the networks on one scale. The
statistics are float64 sums (exact and order-independent enough for bit-identical resumes) and
live as buffers, so they travel in state_dict(), checkpoints and exports.
"""

from __future__ import annotations

import torch
from torch import nn


class RunningNormaliser(nn.Module):
    def __init__(self, dim: int, clip: float = 5.0, eps: float = 0.01):
        super().__init__()
        self.clip = float(clip)
        self.eps = float(eps)  # baselines' floor on the std: a constant input is not blown up
        self.register_buffer("count", torch.zeros((), dtype=torch.float64))
        self.register_buffer("total", torch.zeros(dim, dtype=torch.float64))
        self.register_buffer("total_sq", torch.zeros(dim, dtype=torch.float64))
        self.register_buffer("mean", torch.zeros(dim))
        self.register_buffer("std", torch.ones(dim))

    @torch.no_grad()
    def update(self, x: torch.Tensor) -> None:
        x = x.reshape(-1, self.total.shape[0]).to(self.total.device, torch.float64)  # data may come from host memory
        self.count += x.shape[0]
        self.total += x.sum(0)
        self.total_sq += (x * x).sum(0)
        mean = self.total / self.count
        var = (self.total_sq / self.count - mean * mean).clamp_min(self.eps**2)
        self.mean.copy_(mean)
        self.std.copy_(var.sqrt())

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        return ((x - self.mean) / self.std).clamp(-self.clip, self.clip)
