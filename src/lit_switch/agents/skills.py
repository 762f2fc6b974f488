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

    @torch.no_grad()
    def act(self, states: Tensor, goals: Tensor, rows: np.ndarray) -> Tensor:
        """Actions (len(rows), a) for the envs ``rows`` (indices), states/goals of those rows."""
        if len(rows) == 0:
            return torch.zeros(0, int(self.vae.hparams.action_dim))
        need = self.age[rows] >= self.replan_every
        if need.any():
            sub = np.flatnonzero(need)
            s, g = states[sub], goals[sub]
            mu, log_std = self.vae.prior(self.vae.normalize(s), self.vae.normalize(g))
            z = mu
            if self.sample_z:
                noise = torch.as_tensor(np.stack([self.rngs[rows[i]].standard_normal(self.z_dim) for i in sub]),
                                        dtype=mu.dtype)
                z = mu + log_std.exp() * noise
            self.z[rows[sub]] = z
            self.age[rows[sub]] = 0
        self.age[rows] += 1
        return self.vae.decode(states, self.z[rows])
