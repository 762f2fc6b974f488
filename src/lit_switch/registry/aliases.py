"""The registry aliases of this project: one rule, composed in ``qualifier``.

A version's alias names what it is and, when that is not the default, where it came from, so a
quick or special run never takes the place of the models a user relies on:

- pretrained: ``registry.alias`` (``pretrained``) + qualifier, e.g. ``pretrained`` (default
  preset), ``pretrained-smoke``, ``pretrained-paper``, ``pretrained-ideal-task1``,
  ``pretrained-smoke-ideal-task1``;
- fine-tuned: ``<task>-<N>demo-s<seed>`` + qualifier, e.g. ``task1-1demo-s0``,
  ``task1-1demo-s0-smoke``, ``task1-1demo-s0-ideal``, ``task1-1demo-s0-smoke-ideal`` (the task
  is already in the name, so the ideal part carries none).

Every writer (pretrain, finetune) and reader (finetune's source, evaluation, scripts, docs)
goes through ``pretrained_alias`` / ``finetuned_alias``.
"""

from __future__ import annotations

from omegaconf import DictConfig

DEFAULT_PRESET = "default"


def qualifier(cfg: DictConfig, task: str | None = None) -> str:
    """``-<preset>`` unless the preset is the default, then ``-ideal`` (``-ideal-<task>`` given a
    task) with dataset=ideal; ``""`` for a default-preset, subtask-local config."""
    parts = []
    if str(cfg.preset) != DEFAULT_PRESET:
        parts.append(str(cfg.preset))
    if str(cfg.dataset) == "ideal":
        parts += ["ideal", task] if task else ["ideal"]
    return "".join(f"-{p}" for p in parts)


def pretrained_alias(cfg: DictConfig, task: str | None = None) -> str:
    """The alias of a pretrained version of ``cfg`` (``task``: the resolved task name, if any)."""
    ideal_task = (task or str(cfg.task)) if str(cfg.dataset) == "ideal" else None
    return f"{cfg.registry.alias}{qualifier(cfg, ideal_task)}"


def finetuned_alias(cfg: DictConfig, task_name: str) -> str:
    """``task1-1demo-s0`` plus the qualifier (``task1-1demo-s0-smoke``, ``...-ideal``)."""
    return f"{task_name}-{int(cfg.demos)}demo-s{int(cfg.seed)}{qualifier(cfg)}"
