"""Target demonstrations of any 4-subtask sequence (one-shot imitation's input).

Where they come from, in this order:
1. ``demo=PATH``: a D4RL hdf5 or Minari dataset; its demos whose rewarded subtasks, in reward
   order, are exactly the target sequence;
2. the generated dataset's ``targets-<task>`` split (the paper's five tasks);
3. otherwise the scripted expert records them from the custom-target seed stream of the dataset's
   seed (``custom_target_seed``: apart from play, targets and evaluation; the run's ``seed`` only
   where the folder has no manifest), cached beside the dataset
   in ``<dataset>/targets-cache/<SEQ>-<fingerprint>.npz`` so a second call reads them back.
``demos=N`` takes N from ``demo_index`` on (the first N by default); the rest stay held out.
``protocol=test`` reads instead the held-out test demos (``heldout_demos``: each from seeds of its own,
``data.protocol``), cached as ``targets-cache/test-<SEQ>-<fingerprint>.npz``.
"""

from __future__ import annotations

import hashlib
import os
import sys
from collections import Counter
from itertools import permutations
from pathlib import Path

import numpy as np

from lit_switch.data.store import (
    MANIFEST,
    fingerprint,
    load_cache,
    load_split,
    read_manifest,
    save_cache,
)
from lit_switch.data.trajectory import Trajectory
from lit_switch.errors import UserError
from lit_switch.kitchen.tasks import SUBTASKS, short_name

CUSTOM_STREAM = 3  # episode seeds seed * 10^7 + 3 * 10^6 + ...: disjoint from play (0), targets (1), evaluation (2)
CACHE_DIR = "targets-cache"


def custom_target_seed(seed: int, tasks: tuple[str, ...], attempt: int) -> int:
    """Expert seed of one attempt at a custom target sequence (index of the 4-permutation, attempt < 1000)."""
    perms = list(permutations(SUBTASKS, len(tasks)))
    k = perms.index(tuple(tasks))
    if attempt >= 1000:
        raise UserError(f"the expert needed over 1000 attempts at {short_name(tasks)}: it cannot perform that sequence")
    return int(seed) * 10**7 + CUSTOM_STREAM * 10**6 + k * 1000 + attempt


def completed_order(traj: Trajectory) -> tuple[str, ...]:
    """The subtasks a trajectory was rewarded for, in reward order."""
    return tuple(name for name, _ in sorted(traj.reward_steps().items(), key=lambda kv: kv[1]))


def demo_fingerprint(demos: list[Trajectory]) -> str:
    """16 hex digits of sha256 over the demos' observations and actions."""
    h = hashlib.sha256()
    for d in demos:
        h.update(np.ascontiguousarray(d.observations, dtype=np.float32).tobytes())
        h.update(np.ascontiguousarray(d.actions, dtype=np.float32).tobytes())
    return h.hexdigest()[:16]


def from_file(path: str, tasks: tuple[str, ...]) -> list[Trajectory]:
    """The demos of ``tasks`` in a D4RL / Minari file (UserError naming what the file holds)."""
    trajs = load_split(path, "play")
    keep = [t for t in trajs if completed_order(t) == tasks]
    if not keep:
        seen = Counter(short_name(o) for t in trajs if len(o := completed_order(t)) == len(tasks) and len(set(o)) == len(o))
        top = ", ".join(f"{k} ({v})" for k, v in seen.most_common(3)) or "no complete 4-subtask demo"
        raise UserError(f"{path} holds no demo of {short_name(tasks)} (it holds: {top}): give the matching task= or another demo=")
    return keep


def record(tasks: tuple[str, ...], n: int, *, seed: int, arm_std: float, max_steps: int, recorder=None,
           style: dict | None = None, attempt_seeds=None) -> list[Trajectory]:
    """The first ``n`` successful expert demos of ``tasks`` from the custom-target stream (or from
    ``attempt_seeds``, in order), recorded with the expert's ``style`` (a
    ``kitchen.expert.style.Style`` dict; None: the recorder's default)."""
    from lit_switch.data.generation import attempt_budget, record_to_trajectory

    if recorder is None:
        from lit_switch.kitchen.expert import record_episode as recorder
    out: list[Trajectory] = []
    if attempt_seeds is None:  # custom_target_seed holds 1000 attempts per sequence
        attempt_seeds = [custom_target_seed(seed, tasks, a) for a in range(min(attempt_budget(n), 1000))]
    for a, s in enumerate(attempt_seeds):
        if style is None:
            rec = recorder(tasks, s, max_steps=max_steps, arm_std=arm_std)
        else:
            from lit_switch.kitchen.expert.style import Style

            rec = recorder(tasks, s, max_steps=max_steps, arm_std=arm_std, style=Style(**style))
        if rec.success:
            tr = record_to_trajectory(rec, "targets")
            tr.meta["attempt"] = a
            out.append(tr)
            if len(out) == n:
                return out
    raise UserError(f"the scripted expert completed only {len(out)} of {n} demos of {short_name(tasks)} in "
                    f"{len(attempt_seeds)} attempts: choose another order (docs/expert.md, 'Other orders') or give demo=PATH")


def target_style(folder) -> dict | None:
    """The style the dataset in ``folder`` records its target and test demos with (its manifest's;
    None where it has none: the expert's default)."""
    return _manifest_style_seed(Path(folder), 0)[1]


def _manifest_style_seed(folder: Path, seed: int) -> tuple[dict | None, dict | None, int]:
    """(manifest or None, the dataset's target-demo style, the dataset's seed: the run's ``seed`` only
    where the folder has no manifest)."""
    man = read_manifest(folder) if (Path(folder) / MANIFEST).is_file() else None
    style = ((man or {}).get("spec", {}).get("style") or {}).get("targets")
    # the dataset's seed, not the run's: a fine-tuning seed must not swap the demo it imitates
    # (the paper's five tasks read theirs from the dataset whatever the run's seed)
    return man, style, int(man["seed"]) if man is not None and "seed" in man else int(seed)


def target_demos(folder: Path, name: str, tasks: tuple[str, ...], n: int, *, demo_path: str | None,
                 seed: int, arm_std: float, max_steps: int = 320, recorder=None, first: int = 0,
                 protocol: str = "development", test_seed: int = 0) -> list[Trajectory]:
    """Demos ``first .. first + n - 1`` of the target (see the module docstring); ``protocol=test``:
    the held-out test demos of ``test_seed`` (``heldout_demos``), whatever the dataset holds."""
    if n < 1:
        raise UserError(f"demos={n}: target_demos needs at least 1")
    if protocol == "test" and not demo_path:
        _, style, data_seed = _manifest_style_seed(Path(folder), seed)
        return heldout_demos(Path(folder), tasks, first, n, data_seed=data_seed, test_seed=test_seed, arm_std=arm_std,
                          max_steps=max_steps, recorder=recorder, style=style)
    need = first + n
    if demo_path:
        got, where = from_file(str(demo_path), tasks), str(demo_path)
    else:
        man, style, data_seed = _manifest_style_seed(Path(folder), seed)
        split = f"targets-{name}"
        if man is not None and split in man["splits"]:
            got, where = load_split(folder, split), f"{folder} split {split}"
        else:
            got, where = cached_recording(Path(folder), tasks, need, seed=data_seed, arm_std=arm_std,
                                          max_steps=max_steps, recorder=recorder, style=style)
    if len(got) < need:
        what = f"demos={n}" + (f" from demo_index={first}" if first else "")
        raise UserError(f"{what} but {where} holds {len(got)} demo(s) of {short_name(tasks)}: use demo_index + demos <= {len(got)}")
    return got[first:need]


def heldout_demos(folder: Path, tasks: tuple[str, ...], first: int, n: int, *, data_seed: int, test_seed: int,
               arm_std: float, max_steps: int, recorder=None, style: dict | None = None) -> list[Trajectory]:
    """Test demos ``first .. first + n - 1`` of ``tasks``: demo k is the expert's first success over
    ``data.protocol.heldout_demo_seeds(test_seed, sequence, k)`` (each demo its own seeds, so demo k is
    the same whichever others a run reads), cached like the custom targets (``data_seed`` names
    the cache's dataset only)."""
    from lit_switch.data.protocol import heldout_demo_seeds

    out = []
    for k in range(int(first), int(first) + int(n)):
        seeds = heldout_demo_seeds(test_seed, short_name(tasks), k)
        stream = {"protocol": "test", "test_seed": int(test_seed), "index": k}
        got, _ = cached_recording(folder, tasks, 1, seed=data_seed, arm_std=arm_std, max_steps=max_steps,
                                  recorder=recorder, style=style, attempt_seeds=seeds, stream=stream)
        tr = got[0]
        tr.meta["test_index"] = k
        out.append(tr)
    return out


def cached_recording(folder: Path, tasks: tuple[str, ...], n: int, *, seed: int, arm_std: float,
                     max_steps: int, recorder=None, style: dict | None = None, attempt_seeds=None,
                     stream: dict | None = None) -> tuple[list[Trajectory], str]:
    """Expert demos of ``tasks``, read from / written to ``<folder>/targets-cache`` (recorded with
    the dataset's target-demo ``style``, so they are demos like its own targets splits).
    ``attempt_seeds`` (with ``stream``, what names them in the cache's key): the seeds to try in
    order instead of the custom-target stream's."""
    spec = {"tasks": list(tasks), "seed": int(seed), "arm_std": float(arm_std), "max_steps": int(max_steps),
            "recorder": "expert" if recorder is None else getattr(recorder, "__name__", "custom")}
    if style is not None:
        spec["style"] = style
    if stream is not None:
        spec["stream"] = stream
    if recorder is None:
        from lit_switch.data.generation import expert_version

        spec["expert"] = expert_version()  # a changed expert records new demos
    prefix = "" if stream is None else f"{stream['protocol']}-"
    cache = folder / CACHE_DIR / f"{prefix}{short_name(tasks)}-{fingerprint(spec)}.npz"
    if cache.is_file():
        got = load_cache(cache)
        if len(got) >= n:
            return got, str(cache)
    print(f"recording {n} expert demo(s) of {short_name(tasks)} (cached in {cache})", file=sys.stderr)
    got = record(tasks, n, seed=seed, arm_std=arm_std, max_steps=max_steps, recorder=recorder, style=style,
                 attempt_seeds=attempt_seeds)
    cache.parent.mkdir(parents=True, exist_ok=True)
    tmp = cache.with_name(f"{cache.name}.{os.getpid()}.partial.npz")  # one per process (torchrun ranks)
    save_cache(got, tmp)
    tmp.replace(cache)  # never a half-written cache
    return got, str(cache)
