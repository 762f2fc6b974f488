"""The registry aliases of this project: one rule, composed in ``qualifier``.

A version's alias names what it is and, when that is not the default, where it came from, so a
quick or special run never takes the place of the models a user relies on:

- pretrained: ``registry.alias`` (``pretrained``) + qualifier, e.g. ``pretrained`` (default
  preset), ``pretrained-smoke``, ``pretrained-paper``, ``pretrained-ideal-task1``,
  ``pretrained-smoke-ideal-task1``;
- fine-tuned: ``<task>-<N>demo-s<seed>`` + run + qualifier, e.g. ``task1-1demo-s0``,
  ``task1-1demo-s0-smoke``, ``task1-1demo-s0-ideal``, ``task1-1demo-s0-smoke-ideal`` (the task
  is already in the name, so the ideal part carries none); a run of ``make paper`` adds its demo
  (``-d<demo_index>`` where not 0, ``-t<test_seed>`` on the test protocol), e.g. ``task1-1demo-s3-d3-t0``;
- a pretraining seed of its own (``pretrain_seed``, not ``seed``) adds ``-p<N>`` to both:
  ``pretrained-p1``, ``task1-1demo-s3-d3-t0-p1``.

Every writer (pretrain, finetune) and reader (finetune's source, evaluation, scripts, docs)
goes through ``pretrained_alias`` / ``finetuned_alias``.
"""

from __future__ import annotations

from omegaconf import DictConfig

DEFAULT_PRESET = "default"


def pretrain_seed(cfg: DictConfig) -> int | None:
    """The pretraining's own seed (``pretrain_seed``), None for the default versions (fitted with ``seed``)."""
    ps = cfg.get("pretrain_seed")
    return None if ps is None else int(ps)


def qualifier(cfg: DictConfig, task: str | None = None) -> str:
    """``-p<N>`` for a pretraining seed of its own, ``-<preset>`` unless the preset is the default,
    then ``-ideal`` (``-ideal-<task>`` given a task) with dataset=ideal; ``""`` for a
    default-preset, subtask-local config."""
    parts = [] if pretrain_seed(cfg) is None else [f"p{pretrain_seed(cfg)}"]
    if str(cfg.preset) != DEFAULT_PRESET:
        parts.append(str(cfg.preset))
    if str(cfg.dataset) == "ideal":
        parts += ["ideal", task] if task else ["ideal"]
    return "".join(f"-{p}" for p in parts)


def pretrained_alias(cfg: DictConfig, task: str | None = None) -> str:
    """The alias of a pretrained version of ``cfg`` (``task``: the resolved task name, if any)."""
    ideal_task = (task or str(cfg.task)) if str(cfg.dataset) == "ideal" else None
    return f"{cfg.registry.alias}{qualifier(cfg, ideal_task)}"


def run_part(cfg: DictConfig) -> str:
    """``-d<demo_index>`` where not 0, ``-t<test_seed>`` on the test protocol: which demo a run read."""
    d = int(cfg.get("demo_index", 0))
    out = f"-d{d}" if d else ""
    return out + (f"-t{int(cfg.test_seed)}" if str(cfg.get("protocol", "development")) == "test" else "")


def finetuned_alias(cfg: DictConfig, task_name: str) -> str:
    """``task1-1demo-s0`` plus the run and the qualifier (``task1-1demo-s0-smoke``, ``...-ideal``,
    ``task1-1demo-s3-d3-t0-p1``)."""
    return f"{task_name}-{int(cfg.demos)}demo-s{int(cfg.seed)}{run_part(cfg)}{qualifier(cfg)}"


def source_alias(cfg: DictConfig, task_name: str | None = None) -> str:
    """The alias fine-tuning starts from: ``finetune.source_alias``, else the pretrained alias."""
    return str(cfg.finetune.source_alias) if cfg.finetune.source_alias else pretrained_alias(cfg, task_name)
