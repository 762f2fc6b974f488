"""FIST (Hakhamaneshi et al. 2022; paper App. A.1, Algorithm 4): skills all the way.

Each step: nearest demo state under the retrieval metric, the state H steps later as subgoal g,
z from q_psi(z | s, g) (re-planned every ``replan_every`` steps, sampled or its mean, see
``skills.SkillPolicy``), action from the skill decoder pi(a | s, z).
"""

from __future__ import annotations

import numpy as np
import torch

from lit_switch.agents.base import Agent, Step
from lit_switch.agents.retrieval import GoalRetriever
from lit_switch.agents.skills import SkillPolicy


class FISTAgent(Agent):
    def __init__(self, skill_vae, retriever_args: dict, replan_every: int = 2, sample_z: bool = True):
        super().__init__("fist", skill_vae.hparams.state_view)
        self.skills = SkillPolicy(skill_vae, replan_every, sample_z)
        self.retriever_args = retriever_args

    def _reset(self, seeds: list[int]) -> None:
        self.retriever = GoalRetriever(self.demo_states, **self.retriever_args)
        self.skills.reset(seeds)

    def _act(self, states: torch.Tensor) -> Step:
        idx, goal = self.retriever.lookup(states)
        n = len(states)
        a = self.skills.act(states, self.demo_states[goal], np.arange(n))
        return Step(a, ["skill"] * n, np.full(n, np.nan), idx.numpy(), goal.numpy())
