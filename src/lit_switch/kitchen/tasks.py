"""Subtasks of FrankaKitchen-v1, the canonical order, the paper's target tasks and crop windows.

Names are the env's own (``bottom burner``, ``slide cabinet``...). The success test, qpos
indices and goals mirror gymnasium-robotics' ``kitchen_env.py`` (see shared notes).
"""

from __future__ import annotations

from itertools import combinations

import numpy as np

from lit_switch.errors import UserError

# Canonical execution order of the original relay-policy-learning demos.
SUBTASKS: tuple[str, ...] = (
    "microwave",
    "kettle",
    "bottom burner",
    "top burner",
    "light switch",
    "slide cabinet",
    "hinge cabinet",
)

SHORT = {
    "microwave": "MW",
    "kettle": "K",
    "bottom burner": "BB",
    "top burner": "TB",
    "light switch": "LS",
    "slide cabinet": "SC",
    "hinge cabinet": "HC",
}

# Indices into the full qpos (robot 0:9, objects 9:30) and goals, as in kitchen_env.py.
OBS_ELEMENT_INDICES: dict[str, list[int]] = {
    "bottom burner": [11, 12],
    "top burner": [15, 16],
    "light switch": [17, 18],
    "slide cabinet": [19],
    "hinge cabinet": [20, 21],
    "microwave": [22],
    "kettle": [23, 24, 25, 26, 27, 28, 29],
}
OBS_ELEMENT_GOALS: dict[str, list[float]] = {
    "bottom burner": [-0.88, -0.01],
    "top burner": [-0.92, -0.01],
    "light switch": [-0.69, -0.05],
    "slide cabinet": [0.37],
    "hinge cabinet": [0.0, 1.45],
    "microwave": [-0.75],
    "kettle": [-0.23, 0.75, 1.62, 0.99, 0.0, 0.0, -0.06],
}
BONUS_THRESH = 0.3

# Paper Table 6: crop window (pre, post) relative to the reward step of each subtask.
CROP_WINDOWS: dict[str, tuple[int, int]] = {
    "microwave": (-25, 14),
    "kettle": (-15, 34),
    "bottom burner": (-25, 24),
    "top burner": (-20, 19),
    "light switch": (-20, 9),
    "slide cabinet": (-15, 24),
    "hinge cabinet": (-30, 9),
}

# The paper's five target tasks (Sec. 3 and App. B).
TARGET_TASKS: dict[str, tuple[str, ...]] = {
    "task1": ("microwave", "kettle", "bottom burner", "hinge cabinet"),
    "task2": ("microwave", "kettle", "light switch", "slide cabinet"),
    "task3": ("bottom burner", "top burner", "slide cabinet", "hinge cabinet"),
    "task4": ("microwave", "top burner", "light switch", "hinge cabinet"),
    "task5": ("kettle", "top burner", "light switch", "slide cabinet"),
}


def validate_sequence(tasks, *, distinct: bool = True) -> tuple[str, ...]:
    """Check subtask names (env spelling) and distinctness; return them as a tuple."""
    tasks = tuple(tasks)
    if not tasks:
        raise UserError("empty subtask sequence: name at least one of " + ", ".join(SUBTASKS))
    for t in tasks:
        if t not in SUBTASKS:
            raise UserError(
                f"unknown subtask {t!r}: use one of {', '.join(SUBTASKS)} (the env's own names)"
            )
    if distinct and len(set(tasks)) != len(tasks):
        rep = sorted({t for t in tasks if tasks.count(t) > 1})
        raise UserError(f"subtask sequence repeats {', '.join(rep)}: each subtask may appear once")
    return tasks


def parse_sequence(text: str) -> tuple[str, ...]:
    """Parse 'microwave,kettle,...' or short names 'MW-K-BB-HC' into a validated sequence."""
    inv = {v.lower(): k for k, v in SHORT.items()}
    if "," in text:
        parts = [p.strip() for p in text.split(",")]
    else:
        parts = [p.strip() for p in text.split("-")]
    names = [inv.get(p.lower(), p) for p in parts if p]
    return validate_sequence(names)


def canonical_order(tasks) -> tuple[str, ...]:
    """The tasks sorted into the canonical order of the original data."""
    tasks = validate_sequence(tasks)
    return tuple(sorted(tasks, key=SUBTASKS.index))


def canonical_chains(k: int = 4) -> list[tuple[str, ...]]:
    """All k-subsets of the 7 subtasks in canonical order (35 for k = 4)."""
    return [tuple(c) for c in combinations(SUBTASKS, k)]


def sequence_key(tasks) -> str:
    """The JSON key of a chain: env names joined by commas."""
    return ",".join(tasks)


def task_done(qpos: np.ndarray, task: str) -> bool:
    """The env's success test on a noise-free full qpos (30,)."""
    idx = OBS_ELEMENT_INDICES[task]
    return bool(np.linalg.norm(qpos[idx] - np.asarray(OBS_ELEMENT_GOALS[task])) < BONUS_THRESH)


def completions_from_object_qpos(obj_qpos: np.ndarray) -> np.ndarray:
    """(T, 21) object qpos -> (T, 7) bool 'task within threshold' per step, in SUBTASKS order."""
    obj_qpos = np.asarray(obj_qpos)
    out = np.zeros((obj_qpos.shape[0], len(SUBTASKS)), dtype=bool)
    for j, task in enumerate(SUBTASKS):
        idx = np.asarray(OBS_ELEMENT_INDICES[task]) - 9
        goal = np.asarray(OBS_ELEMENT_GOALS[task])
        out[:, j] = np.linalg.norm(obj_qpos[:, idx] - goal, axis=1) < BONUS_THRESH
    return out


def short_name(tasks) -> str:
    """'MW-K-BB-HC' for ('microwave', 'kettle', 'bottom burner', 'hinge cabinet')."""
    return "-".join(SHORT[t] for t in validate_sequence(tasks))


def resolve_task(value, n_subtasks: int = 4) -> tuple[str, tuple[str, ...]]:
    """A target task from config: (name, subtasks).

    ``value`` is ``task1``..``task5``, short names (``MW-BB-TB-SC``), env names joined by commas,
    or a list of env / short names. The name is ``taskN`` when the sequence is one of the
    paper's five, else its short form (``MW-BB-TB-SC``), so a registry alias or an MLflow run
    names it the same way however it was written.
    """
    if value is None or (isinstance(value, str) and not value.strip()):
        raise UserError("no target task: give task=task1..task5 or a sequence, e.g. task=MW-BB-TB-SC")
    if isinstance(value, str):
        key = value.strip()
        if key in TARGET_TASKS:
            return key, TARGET_TASKS[key]
        if key.lower().startswith("task") and key[4:].isdigit():
            raise UserError(f"unknown target task {key!r}: use task1..task5 or a sequence such as MW-BB-TB-SC")
        tasks = parse_sequence(key)
    else:
        inv = {v.lower(): k for k, v in SHORT.items()}
        tasks = validate_sequence([inv.get(str(t).strip().lower(), str(t).strip()) for t in value])
    if len(tasks) != n_subtasks:
        raise UserError(f"target task {','.join(tasks)} has {len(tasks)} subtasks: give {n_subtasks} distinct ones")
    for name, seq in TARGET_TASKS.items():
        if seq == tasks:
            return name, tasks
    return short_name(tasks), tasks
