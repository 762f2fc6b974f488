"""A batch of FrankaKitchen-v1 envs of one target task, over the cores, with the agents beside them.

``KitchenEnvs(tasks, n_envs, workers, arm_std, block=B)``: ``reset(seeds[, starts])`` starts every env
through ``kitchen.episode_start.EpisodeStart`` (the seeded perturbed reset, or a recorded state
plus the seed's arm noise); ``step(actions, active)`` steps the active envs and returns the
observations (N, 59) and, per env, the subtasks completed at that step; ``play(agent, ...)``
plays whole episodes (``episode.play``).

The episodes are laid out in **blocks** of ``block`` consecutive envs (the last one may be
shorter), and an agent acts on one block at a time: one batched forward pass per block and
step. The layout depends on ``n_envs`` and ``block`` only, never on the process count, because
the nets' float32 outputs depend on the batch size and the thread count in their last bits
(measured on the trained task1 agents: up to 1e-5 in an action between batches of 20, 10, 5
and 1, and between 1 and 2 threads; docs/notes/scripts/batch_bits.py), and a switching agent near its
threshold can take the other branch on such a bit. So ``workers`` 1 and N give the same
episodes to the bit. With ``workers > 1`` the blocks are dealt out contiguously to
``min(workers, blocks)`` worker processes ('forkserver', ``torch.set_num_threads(1)``), talking
over pipes; each plays its blocks one after another. ``workers <= 1`` plays them in this
process (also on one thread while it plays).

Why the agent goes to the workers: with the forward pass in this process, the workers waited
for it every step and it waited for them (2 cores gave 1.4x one core's steps/s, not 2x). So
``play`` sends each worker one pickled copy of the agent per call and the worker plays its
blocks' episodes to the end alone; only the episodes (results, traces, kept states) come
back. Where a block is played does not matter because every agent acts on each env from that
env's observations and its own seeded noise stream alone (``agents.base``;
``tests/test_agents.py``), and the block's batch is the same everywhere. Why our own pool rather than Gymnasium's
``AsyncVectorEnv`` (which ``EpisodeStart`` also serves, ``kitchen.episode_start.vector_env``):
it runs one process per env, so an agent inside it would run one forward pass per env per
step instead of one per block, and its forward costs nearly as much for 1 env as for 8;
bench/rollout_throughput.py measures both (docs/benchmarks.md).
"""

from __future__ import annotations

import multiprocessing as mp
import os
import pickle
import signal
import warnings

import numpy as np

from lit_switch.evaluation.episode import Episode, play
from lit_switch.kitchen.env import OBS_DIM


def block_sizes(n: int, block: int) -> list[int]:
    """The layout of ``n`` episodes: consecutive blocks of ``block`` (the last one shorter)."""
    if int(block) < 1:
        raise ValueError(f"block={block}: give at least 1 episode per block")
    return [min(int(block), n - lo) for lo in range(0, n, int(block))]


def spans(sizes) -> list[tuple[int, int]]:
    """(lo, hi) of consecutive parts of these sizes."""
    ends = np.cumsum([0, *sizes]).tolist()
    return list(zip(ends[:-1], ends[1:], strict=True))


def kept_in(keep: int, lo: int, hi: int) -> int:
    """How many of envs [lo, hi) are among the first ``keep`` (those that keep their states)."""
    return int(np.clip(keep - lo, 0, hi - lo))


class _Block:
    """Some envs of the batch, in whichever process runs them; the batch interface ``play`` uses."""

    def __init__(self, envs: list):
        self.envs = envs
        self.obs = np.zeros((len(envs), OBS_DIM))

    @classmethod
    def make(cls, tasks: tuple[str, ...], n: int, arm_std: float, max_steps: int) -> _Block:
        from lit_switch.kitchen.episode_start import make_started_env

        warnings.filterwarnings("ignore")
        return cls([make_started_env(tasks, arm_std, max_steps) for _ in range(n)])

    def reset(self, seeds: list[int], starts: list | None = None) -> np.ndarray:
        starts = starts or [None] * len(seeds)
        self.obs = np.stack([e.reset(seed=int(s), options={"start": st})[0]["observation"]
                             for e, s, st in zip(self.envs, seeds, starts, strict=True)])
        return self.obs.copy()

    def step(self, actions: np.ndarray, active: np.ndarray) -> tuple[np.ndarray, list[list[str]]]:
        done: list[list[str]] = [[] for _ in self.envs]
        for i, env in enumerate(self.envs):
            if active[i]:
                o, _, _, _, info = env.step(actions[i])
                self.obs[i] = o["observation"]
                done[i] = list(info["step_task_completions"])
        return self.obs.copy(), done

    def play_blocks(self, agent, demo, sizes: list[int], seeds: list[int], max_steps: int, keep: int,
                    starts: list, t0: int, tasks: tuple[str, ...]) -> list[Episode]:
        """``episode.play`` on each block of ``sizes`` (consecutive envs of this process) in turn,
        on one thread: one forward pass per block and step, whatever else runs."""
        import torch

        threads = torch.get_num_threads()
        torch.set_num_threads(1)
        try:
            out: list[Episode] = []
            for lo, hi in spans(sizes):
                out += play(agent, demo, _Block(self.envs[lo:hi]), seeds[lo:hi], max_steps,
                            kept_in(keep, lo, hi), starts[lo:hi], t0, tasks)
            return out
        finally:
            torch.set_num_threads(threads)

    def play(self, blob: bytes, *args) -> list[Episode]:
        """``play_blocks`` with the agent and demo unpickled from ``blob`` (a worker's own copy)."""
        agent, demo = pickle.loads(blob)
        return self.play_blocks(agent, demo, *args)

    def close(self) -> None:
        for e in self.envs:
            e.close()


def _serve(conn, tasks, n, arm_std, max_steps) -> None:
    """A worker: build the block, then answer reset / step / play until close (or the parent goes).
    Ctrl-C is the parent's: it closes (or ends) the workers, so none prints its own traceback."""
    os.environ.setdefault("OMP_NUM_THREADS", "1")
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    block = _Block.make(tasks, n, arm_std, max_steps)
    conn.send(("ok", "ready"))
    while True:
        try:
            cmd, payload = conn.recv()
        except EOFError:
            break
        if cmd not in ("reset", "step", "play"):
            break
        try:
            out = ("ok", getattr(block, cmd)(*payload))
        except Exception as e:  # noqa: BLE001 - raised again in the parent
            out = ("error", e)
        try:
            conn.send(out)
        except (pickle.PicklingError, TypeError, AttributeError):
            conn.send(("error", RuntimeError(f"{type(out[1]).__name__}: {out[1]}")))
    block.close()
    conn.close()


def worker_count(workers: int, n_envs: int) -> int:
    """``workers`` (0 = all cores), never more than envs."""
    w = int(workers) if int(workers) > 0 else (os.cpu_count() or 1)
    return max(1, min(w, n_envs))


class KitchenEnvs:
    """N envs of ``tasks``; see the module docstring."""

    def __init__(self, tasks, n_envs: int, *, workers: int = 1, arm_std: float = 0.0, max_steps: int = 280,
                 block: int = 10):
        self.tasks = tuple(tasks)
        self.n = int(n_envs)
        self.block_sizes = block_sizes(self.n, block)
        self.workers = worker_count(workers, len(self.block_sizes))
        self.layout = [b.tolist() for b in np.array_split(self.block_sizes, self.workers)]  # worker -> its blocks
        sizes = [sum(b) for b in self.layout]
        self.bounds = np.cumsum([0] + sizes)
        self.worker_spans = spans(sizes)  # (lo, hi) of each worker's envs
        self.obs = np.zeros((self.n, OBS_DIM))
        self.conns, self.procs = [], []
        self.busy = False  # a request is out and its answers not all in (an interrupted wait)
        if self.workers == 1:
            self.local = _Block.make(self.tasks, self.n, arm_std, max_steps)
            return
        self.local = None
        ctx = mp.get_context("forkserver")
        for k in sizes:
            parent, child = ctx.Pipe()
            p = ctx.Process(target=_serve, args=(child, self.tasks, k, arm_std, max_steps), daemon=True)
            p.start()
            self.conns.append(parent)
            self.procs.append(p)
        self._gather()

    def _send(self, cmd: str, payloads: list[tuple]) -> list:
        """One request per worker (``payloads[i]`` to worker i), then every answer, in order."""
        for c, p in zip(self.conns, payloads, strict=True):
            c.send((cmd, p))
        return self._gather()

    def _gather(self) -> list:
        """Every worker's answer; a worker's exception is raised here once all have answered."""
        self.busy = True
        answers = [c.recv() for c in self.conns]
        self.busy = False
        for kind, value in answers:
            if kind == "error":
                raise value
        return [value for _, value in answers]

    def _checked(self, seeds, starts) -> tuple[list[int], list]:
        seeds = [int(s) for s in seeds]
        if len(seeds) != self.n:
            raise ValueError(f"reset got {len(seeds)} seeds for {self.n} envs")
        starts = list(starts) if starts is not None else [None] * self.n
        if len(starts) != self.n:
            raise ValueError(f"reset got {len(starts)} starts for {self.n} envs")
        return seeds, starts

    def reset(self, seeds, starts=None) -> np.ndarray:
        """Start env i from ``starts[i]`` (a ``kitchen.starts.Start``, or None: the perturbed
        reset of ``seeds[i]``), with the arm noise of ``seeds[i]``; returns the observations."""
        seeds, starts = self._checked(seeds, starts)
        if self.local is not None:
            self.obs = self.local.reset(seeds, starts)
        else:
            self.obs = np.concatenate(self._send("reset", [(seeds[lo:hi], starts[lo:hi]) for lo, hi in self.worker_spans]))
        return self.obs.copy()

    def step(self, actions: np.ndarray, active: np.ndarray | None = None) -> tuple[np.ndarray, list[list[str]]]:
        actions = np.asarray(actions, dtype=np.float64)
        active = np.ones(self.n, dtype=bool) if active is None else np.asarray(active, dtype=bool)
        if self.local is not None:
            self.obs, done = self.local.step(actions, active)
            return self.obs.copy(), done
        parts = self._send("step", [(actions[lo:hi], active[lo:hi]) for lo, hi in self.worker_spans])
        self.obs = np.concatenate([p[0] for p in parts])
        return self.obs.copy(), [d for p in parts for d in p[1]]

    def play(self, agent, demo, seeds, max_steps: int, keep: int = 0, starts=None, t0: int = 0,
             tasks: tuple[str, ...] | None = None) -> list[Episode]:
        """``episode.play`` of ``agent`` on all N envs, block by block (module docstring): in each
        worker with its own copy of the agent (pickled once per call), or in this process with
        the agent itself when ``workers == 1``. The episodes in env order."""
        seeds, starts = self._checked(seeds, starts)
        tasks = self.tasks if tasks is None else tuple(tasks)
        if self.local is not None:
            return self.local.play_blocks(agent, demo, self.block_sizes, seeds, max_steps, keep, starts, t0, tasks)
        try:
            blob = pickle.dumps((agent, demo))
        except Exception as e:  # noqa: BLE001 - any pickling failure means the same thing here
            raise ValueError(f"agent {getattr(agent, 'name', agent)!r} cannot be copied to the env workers "
                             f"({type(e).__name__}: {e}): give it picklable parts, or use workers=1") from e
        parts = self._send("play", [(blob, self.layout[i], seeds[lo:hi], max_steps, kept_in(keep, lo, hi),
                                     starts[lo:hi], t0, tasks) for i, (lo, hi) in enumerate(self.worker_spans)])
        return [e for p in parts for e in p]

    def close(self) -> None:
        """Close the envs and end the workers: at once when a request was cut short (Ctrl-C
        mid-episode), since those workers are still busy with it."""
        if self.local is not None:
            self.local.close()
        if not self.busy:
            for c in self.conns:
                try:
                    c.send(("close", None))
                except (OSError, BrokenPipeError):
                    pass
        for p in self.procs:
            if not self.busy:
                p.join(timeout=5)
            if p.is_alive():
                p.terminate()
                p.join(timeout=5)
        self.conns, self.procs = [], []

    def __enter__(self) -> KitchenEnvs:
        return self

    def __exit__(self, *exc) -> None:
        self.close()
