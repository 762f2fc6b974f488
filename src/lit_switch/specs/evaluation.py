"""What the evaluation callback reads (``evaluation.callback.EvaluationCallback``)."""

from __future__ import annotations

from dataclasses import dataclass

from lit_switch.specs.agents import AgentSettings
from lit_switch.specs.models import ModelsSpec
from lit_switch.specs.store import Store


@dataclass(frozen=True)
class EvaluationSpec:
    """``roles``: the model roles the agents need (``agents.build.roles_of``); ``seeds``: the episodes' seeds of the protocol, resolved; ``stream``: the label the result
    carries (``test`` on the test protocol); ``start``/``start_std``: ``evaluate.start`` and its arm
    noise, ``reset_arm_std`` the reset's (``kitchen.reset.arm_std``); ``seed``: ``evaluate.seed``
    (the auto-alpha windows); ``video``: episodes per agent to render at ``video_size``."""

    store: Store
    models: ModelsSpec
    agent: AgentSettings
    task_name: str
    tasks: tuple[str, ...]
    agents: tuple[str, ...]
    roles: tuple[str, ...]
    seeds: tuple[int, ...]
    protocol: str
    stream: str
    start: str
    start_std: float
    reset_arm_std: float
    max_steps: int
    block: int
    workers: int
    seed: int
    state_view: str
    demos: int
    finetune_skills: bool
    preset: str
    experiment: str
    traces: bool = True
    video: int = 0
    video_size: tuple[int, int] = (480, 480)
