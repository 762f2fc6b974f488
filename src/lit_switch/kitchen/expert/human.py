"""The human world's demonstrator: the scripted expert with a person's timing and variety.

``data.world: human`` (``configs/presets/human.yaml``) records play and target demos with this
demonstrator. Per demo it draws a tempo; per transit and per approach a route mode; now and
then a pause, an overshoot and its correction, or a regrasp. What it varies lies where a person
varies and the paper's Table 6 windows allow it: the transits, the approaches and the speed
outside the contact. The contact itself (door arc, knob roll, push, kettle lift) keeps the
expert's closed-loop segments, so the windows' timing around each reward holds.

Every parameter here is part of the world (``VERSIONS``). Its values are chosen against the
realism criteria of ``data.realism`` alone, before any agent runs in the world; a change makes a
new world version (``data.worlds``), reported beside the old one. docs/worlds.md gives each
version's criteria.

The fields that default to None are left out of a version's parameters (``to_dict``) while unset, so
version 1, which sets none of them, keeps its episodes and fingerprint. Version 2 sets most: its
transits end on the next approach's axis and bulge off their chord, its approaches line up from a
side or height inside the approach ball, then insert straight. Version 3, the current one, is
version 2 with its vias passed less tightly.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass, replace

import numpy as np

from lit_switch.kitchen.expert.controller import CLOSED, OPEN
from lit_switch.kitchen.expert.segments import Grip, Move, Plan, Runner, run_move
from lit_switch.kitchen.expert.transit import transit, uses_via

TRANSIT_MODES = ("direct", "over", "wide")  # straight on / over the top / a wide arc toward the room
APPROACH_MODES = ("front", "above", "side")  # where the hand lines up before the pre-point (version 1)
LINE_UPS = ("front", "above", "below", "side", "left", "right", "none")  # every mode a version may draw
REGRASP_TASKS = ("microwave", "hinge cabinet", "bottom burner", "top burner")  # windows with room for it
HELD = ("lift", "carry", "lower")  # the kettle's moves while held: inside its window, no tempo


def _per_task(modes) -> bool:
    """True for per-subtask approach modes: (task, modes) pairs."""
    return isinstance(modes, tuple) and bool(modes) and isinstance(modes[0], tuple)


@dataclass(frozen=True)
class Human:
    """The distributions the human demonstrator draws from (one world version)."""

    tempo_sigma: float = 0.15  # per demo: tempo ~ exp(N(0, sigma^2)), clipped to [0.7, 1.4]
    carry: float = 1.25  # free-space moves (transits, pre-points, retreats): speed x tempo x carry;
    #                     the kettle held: speed x carry (its window leaves 15 steps from grasp to reward)
    lift_ahead: float = 0.04  # the kettle is lifted while already moving toward the stove (m ahead) ...
    lift_share: float = 0.6  # ... and to this share of the expert's lift height
    line_up: float = 0.85  # the final approach to a handle or knob: speed x tempo x line_up
    over_height: tuple[float, float] = (0.08, 0.14)  # "over": via raised this much (m)
    wide_reach: tuple[float, float] = (0.12, 0.18)  # "wide": via pulled toward the room (m)
    line_up_dist: float = 0.06  # approach via: this far from the pre-point (m)
    transit_end: str | None = None  # "line-up": a transit goes on to the approach's line-up via, so its
    #                                 route reaches the next object; "near": on toward the pre-point until
    #                                 ``transit_stop`` from it; None: it ends where the expert's transit does
    transit_stop: float | None = None  # m, with transit_end "near" (short of the pre-point) or "axis": the transit
    #                                    ends on the next approach's axis, this far before the point where the hand
    #                                    reaches the object (``_reach``: where a person has come to the object and
    #                                    not yet lined up), passed within route_tol
    route_frame: str | None = None  # "chord": "over" bulges the transit perpendicular to its chord in the
    #                                 vertical plane, "wide" perpendicular to it horizontally toward the room, so
    #                                 the three modes differ for any pair of objects; None: world-fixed offsets
    home_after: tuple[str, ...] | None = None  # the expert's joint homing runs only after these subtasks (the
    #                                            kettle carry leaves the arm in another redundancy branch), else the
    #                                            hand goes on in Cartesian space; None: the expert's transit always
    approach_modes: tuple | dict | None = None  # line-up modes drawn (front, above, below, side, left, right,
    #                                           none), or per subtask {task: modes} (the sides its reach allows; the
    #                                           others: key "*"), kept as sorted (task, modes) pairs; None:
    #                                           APPROACH_MODES, "side" on a random side
    line_up_angle: float | None = None  # degrees: the above / left / right vias lie on a line this far off
    #                                     the approach axis, ``line_up_dist`` out; None: version 1's offsets
    line_up_tol: float | None = None  # m: how near the line-up via is passed; None: 0.05, as every via
    route_tol: float | None = None  # m: how near an "over" or "wide" via is passed; None: 0.05
    insertion: float | None = None  # the pre-point moved to this far (m) before the approach's end, so the
    #                                 line-up bends the path there; None: the expert's pre-point (12-15 cm)
    pre_tol: float | None = None  # m: how near the pre-point is reached before the final approach (with a short
    #                             ``insertion`` an approach begun 2 cm off its line stalls on the lever); None: the plan's
    pause_p: float = 0.25  # share of transits that end in a pause
    pause_steps: tuple[int, int] = (2, 8)
    overshoot_p: float = 0.15  # share of pre-points overshot and then corrected
    overshoot: tuple[float, float] = (0.03, 0.05)  # m past the pre-point along the travel
    regrasp_p: float = 0.05  # share of grasps (REGRASP_TASKS) opened and made again

    def __post_init__(self) -> None:
        modes = self.approach_modes
        if isinstance(modes, dict):  # frozen like the rest: (task, modes) pairs, read back by modes_for
            modes = tuple(sorted((str(k), tuple(v)) for k, v in modes.items()))
            object.__setattr__(self, "approach_modes", modes)
        lists = dict(modes).values() if _per_task(modes) else [modes or ()]
        bad = sorted({m for ms in lists for m in ms} - set(LINE_UPS))
        if bad:
            raise ValueError(f"approach_modes: unknown mode(s) {bad}; known: {list(LINE_UPS)}")
        if _per_task(modes) and "*" not in dict(modes):
            raise ValueError('approach_modes per subtask needs a "*" entry for the other subtasks')
        if self.transit_end not in (None, "line-up", "near", "axis"):
            raise ValueError(f"transit_end={self.transit_end!r}: one of None, 'line-up', 'near', 'axis'")
        if self.transit_end in ("near", "axis") and self.transit_stop is None:
            raise ValueError(f"transit_end={self.transit_end!r} needs transit_stop (m)")
        if self.route_frame not in (None, "chord"):
            raise ValueError(f"route_frame={self.route_frame!r}: None or 'chord'")

    def modes_for(self, task: str) -> tuple[str, ...]:
        """The approach modes drawn for ``task``."""
        modes = self.approach_modes
        if modes is None:
            return APPROACH_MODES
        if _per_task(modes):
            per = dict(modes)
            return per.get(task, per["*"])
        return modes

    def to_dict(self) -> dict:
        """The parameters; a field a version leaves unset (None) is left out, so older versions
        keep the fingerprint they were published with."""
        def plain(v):
            if _per_task(v):
                return {k: list(ms) for k, ms in v}
            return list(v) if isinstance(v, tuple) else v

        return {k: plain(v) for k, v in asdict(self).items() if v is not None}


HUMAN_V1 = Human()
HUMAN_V2 = Human(  # a draft (docs/worlds.md): version 1's tempo and speeds, fewer pauses and overshoots, and
    #               routes that a clustering tells apart
    insertion=0.06, pre_tol=0.01,
    line_up_dist=0.08, line_up_angle=50, line_up_tol=0.02,
    approach_modes={"*": ("front", "above", "left", "right"), "bottom burner": ("front", "above", "left"),
                    "kettle": ("front", "above", "left"), "microwave": ("front", "above", "below")},
    transit_end="axis", transit_stop=0.18, route_frame="chord", route_tol=0.02,
    over_height=(0.06, 0.10), wide_reach=(0.10, 0.14),
    home_after=("kettle",), overshoot_p=0.1, pause_p=0.2)
HUMAN_V3 = replace(  # the current version (docs/worlds.md): version 2 with its vias passed within 4 cm, not
    #                 2 cm, so its routes cost fewer steps
    HUMAN_V2, line_up_tol=0.04, route_tol=0.04)
VERSIONS = {1: HUMAN_V1, 2: HUMAN_V2, 3: HUMAN_V3}  # a new version is added beside the old ones, never edited in place
CURRENT = 3
# The realism criteria a version is fixed without (docs/worlds.md): on this arm the expert bar's 280 steps and
# route variety conflict, so version 3 is the version nearest to all six, and its two misses are named wherever
# its results are. A version not listed here is a draft while it misses any criterion (data.worlds.check_fixed).
FIXED_MISSING = {3: ("expert_bar", "route_modes")}


def _unit(v: np.ndarray) -> np.ndarray:
    n = float(np.linalg.norm(v))
    return v / n if n > 1e-9 else v


class Demonstrator:
    """One demo's draws: its tempo, and the route mode of each transit and approach."""

    def __init__(self, rng: np.random.Generator, params: Human = HUMAN_V1) -> None:
        self.rng, self.p = rng, params
        self.tempo = float(np.clip(np.exp(rng.normal(0.0, params.tempo_sigma)), 0.7, 1.4))
        self.modes: list[tuple[str, str, str]] = []  # (task, "transit" | "approach", mode)

    def _via(self, target: np.ndarray, plan: Plan, tol: float | None = None) -> Move:
        return Move(target, plan.rot, plan.grip, 0.05 if tol is None else tol, 0.05 * self.tempo * self.p.carry, 0.2,
                    stall_window=2, role="via", max_steps=30)

    def transit(self, runner: Runner, prev: str | None, plan: Plan) -> str:
        """A route mode's via-point, the expert's own transit, then perhaps a pause."""
        rng, p = self.rng, self.p
        mode = TRANSIT_MODES[int(rng.integers(len(TRANSIT_MODES)))]
        self.modes.append((plan.task, "transit", mode))
        here, _ = runner.ctrl.tool_pose()
        stop = None
        if p.transit_end == "axis":
            reach, toward = _reach(plan)
            stop = reach - p.transit_stop * toward
        goal = plan.pre_point if stop is None else stop
        mid = 0.5 * (here + goal)
        if p.route_frame == "chord" and mode != "direct":
            up, room = _chord_frame(here, goal)
            off = rng.uniform(*p.over_height) * up if mode == "over" else rng.uniform(*p.wide_reach) * room
            run_move(self._via(mid + off, plan, p.route_tol), runner)
        elif mode == "over":
            run_move(self._via(mid + np.array([0.0, -0.05, rng.uniform(*p.over_height)]), plan, p.route_tol), runner)
        elif mode == "wide":
            side = rng.uniform(-0.05, 0.05)
            run_move(self._via(mid + np.array([side, -rng.uniform(*p.wide_reach), 0.0]), plan, p.route_tol), runner)
        homing = p.home_after is None or prev in p.home_after
        if not homing and (stop is not None or not uses_via(prev, plan.task)):  # "axis": its own route past doors
            kind = "cartesian"
        else:
            kind = transit(runner, prev, plan)
        lead = plan.segments[0]
        if p.transit_end == "line-up" and isinstance(lead, Move) and lead.role == "via":
            run_move(lead, runner)
        elif stop is not None:  # "axis": in front of the object, the line-up still to come
            run_move(self._via(stop, plan, p.route_tol), runner)
        elif p.transit_end == "near":  # on toward the pre-point, stopping short of it: the plan goes on from there
            run_move(self._via(_move(plan.segments, "pre").target, plan, p.transit_stop), runner)
        if rng.random() < p.pause_p:
            runner.hold(int(rng.integers(p.pause_steps[0], p.pause_steps[1] + 1)), plan.grip)
        return f"{kind}-{mode}"

    def vary(self, plan: Plan) -> Plan:
        """The plan with this demo's speeds, an approach mode, an overshoot and a regrasp drawn."""
        rng, p = self.rng, self.p
        segs = []
        grasp_at = next((s.target for s in plan.segments if isinstance(s, Move) and s.role == "approach"), None)
        for seg in plan.segments:
            if isinstance(seg, Move) and seg.role in HELD:
                target = seg.target
                if seg.role == "lift" and grasp_at is not None:
                    up = seg.target - grasp_at
                    target = grasp_at + np.array([up[0], up[1] + p.lift_ahead, p.lift_share * up[2]])
                seg = replace(seg, target=target, vmax=seg.vmax * p.carry)
            elif isinstance(seg, Move) and not seg.work:
                gain = p.line_up if seg.role == "approach" else p.carry
                seg = replace(seg, vmax=seg.vmax * self.tempo * gain)
            segs.append(seg)
        pre = plan.pre_point
        toward = _unit(plan.rot[:, 2])  # the site's z axis: the approach direction
        if p.insertion is not None:
            pre, segs = _nearer_pre(segs, p.insertion)
        if p.pre_tol is not None:
            segs = [replace(s, tol=p.pre_tol) if isinstance(s, Move) and s.role == "pre" else s for s in segs]
        side = _unit(np.cross(np.array([0.0, 0.0, 1.0]), toward))
        drawn = p.modes_for(plan.task)
        mode = drawn[int(rng.integers(len(drawn)))]
        self.modes.append((plan.task, "approach", mode))
        d = p.line_up_dist
        if mode in ("none", "front"):  # "none": no line-up, the hand comes in from where it is
            via = pre - d * toward
        elif p.line_up_angle is not None:
            a = np.radians(p.line_up_angle)
            if mode == "side":
                mode = "left" if rng.random() < 0.5 else "right"
            off = {"above": np.array([0.0, 0.0, 1.0]), "below": np.array([0.0, 0.0, -1.0]), "left": side,
                   "right": -side}[mode]
            via = pre + d * (np.sin(a) * off - np.cos(a) * toward)
        elif mode in ("above", "below"):
            via = pre + np.array([0.0, 0.0, d if mode == "above" else -d]) - 0.3 * d * toward
        elif mode in ("left", "right"):
            via = pre + (1.0 if mode == "left" else -1.0) * d * side - 0.3 * d * toward
        else:
            via = pre + (1.0 if rng.random() < 0.5 else -1.0) * d * side - 0.3 * d * toward
        lead = [] if mode == "none" else [self._via(via, plan, p.line_up_tol)]
        if rng.random() < p.overshoot_p:
            past = pre + rng.uniform(*p.overshoot) * _unit(pre - via)
            lead.append(replace(self._via(past, plan), tol=0.015, role="overshoot"))
        segs = lead + segs
        if plan.task in REGRASP_TASKS and rng.random() < p.regrasp_p:
            segs = _with_regrasp(segs)
        return replace(plan, segments=segs, info={**plan.info, "tempo": self.tempo})


def _move(segs: list, role: str) -> Move:
    """The first Move of ``segs`` with ``role``."""
    return next(s for s in segs if isinstance(s, Move) and s.role == role)


def _reach(plan: Plan) -> tuple[np.ndarray, np.ndarray]:
    """(reach point, approach direction) of a varied plan: where the hand reaches the object, as
    ``data.routes`` reads it (a push's pre-point, on whose way in the fingers close; else the final
    approach's target), and the site's z axis."""
    pre, end = _move(plan.segments, "pre"), _move(plan.segments, "approach").target
    return (pre.target if pre.close_within is not None else end), _unit(plan.rot[:, 2])


def _chord_frame(a: np.ndarray, b: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Unit vectors perpendicular to the chord a -> b: ``up``, the one nearest world up, and
    ``room``, the horizontal one toward the room (-y; toward -x for a chord along y). A chord
    within about 6 degrees of vertical has no "up" of its own: ``up`` is then the perpendicular
    nearest -y."""
    c = _unit(b - a)
    up = np.array([0.0, 0.0, 1.0]) - c[2] * c
    if float(np.linalg.norm(up)) <= 0.1:
        up = np.array([0.0, -1.0, 0.0]) - c[1] * c
    up = _unit(up)
    room = _unit(np.cross(c, up))
    key = room[1] if abs(room[1]) > 1e-9 else room[0]
    return up, room if key <= 0 else -room


def _nearer_pre(segs: list, insertion: float) -> tuple[np.ndarray, list]:
    """The pre-point moved along the expert's approach line to ``insertion`` before its end: the
    straight final approach a grasp or push needs stays, and the line-up shapes the path before it."""
    i = next(k for k, s in enumerate(segs) if isinstance(s, Move) and s.role == "pre")
    end = next(s.target for s in segs[i + 1:] if isinstance(s, Move) and s.role == "approach")
    line = end - segs[i].target
    if float(np.linalg.norm(line)) <= insertion:
        return segs[i].target, segs
    pre = end - insertion * _unit(line)
    return pre, segs[:i] + [replace(segs[i], target=pre)] + segs[i + 1:]


def _with_regrasp(segs: list) -> list:
    """After the first close: open, back off 3 cm, approach again and close again."""
    for i, seg in enumerate(segs):
        if isinstance(seg, Grip) and seg.grip == CLOSED and i > 0 and isinstance(segs[i - 1], Move):
            approach = segs[i - 1]
            back = Move(np.array([0.0, 0.0, -0.03]), None, OPEN, 0.01, 0.02, relative="tool", role="regrasp",
                        max_steps=10)
            again = [Grip(OPEN, 2, seg.rot), back, replace(approach, role="reapproach"), seg]
            return segs[: i + 1] + again + segs[i + 1:]
    return segs

