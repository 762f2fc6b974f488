"""The flat agents: ``replay`` (the demo's actions, open loop), ``bc`` and ``gcbc`` (paper Sec. 4.3).

replay is the no-learning baseline: it shows how much of a result closed-loop imitation earns
over playing the demonstration back from a perturbed reset. gcbc conditions on the subgoal of
FIST's retrieval (``retrieval.GoalRetriever``), as the paper's GCBC baseline does.
"""

from __future__ import annotations

import numpy as np
import torch

from lit_switch.agents.base import Agent, Step
from lit_switch.agents.retrieval import GoalRetriever


class ReplayAgent(Agent):
    """a_t = demo action t (zeros once the demo is over); no model, no feedback."""

    def __init__(self, view: str = "positions"):
        super().__init__("replay", view)

    def _act(self, states: torch.Tensor) -> Step:
        n, T = len(states), len(self.demo_actions)
        t = min(self.t, T)
        a = self.demo_actions[t] if t < T else torch.zeros(self.demo_actions.shape[1])
        nan = np.full(n, np.nan)
        return Step(a.expand(n, -1).clone(), ["replay"] * n, nan, np.full(n, t), np.full(n, t))


class BCAgent(Agent):
    """a = pi_BC(s): no goal, no demo look-up (the demo only fine-tuned the model)."""

    def __init__(self, bc):
        super().__init__("bc", bc.hparams.state_view)
        self.bc = bc

    def _act(self, states: torch.Tensor) -> Step:
        n = len(states)
        return Step(self.bc.act(states), ["bc"] * n, np.full(n, np.nan), np.full(n, -1), np.full(n, -1))


class GCBCAgent(Agent):
    """a = pi_GCBC(s, g), g the H-step look-ahead of the nearest demo state."""

    def __init__(self, gcbc, retriever_args: dict):
        super().__init__("gcbc", gcbc.hparams.state_view)
        self.gcbc = gcbc
        self.retriever_args = retriever_args

    def _reset(self, seeds: list[int]) -> None:
        self.retriever = GoalRetriever(self.demo_states, **self.retriever_args)

    def _act(self, states: torch.Tensor) -> Step:
        idx, goal = self.retriever.lookup(states)
        a = self.gcbc.act(states, self.demo_states[goal])
        n = len(states)
        return Step(a, ["gcbc"] * n, np.full(n, np.nan), idx.numpy(), goal.numpy())
