"""One LightningModule per learned part, and the two functions the pipelines call.

``datamodule_for(name, cfg, trajectories)`` builds the component's ``KitchenDataModule``
from ``cfg[name]`` (batch size, horizons, demo share, ...), ``cfg.seed``,
``cfg.data.state_view`` and the chunk size ``chunking.steps_per_call(cfg, name)`` (the one
``stages.trainer.build_trainer`` assumes); ``build_component(name, cfg, dm)`` builds the module from the
``cfg[name]`` keys its constructor names, with the dims and normaliser of the datamodule.
"""

from __future__ import annotations

import inspect

from omegaconf import DictConfig, OmegaConf

from lit_switch.components.base import Component
from lit_switch.components.bc import BC
from lit_switch.components.chunking import steps_per_call
from lit_switch.components.classifier import Classifier
from lit_switch.components.distance import Distance
from lit_switch.components.gcbc import GCBC
from lit_switch.components.skill_vae import SkillVAE
from lit_switch.data.datamodule import KitchenDataModule
from lit_switch.data.trajectory import Trajectory
from lit_switch.errors import UserError

COMPONENTS: dict[str, type[Component]] = {
    "skill_vae": SkillVAE,
    "distance": Distance,
    "gcbc": GCBC,
    "bc": BC,
    "classifier": Classifier,
}

# constructor arguments that come from the datamodule, never from the config
_FROM_DATA = ("state_dim", "action_dim", "state_view", "state_mean", "state_std")

__all__ = ["BC", "COMPONENTS", "Classifier", "Component", "Distance", "GCBC", "SkillVAE", "build_component", "datamodule_for"]


def _section(name: str, cfg: DictConfig) -> dict:
    if name not in COMPONENTS:
        raise UserError(f"unknown component {name!r}: use one of {', '.join(COMPONENTS)}")
    if name not in cfg:
        raise UserError(f"config has no {name}: section: is configs/components/{name}.yaml there?")
    return OmegaConf.to_container(cfg[name], resolve=True)


def build_component(name: str, cfg: DictConfig, dm: KitchenDataModule) -> Component:
    """The LightningModule of component `name`, sized by cfg[name] and the datamodule."""
    section = _section(name, cfg)
    cls = COMPONENTS[name]
    params = inspect.signature(cls.__init__).parameters
    kwargs = {k: v for k, v in section.items() if k in params and k not in _FROM_DATA}
    kwargs["state_dim"] = dm.state_dim
    if "action_dim" in params:
        kwargs["action_dim"] = dm.action_dim
    kwargs["state_view"] = dm.view
    kwargs.update(Component.normalizer_kwargs(dm.normalizer))
    return cls(**kwargs)


def datamodule_for(name: str, cfg: DictConfig, trajectories: list[Trajectory], demos: list[Trajectory] | None = None,
                   demo_noise: float = 0.0) -> KitchenDataModule:
    """The datamodule that serves component `name` its batches (seed, view, horizons from cfg;
    ``demo_noise``: the fine-tuning's ``finetune.<comp>.demo_noise``)."""
    s = _section(name, cfg)
    return KitchenDataModule(
        trajectories,
        name,
        batch_size=s["batch_size"],
        seed=cfg.seed,
        state_view=cfg.data.state_view,
        val_fraction=s["val_fraction"],
        horizon=s.get("horizon", 10),
        gcbc_horizon=tuple(cfg.gcbc.horizon_range),
        classifier_horizon=tuple(cfg.classifier.horizon_range),
        demos=demos,
        demo_share=s["demo_share"],
        demo_noise=demo_noise,
        batches_per_epoch=s["batches_per_epoch"],
        steps_per_call=steps_per_call(cfg, name),
        val_batches=s["val_batches"],
        num_workers=s["num_workers"],
        fake_states=cfg.classifier.fake_states,
        fake_margin=cfg.classifier.fake_margin,
    )
