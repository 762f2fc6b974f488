"""Minari format: write a list of ``Trajectory`` as a Minari dataset, read one back.

What we write mirrors the released ``D4RL/kitchen/*-v2`` datasets, so one reader serves both:
each ``episode_{i}`` group holds ``observations/observation`` (T+1, 59), ``actions`` (T, 9),
``rewards``, ``terminations``, ``truncations`` (T,), and our extras in ``infos``:
``completions`` (T, 7) bool (SUBTASKS order, True at the reward step) and ``object_state``
(T+1, 21) noise-free object qpos, and for target demos ``sim_state`` (T+1, k), the MuJoCo
state of every step (``kitchen.starts``). The episode's subtasks and seed sit in group attributes
(``options/tasks`` as a comma-joined string, ``seed``), written through ``EpisodeBuffer.options``.

Real Minari kitchen files have no per-step completions; there they are recovered from the
object qpos in the observation (``kitchen.tasks.completions_from_object_qpos``), as for D4RL.
"""

from __future__ import annotations

import json
import os
import warnings
from pathlib import Path

import h5py
import numpy as np

from lit_switch.data.finite import require_finite
from lit_switch.data.trajectory import Trajectory
from lit_switch.errors import UserError
from lit_switch.kitchen.env import ACTION_DIM, OBJECT_QPOS, OBS_DIM
from lit_switch.kitchen.tasks import SUBTASKS, completions_from_object_qpos

NAMESPACE = "lit-switch"


def dataset_id(split: str) -> str:
    """The Minari id of a generated split, e.g. ``lit-switch/targets-task1-v0``."""
    return f"{NAMESPACE}/{split.replace('_', '-')}-v0"


def write_minari(trajectories: list[Trajectory], root: Path, split: str, description: str) -> Path:
    """Write ``trajectories`` as the Minari dataset ``dataset_id(split)`` under ``root``.

    ``root`` plays the role of ``MINARI_DATASETS_PATH``. Returns the dataset folder.
    """
    import gymnasium as gym
    import minari
    from minari.data_collector import EpisodeBuffer

    buffers = []
    for i, tr in enumerate(trajectories):
        T = len(tr)
        done = np.zeros(T, dtype=bool)
        done[-1] = True
        obj = tr.object_state if tr.object_state is not None else tr.observations[:, OBJECT_QPOS]
        options = {"tasks": ",".join(tr.tasks)}
        for k, v in tr.meta.items():
            if isinstance(v, (int, float, str, np.integer, np.floating)) and not isinstance(v, bool):
                options[k] = v
            elif k == "phases":  # the expert's phase steps (the fitted crop windows), as JSON
                options[k] = json.dumps(v, sort_keys=True)
        buffers.append(EpisodeBuffer(
            id=i,
            seed=int(tr.meta["seed"]) if "seed" in tr.meta else None,
            options=options,
            observations={"observation": np.asarray(tr.observations, dtype=np.float32)},
            actions=np.asarray(tr.actions, dtype=np.float32),
            rewards=np.asarray(tr.rewards, dtype=np.float32),
            terminations=np.zeros(T, dtype=bool),
            truncations=done,
            infos={"completions": np.asarray(tr.completions, dtype=bool),
                   "object_state": np.asarray(obj, dtype=np.float32),
                   **({} if tr.sim_state is None else {"sim_state": np.asarray(tr.sim_state, dtype=np.float64)})},
        ))
    obs_space = gym.spaces.Dict(
        {"observation": gym.spaces.Box(-np.inf, np.inf, (OBS_DIM,), np.float64)})
    act_space = gym.spaces.Box(-1.0, 1.0, (ACTION_DIM,), np.float32)
    old = os.environ.get("MINARI_DATASETS_PATH")
    os.environ["MINARI_DATASETS_PATH"] = str(root)
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            minari.create_dataset_from_buffers(
                dataset_id=dataset_id(split), buffer=buffers, env=None,
                observation_space=obs_space, action_space=act_space,
                algorithm_name="lit-switch scripted expert (kitchen/expert)",
                author="lit-switch", author_email="n/a", code_permalink="lit-switch",
                description=description, jpeg_encoding=False)
    finally:
        if old is None:
            os.environ.pop("MINARI_DATASETS_PATH", None)
        else:
            os.environ["MINARI_DATASETS_PATH"] = old
    return root / dataset_id(split)


def _minari_root() -> Path:
    env = os.environ.get("MINARI_DATASETS_PATH")
    return Path(env) if env else Path.home() / ".minari" / "datasets"


def resolve_minari(ref: str | Path) -> Path:
    """A Minari id (under ``MINARI_DATASETS_PATH``), dataset folder or main_data.hdf5 -> the hdf5 path."""
    p = Path(ref)
    for cand in (p, p / "data" / "main_data.hdf5", p / "main_data.hdf5",
                 _minari_root() / str(ref) / "data" / "main_data.hdf5"):
        if cand.is_file():
            return cand
    raise UserError(f"no Minari dataset at {ref}: give a dataset folder, its main_data.hdf5, or an id "
                    f"under MINARI_DATASETS_PATH ({_minari_root()})")


def _decode_tasks(attrs, completions: np.ndarray) -> tuple[str, ...]:
    raw = attrs.get("options/tasks")
    if raw is not None:
        raw = raw.decode() if isinstance(raw, bytes) else str(raw)
        return tuple(t for t in raw.split(",") if t)
    # tasks of a real episode: the subtasks it completed, in the order completed
    first = {SUBTASKS[j]: int(np.flatnonzero(completions[:, j])[0])
             for j in range(len(SUBTASKS)) if completions[:, j].any()}
    return tuple(sorted(first, key=first.get))


def first_completions(within: np.ndarray) -> np.ndarray:
    """(T+1, 7) 'within threshold' per observation -> (T, 7) True at the first reward step.

    Step t is rewarded when observation t+1 is within threshold; a subtask already within
    threshold at the first observation is not completed in this episode.
    """
    out = np.zeros((within.shape[0] - 1, within.shape[1]), dtype=bool)
    for j in range(within.shape[1]):
        hit = np.flatnonzero(within[:, j])
        if hit.size and hit[0] > 0:
            out[hit[0] - 1, j] = True
    return out


def open_hdf5(path: Path, fix: str) -> h5py.File:
    """Open an hdf5 file for reading; a truncated or non-HDF5 file is a one-line UserError."""
    try:
        return h5py.File(path, "r")
    except OSError as e:
        raise UserError(f"cannot open {path} ({str(e).splitlines()[0]}): the file is truncated or not "
                        f"HDF5; {fix}") from None


def read_minari(ref: str | Path) -> list[Trajectory]:
    """Read every episode of a Minari dataset (ours or ``D4RL/kitchen/*-v2``)."""
    path = resolve_minari(ref)
    f = open_hdf5(path, "regenerate or re-download it")
    out = []
    with f:
        names = sorted((k for k in f.keys() if k.startswith("episode_")), key=lambda k: int(k[8:]))
        if not names:
            raise UserError(f"{path} holds no episode_* groups: not a Minari dataset; check the path")
        for name in names:
            g = f[name]
            try:
                obs_node = g["observations"]
                obs = obs_node["observation"][()] if isinstance(obs_node, h5py.Group) else obs_node[()]
                actions = g["actions"][()]
                rewards = g["rewards"][()]
            except KeyError as e:
                raise UserError(f"{path}:{name} lacks {e.args[0] if e.args else 'a key'} (needs "
                                "observations/observation, actions, rewards): the file is incomplete; "
                                "regenerate it") from None
            if obs.ndim != 2 or obs.shape[1] != OBS_DIM:
                raise UserError(f"{path}:{name} has observations of shape {obs.shape}: expected "
                                f"(T+1, {OBS_DIM}) (the FrankaKitchen-v1 layout); use a kitchen dataset")
            fix = "regenerate or re-download it"
            require_finite(obs, f"{path}:{name}", "observations/observation", fix)
            require_finite(actions, f"{path}:{name}", "actions", fix)
            infos = g.get("infos")
            sim_state = None
            if infos is not None and "completions" in infos:
                completions = infos["completions"][()].astype(bool)
                object_state = infos["object_state"][()].astype(np.float32)
                if "sim_state" in infos and len(infos["sim_state"]) == len(obs):
                    sim_state = infos["sim_state"][()].astype(np.float64)
            else:
                object_state = obs[:, OBJECT_QPOS].astype(np.float32)
                completions = first_completions(completions_from_object_qpos(object_state))
            meta = {k[len("options/"):]: (v.item() if hasattr(v, "item") else v)
                    for k, v in g.attrs.items() if k.startswith("options/") and k != "options/tasks"}
            if "seed" in g.attrs:
                meta["seed"] = int(g.attrs["seed"])
            if isinstance(meta.get("phases"), (str, bytes)):
                meta["phases"] = json.loads(meta["phases"])
            meta.setdefault("source", str(path))
            out.append(Trajectory(
                observations=obs.astype(np.float32), actions=actions.astype(np.float32),
                rewards=np.asarray(rewards, dtype=np.float32), completions=completions,
                object_state=object_state, tasks=_decode_tasks(g.attrs, completions), meta=meta,
                sim_state=sim_state))
    return out
