"""The acting contract and the eight agents: replay, nn, bc, gcbc, fist, switch_cls, switch_vae, switch_oldvae.

Every agent meets ``reset(demo, seeds)`` / ``act(obs) -> action`` over a batch of envs
(``base.Agent``); ``build_agent`` assembles one from loaded modules (``evaluation.assemble``
loads them from the registry). Agents act, they never train.
"""

from lit_switch.agents.base import Agent
from lit_switch.agents.build import AGENT_ROLES, AGENTS, build_agent

__all__ = ["AGENTS", "AGENT_ROLES", "Agent", "build_agent"]
