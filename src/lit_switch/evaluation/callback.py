"""The evaluation Callback: registered versions -> agents -> seeded kitchen episodes -> metrics.

``EvaluationCallback(cfg, task_name, tasks, demo, offline)`` runs after a fit (``on_fit_end``:
``finetune`` attaches it, so its result lands in the fine-tuning run) or alone (``run()``:
``lit-switch evaluate``). It loads the versions named by the config (``assemble``), builds each
agent of ``cfg.agents`` and runs ``cfg.seeds`` episodes per agent from the seeds of the protocol
(``protocol_seeds``: ``evaluate.stream`` on the development protocol, the held-out test episodes on
the test protocol), ``evaluate.workers`` env processes at a time. Under ``torch.distributed`` (Lightning
DDP, or ``torchrun ... lit-switch evaluate``) the episodes are sharded across ranks (block i
of ``evaluate.block`` episodes on rank i mod world) and gathered on rank 0, which summarises and logs.
"""

from __future__ import annotations

import functools
import sys
import time

import lightning as L
import torch
from lightning.pytorch.callbacks import Callback
from omegaconf import DictConfig

from lit_switch.agents.build import build_agent, check_agents, roles_of
from lit_switch.agents.scan import windows
from lit_switch.data.generation import episode_seed
from lit_switch.data.protocol import check_protocol, heldout_episode_seeds
from lit_switch.data.trajectory import Trajectory, state_view
from lit_switch.errors import UserError
from lit_switch.evaluation.assemble import load_models, offline_windows, resolve_uris, scan_alphas
from lit_switch.evaluation.envs import KitchenEnvs, block_sizes, spans
from lit_switch.evaluation.metrics import summarize
from lit_switch.evaluation.probe import demo_start, dev_seeds
from lit_switch.evaluation.rollout import run_episodes
from lit_switch.kitchen.tasks import short_name

EVAL_STREAM = 2  # episode seeds seed * 10^7 + 2 * 10^6 + i: apart from play (0), targets (1), custom targets (3)


STREAMS = ("evaluation", "development")
STARTS = ("reset", "demo")


def eval_seeds(seed: int, n: int, stream: str = "evaluation") -> list[int]:
    """The development protocol's episode seeds: the evaluation stream or the development one."""
    if stream == "development":
        return dev_seeds(seed, 0, n)
    return [episode_seed(int(seed), EVAL_STREAM, 0, i) for i in range(int(n))]


def protocol_seeds(cfg: DictConfig, tasks: tuple[str, ...]) -> list[int]:
    """The episodes' seeds of ``cfg.protocol``: ``evaluate.stream``'s (development), or the held-out
    test episodes of ``test_seed`` (``data.protocol``), group ``evaluate.seed``, for ``tasks``."""
    if str(cfg.protocol) == "test":
        return heldout_episode_seeds(int(cfg.test_seed), short_name(tasks), int(cfg.evaluate.seed), int(cfg.seeds))
    return eval_seeds(cfg.evaluate.seed, cfg.seeds, str(cfg.evaluate.stream))


def episode_starts(cfg: DictConfig, demo: Trajectory, n: int) -> tuple[list | None, float]:
    """(per-episode starts, arm noise std) of ``evaluate.start``: the perturbed resets (None,
    ``kitchen.reset.arm_std``), or the demo's first state with ``evaluate.start_std``."""
    if str(cfg.evaluate.start) == "demo":
        return [demo_start(demo, 0)] * n, float(cfg.evaluate.start_std)
    return None, float(cfg.kitchen.reset.arm_std)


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


def check_settings(cfg: DictConfig) -> None:
    """Refuse bad evaluation settings up front (before any env process starts or anything trains)."""
    from lit_switch.agents.retrieval import METRICS

    checks = [
        (int(cfg.seeds) >= 1, f"seeds={cfg.seeds}: evaluate at least 1 episode per agent"),
        (int(cfg.video) >= 0, f"video={cfg.video}: give the number of episodes per agent to render (0 = none)"),
        (int(cfg.evaluate.max_steps) >= 1, f"evaluate.max_steps={cfg.evaluate.max_steps}: must be >= 1 (the env's limit is 280)"),
        (str(cfg.retrieval.metric) in METRICS, f"retrieval.metric={cfg.retrieval.metric!r}: use one of {', '.join(METRICS)}"),
        (int(cfg.retrieval.horizon) >= 0, f"retrieval.horizon={cfg.retrieval.horizon}: must be >= 0"),
        (int(cfg.fist.replan_every) >= 1, f"fist.replan_every={cfg.fist.replan_every}: must be >= 1 (1 = every step)"),
        (str(cfg.switch.alpha_mode) in ("auto", "fixed"), f"switch.alpha_mode={cfg.switch.alpha_mode!r}: use auto or fixed"),
        (float(cfg.switch.auto_scale) > 0, f"switch.auto_scale={cfg.switch.auto_scale}: must be > 0"),
        (int(cfg.switch.auto_windows) >= 1, f"switch.auto_windows={cfg.switch.auto_windows}: must be >= 1"),
        (0.0 <= float(cfg.switch.cls_threshold) <= 1.0, f"switch.cls_threshold={cfg.switch.cls_threshold}: must lie in [0, 1]"),
        (str(cfg.evaluate.stream) in STREAMS, f"evaluate.stream={cfg.evaluate.stream!r}: use one of {', '.join(STREAMS)}"),
        (str(cfg.evaluate.start) in STARTS, f"evaluate.start={cfg.evaluate.start!r}: use one of {', '.join(STARTS)}"),
        (float(cfg.evaluate.start_std) >= 0, f"evaluate.start_std={cfg.evaluate.start_std}: must be >= 0 (rad)"),
        (int(cfg.evaluate.block) >= 1, f"evaluate.block={cfg.evaluate.block}: must be >= 1 (episodes per block)"),
    ]
    for ok, msg in checks:
        if not ok:
            raise UserError(msg)
    check_protocol(cfg.protocol, cfg.demo_index)


class EvaluationCallback(Callback):
    """See the module docstring. ``offline`` is the offline trajectories (auto alpha windows)."""

    def __init__(self, cfg: DictConfig, task_name: str, tasks: tuple[str, ...], demo: Trajectory,
                 offline: list[Trajectory], *, run_id: str | None = None, demo_fingerprint: str = ""):
        self.cfg = cfg
        self.task_name = task_name
        self.tasks = tuple(tasks)
        self.demo = demo
        self.offline = offline
        self.run_id = run_id
        self.demo_fingerprint = demo_fingerprint
        self.agents = check_agents(cfg.agents)
        check_settings(cfg)
        self.result: dict | None = None

    def roles(self) -> list[str]:
        return roles_of(self.agents, str(self.cfg.retrieval.metric))

    def on_fit_end(self, trainer: L.Trainer, pl_module: L.LightningModule) -> None:
        if not trainer.interrupted:
            trainer.strategy.barrier()  # rank 0 registers in on_fit_end too: every rank then resolves the same versions
            self.result = self.run()

    def models(self) -> tuple[dict, dict, dict, str]:
        """(role -> uri, role -> module, agent -> alpha dict, state view) for the configured agents."""
        uris = resolve_uris(self.cfg, self.task_name, self.roles())
        models = load_models(self.cfg, uris)
        view = next((str(m.hparams.state_view) for m in models.values()), str(self.cfg.data.state_view))

        @functools.cache  # both VAE scans may calibrate on the same offline windows
        def offline(H: int):
            return offline_windows(self.offline, H, int(self.cfg.switch.auto_windows), int(self.cfg.evaluate.seed), view)

        def demo(H: int):
            s = torch.as_tensor(state_view(self.demo.observations, view, has_velocities=self.demo.has_velocities))
            ws, wa, _ = windows(s, torch.as_tensor(self.demo.actions), H)
            if len(ws) == 0:
                raise UserError(f"the demo has {len(self.demo)} steps, fewer than the skill horizon {H}: give a longer demo")
            return ws, wa

        return uris, models, scan_alphas(self.cfg, models, uris, self.agents, offline, demo), view

    def run(self) -> dict | None:
        """Evaluate every agent; on rank 0 return (and log) the result dict, elsewhere None."""
        from lit_switch.evaluation.report import format_table, log_evaluation

        cfg = self.cfg
        rank, world = dist_info()
        uris, models, alphas, view = self.models()
        seeds = protocol_seeds(cfg, self.tasks)
        mine = rank_share(seeds, int(cfg.evaluate.block), rank, world)
        starts, arm_std = episode_starts(cfg, self.demo, len(mine))
        max_steps = int(cfg.evaluate.max_steps)
        episodes: dict[str, list[dict]] = {}
        filmed: dict[str, list] = {}  # agent -> the Episodes (with states) to render
        keep = int(cfg.video) if rank == 0 else 0
        t0 = time.perf_counter()
        if mine:
            with KitchenEnvs(self.tasks, len(mine), workers=int(cfg.evaluate.workers), block=int(cfg.evaluate.block),
                             arm_std=arm_std, max_steps=max_steps) as envs:
                for name in self.agents:
                    agent = build_agent(name, models, cfg, {k: v["used"] for k, v in alphas.items()}, view)
                    t1 = time.perf_counter()
                    eps = run_episodes(agent, self.demo, envs, mine, max_steps, keep=keep, starts=starts)
                    episodes[name] = [e.to_dict(trace=bool(cfg.evaluate.traces)) for e in eps]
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
                  for name in self.agents}
        result = {
            "task": self.task_name, "tasks": list(self.tasks), "seeds": len(seeds),
            "agents": {name: summarize(eps) for name, eps in merged.items()},
            "alpha": alphas, "models": uris, "retrieval": str(cfg.retrieval.metric),
            "arm_std": arm_std, "start": str(cfg.evaluate.start),
            "stream": "test" if str(cfg.protocol) == "test" else str(cfg.evaluate.stream), "protocol": str(cfg.protocol),
            "finetune_skills": bool(cfg.finetune_skills),
            "demos": int(cfg.demos), "demo_fingerprint": self.demo_fingerprint,
            "wall_s": round(time.perf_counter() - t0, 1), "world_size": world,
        }
        result["run_id"] = log_evaluation(cfg, result, merged, format_table(result), self.run_id)
        if keep:
            from lit_switch.evaluation.report import log_videos

            result["videos"] = log_videos(cfg, result["run_id"], filmed)
        self.result = result
        return result
