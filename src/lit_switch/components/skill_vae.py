"""The skill VAE with its inverse skill dynamics (Sec. 2.2, eq. 1-2; Algorithm 3).

Trained jointly on windows of H actions and H + 1 states (``data.batches.SkillBatch``):
  recon = mean over (B, H, a) of 0.5 (a - pi(s_{t+k}, z))^2,  z ~ q_phi(z | tau) (reparameterised)
  kl    = KL(q_phi(z | tau) || N(0, I)), summed over z, mean over B
  prior = KL(sg[q_phi(z | tau)] || q_psi(z | s_t, g)), summed over z, mean over B   (eq. 2)
  loss  = recon + beta * kl / z_dim + prior
beta multiplies the per-dimension KL, as FIST does (its 5e-4 is on per-element means).
The posterior is detached in the prior term (stop-gradient): q_psi fits q_phi, never the
other way round. The goal is g = s_{t + goal_offset}: goal_offset = H (FIST, and the
H-step look-ahead of the subgoal retrieval) or H - 1 (eq. 2 as printed); see docs/components.md.
Optimiser: Adam (``optimizer='adam'``), not FIST's RAdam: RAdam's first 5 steps are
un-normalised momentum steps (lr x gradient), and eq. 2's gradient w.r.t. q_psi grows as
1 / var_psi (6e4-1e5 at the first step on the default data), so one early batch threw q_psi to
NaN on 2 of 5 seeds. The trainer also clips the total gradient norm (``skill_vae.grad_clip``,
100), which keeps such spikes out of Adam's second moment (docs/components.md, "Why the skill
VAE diverged and the fix").
"""

from __future__ import annotations

from collections.abc import Sequence

import torch
from torch import Tensor

from lit_switch.components.base import Component
from lit_switch.errors import UserError
from lit_switch.nets.skill_vae import InverseSkillDynamics, SkillDecoder, SkillEncoder, gaussian_kl

RECON_Z = ("mean", "sample")
OPTIMIZERS: dict[str, type[torch.optim.Optimizer]] = {"adam": torch.optim.Adam, "radam": torch.optim.RAdam}


class SkillVAE(Component):
    """Skill VAE + inverse skill dynamics. Agent-facing methods take RAW states (call .eval() first).

    Args:
        state_dim, action_dim: data widths (30 / 9 for the positions view).
        z_dim: skill dimension (Table 7: 10). horizon: H (Table 7: 10).
        hidden: units of the encoder, decoder and q_psi (128).
        decoder_layers, prior_layers: hidden layers of pi and q_psi (Table 7: 5; FIST's q_psi has 6).
        batch_norm: BatchNorm1d in pi and q_psi (FIST).
        beta: weight of the per-dimension KL (FIST 5e-4). prior_weight: weight of eq. (2) (1).
        goal_offset: g = s_{t + goal_offset}; H or H - 1.
        recon_z: z used by ``reconstruction_error``: 'mean' of q_phi, or a 'sample'.
        optimizer: 'adam' (default) or 'radam' (FIST's; diverges, see the module docstring).
        lr: learning rate (1e-3, FIST). state_view: the state the module expects ('positions' | 'full').
        state_mean, state_std: normaliser (d,), stored as buffers.
    """

    def __init__(
        self,
        state_dim: int,
        action_dim: int = 9,
        z_dim: int = 10,
        horizon: int = 10,
        hidden: int = 128,
        decoder_layers: int = 5,
        prior_layers: int = 5,
        batch_norm: bool = True,
        beta: float = 5e-4,
        prior_weight: float = 1.0,
        goal_offset: int = 10,
        recon_z: str = "mean",
        optimizer: str = "adam",
        lr: float = 1e-3,
        state_view: str = "positions",
        state_mean: Sequence[float] | None = None,
        state_std: Sequence[float] | None = None,
    ):
        super().__init__(state_dim, state_mean, state_std)
        if goal_offset not in (horizon - 1, horizon):
            raise UserError(f"skill_vae.goal_offset={goal_offset}: use {horizon} (s_t+H, FIST) or {horizon - 1} (s_t+H-1, eq. 2)")
        if recon_z not in RECON_Z:
            raise UserError(f"skill_vae.recon_z={recon_z!r}: use one of {', '.join(RECON_Z)}")
        if optimizer not in OPTIMIZERS:
            raise UserError(f"skill_vae.optimizer={optimizer!r}: use one of {', '.join(OPTIMIZERS)}")
        self.save_hyperparameters(ignore=["state_mean", "state_std"])
        self.encoder = SkillEncoder(state_dim, action_dim, z_dim, hidden)
        self.decoder = SkillDecoder(state_dim, action_dim, z_dim, hidden, decoder_layers, batch_norm)
        self.prior = InverseSkillDynamics(state_dim, z_dim, hidden, prior_layers, batch_norm)

    @property
    def optimizer(self) -> type[torch.optim.Optimizer]:
        """The class ``Component.configure_optimizers`` builds (hparam ``optimizer``; a module
        pickled before that hparam existed, e.g. one fine-tuned from an old version, gets Adam)."""
        name = self.hparams.get("optimizer", "adam")
        if name not in OPTIMIZERS:
            raise UserError(f"skill_vae optimizer {name!r} (finetune.skill_vae.optimizer?): use one of {', '.join(OPTIMIZERS)}")
        return OPTIMIZERS[name]

    # --- training -----------------------------------------------------------------------

    def _shared_step(self, batch: dict[str, Tensor], stage: str) -> tuple[Tensor, dict[str, Tensor]]:
        hp = self.hparams
        H = hp.horizon
        states = self.normalize(batch["states"])          # (B, H+1, d)
        actions = batch["actions"]                        # (B, H, a)
        mu, log_std = self.encoder(states[:, :H], actions)
        z = mu + log_std.exp() * torch.randn_like(mu)     # reparameterised sample
        a_hat = self.decoder(states[:, :H], z[:, None].expand(-1, H, -1))
        recon = 0.5 * ((a_hat - actions) ** 2).mean()
        zeros = torch.zeros_like(mu)
        kl = gaussian_kl(mu, log_std, zeros, zeros).sum(-1).mean()
        p_mu, p_log_std = self.prior(states[:, 0], states[:, hp.goal_offset])
        prior = gaussian_kl(mu.detach(), log_std.detach(), p_mu, p_log_std).sum(-1).mean()
        loss = recon + hp.beta * kl / hp.z_dim + hp.prior_weight * prior
        # Algorithm 3's per-window error (units of the threshold alpha), from the sampled z
        recon_error = ((a_hat - actions) ** 2).sum(-1).mean(-1).mean()
        return loss, {"recon": recon, "kl": kl, "prior": prior, "recon_error": recon_error.detach()}

    # --- what the agents use (raw states in) ----------------------------------------------

    def encode(self, states: Tensor, actions: Tensor) -> tuple[Tensor, Tensor]:
        """q_phi(z | tau): states (B, H, d) or (B, H+1, d), actions (B, H, a) -> mean, log_std (B, z)."""
        H = actions.shape[1]
        return self.encoder(self.normalize(states[:, :H]), actions.to(self.state_mean.dtype))

    def decode(self, state: Tensor, z: Tensor) -> Tensor:
        """pi(a | s, z): state (B, d), z (B, z) -> action (B, a) (the mean)."""
        return self.decoder(self.normalize(state), z)

    def infer_z(self, state: Tensor, goal: Tensor, sample: bool = True) -> Tensor:
        """q_psi(z | s, g): (B, d), (B, d) -> z (B, z); a sample (FIST) or the mean."""
        mu, log_std = self.prior(self.normalize(state), self.normalize(goal))
        return mu + log_std.exp() * torch.randn_like(mu) if sample else mu

    def reconstruction_error(self, states: Tensor, actions: Tensor, sample: bool | None = None) -> Tensor:
        """Algorithm 3: l = (1/H) sum_k ||a_{t+k} - pi(s_{t+k}, z)||^2 per window -> (B,).

        states (B, H, d) or (B, H+1, d), actions (B, H, a); z is q_phi's mean, or a sample
        (default: hparam recon_z). Squared error summed over action dims, mean over the H steps.
        """
        H = actions.shape[1]
        actions = actions.to(self.state_mean.dtype)
        s = self.normalize(states[:, :H])
        mu, log_std = self.encoder(s, actions)
        use_sample = self.hparams.recon_z == "sample" if sample is None else sample
        z = mu + log_std.exp() * torch.randn_like(mu) if use_sample else mu
        a_hat = self.decoder(s, z[:, None].expand(-1, H, -1))
        return ((a_hat - actions) ** 2).sum(-1).mean(-1)
