"""Loading splits from any source, the npz cache, the manifest and the dataset fingerprint.

A generated folder (``lit-switch data generate``) looks like::

    <out>/manifest.json                       written last: config, seed, fingerprint, counts
    <out>/lit-switch/<split>-v0/data/...      Minari datasets (MINARI_DATASETS_PATH=<out>)
    <out>/cache/<split>.npz                   the same arrays, flat, for fast loading

Splits: ``play``, ``subtask_local``, ``ideal`` + task (play minus the target's set; stored
as play indices in the manifest), ``targets`` + task. A D4RL hdf5 or a Minari dataset offers
``play`` (its demos) and ``subtask_local`` (crops made from them).
"""

from __future__ import annotations

import hashlib
import json
from pathlib import Path

import numpy as np

from lit_switch.data.crop import subtask_local
from lit_switch.data.d4rl_io import is_d4rl, read_d4rl
from lit_switch.data.finite import require_finite
from lit_switch.data.minari_io import dataset_id, read_minari, resolve_minari
from lit_switch.data.trajectory import Trajectory
from lit_switch.errors import UserError
from lit_switch.kitchen.tasks import TARGET_TASKS

MANIFEST = "manifest.json"
FORMAT = 1
SOURCE_SPLITS = ("play", "subtask_local")


def fingerprint(spec: dict) -> str:
    """16 hex digits of sha256 over the canonical JSON of what determines a dataset."""
    return hashlib.sha256(json.dumps(spec, sort_keys=True).encode()).hexdigest()[:16]


def read_manifest(path: Path) -> dict | None:
    p = Path(path) / MANIFEST
    if not p.is_file():
        return None
    try:
        return json.loads(p.read_text())
    except (OSError, ValueError):
        raise UserError(f"{p} is unreadable or corrupt: delete {path} and generate it again") from None


# ---- npz cache: flat arrays + episode lengths -------------------------------------------

def save_cache(trajs: list[Trajectory], file: Path) -> None:
    """One npz per split: observations (sum T+1, 59), actions (sum T, 9), ..., lengths (E,)."""
    lengths = np.array([len(t) for t in trajs], dtype=np.int64)
    np.savez(
        file,
        lengths=lengths,
        observations=np.concatenate([t.observations for t in trajs]).astype(np.float32),
        actions=np.concatenate([t.actions for t in trajs]).astype(np.float32),
        rewards=np.concatenate([t.rewards for t in trajs]).astype(np.float32),
        completions=np.concatenate([t.completions for t in trajs]).astype(bool),
        object_state=np.concatenate([t.object_state for t in trajs]).astype(np.float32),
        tasks=np.array([",".join(t.tasks) for t in trajs]),
        has_velocities=np.array([t.has_velocities for t in trajs]),
        meta=np.array([json.dumps(t.meta, sort_keys=True) for t in trajs]),
        **({"sim_state": np.concatenate([t.sim_state for t in trajs])}
           if trajs and all(t.sim_state is not None for t in trajs) else {}),
    )


def load_cache(file: Path, indices: list[int] | None = None) -> list[Trajectory]:
    """Trajectories of a cache file (views into its arrays), optionally only ``indices``."""
    try:
        z = np.load(file, allow_pickle=False)
        arrays = {k: z[k] for k in z.files}
    except (OSError, ValueError, KeyError) as e:
        raise UserError(f"cache {file} is corrupt ({str(e).splitlines()[0]}): delete its dataset folder "
                        "and generate it again") from None
    for key in ("observations", "actions"):
        require_finite(arrays[key], str(file), key, f"delete {Path(file).parent.parent} and generate it again")
    lengths = arrays["lengths"]
    act_start = np.concatenate([[0], np.cumsum(lengths)])
    obs_start = act_start + np.arange(len(act_start))
    out = []
    for i in range(len(lengths)) if indices is None else indices:
        a, b, o = act_start[i], act_start[i + 1], obs_start[i]
        n = b - a
        out.append(Trajectory(
            observations=arrays["observations"][o : o + n + 1], actions=arrays["actions"][a:b],
            rewards=arrays["rewards"][a:b], completions=arrays["completions"][a:b],
            object_state=arrays["object_state"][o : o + n + 1],
            tasks=tuple(t for t in str(arrays["tasks"][i]).split(",") if t),
            has_velocities=bool(arrays["has_velocities"][i]), meta=json.loads(str(arrays["meta"][i])),
            sim_state=arrays["sim_state"][o : o + n + 1] if "sim_state" in arrays else None))
    return out


# ---- split names and sources --------------------------------------------------------------

def split_name(split: str, task: str | None = None) -> str:
    """'ideal' + 'task1' -> 'ideal-task1'; also accepts 'ideal-task1' directly."""
    base, _, suffix = split.partition("-")
    task = task or (suffix or None)
    if base in ("ideal", "targets"):
        if task is None:
            raise UserError(f"split {base!r} needs a target task: use {base}-task1 .. {base}-task5")
        if task not in TARGET_TASKS:
            raise UserError(f"unknown target task {task!r}: use one of {', '.join(TARGET_TASKS)}")
        return f"{base}-{task}"
    if base in SOURCE_SPLITS and not suffix:
        return base
    raise UserError(f"unknown split {split!r}: use play, subtask_local, ideal-<task> or targets-<task>")


def _kind(path: str | Path) -> tuple[str, Path]:
    """('generated' | 'd4rl' | 'minari', resolved path) for a dataset reference."""
    p = Path(path)
    if p.is_dir():
        if (p / MANIFEST).is_file():
            return "generated", p
        if (p / "data" / "main_data.hdf5").is_file() or (p / "main_data.hdf5").is_file():
            return "minari", resolve_minari(p)
        raise UserError(f"{p} is neither a complete generated dataset (no {MANIFEST}) nor a Minari "
                        "dataset folder: generate it (lit-switch data generate out=...) or fix the path")
    if p.is_file():
        if p.name == "main_data.hdf5":
            return "minari", p
        return ("d4rl" if is_d4rl(p) else "hdf5?"), p
    try:
        return "minari", resolve_minari(str(path))
    except UserError:
        raise UserError(f"no dataset at {path}: give a generated folder, a D4RL .hdf5 file or a Minari "
                        "dataset id/folder (check the path or MINARI_DATASETS_PATH)") from None


def is_generated(path: str | Path) -> bool:
    """True for a folder written by ``lit-switch data generate`` (it has a manifest)."""
    return _kind(path)[0] == "generated"


def available_splits(path: str | Path) -> list[str]:
    """The split names ``load_split`` accepts for ``path``."""
    kind, p = _kind(path)
    if kind == "generated":
        return list(read_manifest(p)["splits"])
    return list(SOURCE_SPLITS)


def _read_source(kind: str, p: Path) -> list[Trajectory]:
    if kind == "d4rl":
        return read_d4rl(p)
    if kind == "minari":
        return read_minari(p)
    # an hdf5 that is neither layout, or fails to open: let the D4RL reader name the problem
    try:
        return read_minari(p)
    except UserError:
        return read_d4rl(p)


def load_split(path: str | Path, split: str, task: str | None = None) -> list[Trajectory]:
    """The trajectories of one split of a generated folder, a D4RL file or a Minari dataset."""
    kind, p = _kind(path)
    name = split_name(split, task)
    if kind != "generated":
        if name not in SOURCE_SPLITS:
            raise UserError(f"{p} offers only the splits {', '.join(SOURCE_SPLITS)}, not {name!r}: "
                            "ideal and targets exist only in generated datasets")
        play = _read_source(kind, p)
        if not play:
            raise UserError(f"{p} holds no demos of 2 or more steps: check the file")
        return play if name == "play" else subtask_local(play, str(p))
    man = read_manifest(p)
    if name not in man["splits"]:
        raise UserError(f"{p} has no split {name!r}: use one of {', '.join(man['splits'])}")
    info = man["splits"][name]
    if "of" in info:  # an index view of another split (ideal = play minus the target's set)
        base = man["splits"][info["of"]]
        cache = p / base["cache"]
        if cache.is_file():
            return load_cache(cache, info["indices"])
        full = read_minari(p / dataset_id(info["of"]))
        return [full[i] for i in info["indices"]]
    cache = p / info["cache"]
    if cache.is_file():
        return load_cache(cache)
    return read_minari(p / dataset_id(name))


def dataset_fingerprint(path: str | Path) -> str:
    """A generated folder's fingerprint; for other sources, sha256 of the file's first 16 MiB + size."""
    kind, p = _kind(path)
    if kind == "generated":
        return read_manifest(p)["fingerprint"]
    h = hashlib.sha256(str(p.stat().st_size).encode())
    with open(p, "rb") as f:
        h.update(f.read(16 << 20))
    return h.hexdigest()[:16]


def crop_windows(path: str | Path) -> dict[str, tuple[int, int]]:
    """The subtask crop windows of a dataset: a generated folder's own (its manifest's ``crop``
    table: fitted or Table 6), Table 6 for a D4RL or Minari file."""
    from lit_switch.kitchen.tasks import CROP_WINDOWS

    kind, p = _kind(path)
    if kind == "generated":
        table = (read_manifest(p).get("crop") or {}).get("table")
        if table:
            return {s: (int(w[0]), int(w[1])) for s, w in table.items()}
    return dict(CROP_WINDOWS)
