"""The evaluation Callback: registered versions -> agents -> seeded kitchen episodes -> metrics.

``EvaluationCallback(spec, demo, offline)`` runs after a fit (``on_fit_end``:
``finetune`` attaches it, so its result lands in the fine-tuning run; it resolves the versions
the fit registered) or alone (``run(uris)``: ``lit-switch evaluate`` hands it the versions it
resolved before reading any data). It loads them and calibrates the switches' alphas
(``assemble``), builds each agent of ``spec.agents`` and runs one episode per seed of
``spec.seeds``, the seeds of the protocol
(``protocol_seeds``: ``evaluate.stream`` on the development protocol, the held-out test episodes on
the test protocol), ``evaluate.workers`` env processes at a time. Under ``torch.distributed`` (Lightning
DDP, or ``torchrun ... lit-switch evaluate``) the episodes are sharded across ranks (block i
of ``evaluate.block`` episodes on rank i mod world) and gathered on rank 0, which summarises and logs.
"""

from __future__ import annotations

import sys
import time

import lightning as L
import torch
from lightning.pytorch.callbacks import Callback

from lit_switch.agents.build import build_agent
from lit_switch.data.generation import episode_seed
from lit_switch.data.protocol import heldout_episode_seeds
from lit_switch.data.trajectory import Trajectory
from lit_switch.evaluation.assemble import assemble, resolve_uris
from lit_switch.evaluation.envs import KitchenEnvs, block_sizes, spans
from lit_switch.evaluation.metrics import summarize
from lit_switch.evaluation.probe import demo_start, dev_seeds
from lit_switch.evaluation.rollout import run_episodes
from lit_switch.kitchen.tasks import short_name
from lit_switch.specs.evaluation import EvaluationSpec

EVAL_STREAM = 2  # episode seeds seed * 10^7 + 2 * 10^6 + i: apart from play (0), targets (1), custom targets (3)


STREAMS = ("evaluation", "development")
STARTS = ("reset", "demo")


def eval_seeds(seed: int, n: int, stream: str = "evaluation") -> list[int]:
    """The development protocol's episode seeds: the evaluation stream or the development one."""
    if stream == "development":
        return dev_seeds(seed, 0, n)
    return [episode_seed(int(seed), EVAL_STREAM, 0, i) for i in range(int(n))]


def protocol_seeds(protocol: str, test_seed: int, tasks: tuple[str, ...], seed: int, n: int,
                   stream: str) -> list[int]:
    """The episodes' seeds of ``protocol``: ``stream``'s (development), or the held-out test
    episodes of ``test_seed`` (``data.protocol``), group ``seed`` (``evaluate.seed``), for ``tasks``."""
    if protocol == "test":
        return heldout_episode_seeds(int(test_seed), short_name(tasks), int(seed), int(n))
    return eval_seeds(seed, n, stream)


def episode_starts(spec: EvaluationSpec, demo: Trajectory, n: int) -> tuple[list | None, float]:
    """(per-episode starts, arm noise std) of ``evaluate.start``: the perturbed resets (None,
    ``kitchen.reset.arm_std``), or the demo's first state with ``evaluate.start_std``."""
    if spec.start == "demo":
        return [demo_start(demo, 0)] * n, spec.start_std
    return None, spec.reset_arm_std


def dist_info() -> tuple[int, int]:
    """(rank, world size) of torch.distributed, (0, 1) outside it."""
    if torch.distributed.is_available() and torch.distributed.is_initialized():
        return torch.distributed.get_rank(), torch.distributed.get_world_size()
    return 0, 1


def rank_share(seeds: list[int], block: int, rank: int, world: int) -> list[int]:
    """This rank's seeds: whole blocks of the envs' layout (block i on rank i mod world), so each
    block is played together whatever the world size and the episodes do not depend on it."""
    return [s for lo, hi in spans(block_sizes(len(seeds), block))[rank::world] for s in seeds[lo:hi]]


def gather_to_rank0(obj, rank: int, world: int) -> list | None:
    """Every rank's ``obj`` on rank 0 (a list in rank order), None elsewhere."""
    if world == 1:
        return [obj]
    out = [None] * world if rank == 0 else None
    torch.distributed.gather_object(obj, out, dst=0)
    return out


class EvaluationCallback(Callback):
    """See the module docstring. ``offline`` is the offline trajectories (auto alpha windows)."""

    def __init__(self, spec: EvaluationSpec, demo: Trajectory, offline: list[Trajectory], *,
                 run_id: str | None = None, demo_fingerprint: str = ""):
        self.spec = spec
        self.demo = demo
        self.offline = offline
        self.run_id = run_id
        self.demo_fingerprint = demo_fingerprint
        self.result: dict | None = None
        self.fit_end_s = 0.0  # seconds spent in on_fit_end: the fit's caller times its fit without them

    def on_fit_end(self, trainer: L.Trainer, pl_module: L.LightningModule) -> None:
        if not trainer.interrupted:
            t0 = time.perf_counter()
            trainer.strategy.barrier()  # rank 0 registers in on_fit_end too: every rank then resolves the same versions
            self.result = self.run(resolve_uris(self.spec.models, self.spec.roles))
            self.fit_end_s = time.perf_counter() - t0

    def run(self, uris: dict[str, str]) -> dict | None:
        """Evaluate every agent on the versions ``uris`` (role -> URI, ``assemble.resolve_uris``: the
        caller's, or after a fit those it registered); on rank 0 return (and log) the result dict,
        elsewhere None."""
        from lit_switch.evaluation.report import format_table, log_evaluation

        spec = self.spec
        rank, world = dist_info()
        models, alphas, view = assemble(spec, uris, self.demo, self.offline)
        seeds = list(spec.seeds)
        mine = rank_share(seeds, spec.block, rank, world)
        starts, arm_std = episode_starts(spec, self.demo, len(mine))
        episodes: dict[str, list[dict]] = {}
        filmed: dict[str, list] = {}  # agent -> the Episodes (with states) to render
        keep = spec.video if rank == 0 else 0
        t0 = time.perf_counter()
        if mine:
            with KitchenEnvs(spec.tasks, len(mine), workers=spec.workers, block=spec.block,
                             arm_std=arm_std, max_steps=spec.max_steps) as envs:
                for name in spec.agents:
                    agent = build_agent(name, models, spec.agent, {k: v["used"] for k, v in alphas.items()}, view)
                    t1 = time.perf_counter()
                    eps = run_episodes(agent, self.demo, envs, mine, spec.max_steps, keep=keep, starts=starts)
                    episodes[name] = [e.to_dict(trace=spec.traces) for e in eps]
                    filmed[name] = eps[:keep]
                    if rank == 0:
                        s = summarize(episodes[name])
                        print(f"  {name:<14} success {s['success_rate']:.2f}  reward {s['mean_reward']:.2f}  "
                              f"({time.perf_counter() - t1:.0f} s)", file=sys.stderr)
        parts = gather_to_rank0(episodes, rank, world)
        if rank != 0:
            return None
        order = {s: i for i, s in enumerate(seeds)}
        merged = {name: sorted((e for p in parts for e in p.get(name, [])), key=lambda e: order[e["seed"]])
                  for name in spec.agents}
        result = {
            "task": spec.task_name, "tasks": list(spec.tasks), "seeds": len(seeds),
            "agents": {name: summarize(eps) for name, eps in merged.items()},
            "alpha": alphas, "models": uris, "retrieval": spec.agent.metric,
            "arm_std": arm_std, "start": spec.start, "stream": spec.stream, "protocol": spec.protocol,
            "finetune_skills": spec.finetune_skills,
            "demos": spec.demos, "demo_fingerprint": self.demo_fingerprint,
            "wall_s": round(time.perf_counter() - t0, 1), "world_size": world,
        }
        result["run_id"] = log_evaluation(spec, result, merged, format_table(result), self.run_id)
        if keep:
            from lit_switch.evaluation.report import log_videos

            result["videos"] = log_videos(spec.store, spec.video_size, result["run_id"], filmed)
        self.result = result
        return result
