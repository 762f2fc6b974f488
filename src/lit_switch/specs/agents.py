"""The agents' own settings (``agents.build``): look-up, skill replanning, switch thresholds."""

from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class AgentSettings:
    """``retrieval.metric`` / ``.horizon``, ``fist.replan_every`` / ``.sample_z``, and the
    switches' ``switch.*``: the alpha mode, scale and windows of the auto calibration, the fixed
    alphas and the classifier's threshold; the variants' ``cls_hysteresis`` and ``dwell``."""

    metric: str = "learned"
    horizon: int = 0
    replan_every: int = 1
    sample_z: bool = False
    alpha_mode: str = "auto"
    auto_scale: float = 1.0
    auto_windows: int = 1
    alpha_vae: float = 1.0
    alpha_oldvae: float = 1.0
    cls_threshold: float = 0.5
    cls_hysteresis: float = 0.0
    dwell: int = 0
