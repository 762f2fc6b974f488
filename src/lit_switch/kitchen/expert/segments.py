"""Segment executors of a subtask plan: move, grip, door-track and roll-track.

A plan (``plans.py``) is a list of segments; each runs until it reaches its goal, stalls or
times out. The stall rule advances a waypoint once the error stops falling, instead of waiting
for a fixed timeout (the prototype's 40-step waits made a 4-subtask chain about 490 steps).
Segments marked ``work`` (push, sweep, arc, roll) end a few steps after the subtask's reward:
completion-triggered release (shared notes, kitchen-expert-recipe.md, section 3).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Protocol

import numpy as np

from lit_switch.kitchen.expert.controller import CLOSED, ToolController

STALL_GAIN = 0.0015  # the last errors must beat the earlier best by 1.5 mm, or the move stalls
ROT_ERR_WEIGHT = 0.05  # metres per unit of Frobenius rotation error in the stall signal
BLOCKED = 0.025  # an approach that stalls this far from its goal is retried once


class Runner(Protocol):
    """What a segment needs from the episode: the controller, one env step, the reward."""

    ctrl: ToolController
    rng: np.random.Generator
    t: int  # env steps taken so far in the episode

    def step(self, action: np.ndarray) -> None: ...

    def done(self, task: str) -> bool: ...

    def hold(self, n: int | None = None, grip: float = 1.0) -> None: ...


@dataclass
class Move:
    """Go to (target, rot) with gripper ``grip``; ok when within tol (and rtol if given)."""

    target: np.ndarray
    rot: np.ndarray | None
    grip: float
    tol: float
    vmax: float
    wmax: float = 0.2
    rtol: float | None = None
    max_steps: int = 40
    stall_window: int = 3
    work: bool = False
    role: str = ""
    jitter: float = 0.0  # pre-points: the jitter half-width a retry redraws
    relative: str | None = None  # "world"/"tool": target is an offset from the start pose
    close_within: float | None = None  # close the gripper once within this distance (and keep moving in)


@dataclass
class Grip:
    """Hold the current pose for n steps while commanding the gripper."""

    grip: float
    n: int
    rot: np.ndarray | None = None


@dataclass
class DoorTrack:
    """Closed-loop arc: grasp point rotated about the hinge by (measured angle + lead)."""

    qadr: int  # qpos address of the hinge joint
    anchor: np.ndarray  # (3,) hinge anchor
    axis: np.ndarray  # (3,) hinge axis (unit)
    grasp: np.ndarray  # (3,) grasp point at the start angle
    theta0: float
    end: float  # end angle (rad)
    lead: float
    vmax: float
    rot: np.ndarray
    max_steps: int = 60
    work: bool = True


@dataclass
class RollTrack:
    """Closed-loop knob roll about world +y, position held at the grasp point."""

    grasp: np.ndarray
    rot0: np.ndarray
    lead: float = 0.3
    max_roll: float = 1.7
    wmax: float = 0.25
    max_steps: int = 30
    work: bool = True


Segment = Move | Grip | DoorTrack | RollTrack


@dataclass
class Plan:
    """A subtask plan: its segments, the release rule and what a transit needs to know."""

    task: str
    segments: list[Segment]
    extra: int  # steps a work segment keeps going after the reward
    pre_point: np.ndarray  # first Cartesian target (for the via-point rule)
    rot: np.ndarray  # orientation of the first segment
    grip: float  # gripper command of the first segment
    info: dict = field(default_factory=dict)


def _axis_rotation(axis: np.ndarray, angle: float) -> np.ndarray:
    x, y, z = axis
    c, s = np.cos(angle), np.sin(angle)
    k = np.array([[0.0, -z, y], [z, 0.0, -x], [-y, x, 0.0]])
    return np.eye(3) + s * k + (1.0 - c) * (k @ k)


def _stalled(errs: list[float], window: int) -> bool:
    """True when the best of the last ``window`` errors is not STALL_GAIN below the earlier best."""
    if len(errs) < window + 1:
        return False
    return min(errs[-window:]) > min(errs[:-window]) - STALL_GAIN


class _Release:
    """Counts the post-reward steps of a work segment (completion-triggered release)."""

    def __init__(self, runner: Runner, task: str | None, extra: int, work: bool) -> None:
        self.runner, self.task, self.left, self.work = runner, task, extra, work

    def due(self) -> bool:
        if not self.work or self.task is None or not self.runner.done(self.task):
            return False
        self.left -= 1
        return self.left < 0


def run_move(seg: Move, runner: Runner, task: str | None = None, extra: int = 0) -> tuple[str, float]:
    """Execute a Move; returns (status, final position error), status in ok/stall/timeout/reward."""
    ctrl = runner.ctrl
    errs: list[float] = []
    rel = _Release(runner, task, extra, seg.work)
    err = np.inf
    target = seg.target
    if seg.relative is not None:
        p0, r0 = ctrl.tool_pose()
        target = p0 + (r0 @ seg.target if seg.relative == "tool" else seg.target)
    grip = seg.grip
    for k in range(seg.max_steps + 1):
        p, r = ctrl.tool_pose()
        err = float(np.linalg.norm(target - p))
        rerr = 0.0 if seg.rot is None or seg.rtol is None else float(np.linalg.norm(r - seg.rot))
        if err < seg.tol and (seg.rtol is None or rerr < seg.rtol):
            return "ok", err
        if rel.due():
            return "reward", err
        errs.append(err + (ROT_ERR_WEIGHT * rerr if seg.rtol is not None else 0.0))
        if k >= 3 and _stalled(errs, seg.stall_window):
            return "stall", err
        if k == seg.max_steps:
            break
        if seg.close_within is not None and err < seg.close_within:
            grip = CLOSED  # the state shows why: the hand is at the handle (grasp="visible")
        runner.step(ctrl.cartesian_action(target, seg.rot, grip, seg.vmax, seg.wmax))
    return "timeout", err


def run_grip(seg: Grip, runner: Runner) -> str:
    """Hold the pose at the segment's start while the gripper opens or closes."""
    ctrl = runner.ctrl
    p, r = ctrl.tool_pose()
    rot = r if seg.rot is None else seg.rot
    for _ in range(seg.n):
        runner.step(ctrl.cartesian_action(p, rot, seg.grip, 0.03, 0.1))
    return "ok"


def run_door(seg: DoorTrack, runner: Runner, task: str | None = None, extra: int = 0) -> str:
    """Closed-loop door arc (microwave, hinge cabinet); gripper orientation kept fixed."""
    ctrl, data = runner.ctrl, runner.ctrl.data
    sign = 1.0 if seg.end >= seg.theta0 else -1.0
    rel = _Release(runner, task, extra, seg.work)
    hist: list[float] = []
    rel_grasp = seg.grasp - seg.anchor
    for _ in range(seg.max_steps):
        theta = float(data.qpos[seg.qadr])
        if sign * (seg.end - theta) <= 0.01:
            return "ok"
        if rel.due():
            return "reward"
        hist.append(theta)
        if len(hist) > 4 and sign * (hist[-1] - hist[-5]) < 0.01:
            return "stall"
        cmd = theta + sign * seg.lead
        cmd = min(cmd, seg.end) if sign > 0 else max(cmd, seg.end)
        target = seg.anchor + _axis_rotation(seg.axis, cmd - seg.theta0) @ rel_grasp
        target[2] = seg.grasp[2]
        runner.step(ctrl.cartesian_action(target, seg.rot, -1.0, seg.vmax, 0.2, 0.05))
    return "timeout"


def run_roll(seg: RollTrack, runner: Runner, task: str | None = None, extra: int = 0) -> str:
    """Closed-loop knob roll: commanded roll = measured roll + lead, capped at max_roll."""
    ctrl = runner.ctrl
    rel = _Release(runner, task, extra, seg.work)
    hist: list[float] = []
    for _ in range(seg.max_steps):
        _, r = ctrl.tool_pose()
        m = r @ seg.rot0.T
        roll = float(np.arctan2(m[0, 2], m[2, 2]))
        if roll >= seg.max_roll - 0.05:
            return "ok"
        if rel.due():
            return "reward"
        hist.append(roll)
        if len(hist) > 4 and hist[-1] - hist[-5] < 0.02:
            return "stall"
        cmd = min(roll + seg.lead, seg.max_roll)
        c, s = np.cos(cmd), np.sin(cmd)
        r_cmd = np.array([[c, 0.0, s], [0.0, 1.0, 0.0], [-s, 0.0, c]]) @ seg.rot0
        runner.step(ctrl.cartesian_action(seg.grasp, r_cmd, -1.0, 0.03, seg.wmax, 0.05))
    return "timeout"


def run_plan(plan: Plan, runner: Runner) -> list[tuple[str, str, int, int]]:
    """Execute a plan; returns (role or type, status, first step, end step) per executed segment.

    The steps are the episode's env-step counter ``runner.t`` before and after the segment, so a
    recording knows where each phase (approach, grip, door, roll, ...) lay in time.
    """
    log: list[tuple[str, str, int, int]] = []
    rewarded = False
    retried = False
    i = 0
    segs = plan.segments
    while i < len(segs):
        seg = segs[i]
        if getattr(seg, "work", False) and rewarded:
            i += 1  # completion-triggered release: skip the remaining work
            continue
        t0 = runner.t
        if isinstance(seg, Move):
            status, err = run_move(seg, runner, plan.task, plan.extra)
            log.append((seg.role or "move", status, t0, runner.t))
            blocked = seg.role == "approach" and status == "stall" and err > BLOCKED
            # (Aborting a grasp that is still blocked after this retry was tried and made
            # chains worse: the grasp usually catches the knob anyway; see docs/expert.md.)
            if blocked and not retried and i > 0 and isinstance(segs[i - 1], Move):
                retried = True
                pre = segs[i - 1]
                jit = runner.rng.uniform(-pre.jitter, pre.jitter, 3) if pre.jitter else 0.0
                run_move(Move(**{**pre.__dict__, "target": pre.target + jit}), runner)
                continue  # approach again
        elif isinstance(seg, Grip):
            status = run_grip(seg, runner)
            log.append(("grip", status, t0, runner.t))
        elif isinstance(seg, DoorTrack):
            status = run_door(seg, runner, plan.task, plan.extra)
            log.append(("door", status, t0, runner.t))
        else:
            status = run_roll(seg, runner, plan.task, plan.extra)
            log.append(("roll", status, t0, runner.t))
        if status == "reward" or (getattr(seg, "work", False) and runner.done(plan.task)):
            rewarded = True
        i += 1
    return log
