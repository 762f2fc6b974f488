"""The acting contract every agent meets, over a batch of N environments.

``reset(demo, seeds)`` takes the target demonstration (one ``Trajectory``, shared by all envs)
and one seed per env (each env's sampling noise is its own stream, so acting on a batch gives
the same actions as acting env by env); ``act(obs)`` takes the raw observations (N, 59) and
returns actions (N, 9) in [-1, 1] from one forward pass for the whole batch. Per env and per
step the agent appends to ``traces[i]`` what it did: the policy that acted, the switching score
(classifier output or reconstruction error, NaN where none), the index of the demo state it
retrieved and of the subgoal.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np
import torch

from lit_switch.data.trajectory import Trajectory, state_view


@dataclass
class Trace:
    """One env's per-step record: policy name, score, retrieved demo index, subgoal index."""

    policy: list[str] = field(default_factory=list)
    score: list[float] = field(default_factory=list)
    index: list[int] = field(default_factory=list)
    goal: list[int] = field(default_factory=list)

    def add(self, policy: str, score: float, index: int, goal: int) -> None:
        self.policy.append(policy)
        self.score.append(float(score))
        self.index.append(int(index))
        self.goal.append(int(goal))

    def cut(self, n: int) -> Trace:
        return Trace(self.policy[:n], self.score[:n], self.index[:n], self.goal[:n])

    def to_dict(self) -> dict:
        return {"policy": self.policy, "score": [None if np.isnan(s) else round(s, 6) for s in self.score],
                "index": self.index, "goal": self.goal}


@dataclass
class Step:
    """What ``_act`` returns for the batch: actions (N, a) and the per-env trace fields."""

    actions: torch.Tensor
    policy: Sequence[str]
    score: np.ndarray
    index: np.ndarray
    goal: np.ndarray


class Agent:
    """Base of every agent: demo handling, state view, traces; subclasses implement ``_act``.

    Args:
        name: the agent's table name (``gcbc``, ``switch_cls``, ...).
        view: the state view its models were trained on ('positions' | 'full').
    """

    def __init__(self, name: str, view: str):
        self.name = name
        self.view = view
        self.demo: Trajectory | None = None
        self.traces: list[Trace] = []

    def states(self, obs: np.ndarray) -> torch.Tensor:
        """Raw observations (N, 59) -> the models' states (N, d), float32."""
        return torch.as_tensor(state_view(np.asarray(obs, dtype=np.float32), self.view), dtype=torch.float32)

    def reset(self, demo: Trajectory, seeds: Sequence[int], t0: int = 0) -> None:
        """Start N = len(seeds) episodes imitating ``demo``; ``t0``: the demo step the episodes
        start at (0 from a reset; the probe starts mid-demo), where ``replay`` begins playing."""
        self.demo = demo
        self.n = len(seeds)
        self.t = int(t0)
        self.demo_states = torch.as_tensor(
            state_view(demo.observations, self.view, has_velocities=demo.has_velocities), dtype=torch.float32)
        self.demo_actions = torch.as_tensor(demo.actions, dtype=torch.float32)
        self.traces = [Trace() for _ in seeds]
        self._reset([int(s) for s in seeds])

    def _reset(self, seeds: list[int]) -> None:
        """Per-agent state (retrieval index, skills, demo scan); nothing by default."""

    @torch.no_grad()
    def act(self, obs: np.ndarray) -> np.ndarray:
        """Raw observations (N, 59) -> actions (N, 9) float64 in [-1, 1]."""
        if self.demo is None:
            raise RuntimeError(f"{self.name}: call reset(demo, seeds) before act(obs)")
        states = self.states(obs)
        if states.shape[0] != self.n:
            raise ValueError(f"{self.name}: act got {states.shape[0]} observations for {self.n} envs")
        step = self._act(states)
        for i, tr in enumerate(self.traces):
            tr.add(step.policy[i], step.score[i], step.index[i], step.goal[i])
        self.t += 1
        return np.clip(step.actions.double().numpy(), -1.0, 1.0)

    def _act(self, states: torch.Tensor) -> Step:
        raise NotImplementedError
