"""The registry aliases of this project, one rule each.

- pretrained versions: ``registry.alias`` (``pretrained``); a model pretrained on the ideal
  dataset of a task gets ``pretrained-ideal-<task>`` so it never takes @pretrained's place;
- fine-tuned versions: ``<task>-<N>demo-s<seed>`` (``-ideal`` appended with dataset=ideal),
  naming the task, the number of demos and the fine-tuning seed.
"""

from __future__ import annotations

from omegaconf import DictConfig


def pretrained_alias(cfg: DictConfig, task: str | None = None) -> str:
    """The alias of a pretrained version of ``cfg`` (``task``: the resolved task name, if any)."""
    if str(cfg.dataset) == "ideal":
        return f"{cfg.registry.alias}-ideal-{task or cfg.task}"
    return str(cfg.registry.alias)


def finetuned_alias(cfg: DictConfig, task_name: str) -> str:
    """``task1-1demo-s0`` (``-ideal`` appended with dataset=ideal)."""
    tail = "-ideal" if str(cfg.dataset) == "ideal" else ""
    return f"{task_name}-{int(cfg.demos)}demo-s{int(cfg.seed)}{tail}"
