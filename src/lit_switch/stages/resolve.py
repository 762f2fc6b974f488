"""The config resolved once, at the edge, into the stages' specs (``lit_switch.specs``).

The command line resolves its config here, and so does each paper job on its node: what a stage
reads is looked up, converted and checked once, and bad input fails with its one-line message
before any data is made, any model loaded or the store touched.
"""

from __future__ import annotations

import os
from pathlib import Path

from omegaconf import DictConfig, OmegaConf

from lit_switch.agents.build import check_agents, roles_of
from lit_switch.agents.retrieval import METRICS
from lit_switch.config import project_root
from lit_switch.data.protocol import check_protocol
from lit_switch.errors import UserError
from lit_switch.evaluation.callback import STARTS, STREAMS, protocol_seeds
from lit_switch.kitchen.tasks import resolve_task
from lit_switch.registry.aliases import finetuned_alias, source_alias
from lit_switch.specs.agents import VAE_STALL, AgentSettings
from lit_switch.specs.evaluation import EvaluationSpec
from lit_switch.specs.inputs import DatasetSpec, InputsSpec
from lit_switch.specs.models import ModelsSpec
from lit_switch.specs.stages import EvaluateSpec, ProbeSpec, Threads
from lit_switch.specs.store import Store


def output_dir(cfg: DictConfig) -> Path:
    """``out`` (relative paths from the cwd), else <project root>/${paths.data}/<preset>."""
    if cfg.out is not None:
        return Path(str(cfg.out)).expanduser().resolve()
    return (project_root() / str(cfg.paths.data) / str(cfg.preset)).resolve()


def workers(cfg: DictConfig) -> int:
    """``workers`` (0 = all cores)."""
    n = int(cfg.workers)
    return n if n > 0 else (os.cpu_count() or 1)


def global_rank(cfg: DictConfig) -> int:
    """This process's DDP rank from the launcher's environment (0 outside DDP)."""
    if "RANK" in os.environ:
        return int(os.environ["RANK"])
    node, local = int(os.environ.get("NODE_RANK", 0)), int(os.environ.get("LOCAL_RANK", 0))
    return node * int(cfg.trainer.devices) + local


def style_of(cfg: DictConfig, stream: str) -> dict:
    """The expert's style (``kitchen.expert.style.Style``) for ``play`` or ``targets``, as a dict."""
    from lit_switch.kitchen.expert.style import Style

    d = cfg.data
    return Style(noise=float(d[stream].noise), labels=str(d[stream].labels), grasp=str(d.expert.grasp),
                 push=str(d.expert.push), world=str(d.world), world_version=world_version(cfg)).to_dict()


def world_version(cfg: DictConfig) -> int | None:
    """``data.world_version`` (null: the named world's current version)."""
    v = cfg.data.world_version
    return None if v is None else int(v)


def dataset_of(cfg: DictConfig, task: str | None = None, recorder=None) -> DatasetSpec:
    """The dataset ``cfg`` names; ``task``: the ideal split's (``cfg.task`` where not given)."""
    from lit_switch.data.generation import dataset_spec, expert_version
    from lit_switch.data.worlds import world_block, world_params

    d = cfg.data
    spec = dataset_spec(seed=int(cfg.seed), play_demos=int(d.play.demos), sets=int(d.play.sets),
                        max_steps=int(d.play.max_steps), target_demos=int(d.targets.demos),
                        chains=list(OmegaConf.to_container(d.play.chains)),
                        arm_std=float(cfg.kitchen.reset.arm_std),
                        play_style=style_of(cfg, "play"), target_style=style_of(cfg, "targets"),
                        crop={"windows": str(d.crop.windows), "coverage": float(d.crop.coverage),
                              "lead": int(d.crop.lead)},
                        expert=expert_version() if recorder is None else getattr(recorder, "__name__", "custom"))
    world = str(d.world)
    version, params = world_params(world, world_version(cfg))
    if params is not None:  # the demonstrator's parameters fix the arrays: part of the dataset fingerprint
        spec["world"] = {"name": world, "version": version, "params": params}
    protocol = {"test_seed": int(cfg.test_seed),
                "heldout": {k: int(cfg.paper.heldout[k]) for k in ("count", "test_seed", "dev_seed")}}
    task = cfg.task if task is None else task
    return DatasetSpec(folder=str(output_dir(cfg)), split=str(cfg.dataset), task=None if task is None else str(task),
                       preset=str(cfg.preset), seed=int(cfg.seed), spec=spec, workers=workers(cfg),
                       rank=global_rank(cfg), world=world_block(world, spec, protocol, version),
                       draft_world=bool(d.draft_world))


def threads_of(cfg: DictConfig) -> Threads:
    return Threads(num_threads=int(cfg.trainer.num_threads), flush_denormal=bool(cfg.trainer.flush_denormal))


def store_of(cfg: DictConfig) -> Store:
    return Store(mlruns=str(cfg.paths.mlruns))


def demo_count(cfg: DictConfig) -> int:
    n = int(cfg.demos)
    if n < 0:
        raise UserError(f"demos={n}: give 0 (no fine-tuning) or more")
    return n


def inputs_of(cfg: DictConfig) -> InputsSpec:
    """The offline dataset (the ideal split of the resolved task) and the target demos of ``cfg``."""
    name, tasks = resolve_task(cfg.task)
    n = demo_count(cfg)
    check_protocol(cfg.protocol, cfg.demo_index)
    return InputsSpec(dataset=dataset_of(cfg, task=name if str(cfg.dataset) == "ideal" else None),
                      task_name=name, tasks=tuple(tasks), demos=n,
                      demo_path=None if cfg.demo is None else str(cfg.demo), seed=int(cfg.seed),
                      arm_std=float(cfg.kitchen.reset.arm_std), max_steps=int(cfg.data.play.max_steps),
                      demo_index=int(cfg.demo_index), protocol=str(cfg.protocol), test_seed=int(cfg.test_seed))


def check_settings(cfg: DictConfig) -> None:
    """Refuse bad evaluation settings up front (before any env process starts or anything trains)."""
    checks = [
        (int(cfg.seeds) >= 1, f"seeds={cfg.seeds}: evaluate at least 1 episode per agent"),
        (int(cfg.video) >= 0, f"video={cfg.video}: give the number of episodes per agent to render (0 = none)"),
        (int(cfg.evaluate.max_steps) >= 1, f"evaluate.max_steps={cfg.evaluate.max_steps}: must be >= 1 (the env's limit is 280)"),
        (str(cfg.retrieval.metric) in METRICS, f"retrieval.metric={cfg.retrieval.metric!r}: use one of {', '.join(METRICS)}"),
        (int(cfg.retrieval.horizon) >= 0, f"retrieval.horizon={cfg.retrieval.horizon}: must be >= 0"),
        (window_of(cfg) is None or window_of(cfg) >= 1,
         f"retrieval.window={cfg.retrieval.get('window')}: must be >= 1 (steps ahead of the last index), or null for the whole demo"),
        (int(cfg.fist.replan_every) >= 1, f"fist.replan_every={cfg.fist.replan_every}: must be >= 1 (1 = every step)"),
        (str(cfg.switch.alpha_mode) in ("auto", "fixed"), f"switch.alpha_mode={cfg.switch.alpha_mode!r}: use auto or fixed"),
        (float(cfg.switch.auto_scale) > 0, f"switch.auto_scale={cfg.switch.auto_scale}: must be > 0"),
        (int(cfg.switch.auto_windows) >= 1, f"switch.auto_windows={cfg.switch.auto_windows}: must be >= 1"),
        (0.0 <= float(cfg.switch.cls_threshold) <= 1.0, f"switch.cls_threshold={cfg.switch.cls_threshold}: must lie in [0, 1]"),
        (str(cfg.evaluate.stream) in STREAMS, f"evaluate.stream={cfg.evaluate.stream!r}: use one of {', '.join(STREAMS)}"),
        (str(cfg.evaluate.start) in STARTS, f"evaluate.start={cfg.evaluate.start!r}: use one of {', '.join(STARTS)}"),
        (float(cfg.evaluate.start_std) >= 0, f"evaluate.start_std={cfg.evaluate.start_std}: must be >= 0 (rad)"),
        (int(cfg.switch.get("stall") or 0) >= 0, f"switch.stall={cfg.switch.get('stall')}: must be >= 0 (0: off)"),
        (int(cfg.switch.get("vae_stall", VAE_STALL)) >= 1,
         f"switch.vae_stall={cfg.switch.get('vae_stall')}: must be >= 1 (switch_vae_stall's steps without progress)"),
        (int(cfg.evaluate.block) >= 1, f"evaluate.block={cfg.evaluate.block}: must be >= 1 (episodes per block)"),
    ]
    for ok, msg in checks:
        if not ok:
            raise UserError(msg)
    check_protocol(cfg.protocol, cfg.demo_index)


def agent_settings(cfg: DictConfig) -> AgentSettings:
    s = cfg.switch
    return AgentSettings(metric=str(cfg.retrieval.metric), horizon=int(cfg.retrieval.horizon),
                         replan_every=int(cfg.fist.replan_every), sample_z=bool(cfg.fist.sample_z),
                         alpha_mode=str(s.alpha_mode), auto_scale=float(s.auto_scale), auto_windows=int(s.auto_windows),
                         alpha_vae=float(s.alpha_vae), alpha_oldvae=float(s.alpha_oldvae),
                         cls_threshold=float(s.cls_threshold), cls_hysteresis=float(s.cls_hysteresis),
                         dwell=int(s.dwell), window=window_of(cfg), stall=int(s.get("stall") or 0),
                         vae_stall=int(s.get("vae_stall", VAE_STALL)))


def window_of(cfg: DictConfig) -> int | None:
    """``retrieval.window``: None (the whole demo) where unset or null."""
    w = cfg.retrieval.get("window")
    return None if w is None else int(w)


def models_of(cfg: DictConfig, task_name: str) -> ModelsSpec:
    """The versions an evaluation of ``task_name`` reads (``evaluation.assemble.resolve_uris``)."""
    ev = cfg.evaluate
    return ModelsSpec(store=store_of(cfg), task_name=task_name, source=source_alias(cfg, task_name),
                      finetuned=str(ev.alias) if ev.alias else finetuned_alias(cfg, task_name),
                      wants_finetuned=bool(ev.alias) or int(cfg.demos) > 0, demos=int(cfg.demos),
                      finetune_skills=bool(cfg.finetune_skills),
                      explicit=tuple((str(r), str(u)) for r, u in ev.models.items() if u),
                      prefix=str(cfg.registry.prefix))


def evaluation_of(cfg: DictConfig, agents=None) -> EvaluationSpec:
    """The evaluation of ``cfg`` (``agents``: the rows, ``cfg.agents`` where not given), checked."""
    check_settings(cfg)
    name, tasks = resolve_task(cfg.task)
    agents = check_agents(cfg.agents if agents is None else agents)
    roles = roles_of(agents, str(cfg.retrieval.metric))
    ev = cfg.evaluate
    protocol, stream = str(cfg.protocol), str(ev.stream)
    seeds = protocol_seeds(protocol, int(cfg.test_seed), tuple(tasks), int(ev.seed), int(cfg.seeds), stream)
    w, h = (int(x) for x in ev.video_size)
    return EvaluationSpec(store=store_of(cfg), models=models_of(cfg, name), agent=agent_settings(cfg),
                          task_name=name, tasks=tuple(tasks), agents=tuple(agents), roles=tuple(roles), seeds=tuple(seeds),
                          protocol=protocol, stream="test" if protocol == "test" else stream, start=str(ev.start),
                          start_std=float(ev.start_std), reset_arm_std=float(cfg.kitchen.reset.arm_std),
                          max_steps=int(ev.max_steps), block=int(ev.block), workers=int(ev.workers), seed=int(ev.seed),
                          state_view=str(cfg.data.state_view), demos=int(cfg.demos),
                          finetune_skills=bool(cfg.finetune_skills), preset=str(cfg.preset),
                          experiment=str(ev.experiment), traces=bool(ev.traces), video=int(cfg.video),
                          video_size=(w, h))


def evaluate_spec(cfg: DictConfig) -> EvaluateSpec:
    """``lit-switch evaluate``'s spec: bad settings, agents and task fail here, before anything runs."""
    evaluation = evaluation_of(cfg)
    return EvaluateSpec(threads=threads_of(cfg), inputs=inputs_of(cfg), evaluation=evaluation)


def probe_agents(cfg: DictConfig) -> list[str]:
    """``agents`` plus the diagnostic rows ``probe.diagnostics`` (each once, in order)."""
    return check_agents(list(dict.fromkeys([*map(str, cfg.agents), *map(str, cfg.probe.diagnostics)])))


PROBE_MODES = ("subtasks", "transits")

def check_probe(cfg: DictConfig) -> None:
    p = cfg.probe
    checks = [(int(cfg.trials) >= 1, f"trials={cfg.trials}: run at least 1 episode per agent and subtask"),
              (float(p.arm_std) >= 0, f"probe.arm_std={p.arm_std}: must be >= 0 (rad)"),
              (int(p.lead) >= 0, f"probe.lead={p.lead}: must be >= 0 (steps)"),
              (str(p.mode) in PROBE_MODES, f"probe.mode={p.mode}: give subtasks (each subtask alone, from its crop "
                                             "window) or transits (each from the previous subtask's reward)"),
              (float(p.budget_factor) > 0, f"probe.budget_factor={p.budget_factor}: must be > 0"),
              (int(p.min_budget) >= 1, f"probe.min_budget={p.min_budget}: must be >= 1 (steps)"),
              (int(p.block) >= 1, f"probe.block={p.block}: must be >= 1 (trials per block)")]
    for ok, msg in checks:
        if not ok:
            raise UserError(msg)


def probe_spec(cfg: DictConfig) -> ProbeSpec:
    """``lit-switch probe``'s spec: the probe's settings, then the evaluation's, checked."""
    check_probe(cfg)
    evaluation = evaluation_of(cfg, agents=probe_agents(cfg))
    p = cfg.probe
    return ProbeSpec(threads=threads_of(cfg), inputs=inputs_of(cfg), evaluation=evaluation, trials=int(cfg.trials),
                     arm_std=float(p.arm_std), lead=int(p.lead), budget_factor=float(p.budget_factor), mode=str(p.mode),
                     min_budget=int(p.min_budget), block=int(p.block), seed=int(p.seed), experiment=str(p.experiment))
