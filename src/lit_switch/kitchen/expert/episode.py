"""record_episode: run the scripted expert on a chain of subtasks and record everything."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np

from lit_switch.kitchen.env import EPISODE_STEPS, make_env
from lit_switch.kitchen.expert.controller import OPEN, ToolController
from lit_switch.kitchen.expert.human import VERSIONS, Demonstrator
from lit_switch.kitchen.expert.plans import build_plan
from lit_switch.kitchen.expert.segments import run_plan
from lit_switch.kitchen.expert.style import Style
from lit_switch.kitchen.expert.transit import transit
from lit_switch.kitchen.reset import DEFAULT_ARM_STD, perturbed_reset
from lit_switch.kitchen.starts import sim_state, sim_state_size
from lit_switch.kitchen.tasks import SUBTASKS, completions_from_object_qpos, validate_sequence

NOISE_CORR = 0.5  # AR(1) coefficient of the action noise (0 = white)
START_PAUSE = (3, 6)  # steps the expert waits at reset before moving (a human's reaction time)
PLAN_RETRIES = 1  # a plan that ends without its reward is rebuilt from the scene and run again


@dataclass
class EpisodeRecord:
    """One expert episode of T = max_steps env steps.

    observations (T+1, 59) float32 env observation incl. the reset one; actions (T, 9) float32,
    the labels of ``style.labels``: the clipped action sent to env.step (``executed``) or the
    expert's action before its noise (``intended``); executed (T, 9) float32 what env.step got;
    rewards (T,) float32; completions (T, 7) bool (SUBTASKS order, True at the step the env
    reports the task); object_state (T+1, 21) float32 noise-free qpos[9:30]; sim_state (T+1, k)
    float64 the MuJoCo state before each step and after the last (``kitchen.starts``);
    reward_steps: task -> step index t in [0, T); success: all reward steps < 280; held: every
    task within threshold at step min(280, T); length: 1 + the last reward step, or T if not
    all tasks completed. info: the segment log and ``phases`` (``phases_of``).
    """

    observations: np.ndarray
    actions: np.ndarray
    rewards: np.ndarray
    completions: np.ndarray
    object_state: np.ndarray
    tasks: tuple[str, ...]
    seed: int
    reward_steps: dict[str, int]
    success: bool
    held: bool
    length: int
    info: dict = field(default_factory=dict)
    executed: np.ndarray | None = None
    sim_state: np.ndarray | None = None


class _EpisodeOver(Exception):
    """Raised by the runner when the step budget is used up."""


class _Recorder:
    """Steps the env, records each transition, and tells segments when a reward fired."""

    def __init__(self, env, rng: np.random.Generator, style: Style, max_steps: int,
                 first_obs: np.ndarray) -> None:
        self.env = env
        self.rng = rng
        self.ctrl = ToolController(env, rng, style.noise, NOISE_CORR)
        self.intended = style.labels == "intended"
        self.max_steps = max_steps
        self.t = 0
        self.obs = np.zeros((max_steps + 1, first_obs.shape[0]), dtype=np.float32)
        self.obj = np.zeros((max_steps + 1, 21), dtype=np.float32)
        self.sim = np.zeros((max_steps + 1, sim_state_size(env)))
        self.act = np.zeros((max_steps, 9), dtype=np.float32)
        self.label = np.zeros((max_steps, 9), dtype=np.float32)
        self.rew = np.zeros(max_steps, dtype=np.float32)
        self.comp = np.zeros((max_steps, len(SUBTASKS)), dtype=bool)
        self.reward_steps: dict[str, int] = {}
        self.obs[0] = first_obs
        self.obj[0] = self.ctrl.data.qpos[9:30]
        self.sim[0] = sim_state(env)

    def done(self, task: str) -> bool:
        return task in self.reward_steps

    def step(self, action: np.ndarray) -> None:
        if self.t >= self.max_steps:
            raise _EpisodeOver
        a = np.asarray(action, dtype=np.float32)
        label = a
        if self.intended:
            last = self.ctrl.last_action
            if last is None or not np.array_equal(np.asarray(last, np.float32), a):
                raise RuntimeError("intended labels need every action to come from the controller")
            label = np.asarray(self.ctrl.last_intended, dtype=np.float32)
        obs, rew, _, _, info = self.env.step(a)
        t = self.t
        self.act[t] = a
        self.label[t] = label
        self.rew[t] = rew
        self.obs[t + 1] = obs["observation"]
        self.obj[t + 1] = self.ctrl.data.qpos[9:30]
        self.sim[t + 1] = sim_state(self.env)
        for task in info["step_task_completions"]:
            self.comp[t, SUBTASKS.index(task)] = True
            self.reward_steps.setdefault(task, t)
        self.t += 1

    def hold(self, n: int | None = None, grip: float = OPEN) -> None:
        """Hold the current pose, the gripper at ``grip`` (open), for n steps (None: until the end)."""
        p, r = self.ctrl.tool_pose()
        k = 0
        while n is None or k < n:
            self.step(self.ctrl.cartesian_action(p, r, grip, 0.03, 0.1, 0.05))
            k += 1


_ENV_CACHE: dict[tuple, object] = {}


def _env_for(tasks: tuple[str, ...], max_steps: int):
    """The env for (tasks, max_steps), reused across calls in this process (one at a time).

    Building FrankaKitchen-v1 costs about as much as 100 env steps; reset() restores the full
    MuJoCo state (mj_resetData + init_qpos), so reuse does not change any recorded array.
    """
    key = (tasks, max_steps)
    if key not in _ENV_CACHE:
        for old in _ENV_CACHE.values():
            old.close()
        _ENV_CACHE.clear()
        _ENV_CACHE[key] = make_env(tasks, max_episode_steps=max_steps, terminate=False)
    return _ENV_CACHE[key]


def record_episode(tasks: Sequence[str], seed: int, *, max_steps: int = 320,
                   noise: float = 0.05, arm_std: float = DEFAULT_ARM_STD,
                   style: Style | None = None) -> EpisodeRecord:
    """Run the expert on ``tasks`` (in the given order) from the perturbed reset of ``seed``.

    The episode starts from ``kitchen.reset.perturbed_reset(env, seed, arm_std)``: the arm's
    7 joints get N(0, arm_std^2) rad noise seeded by ``seed`` (0 = the env's deterministic
    reset). The rest of the diversity comes from the expert's generator, seeded from ``seed``.
    ``style`` (``expert.style.Style``: action noise, which action is the label, when the
    gripper closes) defaults to ``Style(noise=noise)``.
    """
    tasks = validate_sequence(tasks)
    style = Style(noise=noise) if style is None else style
    env = _env_for(tasks, max_steps)
    try:
        obs, _ = perturbed_reset(env, int(seed), float(arm_std))
        rng = np.random.default_rng([int(seed), 7])
        rec = _Recorder(env, rng, style, max_steps, obs["observation"])
        log: list = []
        human = Demonstrator(rng, VERSIONS[style.world_version]) if style.world == "human" else None

        def plan_for(task: str):
            plan = build_plan(task, rec.ctrl, rng, style.grasp, style.push)
            return plan if human is None else human.vary(plan)

        try:
            rec.hold(int(rng.integers(START_PAUSE[0], START_PAUSE[1] + 1)))
            prev = None
            for task in tasks:
                plan = plan_for(task)
                kind = transit(rec, prev, plan) if human is None else human.transit(rec, prev, plan)
                log.append((task, kind, rec.t))
                log.append((task, run_plan(plan, rec), rec.t))
                for _ in range(PLAN_RETRIES):
                    # e.g. a finger hit the bottom knob on the approach and the grasp missed;
                    # fresh jitter, no transit (the plan's retreat left the arm in front).
                    if rec.done(task):
                        break
                    plan = plan_for(task)
                    log.append((task, "retry", rec.t))
                    log.append((task, run_plan(plan, rec), rec.t))
                prev = task
            rec.hold()
        except _EpisodeOver:
            pass
    except BaseException:
        _ENV_CACHE.clear()  # never reuse an env left mid-episode by an error
        env.close()
        raise
    rec_out = _finish(rec, tasks, int(seed), log)
    if human is not None:
        rec_out.info["modes"] = human.modes
    return rec_out


def _finish(rec: _Recorder, tasks: tuple[str, ...], seed: int, log: list) -> EpisodeRecord:
    steps = rec.reward_steps
    all_done = all(t in steps for t in tasks)
    success = all_done and all(steps[t] < EPISODE_STEPS for t in tasks)
    at = min(EPISODE_STEPS, rec.max_steps)
    comp_at = completions_from_object_qpos(rec.obj[at : at + 1])[0]
    held = bool(all(comp_at[SUBTASKS.index(t)] for t in tasks))
    length = 1 + max(steps[t] for t in tasks) if all_done else rec.max_steps
    return EpisodeRecord(observations=rec.obs, actions=rec.label, rewards=rec.rew, completions=rec.comp,
                         object_state=rec.obj, tasks=tasks, seed=seed,
                         reward_steps={t: int(steps[t]) for t in tasks if t in steps}, success=bool(success),
                         held=held, length=int(length), info={"log": log, "phases": phases_of(log, rec.act[:, 7])},
                         executed=rec.act, sim_state=rec.sim)


CONTACT_ROLES = ("grip", "door", "roll", "sweep", "push")  # the first of these starts the contact phase


def phases_of(log: list, grip: np.ndarray | None = None) -> dict[str, dict[str, int]]:
    """Per subtask, where its phases lay (env steps), from the segment log of record_episode.

    ``plan``: first step after the transit; ``approach``: first step of the final approach to
    the object (after the pre-point); ``contact``: the first step of the grip or push/sweep/door/
    roll segment that touches the object, or earlier, the first step from the plan's start on whose
    gripper command (``grip``, the executed actions' dim 7) closes a gripper that was open
    (grasp="visible" closes during the approach, push="approach" on the way into the
    pre-point); ``end``: the step after the plan (release and retreat included). Where a plan
    was retried, the retry's approach and contact count (its close is searched from its start).
    """
    out: dict[str, dict[str, int]] = {}
    start: dict[str, int] = {}  # where the close is searched from: the (last) attempt's first step
    for task, entry, t_end in log:
        if entry == "retry" and task in out:
            out[task].pop("approach", None)
            out[task].pop("contact", None)
        if not isinstance(entry, list):
            continue
        start[task] = entry[0][2] if entry else t_end
        ph = out.setdefault(task, {"plan": start[task]})
        for role, _status, t0, _t1 in entry:
            if role == "approach" and "approach" not in ph:
                ph["approach"] = t0
            if role in CONTACT_ROLES and "contact" not in ph:
                ph["contact"] = t0
        ph["end"] = t_end
    if grip is not None:
        for task, ph in out.items():
            # from the attempt's start: the push plans close on the way into the pre-point
            # (push="approach"), the grasps on the approach (grasp="visible")
            a = start[task]
            if "approach" not in ph or a >= len(grip) or grip[a] < 0:
                continue  # no approach, or a plan made with a closed gripper (switch, slide with push="transit")
            closes = np.flatnonzero(grip[a:ph["end"]] < 0)
            if closes.size and a + int(closes[0]) < ph.get("contact", ph["end"]):
                ph["contact"] = a + int(closes[0])
    return out
