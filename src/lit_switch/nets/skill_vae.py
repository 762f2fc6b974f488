"""The skill VAE's nets (Sec. 2.2, Table 7; unstated details from the public FIST code).

- SkillEncoder q_phi(z | tau): LSTM over (s_t, a_t) pairs of the window.
- SkillDecoder pi_theta(a | s, z): closed-loop, one action per (state, skill).
- InverseSkillDynamics q_psi(z | s_t, g): the skill that leads from s_t to the goal g.
All take normalised states; the LightningModule normalises.
"""

from __future__ import annotations

import torch
from torch import Tensor, nn

from lit_switch.nets.mlp import MLP

LOG_STD_RANGE = (-10.0, 2.0)  # FIST clamps the log sigma of its Gaussians to this range


def split_gaussian(out: Tensor) -> tuple[Tensor, Tensor]:
    """(..., 2z) -> mean (..., z), log_std (..., z) clamped to LOG_STD_RANGE."""
    mu, log_std = out.chunk(2, dim=-1)
    return mu, log_std.clamp(*LOG_STD_RANGE)


class SkillEncoder(nn.Module):
    """q_phi(z | tau): per step cat(s, a) -> Linear(hidden) -> LSTM(hidden) -> Linear(hidden) -> Linear(2z).

    Table 7: '1 LSTM + 1 linear', 128 units; the input embedding and the final Gaussian head
    are FIST's. The last step's output parameterises a diagonal Gaussian.
    states (B, H, d), actions (B, H, a) -> mean (B, z), log_std (B, z).
    """

    def __init__(self, state_dim: int, action_dim: int, z_dim: int, hidden: int):
        super().__init__()
        self.embed = nn.Linear(state_dim + action_dim, hidden)
        self.lstm = nn.LSTM(hidden, hidden, batch_first=True)
        with torch.no_grad():  # forget-gate bias 1 (FIST); PyTorch orders gates i, f, g, o
            for name, p in self.lstm.named_parameters():
                if name.startswith("bias"):
                    p.zero_()
                    p[hidden : 2 * hidden] = 0.5  # bias_ih + bias_hh = 1
        self.head = nn.Sequential(nn.Linear(hidden, hidden), nn.Linear(hidden, 2 * z_dim))

    def forward(self, states: Tensor, actions: Tensor) -> tuple[Tensor, Tensor]:
        h, _ = self.lstm(self.embed(torch.cat([states, actions], dim=-1)))
        return split_gaussian(self.head(h[:, -1]))


class SkillDecoder(nn.Module):
    """pi_theta(a | s, z): MLP on cat(s, z), `n_hidden` x `hidden`, linear output (the mean).

    state (..., d), z (..., z) -> action (..., a); leading dims are flattened for BatchNorm.
    """

    def __init__(self, state_dim: int, action_dim: int, z_dim: int, hidden: int, n_hidden: int, batch_norm: bool):
        super().__init__()
        self.mlp = MLP(state_dim + z_dim, action_dim, hidden, n_hidden, "leaky_relu", batch_norm, xavier=True)

    def forward(self, state: Tensor, z: Tensor) -> Tensor:
        x = torch.cat([state, z], dim=-1)
        lead = x.shape[:-1]
        return self.mlp(x.reshape(-1, x.shape[-1])).reshape(*lead, -1)


class InverseSkillDynamics(nn.Module):
    """q_psi(z | s_t, g): MLP on cat(s_t, g) -> diagonal Gaussian. (B, d), (B, d) -> (B, z) x 2."""

    def __init__(self, state_dim: int, z_dim: int, hidden: int, n_hidden: int, batch_norm: bool):
        super().__init__()
        self.mlp = MLP(2 * state_dim, 2 * z_dim, hidden, n_hidden, "leaky_relu", batch_norm, xavier=True)

    def forward(self, state: Tensor, goal: Tensor) -> tuple[Tensor, Tensor]:
        return split_gaussian(self.mlp(torch.cat([state, goal], dim=-1)))


def gaussian_kl(mu_q: Tensor, log_std_q: Tensor, mu_p: Tensor, log_std_p: Tensor) -> Tensor:
    """KL(N(mu_q, std_q^2) || N(mu_p, std_p^2)) per dimension, (..., z) -> (..., z)."""
    var_q, var_p = (2 * log_std_q).exp(), (2 * log_std_p).exp()
    return log_std_p - log_std_q + (var_q + (mu_q - mu_p) ** 2) / (2 * var_p) - 0.5
