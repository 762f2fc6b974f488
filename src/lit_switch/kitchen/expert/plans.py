"""One plan builder per subtask, read from the simulator when the subtask starts.

Offsets are world metres from the named MJCF site (shared notes, kitchen-expert-recipe.md,
section 4). Every random draw here is a diversity knob (section 6): approach jitter, grasp
height / point, speed factor, door end angle, kettle goal, post-reward extra steps.
"""

from __future__ import annotations

import numpy as np

from lit_switch.kitchen.expert.controller import CLOSED, OPEN, R_FWD, rot_y, rot_z
from lit_switch.kitchen.expert.segments import DoorTrack, Grip, Move, Plan, RollTrack

# Post-reward steps a work segment keeps pushing before release (EXTRA, drawn per subtask).
EXTRA_RANGE: dict[str, tuple[int, int]] = {
    "light switch": (1, 2),
    "slide cabinet": (1, 3),
    "bottom burner": (1, 2),
    "top burner": (1, 2),
    "hinge cabinet": (1, 3),
    "microwave": (4, 7),  # the door springs back ~0.1 rad after release
}
SPEED_RANGE = (0.8, 1.2)
CLOSE_WITHIN = 0.012  # grasp="visible": the gripper closes once the hand is this close to the grasp point
PUSH_CLOSE_WITHIN = 0.06  # push="approach": the fingers close once the hand is this close to the pre-point
KETTLE_GOAL = np.array([-0.23, 0.75, 1.62])  # kettle body goal (kitchen_env.py)
R_MICROWAVE = rot_z(0.3) @ R_FWD  # approach along the microwave door normal
R_KETTLE = rot_y(-np.pi / 2) @ R_FWD  # fingers vertical; +pi/2 runs joint 7 past its limit


def _site(sim, name: str) -> np.ndarray:
    return sim.data.site_xpos[sim.model.site(name).id].copy()


def _u(rng: np.random.Generator, a: float, n: int = 3) -> np.ndarray:
    return rng.uniform(-a, a, n)


def _pre(target: np.ndarray, rot: np.ndarray, grip: float, sp: float, tol: float = 0.02,
         jitter: float = 0.01, close_within: float | None = None) -> Move:
    """A pre-point: fast, and re-orientation must finish before the approach (rtol 0.2)."""
    return Move(target, rot, grip, tol, 0.05 * sp, 0.2, rtol=0.2, role="pre", jitter=jitter,
                close_within=close_within)


def _retreat_y(grip: float, tol: float = 0.05) -> Move:
    return Move(np.array([0.0, -0.10, 0.0]), None, grip, tol, 0.04, relative="world",
                role="retreat")


def _retreat_ax() -> Move:
    return Move(np.array([0.0, 0.0, -0.10]), None, OPEN, 0.05, 0.04, relative="tool",
                role="retreat")


def _approach(gp: np.ndarray, rot: np.ndarray, tol: float, vmax: float, grasp: str, **kw) -> Move:
    """The final approach to a grasp point; with grasp="visible" it closes on arrival."""
    close = CLOSE_WITHIN if grasp == "visible" else None
    return Move(gp, rot, OPEN, tol, vmax, role="approach", close_within=close, **kw)


def _close(rot: np.ndarray, grasp: str, timer_steps: int = 2) -> Grip:
    """Hold while the fingers close: one step when they closed on the way in (visible)."""
    return Grip(CLOSED, 1 if grasp == "visible" else timer_steps, rot)


def _open(rot: np.ndarray | None, grasp: str) -> Grip:
    """Release: the fingers open within one step (two held steps in the timer expert)."""
    return Grip(OPEN, 1 if grasp == "visible" else 2, rot)


def _extra(task: str, rng: np.random.Generator) -> int:
    lo, hi = EXTRA_RANGE.get(task, (0, 0))
    return int(rng.integers(lo, hi + 1))


def _push_grips(push: str) -> tuple[float, float | None, float]:
    """(transit, pre-point move's close distance, retreat) finger commands of a push plan.

    The push and sweep are made with closed fingers. ``push="approach"``: open through the
    transit, closed on the way into the pre-point once the hand is within ``PUSH_CLOSE_WITHIN``
    of it (so they are shut before the approach: open fingers straddle the light switch and
    stall on it), opened again on the retreat. Both switches are a function of the state (hand
    near the object, fingers) and lie inside the subtask's crop (the close is its contact
    onset, ``episode.phases_of``). ``"transit"``: the expert before the unseen-orders work,
    which closes at the start of the transit (outside every crop) and keeps them closed into the
    next transit; a policy cloned from the crops never learns that close.
    """
    if push == "approach":
        return OPEN, PUSH_CLOSE_WITHIN, OPEN
    return CLOSED, None, CLOSED


def light_switch(sim, rng: np.random.Generator, sp: float, grasp: str, push: str) -> Plan:
    s = _site(sim, "light_site")
    dz = rng.uniform(-0.01, 0.01)
    pre = s + np.array([0.06, -0.12, 0.0]) + _u(rng, 0.01)
    g_pre, close, g_out = _push_grips(push)
    segs = [
        _pre(pre, R_FWD, g_pre, sp, close_within=close),
        Move(s + [0.045, -0.01, dz], R_FWD, CLOSED, 0.012, 0.035 * sp, role="approach"),
        Move(s + [-0.10, -0.01, dz], R_FWD, CLOSED, 0.01, 0.03 * sp, work=True, role="sweep"),
        Move(s + [-0.06, -0.12, dz], R_FWD, g_out, 0.03, 0.05, role="retreat"),
    ]
    return Plan("light switch", segs, _extra("light switch", rng), pre, R_FWD, g_pre)


def slide_cabinet(sim, rng: np.random.Generator, sp: float, grasp: str, push: str) -> Plan:
    s = _site(sim, "slide_site")
    dz = rng.uniform(-0.08, -0.02)
    pre = s + np.array([-0.05, -0.12, dz]) + _u(rng, 0.01)
    g_pre, close, g_out = _push_grips(push)
    segs = [
        _pre(pre, R_FWD, g_pre, sp, close_within=close),
        Move(s + [-0.045, 0.0, dz], R_FWD, CLOSED, 0.012, 0.035 * sp, role="approach"),
        Move(s + [0.22, 0.0, dz], R_FWD, CLOSED, 0.01, 0.03 * sp, work=True, role="push"),
        _retreat_y(g_out),
    ]
    return Plan("slide cabinet", segs, _extra("slide cabinet", rng), pre, R_FWD, g_pre)


def _door(sim, joint: str, grasp: np.ndarray, end: float, lead: float, vmax: float,
          rot: np.ndarray) -> DoorTrack:
    j = sim.model.joint(joint).id
    qadr = int(sim.model.jnt_qposadr[j])
    return DoorTrack(qadr, sim.data.xanchor[j].copy(), sim.data.xaxis[j].copy(), grasp,
                     float(sim.data.qpos[qadr]), end, lead, vmax, rot)


def microwave(sim, rng: np.random.Generator, sp: float, grasp: str, push: str) -> Plan:
    n = R_MICROWAVE[:, 2]  # door normal (-0.296, 0.955, 0)
    hp = _site(sim, "microhandle_site") + np.array([0.0, 0.0, rng.uniform(-0.04, 0.04)])
    gp = hp + 0.01 * n  # 1 cm past the handle centre: short of it slips off
    pre = hp - 0.15 * n + _u(rng, 0.015)
    end = -rng.uniform(0.70, 0.85)
    segs = [
        _pre(pre, R_MICROWAVE, OPEN, sp, jitter=0.015),
        _approach(gp, R_MICROWAVE, 0.01, 0.03 * sp, grasp),
        _close(R_MICROWAVE, grasp),
        # Gripper yaw fixed: following the door drives joint 6 into its bound.
        _door(sim, "microwave", gp, end, 0.12, 0.03 * sp, R_MICROWAVE),
        _open(R_MICROWAVE, grasp),
        _retreat_ax(),
    ]
    return Plan("microwave", segs, _extra("microwave", rng), pre, R_MICROWAVE, OPEN)


def hinge_cabinet(sim, rng: np.random.Generator, sp: float, grasp: str, push: str) -> Plan:
    hp = _site(sim, "hinge_site2") + np.array([0.0, 0.0, -0.05 + rng.uniform(-0.04, 0.04)])
    gp = hp + np.array([0.0, 0.01, 0.0])
    pre = hp + np.array([0.0, -0.12, 0.0]) + _u(rng, 0.015)
    segs = [
        _pre(pre, R_FWD, OPEN, sp, jitter=0.015),
        _approach(gp, R_FWD, 0.012, 0.035 * sp, grasp),
        _close(R_FWD, grasp),
        _door(sim, "right_hinge_cabinet", gp, 1.5, 0.20, 0.035 * sp, R_FWD),
        _open(R_FWD, grasp),
        _retreat_ax(),
    ]
    return Plan("hinge cabinet", segs, _extra("hinge cabinet", rng), pre, R_FWD, OPEN)


def _burner(task: str, site: str, sim, rng: np.random.Generator, sp: float, grasp: str) -> Plan:
    s = _site(sim, site)
    gp = s + np.array([0.0, -0.025, 0.0])  # pinch the 2.8 cm lever box
    pre = s + np.array([0.0, -0.13, 0.0]) + _u(rng, 0.01)
    segs = [
        _pre(pre, R_FWD, OPEN, sp),
        _approach(gp, R_FWD, 0.008, 0.03 * sp, grasp),
        _close(R_FWD, grasp),
        # The knob slips: it passes its threshold at ~1.1 rad of tool roll.
        RollTrack(gp, R_FWD),
        _open(None, grasp),
        _retreat_y(OPEN, tol=0.02),
    ]
    return Plan(task, segs, _extra(task, rng), pre, R_FWD, OPEN)


def bottom_burner(sim, rng: np.random.Generator, sp: float, grasp: str, push: str) -> Plan:
    return _burner("bottom burner", "knob2_site", sim, rng, sp, grasp)


def top_burner(sim, rng: np.random.Generator, sp: float, grasp: str, push: str) -> Plan:
    return _burner("top burner", "knob4_site", sim, rng, sp, grasp)


def kettle(sim, rng: np.random.Generator, sp: float, grasp: str, push: str) -> Plan:
    s = _site(sim, "kettle_site")
    off = s - sim.data.qpos[23:26]  # handle site relative to the kettle body
    dx = rng.uniform(-0.02, 0.02)
    gp = s + np.array([dx, 0.01, 0.0])
    pre = s + np.array([dx, -0.14, 0.0]) + _u(rng, 0.01) * np.array([1.0, 1.0, 0.3])
    lift = np.array([0.0, 0.0, rng.uniform(0.06, 0.08)])
    ty = rng.uniform(0.62, 0.68)  # the goal y 0.75 is at the edge of reach; 0.3 threshold
    hg = np.array([KETTLE_GOAL[0] + off[0] + dx + rng.uniform(-0.02, 0.02),
                   ty + off[1], KETTLE_GOAL[2] + off[2] + 0.005])
    carry = 0.03 * min(sp, 1.0)  # slower only while holding
    segs = [
        _pre(pre, R_KETTLE, OPEN, sp, tol=0.015),
        _approach(gp, R_KETTLE, 0.008, 0.03 * sp, grasp, max_steps=30),
        _close(R_KETTLE, grasp, timer_steps=3),
        Move(gp + lift, R_KETTLE, CLOSED, 0.015, carry, role="lift"),
        Move(hg + lift, R_KETTLE, CLOSED, 0.02, carry, role="carry"),
        Move(hg, R_KETTLE, CLOSED, 0.01, 0.02, role="lower"),
        _open(R_KETTLE, grasp),
        Move(hg + [0.0, -0.12, 0.02], R_KETTLE, OPEN, 0.03, 0.05, role="retreat"),
    ]
    return Plan("kettle", segs, 0, pre, R_KETTLE, OPEN)


BUILDERS = {
    "microwave": microwave,
    "kettle": kettle,
    "bottom burner": bottom_burner,
    "top burner": top_burner,
    "light switch": light_switch,
    "slide cabinet": slide_cabinet,
    "hinge cabinet": hinge_cabinet,
}


def build_plan(task: str, sim, rng: np.random.Generator, grasp: str = "visible", push: str = "approach") -> Plan:
    """The plan of ``task`` from the current scene, with its own speed factor sp ~ U(0.8, 1.2).

    ``grasp``: "visible" (close on arrival) or "timer" (the earlier expert), read by the grasp
    plans; ``push``: where the push plans close their fingers, "approach" or "transit" (the
    earlier expert), read by light_switch and slide_cabinet; see ``style.Style``.
    """
    sp = float(rng.uniform(*SPEED_RANGE))
    plan = BUILDERS[task](sim, rng, sp, grasp, push)  # a builder reads the style it has a phase for
    plan.info["speed"] = sp
    return plan
