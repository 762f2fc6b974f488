"""The skill policy of FIST and Switch: z from q_psi(z | s, g), actions from the decoder pi(a | s, z).

z is re-inferred every ``replan_every`` env steps an env spends on skills (FIST's code: 2), and
at once when an env comes back to skills from GCBC. It is sampled (FIST) from q_psi with each
env's own noise stream, or is q_psi's mean. Both nets are in eval mode (BatchNorm uses its
running statistics), so each row of a batch is computed independently of the others.
"""

from __future__ import annotations

import numpy as np
import torch
from torch import Tensor


class SkillPolicy:
    """Per-env skill state (z, steps since re-planning, noise stream) over a batch of envs."""

    def __init__(self, vae, replan_every: int = 2, sample_z: bool = True):
        if replan_every < 1:
            raise ValueError(f"fist.replan_every={replan_every} must be >= 1")
        self.vae = vae
        self.replan_every = int(replan_every)
        self.sample_z = bool(sample_z)
        self.z_dim = int(vae.hparams.z_dim)

    def reset(self, seeds: list[int]) -> None:
        self.z = torch.zeros(len(seeds), self.z_dim)
        self.age = np.full(len(seeds), np.iinfo(np.int64).max // 2, dtype=np.int64)
        self.rngs = [np.random.default_rng([seed, 0x5C1]) for seed in seeds]

    def pause(self, mask: np.ndarray) -> None:
        """Envs in ``mask`` acted with another policy: they re-plan when they come back."""
        self.age[mask] = np.iinfo(np.int64).max // 2

    def infer(self, states: Tensor, goals: Tensor, idx: np.ndarray | None, rows: np.ndarray) -> tuple[Tensor, Tensor]:
        """(mean, log_std) of the skill to run, (B, z) each: q_psi(z | s, g)."""
        return self.vae.prior(self.vae.normalize(states), self.vae.normalize(goals))

    @torch.no_grad()
    def act(self, states: Tensor, goals: Tensor, rows: np.ndarray, idx: np.ndarray | None = None) -> Tensor:
        """Actions (len(rows), a) for the envs ``rows`` (indices), states/goals of those rows
        (``idx``: their retrieved demo indices, for the oracle's windows)."""
        if len(rows) == 0:
            return torch.zeros(0, int(self.vae.hparams.action_dim))
        need = self.age[rows] >= self.replan_every
        if need.any():
            sub = np.flatnonzero(need)
            mu, log_std = self.infer(states[sub], goals[sub], None if idx is None else np.asarray(idx)[sub], rows[sub])
            z = mu
            if self.sample_z:
                noise = torch.as_tensor(np.stack([self.rngs[rows[i]].standard_normal(self.z_dim) for i in sub]),
                                        dtype=mu.dtype)
                z = mu + log_std.exp() * noise
            self.z[rows[sub]] = z
            self.age[rows[sub]] = 0
        self.age[rows] += 1
        return self.vae.decode(states, self.z[rows])


class OracleSkillPolicy(SkillPolicy):
    """The decoder with an oracle skill: z from q_phi(z | tau) of the demo's own window that
    starts at the retrieved demo index i* (clipped to the last window), its mean unless
    ``sample_z``. A diagnostic (the closed-loop probe): it separates the decoder from q_psi.
    """

    def __init__(self, vae, demo_states: Tensor, demo_actions: Tensor, replan_every: int = 2, sample_z: bool = False):
        super().__init__(vae, replan_every, sample_z)
        H = int(vae.hparams.horizon)
        T = len(demo_actions)
        if T < H:
            raise ValueError(f"the demo has {T} steps, fewer than the skill horizon {H}")
        starts = torch.arange(T - H + 1)
        ix = starts[:, None] + torch.arange(H)[None]
        with torch.no_grad():
            self.window_mu, self.window_log_std = vae.encode(demo_states[ix], demo_actions[ix])  # (W, z)
        self.last_window = T - H

    def infer(self, states, goals, idx, rows):
        if idx is None:
            raise ValueError("the oracle skill policy needs the retrieved demo indices")
        w = torch.as_tensor(np.minimum(idx, self.last_window))
        return self.window_mu[w], self.window_log_std[w]
