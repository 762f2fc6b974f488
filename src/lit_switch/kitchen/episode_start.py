"""The episode start as a Gymnasium wrapper, so any env stack, vector envs included, starts episodes alike.

``EpisodeStart(env, arm_std, index)``: ``reset(seed=s, options=...)`` is ``kitchen.starts.restore``
(the seeded perturbed reset, or a recorded ``Start`` plus the seed's arm noise) instead of the
plain ``env.reset(seed=s)``. The start comes from ``options``:

- ``None`` or ``{}``: the perturbed reset of ``seed``;
- ``{"start": Start | None}``: that start, for a single env;
- ``{"starts": [Start | None, ...]}``: one start per env of a vector env. Gymnasium's vector envs
  pass one ``options`` dict to every sub-env (only the seeds are per env), so each wrapper
  picks entry ``index``, its own position in the vector env (``vector_env`` numbers them).

A seed is required: a start is a function of the episode seed, and a reset without one (a
vector env's autoreset after a time limit) would not be reproducible, so it is refused.
"""

from __future__ import annotations

import gymnasium as gym

from lit_switch.kitchen.starts import Start, restore


class EpisodeStart(gym.Wrapper):
    """See the module docstring. ``arm_std``: the N(0, arm_std^2) arm noise (rad) of every start."""

    def __init__(self, env: gym.Env, arm_std: float, index: int = 0):
        super().__init__(env)
        if arm_std < 0:
            raise ValueError(f"arm_std={arm_std}: must be >= 0")
        self.arm_std = float(arm_std)
        self.index = int(index)

    def start_of(self, options: dict | None) -> Start | None:
        """The start that ``options`` names for this env (see the module docstring)."""
        options = options or {}
        if "starts" in options:
            starts = options["starts"]
            if self.index >= len(starts):
                raise ValueError(f"options['starts'] has {len(starts)} entries: none for env {self.index}")
            return starts[self.index]
        return options.get("start")

    def reset(self, *, seed: int | None = None, options: dict | None = None):
        if seed is None:
            raise ValueError("EpisodeStart.reset needs seed=: an episode's start is a function of its seed "
                             "(a vector env's autoreset calls reset without one)")
        return restore(self.env, int(seed), self.start_of(options), self.arm_std)


def make_started_env(tasks, arm_std: float, max_steps: int, index: int = 0) -> EpisodeStart:
    """A FrankaKitchen-v1 env of ``tasks`` that starts episodes with ``EpisodeStart``; its time
    limit lies one step past ``max_steps`` and nothing terminates it, so a rollout of
    ``max_steps`` steps ends it, never the env (and no vector env autoresets it)."""
    from lit_switch.kitchen.env import make_env

    return EpisodeStart(make_env(tuple(tasks), max_episode_steps=max_steps + 1, terminate=False), arm_std, index)


def vector_env(tasks, n: int, arm_std: float, max_steps: int, asynchronous: bool = True) -> gym.vector.VectorEnv:
    """``n`` such envs in Gymnasium's ``AsyncVectorEnv`` (one process per env, 'forkserver') or
    ``SyncVectorEnv``; reset it with ``seed=[...]`` (one per env) and ``options={"starts": [...]}``."""
    tasks = tuple(tasks)
    fns = [lambda i=i: make_started_env(tasks, arm_std, max_steps, i) for i in range(int(n))]
    if asynchronous:
        return gym.vector.AsyncVectorEnv(fns, context="forkserver")
    return gym.vector.SyncVectorEnv(fns)
