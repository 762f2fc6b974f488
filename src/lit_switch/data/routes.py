"""Route modes: the end-effector paths of a subtask or a transit, clustered.

A demo's route for a subtask is how the hand comes to the object (the side and height it comes
from): the tool point's path inside the ball of radius ``APPROACH_M`` around the point where it
reaches the object, from the step it last entered that ball. That point is the contact onset, or,
for a push whose fingers close on the way, the start of its final approach; the ball is searched
back to the previous subtask's end. A transit A -> B's route is the path from the end of A's plan
to the first step of B's (``meta["phases"]`` of generated demos).

Clustering (``modes``): a transit's path is resampled to ``POINTS`` points evenly spaced along
its arc length, and its straight line between its ends is subtracted (what is left is the
route's shape, not where the objects stand). An approach is read at ``POINTS`` radii from
``APPROACH_M`` down to ``APPROACH_M / POINTS``: where the path first comes that close to the
contact point, seen from that point (the direction it came from; the hand's dithering in the last
centimetres, where a grasp settles, adds no length to it). The flattened points are clustered with k-means
(k-means++ seeding, ``RESTARTS`` restarts, a fixed seed) for k = 2..``K_MAX``. The k with the
highest mean silhouette is kept when that silhouette is at least ``MIN_SILHOUETTE`` (Kaufman and
Rousseeuw's "reasonable structure"); otherwise the paths form one mode.
"""

from __future__ import annotations

import numpy as np

from lit_switch.data.trajectory import Trajectory
from lit_switch.kitchen.env import ROBOT_QPOS

APPROACH_M = 0.15
POINTS = 12
K_MAX = 6
RESTARTS = 8
MIN_SILHOUETTE = 0.5
MIN_DEMOS = 20  # a transit is reported when at least this many demos take it
TOOL_OFFSET = 0.02  # the expert's tool point: 2 cm along the end-effector site's z axis


class ToolPoints:
    """Forward kinematics of the kitchen's Franka: robot qpos (T, 9) -> tool points (T, 3)."""

    def __init__(self) -> None:
        import mujoco

        from lit_switch.kitchen.env import make_env

        self._mj = mujoco
        self.env = make_env(("microwave",))
        self.model = self.env.unwrapped.model
        self.data = mujoco.MjData(self.model)
        self.site = self.model.site("end_effector").id

    def __call__(self, qpos: np.ndarray) -> np.ndarray:
        out = np.empty((len(qpos), 3))
        for t, q in enumerate(qpos):
            self.data.qpos[:9] = q
            self._mj.mj_kinematics(self.model, self.data)
            r = self.data.site_xmat[self.site].reshape(3, 3)
            out[t] = self.data.site_xpos[self.site] + TOOL_OFFSET * r[:, 2]
        return out

    def close(self) -> None:
        self.env.close()


def route_spans(traj: Trajectory) -> dict[str, tuple[int, int]]:
    """Per subtask and transit, its step span. A subtask (key ``"microwave"``) runs from the previous
    subtask's end (or the start) to where it reaches the object: its contact onset, or its final
    approach's start where the fingers closed before it. A transit (key ``"microwave -> kettle"``)
    runs from A's end to B's plan."""
    phases = traj.meta.get("phases") or {}
    out: dict[str, tuple[int, int]] = {}
    done = [s for s in traj.tasks if s in phases]
    for prev, s in zip([None, *done], done, strict=False):
        ph = phases[s]
        start = 0 if prev is None else int(phases[prev]["end"])  # the whole lead-in: transit and plan
        if "contact" in ph:
            # a push's fingers close on the way into its pre-point: it reaches the object at its approach
            reach = max(int(ph["contact"]), int(ph.get("approach", ph["contact"])))
            if reach > start:
                out[s] = (start, reach + 1)
    for a, b in zip(done, done[1:], strict=False):
        start, stop = int(phases[a]["end"]), int(phases[b]["plan"]) + 1
        if stop - start >= 2:
            out[f"{a} -> {b}"] = (start, stop)
    return out


def last_inside(path: np.ndarray, radius: float = APPROACH_M) -> np.ndarray:
    """The tail of a (T, 3) path from the step before it last entered the ball of ``radius``
    around its end (all of it if it never left the ball)."""
    out = np.flatnonzero(np.linalg.norm(path - path[-1], axis=1) > radius)
    return path[int(out[-1]):] if len(out) else path


def approach_shape(path: np.ndarray, radius: float = APPROACH_M, points: int = POINTS) -> np.ndarray:
    """(T, 3) path ending at the contact -> (points * 3,): for radii ``radius`` .. ``radius /
    points``, the point (interpolated) where the path first comes that close to its end, minus the end."""
    tail = last_inside(path, radius)
    end = tail[-1]
    d = np.linalg.norm(tail - end, axis=1)
    closest = np.minimum.accumulate(d)  # how close the path has come so far: non-increasing
    out = np.empty((points, 3))
    for j, r in enumerate(np.linspace(radius, radius / points, points)):
        i = int(np.flatnonzero(closest <= r)[0])
        if i == 0 or closest[i - 1] == closest[i]:
            out[j] = tail[i] - end
            continue
        w = (closest[i - 1] - r) / (closest[i - 1] - closest[i])  # between the step before and this one
        out[j] = (1 - w) * tail[i - 1] + w * tail[i] - end
    return out.ravel()


def shape(path: np.ndarray, points: int = POINTS) -> np.ndarray:
    """A transit's (T, 3) path -> (points * 3,), resampled by arc length: its deviation from its chord."""
    seg = np.linalg.norm(np.diff(path, axis=0), axis=1)
    s = np.concatenate([[0.0], np.cumsum(seg)])
    if s[-1] < 1e-9:
        return np.zeros(points * 3)
    u = np.linspace(0.0, s[-1], points)
    pts = np.stack([np.interp(u, s, path[:, i]) for i in range(3)], axis=1)
    line = pts[0] + (u / s[-1])[:, None] * (pts[-1] - pts[0])
    return (pts - line).ravel()


def features(key: str, path: np.ndarray) -> np.ndarray:
    """What a route's mode is read from: a transit's shape, an approach's direction."""
    return shape(path) if "->" in key else approach_shape(path)


def _kmeans(x: np.ndarray, k: int, rng: np.random.Generator, iters: int = 50) -> tuple[np.ndarray, float]:
    """One k-means++ run: (labels, inertia)."""
    centres = [x[rng.integers(len(x))]]
    for _ in range(1, k):
        d2 = np.min(((x[:, None] - np.array(centres)[None]) ** 2).sum(-1), axis=1)
        p = d2 / d2.sum() if d2.sum() > 0 else np.full(len(x), 1 / len(x))
        centres.append(x[rng.choice(len(x), p=p)])
    c = np.array(centres)
    labels = np.zeros(len(x), dtype=int)
    for _ in range(iters):
        labels = np.argmin(((x[:, None] - c[None]) ** 2).sum(-1), axis=1)
        new = np.array([x[labels == j].mean(0) if np.any(labels == j) else c[j] for j in range(k)])
        if np.allclose(new, c):
            break
        c = new
    labels = np.argmin(((x[:, None] - c[None]) ** 2).sum(-1), axis=1)
    return labels, float(((x - c[labels]) ** 2).sum())


def silhouette(x: np.ndarray, labels: np.ndarray) -> float:
    """Mean silhouette of a labelling (points alone in their cluster score 0)."""
    d = np.sqrt(((x[:, None] - x[None]) ** 2).sum(-1))
    ks = np.unique(labels)
    if len(ks) < 2:
        return 0.0
    scores = np.zeros(len(x))
    for i in range(len(x)):
        own = labels == labels[i]
        if own.sum() <= 1:
            continue
        a = d[i, own].sum() / (own.sum() - 1)
        b = min(d[i, labels == k].mean() for k in ks if k != labels[i])
        scores[i] = (b - a) / max(a, b) if max(a, b) > 0 else 0.0
    return float(scores.mean())


def cluster(shapes: np.ndarray, seed: int = 0) -> np.ndarray:
    """Mode labels (n,) of a set of path shapes, 0 = the most taken mode (all 0: one mode)."""
    x = np.asarray(shapes, dtype=float)
    one = np.zeros(len(x), dtype=int)
    if len(x) < 4:
        return one
    rng = np.random.default_rng(seed)
    best, best_s = None, -1.0
    for k in range(2, min(K_MAX, len(x) - 1) + 1):
        labels = min((_kmeans(x, k, rng) for _ in range(RESTARTS)), key=lambda r: r[1])[0]
        s = silhouette(x, labels)
        if s > best_s:
            best, best_s = labels, s
    if best is None or best_s < MIN_SILHOUETTE:
        return one
    order = np.argsort(-np.bincount(best))
    return np.argsort(order)[best]


def modes(shapes: np.ndarray, seed: int = 0) -> list[float]:
    """The route modes of a set of path shapes: their shares, largest first (one mode: [1.0])."""
    labels = cluster(shapes, seed)
    if len(labels) == 0:
        return [1.0]
    shares = np.bincount(labels) / len(labels)
    return [round(float(v), 4) for v in shares if v > 0]


def demo_routes(fk: ToolPoints, tr: Trajectory) -> dict[str, np.ndarray]:
    """One demo's route paths (T, 3) per subtask and transit (``route_spans``): a transit's whole
    path, a subtask's from its last entry into the approach ball (``last_inside``)."""
    spans = route_spans(tr)
    if not spans:
        return {}
    lo, hi = min(a for a, _ in spans.values()), max(b for _, b in spans.values())
    pts = fk(tr.observations[lo:hi, ROBOT_QPOS])
    return {key: pts[a - lo:b - lo] if "->" in key else last_inside(pts[a - lo:b - lo])
            for key, (a, b) in spans.items()}


def route_paths(play: list[Trajectory]) -> dict[str, list[np.ndarray]]:
    """Per subtask and transit, the tool-point path (T, 3) of every demo that has one."""
    fk = ToolPoints()
    try:
        out: dict[str, list[np.ndarray]] = {}
        for tr in play:
            for key, path in demo_routes(fk, tr).items():
                out.setdefault(key, []).append(path)
        return out
    finally:
        fk.close()


def route_modes(play: list[Trajectory], min_demos: int = MIN_DEMOS) -> dict[str, list[float]]:
    """Per subtask and per transit taken by at least ``min_demos`` demos: its mode shares."""
    paths = route_paths(play)
    return {key: modes(np.stack([features(key, p) for p in ps])) for key, ps in sorted(paths.items())
            if len(ps) >= min_demos}
