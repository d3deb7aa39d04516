"""The counterfactual model: CoPhy adapted to structured TriFinger observations.

From the factual window AB and the intervened start C it predicts the counterfactual future D.
On the way it infers the confounder U from AB: the causal representation.

Shapes (B batch, T window length, K objects, Dt token width, D flat width, H hidden):

- ``encode``: AB (B, T, D) -> tokens (B, T, K, Dt) -> interaction network (B, T, K, H), all time
  steps at once -> one GRU over time per object -> U = its last state (B, K, H).
- ``rollout``: from a start (B, D) and U, T-1 autoregressive steps: [x_t, U] -> interaction
  network -> GRU cell -> linear -> delta (B, K, Dt) -> x_{t+1} = x_t + gate * delta on the
  predicted dims. ``gate`` is the reference's unsupervised stability head, or 1 without one.
  Without one, for one object (pushing, picking), the steps run as one autograd function
  (:mod:`cfmodels.fused_rollout`); :meth:`CFModel.step` is the same step, op by op. The
  encoder's GRU runs through :mod:`cfmodels.fused_gru`; both take their loops from C++
  (:mod:`cfmodels.native`) where that is built.
- Inputs and outputs are raw observations; the model z-scores them with the training statistics
  it stores (identity for the paper preset).
"""

from __future__ import annotations

import torch
from torch import nn

from cfdata.data.layout import LAYOUT, ObservationLayout
from cfmodels import fused_gru, fused_rollout
from cfmodels.config import ModelConfig, Stability
from cfmodels.network import Fixed, InteractionNetwork
from cfmodels.normaliser import Normaliser
from cfmodels.tokenizer import Tokenizer

#: Temperature of the reference's stability gate, 1 - sigmoid(logit / 0.01).
GATE_TEMPERATURE = 0.01


class CFModel(nn.Module):
    """CoPhy-style CF model; see the module docstring for the data flow and shapes."""

    def __init__(
        self, cfg: ModelConfig, stats: Normaliser, layout: ObservationLayout = LAYOUT
    ) -> None:
        super().__init__()
        if len(stats.mean) != layout.dim:
            raise ValueError(f"statistics of {len(stats.mean)} values for a layout of {layout.dim}")
        self.cfg = cfg
        self.layout = layout
        self.tok = Tokenizer(layout)
        h = cfg.hidden
        dt = self.tok.token_dim
        self.encoder = InteractionNetwork(dt, h)
        self.confounder = nn.GRU(h, h, batch_first=True)
        self.dynamics = InteractionNetwork(dt + h, h)
        self.cell = nn.GRUCell(h, h)
        self.delta = nn.Linear(h, dt)
        self.stability: nn.Module | None = None
        if cfg.stability is Stability.GATE:
            self.stability = nn.Sequential(InteractionNetwork(dt + h, h), nn.Linear(h, 1))
        predict = stats.moving if cfg.moving_only else torch.ones(layout.dim, dtype=torch.bool)
        self.register_buffer("mean", torch.as_tensor(stats.mean, dtype=torch.float32))
        self.register_buffer("std", torch.as_tensor(stats.std, dtype=torch.float32))
        self.register_buffer("predict", torch.as_tensor(predict, dtype=torch.float32))
        self.register_buffer("moving", torch.as_tensor(stats.moving, dtype=torch.bool))

    @property
    def objects(self) -> int:
        return self.tok.objects

    def normalise(self, x: torch.Tensor) -> torch.Tensor:
        return (x - self.mean) / self.std

    def denormalise(self, z: torch.Tensor) -> torch.Tensor:
        return z * self.std + self.mean

    def encode(self, window: torch.Tensor) -> torch.Tensor:
        """Raw window (B, T, D) -> U (B, K, H)."""
        b, t, _ = window.shape
        e = self.encoder(self.tok(self.normalise(window)))  # (B, T, K, H)
        e = e.transpose(1, 2).reshape(b * self.objects, t, -1)  # (B*K, T, H)
        return fused_gru.last_state(self.confounder, e).view(b, self.objects, -1)  # (B*K, H)

    def rollout_z(self, start: torch.Tensor, u: torch.Tensor, steps: int) -> torch.Tensor:
        """Raw start (B, D), U (B, K, H) -> the next ``steps`` states in model units (B, S, D)."""
        x = self.normalise(start)
        h = x.new_zeros(x.shape[0] * self.objects, self.cfg.hidden)
        if self.tok.identity and self.stability is None:  # the same steps, fused (one object)
            return fused_rollout.rollout(x, h, self._fused_weights(u), steps)
        # U's share of the dynamics' first layers is the same at every step: computed once
        fixed = self.dynamics.fixed(u) if self.objects == 1 and self.stability is None else None
        out = []
        for _ in range(steps):
            x, h = self.step(x, u, h, fixed)
            out.append(x)
        return torch.stack(out, dim=1)

    def _fused_weights(self, u: torch.Tensor) -> fused_rollout.Weights:
        """The rollout's weights as :func:`cfmodels.fused_rollout.rollout` takes them, for U
        (B, 1, H): U's share of the dynamics' first layers folded into their bias, and the
        delta layer's rows of dims that are not predicted set to 0."""
        f = self.dynamics.fixed(u)
        _, e1, e2 = (m for m in self.dynamics.edge if isinstance(m, nn.Linear))
        _, n1 = (m for m in self.dynamics.node if isinstance(m, nn.Linear))
        cell = self.cell
        p = self.predict
        return fused_rollout.Weights(
            torch.cat([f.edge_x, f.node_x]),
            torch.cat([f.edge_c, f.node_c], dim=-1)[:, 0],
            e1.weight,
            e1.bias,
            e2.weight,
            e2.bias,
            f.node_m,
            n1.weight,
            n1.bias,
            cell.weight_ih,
            cell.bias_ih,
            cell.weight_hh,
            cell.bias_hh,
            self.delta.weight * p[:, None],
            self.delta.bias * p,
        )

    def step(
        self, x: torch.Tensor, u: torch.Tensor, h: torch.Tensor, fixed: Fixed | None = None
    ) -> tuple[torch.Tensor, torch.Tensor]:
        """One rollout step in model units: x (B, D), U (B, K, H), h (B*K, H); ``fixed``: U's
        share of the dynamics (:meth:`InteractionNetwork.fixed`), or None to compute it here."""
        tokens = self.tok(x)  # (B, K, Dt)
        if fixed is not None:
            dynamics = self.dynamics(tokens, fixed)
        else:
            inp = torch.cat([tokens, u], dim=-1)  # (B, K, Dt + H)
            dynamics = self.dynamics(inp)
        h = self.cell(dynamics.flatten(0, 1), h)
        delta = self.delta(h).view(*tokens.shape[:2], -1)  # (B, K, Dt)
        if self.stability is not None:
            delta = delta * (1 - torch.sigmoid(self.stability(inp) / GATE_TEMPERATURE))
        return x + self.tok.merge(delta) * self.predict, h

    def rollout(self, start: torch.Tensor, u: torch.Tensor, steps: int) -> torch.Tensor:
        """Raw start (B, D), U (B, K, H) -> raw predictions (B, steps, D)."""
        return self.denormalise(self.rollout_z(start, u, steps))

    def forward(self, ab: torch.Tensor, c: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        """AB (B, T, D), C (B, D) -> (D prediction (B, T-1, D), U (B, K, H)), raw units."""
        u = self.encode(ab)
        return self.rollout(c, u, ab.shape[1] - 1), u
