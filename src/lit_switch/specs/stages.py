"""The specs of the four stages: ``lit-switch evaluate``, ``probe``, ``finetune`` and ``pretrain``
(the command line and each paper job build them with ``stages.resolve``)."""

from __future__ import annotations

from dataclasses import dataclass

from omegaconf import DictConfig

from lit_switch.specs.evaluation import EvaluationSpec
from lit_switch.specs.inputs import DatasetSpec, InputsSpec
from lit_switch.specs.store import Store


@dataclass(frozen=True)
class Threads:
    """The process's CPU math: ``trainer.num_threads`` (0 = torch's default) and ``trainer.flush_denormal``."""

    num_threads: int = 1
    flush_denormal: bool = True


@dataclass(frozen=True)
class EvaluateSpec:
    threads: Threads
    inputs: InputsSpec
    evaluation: EvaluationSpec


@dataclass(frozen=True)
class ProbeSpec:
    """``evaluation.agents`` holds ``agents`` and the diagnostic rows; ``probe.*`` the rest."""

    threads: Threads
    inputs: InputsSpec
    evaluation: EvaluationSpec
    trials: int
    arm_std: float
    lead: int
    budget_factor: float
    min_budget: int
    block: int
    seed: int
    experiment: str
    mode: str = "subtasks"  # subtasks | transits (evaluation.probe.probe_starts)


@dataclass(frozen=True)
class FitSpec:
    """The fits' own settings: ``config`` is the resolved config the component sections, the
    trainer and the registry read, and what every run logs (``config.yaml``) and every version saves."""

    config: DictConfig


@dataclass(frozen=True)
class FinetuneSpec:
    """``components``: ``finetune.components``, checked; ``evaluation``: None unless
    ``finetune.evaluate``; ``source``/``alias``: the aliases fine-tuning reads and writes;
    ``experiment``: ``finetune.experiment``."""

    threads: Threads
    store: Store
    inputs: InputsSpec
    evaluation: EvaluationSpec | None
    fit: FitSpec
    components: tuple[str, ...]
    source: str
    alias: str
    experiment: str


@dataclass(frozen=True)
class PretrainSpec:
    """``components``: checked; ``alias``: the preset's and dataset's pretrained alias (already in
    ``fit.config.registry.alias``)."""

    threads: Threads
    store: Store
    dataset: DatasetSpec
    fit: FitSpec
    components: tuple[str, ...]
    alias: str
