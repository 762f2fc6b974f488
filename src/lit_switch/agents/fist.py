"""FIST (Hakhamaneshi et al. 2022; paper App. A.1, Algorithm 4): skills all the way.

Each step: nearest demo state under the retrieval metric, the state H steps later as subgoal g,
z from q_psi(z | s, g) (re-planned every ``replan_every`` steps, sampled or its mean, see
``skills.SkillPolicy``), action from the skill decoder pi(a | s, z). The probe's diagnostic rows
are this agent too: ``fist_mean`` (q_psi's mean z) and ``fist_oracle`` (z from q_phi of the demo's
own window at the retrieved index: the decoder alone, with the skill the demo used there).
"""

from __future__ import annotations

import numpy as np
import torch

from lit_switch.agents.base import Agent, Step
from lit_switch.agents.retrieval import GoalRetriever
from lit_switch.agents.skills import OracleSkillPolicy, SkillPolicy


class FISTAgent(Agent):
    """Args: skill_vae, retriever_args (GoalRetriever keywords), replan_every, sample_z as in
    ``skills.SkillPolicy``; ``name`` its table name; ``oracle``: z from q_phi of the demo's own
    window at the retrieved index instead of q_psi (the probe's ``fist_oracle`` row)."""

    def __init__(self, skill_vae, retriever_args: dict, replan_every: int = 2, sample_z: bool = True,
                 name: str = "fist", oracle: bool = False):
        super().__init__(name, skill_vae.hparams.state_view)
        self.vae = skill_vae
        self.oracle = oracle
        self.replan_every, self.sample_z = replan_every, sample_z
        self.skills = SkillPolicy(skill_vae, replan_every, sample_z)
        self.retriever_args = retriever_args

    def _reset(self, seeds: list[int]) -> None:
        self.retriever = GoalRetriever(self.demo_states, **self.retriever_args)
        if self.oracle:
            self.skills = OracleSkillPolicy(self.vae, self.demo_states, self.demo_actions, self.replan_every,
                                            self.sample_z)
        self.skills.reset(seeds)

    def _act(self, states: torch.Tensor) -> Step:
        idx, goal = self.retriever.lookup(states)
        n = len(states)
        a = self.skills.act(states, self.demo_states[goal], np.arange(n), idx.numpy())
        return Step(a, ["skill"] * n, np.full(n, np.nan), idx.numpy(), goal.numpy())
