"""A batch of FrankaKitchen-v1 envs of one target task, stepped in parallel over the cores.

``KitchenEnvs(tasks, n_envs, workers, arm_std)``: ``reset(seeds[, starts])`` starts every env
from its seeded perturbed reset (``kitchen.reset.perturbed_reset``), or from a recorded state
plus the seed's arm noise (``kitchen.starts``); ``step(actions, active)`` steps the
active envs and returns the observations (N, 59) and, per env, the subtasks completed at that
step. With ``workers > 1`` the envs are split into contiguous blocks, one per worker process
('forkserver'), talking over pipes; ``workers <= 1`` steps them in this process. The
observations are the same either way (each env's state depends only on its seed and actions):
bench/rollout_throughput.py measures which is faster.
"""

from __future__ import annotations

import multiprocessing as mp
import os
import warnings

import numpy as np

from lit_switch.kitchen.env import OBS_DIM


class _Block:
    """Envs [lo, hi) of the batch, in whichever process runs them."""

    def __init__(self, tasks: tuple[str, ...], n: int, arm_std: float, max_steps: int):
        from lit_switch.kitchen.env import make_env

        warnings.filterwarnings("ignore")
        self.envs = [make_env(tasks, max_episode_steps=max_steps + 1, terminate=False) for _ in range(n)]
        self.arm_std = float(arm_std)

    def reset(self, seeds: list[int], starts: list | None = None) -> np.ndarray:
        from lit_switch.kitchen.starts import restore

        starts = starts or [None] * len(seeds)
        return np.stack([restore(e, int(s), st, self.arm_std)[0]["observation"]
                         for e, s, st in zip(self.envs, seeds, starts, strict=True)])

    def step(self, actions: np.ndarray, active: np.ndarray, last: np.ndarray) -> tuple[np.ndarray, list[list[str]]]:
        obs = last.copy()
        done: list[list[str]] = [[] for _ in self.envs]
        for i, env in enumerate(self.envs):
            if active[i]:
                o, _, _, _, info = env.step(actions[i])
                obs[i] = o["observation"]
                done[i] = list(info["step_task_completions"])
        return obs, done

    def close(self) -> None:
        for e in self.envs:
            e.close()


def _serve(conn, tasks, n, arm_std, max_steps) -> None:
    os.environ.setdefault("OMP_NUM_THREADS", "1")
    block = _Block(tasks, n, arm_std, max_steps)
    conn.send("ready")
    while True:
        cmd, payload = conn.recv()
        if cmd == "reset":
            conn.send(block.reset(*payload))
        elif cmd == "step":
            conn.send(block.step(*payload))
        else:
            block.close()
            conn.close()
            return


def worker_count(workers: int, n_envs: int) -> int:
    """``workers`` (0 = all cores), never more than envs."""
    w = int(workers) if int(workers) > 0 else (os.cpu_count() or 1)
    return max(1, min(w, n_envs))


class KitchenEnvs:
    """N envs of ``tasks``; see the module docstring."""

    def __init__(self, tasks, n_envs: int, *, workers: int = 1, arm_std: float = 0.0, max_steps: int = 280):
        self.tasks = tuple(tasks)
        self.n = int(n_envs)
        self.workers = worker_count(workers, self.n)
        sizes = [self.n // self.workers + (i < self.n % self.workers) for i in range(self.workers)]
        self.bounds = np.cumsum([0] + sizes)
        self.obs = np.zeros((self.n, OBS_DIM))
        if self.workers == 1:
            self.local = _Block(self.tasks, self.n, arm_std, max_steps)
            self.conns, self.procs = [], []
            return
        self.local = None
        ctx = mp.get_context("forkserver")
        self.conns, self.procs = [], []
        for k in sizes:
            parent, child = ctx.Pipe()
            p = ctx.Process(target=_serve, args=(child, self.tasks, k, arm_std, max_steps), daemon=True)
            p.start()
            self.conns.append(parent)
            self.procs.append(p)
        for c in self.conns:
            c.recv()

    def _blocks(self):
        return [(self.bounds[i], self.bounds[i + 1]) for i in range(self.workers)]

    def reset(self, seeds, starts=None) -> np.ndarray:
        """Start env i from ``starts[i]`` (a ``kitchen.starts.Start``, or None: the perturbed
        reset of ``seeds[i]``), with the arm noise of ``seeds[i]``; returns the observations."""
        seeds = [int(s) for s in seeds]
        if len(seeds) != self.n:
            raise ValueError(f"reset got {len(seeds)} seeds for {self.n} envs")
        starts = list(starts) if starts is not None else [None] * self.n
        if len(starts) != self.n:
            raise ValueError(f"reset got {len(starts)} starts for {self.n} envs")
        if self.local is not None:
            self.obs = self.local.reset(seeds, starts)
        else:
            for c, (lo, hi) in zip(self.conns, self._blocks(), strict=True):
                c.send(("reset", (seeds[lo:hi], starts[lo:hi])))
            self.obs = np.concatenate([c.recv() for c in self.conns])
        return self.obs.copy()

    def step(self, actions: np.ndarray, active: np.ndarray | None = None) -> tuple[np.ndarray, list[list[str]]]:
        actions = np.asarray(actions, dtype=np.float64)
        active = np.ones(self.n, dtype=bool) if active is None else np.asarray(active, dtype=bool)
        if self.local is not None:
            self.obs, done = self.local.step(actions, active, self.obs)
            return self.obs.copy(), done
        for c, (lo, hi) in zip(self.conns, self._blocks(), strict=True):
            c.send(("step", (actions[lo:hi], active[lo:hi], self.obs[lo:hi])))
        parts = [c.recv() for c in self.conns]
        self.obs = np.concatenate([p[0] for p in parts])
        return self.obs.copy(), [d for p in parts for d in p[1]]

    def close(self) -> None:
        if self.local is not None:
            self.local.close()
        for c in self.conns:
            try:
                c.send(("close", None))
            except (OSError, BrokenPipeError):
                pass
        for p in self.procs:
            p.join(timeout=5)
            if p.is_alive():
                p.terminate()
        self.conns, self.procs = [], []

    def __enter__(self) -> KitchenEnvs:
        return self

    def __exit__(self, *exc) -> None:
        self.close()
