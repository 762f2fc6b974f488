"""Seeded episodes of one agent over a batch of envs: what the evaluation and the probe call.

``run_episodes`` plays the episodes where the envs live: in this process with ``agent``
itself, or in the env workers, each with its own copy of ``agent`` for its blocks of envs
(``evaluation.envs``); the episodes and traces are the same either way
(``tests/test_evaluation_kitchen.py``). The loop itself and ``Episode`` are in
``evaluation.episode``.
"""

from __future__ import annotations

from lit_switch.agents.base import Agent
from lit_switch.data.trajectory import Trajectory
from lit_switch.evaluation.envs import KitchenEnvs
from lit_switch.evaluation.episode import Episode

__all__ = ["Episode", "run_episodes"]


def run_episodes(agent: Agent, demo: Trajectory, envs: KitchenEnvs, seeds, max_steps: int = 280,
                 keep: int = 0, starts=None, t0: int = 0, tasks: tuple[str, ...] | None = None) -> list[Episode]:
    """``len(seeds) == envs.n`` episodes of ``agent`` imitating ``demo``, all envs at once.

    ``keep``: the first ``keep`` episodes also keep their states (positions view) for a video.
    ``starts``: per env a ``kitchen.starts.Start`` (None: the perturbed reset), ``t0`` the demo
    step they stand for (the probe); ``tasks``: the subtasks that count (default: the envs').
    Afterwards ``agent.traces[i]`` is episode i's trace, wherever it was played.
    """
    episodes = envs.play(agent, demo, seeds, max_steps, keep, starts, t0, tasks)
    agent.traces = [e.trace for e in episodes]
    return episodes
