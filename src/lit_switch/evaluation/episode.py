"""One evaluated episode (``Episode``) and the step loop that plays a batch of them (``play``).

``play`` is the loop between ``Agent.act`` and a batch of envs: it runs wherever the envs are,
on one block of envs (``evaluation.envs``: a fixed layout of blocks), in this process
(``KitchenEnvs(workers=1)``) or inside the env worker that holds the block, with the worker's
own copy of the agent, so a whole episode crosses no pipe step by step. An episode ends when all target subtasks are done
or after ``max_steps`` (280, the env's TimeLimit). Each env is stepped until it ends; the agent
acts on the whole block every step (one forward pass) and an ended env's action is dropped.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from lit_switch.agents.base import Agent, Trace
from lit_switch.data.trajectory import Trajectory, state_view
from lit_switch.evaluation.chain import TOUCH
from lit_switch.kitchen.tasks import OBS_ELEMENT_INDICES, SUBTASKS


@dataclass
class Episode:
    """One evaluated episode: seed, target subtasks completed (name, step) in order, trace."""

    agent: str
    seed: int
    tasks: tuple[str, ...]
    completed: list[tuple[str, int]]
    length: int
    trace: Trace
    positions: np.ndarray | None = None  # (length + 1, 30) states, kept for a video only
    touched: list[tuple[str, int]] | None = None  # non-target subtasks whose object moved (``chain.TOUCH``), first step each

    @property
    def reward(self) -> int:
        return len(self.completed)

    @property
    def success(self) -> bool:
        return self.reward == len(self.tasks)

    @property
    def ordered(self) -> bool:
        return self.success and tuple(t for t, _ in self.completed) == self.tasks

    @property
    def skill_steps(self) -> int:
        return sum(p == "skill" for p in self.trace.policy[: self.length])

    @property
    def switches(self) -> int:
        """Changes of the acting policy (skill <-> gcbc) over the episode."""
        p = self.trace.policy[: self.length]
        return sum(a != b for a, b in zip(p, p[1:], strict=False))

    def to_dict(self, trace: bool = True) -> dict:
        out = {"agent": self.agent, "seed": self.seed, "tasks": list(self.tasks),
               "completed": [[t, s] for t, s in self.completed], "reward": self.reward,
               "success": self.success, "ordered": self.ordered, "length": self.length,
               "skill_steps": self.skill_steps, "switches": self.switches,
               "touched": [[t, s] for t, s in self.touched or []]}
        if trace:
            out["trace"] = self.trace.cut(self.length).to_dict()
        return out


def play(agent: Agent, demo: Trajectory, envs, seeds: list[int], max_steps: int, keep: int,
         starts: list | None, t0: int, tasks: tuple[str, ...]) -> list[Episode]:
    """``len(seeds)`` episodes of ``agent`` on ``envs`` (any batch with ``reset(seeds, starts)``
    -> obs (N, 59) and ``step(actions, active)`` -> (obs, per-env completions)); the first
    ``keep`` episodes keep their states. Arguments as ``rollout.run_episodes``."""
    obs = envs.reset(seeds, starts)
    agent.reset(demo, seeds, t0)
    n = len(seeds)
    completed: list[list[tuple[str, int]]] = [[] for _ in range(n)]
    others = [(t, np.asarray(OBS_ELEMENT_INDICES[t])) for t in SUBTASKS if t not in tasks]
    found = state_view(obs, "positions")  # where the episode found every object (the chain report's "wrong object")
    touched: list[list[tuple[str, int]]] = [[] for _ in range(n)]
    active = np.ones(n, dtype=bool)
    length = np.full(n, max_steps)
    kept = [[] for _ in range(min(keep, n))]
    for t in range(max_steps):
        for i, rows in enumerate(kept):
            if active[i]:
                rows.append(state_view(obs[i:i + 1], "positions")[0])
        actions = agent.act(obs)
        obs, done = envs.step(actions, active)
        pos = state_view(obs, "positions")
        for task, idx in others:
            moved = np.linalg.norm(pos[:, idx] - found[:, idx], axis=1) > TOUCH
            for i in np.flatnonzero(moved & active):
                if task not in (c for c, _ in touched[i]):
                    touched[i].append((task, t))
        for i in np.flatnonzero(active):
            for task in done[i]:
                if task in tasks and task not in (c for c, _ in completed[i]):
                    completed[i].append((task, t))
            if len(completed[i]) == len(tasks):
                active[i] = False
                length[i] = t + 1
        if not active.any():
            break
    for i, rows in enumerate(kept):
        if len(rows) == length[i]:
            rows.append(state_view(obs[i:i + 1], "positions")[0])  # the state the last action led to
    return [Episode(agent.name, seeds[i], tasks, completed[i], int(length[i]), agent.traces[i],
                    np.stack(kept[i]) if i < len(kept) else None, touched[i]) for i in range(n)]
