"""Transits between subtasks: joint-space homing, or a Cartesian via-point near doors/levers.

Joint homing (shared notes, kitchen-expert-recipe.md, section 5) brings the arm back to the
redundancy branch each plan was tuned in (after the kettle carry it sits in another one). Three
transits use a Cartesian via instead: after the microwave (homing sweeps the forearm through the
open door and pushes it back), and knob -> hinge (the joint path brushes the light-switch lever).
After the hinge cabinet (last in the canonical order, so only in other orders) the same
door push-back was seen, so it also leaves by a via.
"""

from __future__ import annotations

import numpy as np

from lit_switch.kitchen.expert.segments import Move, Plan, Runner, run_move

# Configuration the controller reaches at each subtask's pre-point when started from reset.
Q_REF: dict[str, np.ndarray] = {
    "microwave": np.array([-0.86, -1.73, 2.02, -1.74, -0.95, 1.13, 2.80]),
    "kettle": np.array([0.05, -1.41, 2.27, -2.82, -0.25, 1.10, 1.02]),
    "bottom burner": np.array([-0.95, -1.28, 1.37, -2.65, 0.01, 2.05, 1.21]),
    "top burner": np.array([-0.85, -1.07, 1.12, -2.55, -0.10, 1.95, 0.99]),
    "light switch": np.array([-0.85, -1.23, 1.28, -2.56, -0.01, 1.90, 1.13]),
    "slide cabinet": np.array([-0.41, -0.74, 0.51, -2.30, -0.26, 1.63, 0.60]),
    "hinge cabinet": np.array([-0.99, -0.94, 1.26, -1.53, -0.10, 1.07, 0.97]),
}
HOME_JITTER = 0.05  # rad per joint
HOME_TOL = 0.25  # rad: the pre-point move finishes the approach
HOME_MAX_STEPS = 40
VIA_MIN_DIST = 0.2  # a via is inserted only when the next pre-point is farther than this
KNOBS = ("bottom burner", "top burner")


def uses_via(prev: str | None, nxt: str) -> bool:
    """True for the transits that must stay in Cartesian space."""
    if prev is None:
        return False
    if prev in ("microwave", "hinge cabinet"):  # open doors: homing would push them shut
        return True
    return prev in KNOBS and nxt == "hinge cabinet"


def home(runner: Runner, nxt: Plan) -> int:
    """Joint-space homing to Q_REF[next] + jitter; returns the number of steps taken."""
    ctrl = runner.ctrl
    q_ref = np.clip(Q_REF[nxt.task] + runner.rng.uniform(-HOME_JITTER, HOME_JITTER, 7),
                    ctrl.lo, ctrl.hi)
    for k in range(HOME_MAX_STEPS):
        if np.max(np.abs(ctrl.q - q_ref)) < HOME_TOL:
            return k
        runner.step(ctrl.joint_action(q_ref, nxt.grip))
    return HOME_MAX_STEPS


def via(runner: Runner, nxt: Plan) -> int:
    """One Cartesian via-point in front of both ends, if the next pre-point is far."""
    p, _ = runner.ctrl.tool_pose()
    goal = nxt.pre_point
    if np.linalg.norm(goal - p) <= VIA_MIN_DIST:
        return 0
    mid = 0.5 * (p + goal)
    mid[1] = min(p[1], goal[1]) - 0.05
    mid = mid + runner.rng.uniform(-0.02, 0.02, 3)
    seg = Move(mid, nxt.rot, nxt.grip, 0.06, 0.05, 0.2, stall_window=2, role="via")
    run_move(seg, runner)
    return 1


def transit(runner: Runner, prev: str | None, nxt: Plan) -> str:
    """Move from where ``prev`` left the arm (None = reset) toward ``nxt``; returns the kind."""
    if uses_via(prev, nxt.task):
        via(runner, nxt)
        return "via"
    home(runner, nxt)
    return "home"
