"""The agents' own settings (``agents.build``): look-up, skill replanning, switch thresholds."""

from __future__ import annotations

from dataclasses import dataclass

VAE_STALL = 20  # switch.vae_stall where a config has none (one stored before the key existed)


@dataclass(frozen=True)
class AgentSettings:
    """``retrieval.metric`` / ``.horizon`` / ``.window``, ``fist.replan_every`` / ``.sample_z``, and the
    switches' ``switch.*``: the alpha mode, scale and windows of the auto calibration, the fixed
    alphas and the classifier's threshold; the variants' ``cls_hysteresis``, ``dwell`` and ``vae_stall``. No
    defaults: every field comes from the config (``stages.resolve.agent_settings``), the one place
    their values are set."""

    metric: str
    horizon: int
    replan_every: int
    sample_z: bool
    alpha_mode: str
    auto_scale: float
    auto_windows: int
    alpha_vae: float
    alpha_oldvae: float
    cls_threshold: float
    cls_hysteresis: float
    dwell: int
    window: int | None = None  # retrieval.window: None, the whole demo (older configs have no such key)
    stall: int = 0             # switch.stall: 0, off (likewise)
    vae_stall: int = VAE_STALL  # switch.vae_stall: switch_vae_stall's own stall (likewise)
