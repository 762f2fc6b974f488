"""Dataset generation: which demos to record, recording them in parallel, and the splits.

The paper's data (Sec. 3, App. B) are ~600 human demos of 4 subtasks each; ours come from the
scripted expert (``kitchen.expert.record_episode``). Everything here is a function of the seed:

- play sets: the five target sets of the paper plus ``sets - 5`` more of the 35 canonical
  4-subtask chains, drawn with ``numpy.random.default_rng(seed)``; demos spread evenly.
- episode seeds: ``episode_seed(seed, stream, group, attempt)`` = seed * 10^7 + stream * 10^6
  + group * 10^4 + attempt; stream 0 is play, stream 1 the held-out targets, so no seed (and
  hence no demo) is shared between them.
- a group keeps the first n successful attempts in attempt order, whatever the worker count
  and completion order, so the same seed gives the same arrays.
- every episode starts from the perturbed reset of its episode seed
  (``kitchen.reset.perturbed_reset``, std ``kitchen.reset.arm_std``, part of the spec).
"""

from __future__ import annotations

import json
import multiprocessing as mp
import os
import shutil
import sys
import tempfile
import time
import warnings
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from lit_switch.data.crop import WINDOW_MODES, fit_windows, play_end, subtask_local
from lit_switch.data.minari_io import dataset_id, write_minari
from lit_switch.data.store import FORMAT, MANIFEST, fingerprint, read_manifest, save_cache
from lit_switch.data.trajectory import Trajectory
from lit_switch.errors import UserError
from lit_switch.kitchen.env import EPISODE_STEPS
from lit_switch.kitchen.reset import DEFAULT_ARM_STD
from lit_switch.kitchen.tasks import CROP_WINDOWS, TARGET_TASKS, canonical_chains, parse_sequence

PLAY_STREAM, TARGET_STREAM = 0, 1
MAX_ATTEMPTS = 10_000  # attempts per group fit below 10^4 (episode_seed layout)


def attempt_budget(n: int) -> int:
    """Expert attempts allowed for ``n`` successful demos of one sequence before giving up."""
    return min(3 * n + 20, MAX_ATTEMPTS)


def episode_seed(seed: int, stream: int, group: int, attempt: int) -> int:
    """The expert's seed of one attempt; disjoint across streams, groups and attempts.

    >>> episode_seed(3, 1, 2, 5)
    31020005
    """
    return seed * 10**7 + stream * 10**6 + group * 10**4 + attempt


def plan_sets(seed: int, n_sets: int, chains=()) -> list[tuple[str, ...]]:
    """The play sets: the 5 targets, the user's ``chains``, then seeded canonical chains.

    Returned in canonical-chain order (explicit non-canonical chains last, as given). The seeded
    picks are sets no chain already covers in any order, so a non-canonical chain (TB-SC-LS-HC)
    does not also bring its canonical twin (TB-LS-SC-HC) in by draw; a chain that reorders a
    target's set adds an order, not a set.
    """
    targets = list(TARGET_TASKS.values())
    extra = [parse_sequence(c) if isinstance(c, str) else parse_sequence(",".join(c)) for c in chains]
    chosen = list(dict.fromkeys(targets + extra))
    covered = {frozenset(c) for c in chosen}
    pool = [c for c in canonical_chains(4) if frozenset(c) not in covered]
    if not len(chosen) <= n_sets <= len(chosen) + len(pool):
        raise UserError(f"data.play.sets={n_sets} is out of range: use {len(chosen)}..{len(chosen) + len(pool)} "
                        "(the 5 target sets and any data.play.chains are always included)")
    rng = np.random.default_rng(seed)
    picks = [pool[i] for i in sorted(rng.choice(len(pool), n_sets - len(chosen), replace=False))]
    order = {c: i for i, c in enumerate(canonical_chains(4))}
    chosen += picks
    return sorted(chosen, key=lambda c: order.get(c, len(order)))


def spread(n: int, k: int) -> list[int]:
    """n demos over k sets as evenly as possible, the first sets taking the remainder.

    >>> spread(10, 4)
    [3, 3, 2, 2]
    """
    return [n // k + (i < n % k) for i in range(k)]


@dataclass(frozen=True)
class Group:
    """Demos wanted of one subtask sequence from one seed stream."""

    name: str
    tasks: tuple[str, ...]
    stream: int
    index: int
    count: int


SIM_STATE_SPLITS = ("targets",)  # the demos agents imitate keep their MuJoCo states (probe, demo-centred starts)


def record_to_trajectory(rec, split: str) -> Trajectory:
    """An expert EpisodeRecord -> a Trajectory cut at ``play_end`` (docs/data.md).

    Target demos keep the recorded MuJoCo state of every step (``Trajectory.sim_state``: the
    probe and the demo-centred evaluation start from it); play demos do not (about 0.2 MB a
    demo that no learner reads). Every demo keeps the expert's phase steps in
    ``meta["phases"]`` (subtask -> plan / approach / contact / end), which the fitted crop
    windows are derived from (``data.crop``).
    """
    T = len(rec.actions)
    meta = {"seed": int(rec.seed), "split": split, "recorded_steps": T}
    phases = (getattr(rec, "info", None) or {}).get("phases")
    if phases:
        meta["phases"] = {k: {p: int(v) for p, v in ph.items()} for k, ph in phases.items()}
    sim = getattr(rec, "sim_state", None)
    tr = Trajectory(
        observations=np.asarray(rec.observations, dtype=np.float32),
        actions=np.asarray(rec.actions, dtype=np.float32),
        rewards=np.asarray(rec.rewards, dtype=np.float32),
        completions=np.asarray(rec.completions, dtype=bool),
        object_state=np.asarray(rec.object_state, dtype=np.float32),
        tasks=tuple(rec.tasks),
        meta=meta,
        sim_state=np.asarray(sim, dtype=np.float64) if sim is not None and split in SIM_STATE_SPLITS else None,
    )
    return tr.slice(0, play_end(tr))


def _style(d: dict):
    from lit_switch.kitchen.expert.style import Style

    return Style(**d)


def _default_recorder():
    from lit_switch.kitchen.expert import record_episode

    return record_episode


def _attempt(job):
    """Worker: record one episode; (key, a Trajectory if every listed subtask completed else None,
    the listed subtasks rewarded within the episode limit).

    ``job`` = (recorder, key, tasks, seed, max_steps, split[, arm_std[, style]]); without
    ``arm_std`` the recorder's default (``DEFAULT_ARM_STD``); ``style`` a ``Style`` dict
    (``kitchen.expert.style``) or None for the recorder's default.
    """
    recorder, key, tasks, seed, max_steps, split, *rest = job
    arm_std = float(rest[0]) if rest else DEFAULT_ARM_STD
    style = rest[1] if len(rest) > 1 else None
    warnings.filterwarnings("ignore")  # gymnasium's passive checker warns on every env, per worker
    kw = {} if style is None else {"style": _style(style)}
    rec = (recorder or _default_recorder())(tasks, seed, max_steps=max_steps, arm_std=arm_std, **kw)
    done = tuple(s for s in tasks if rec.reward_steps.get(s, EPISODE_STEPS) < EPISODE_STEPS)
    if not rec.success:
        return key, None, done
    tr = record_to_trajectory(rec, split)
    tr.meta["attempt"] = key[1]
    return key, tr, done


def record_groups(groups: list[Group], seed: int, *, max_steps: int, workers: int,
                  recorder: Callable | None = None, arm_std: float = DEFAULT_ARM_STD,
                  styles: dict[int, dict] | None = None,
                  tally: dict | None = None) -> tuple[dict[str, list[Trajectory]], dict[str, int]]:
    """Record every group's ``count`` successful demos (first successes in attempt order).

    ``recorder(tasks, seed, max_steps=..., arm_std=...[, style=...])`` records one episode
    (default: the expert's ``record_episode``); ``arm_std`` is the reset perturbation
    (``kitchen.reset``); ``styles`` the expert's style per seed stream (play, targets), a
    ``kitchen.expert.style.Style`` as a dict (None: the recorder's default).

    Returns the kept demos and the attempts used per group (attempts beyond the last kept
    success, recorded in the same round, are not counted). ``tally``, where given, is filled with
    the expert's bar over those attempts (``expert_bar``).

    Attempts run in rounds over a process pool ('forkserver'; ``workers <= 1`` runs inline);
    each round re-tries the deficit with the next attempt numbers. A group that has not filled
    after 3 * count + 20 attempts is a UserError (the expert fails that sequence).
    """
    from lit_switch.terminal import progress_bar

    results: dict[str, dict[int, Trajectory | None]] = {g.name: {} for g in groups}
    done: dict[str, dict[int, tuple[bool, tuple[str, ...]]]] = {g.name: {} for g in groups}
    next_attempt = {g.name: 0 for g in groups}

    def kept(g: Group) -> list[Trajectory]:
        got = results[g.name]
        out = []
        for a in range(next_attempt[g.name]):
            if got.get(a) is not None:
                out.append(got[a])
                if len(out) == g.count:
                    break
        return out

    pool = mp.get_context("forkserver").Pool(workers) if workers > 1 else None
    bar = progress_bar(sum(g.count for g in groups), "recording demos", "demo", mininterval=1.0, dynamic_ncols=True)
    try:
        while True:
            jobs = []
            for g in groups:
                deficit = g.count - len(kept(g))
                if deficit <= 0:
                    continue
                if next_attempt[g.name] + deficit > attempt_budget(g.count):
                    ok = len(kept(g))
                    raise UserError(f"the expert completed only {ok} of {g.count} demos of {','.join(g.tasks)} "
                                    f"in {next_attempt[g.name]} attempts: drop that sequence from "
                                    "data.play.chains or fix the expert (lit-switch expert eval)")
                for a in range(next_attempt[g.name], next_attempt[g.name] + deficit):
                    split = "play" if g.stream == PLAY_STREAM else "targets"
                    jobs.append((recorder, (g.name, a), g.tasks, episode_seed(seed, g.stream, g.index, a),
                                 max_steps, split, float(arm_std), (styles or {}).get(g.stream)))
                next_attempt[g.name] += deficit
            if not jobs:
                break
            it = pool.imap_unordered(_attempt, jobs, chunksize=1) if pool else map(_attempt, jobs)
            for (name, a), tr, ok in it:
                results[name][a] = tr
                done[name][a] = (tr is not None, ok)
                if tr is not None:
                    bar.update(1)
                else:
                    bar.set_postfix_str(f"{sum(v is None for r in results.values() for v in r.values())} rejected")
    finally:
        bar.close()
        if pool is not None:
            pool.terminate()
            pool.join()
    out = {g.name: kept(g) for g in groups}
    used = {g.name: 1 + max((t.meta["attempt"] for t in out[g.name]), default=next_attempt[g.name] - 1)
            for g in groups}
    if tally is not None:
        tally.update(expert_bar(groups, done, used))
    return out, used


def expert_bar(groups: list[Group], done: dict[str, dict[int, tuple[bool, tuple[str, ...]]]],
               used: dict[str, int]) -> dict:
    """The expert's success over the attempts a dataset used, from the perturbed reset.

    ``done[group][attempt]`` = (the attempt succeeded, the subtasks it had rewarded before step 280).
    -> {"chains": {sequence: share of attempts that succeeded},
        "subtasks": {subtask: share of the attempts that asked for it in which it was rewarded},
        "attempts": n}. A sequence recorded by several groups (play and targets) pools them.
    """
    chains: dict[str, list[int]] = {}
    subs: dict[str, list[int]] = {}
    for g in groups:
        name = ",".join(g.tasks)
        for a in range(used[g.name]):
            if a not in done[g.name]:
                continue
            success, ok = done[g.name][a]
            c = chains.setdefault(name, [0, 0])
            c[0] += bool(success)
            c[1] += 1
            for s in g.tasks:
                v = subs.setdefault(s, [0, 0])
                v[0] += s in ok
                v[1] += 1
    share = lambda v: round(v[0] / v[1], 4)  # noqa: E731
    return {"chains": {k: share(v) for k, v in sorted(chains.items())},
            "subtasks": {k: share(v) for k, v in sorted(subs.items())},
            "attempts": int(sum(v[1] for v in chains.values()))}


def plan_groups(seed: int, play_demos: int, n_sets: int, target_demos: int, chains=()) -> list[Group]:
    """Play groups (one per set, stream 0) and target groups (one per target task, stream 1)."""
    sets = plan_sets(seed, n_sets, chains)
    if play_demos < len(sets):
        raise UserError(f"data.play.demos={play_demos} is fewer than data.play.sets={len(sets)}: "
                        "give every set at least one demo")
    if target_demos < 1:
        raise UserError(f"data.targets.demos={target_demos}: need at least 1 (one-shot uses the first)")
    groups = [Group(f"play/{i}", s, PLAY_STREAM, i, n)
              for i, (s, n) in enumerate(zip(sets, spread(play_demos, len(sets)), strict=True))]
    groups += [Group(f"targets-{name}", tasks, TARGET_STREAM, i + 1, target_demos)
               for i, (name, tasks) in enumerate(TARGET_TASKS.items())]
    return groups


def crop_windows(play: list[Trajectory], crop: dict) -> tuple[dict, dict[str, int]]:
    """The crop windows of ``crop['windows']`` ('fitted' from the play demos' phase log, or
    'table6'), and the demos per subtask they were fitted on ({} for table6)."""
    mode = crop.get("windows", "table6")
    if mode not in WINDOW_MODES:
        raise UserError(f"data.crop.windows={mode!r}: use one of {', '.join(WINDOW_MODES)}")
    if mode == "table6":
        return dict(CROP_WINDOWS), {}
    return fit_windows(play, float(crop.get("coverage", 0.99)), int(crop.get("lead", 8)))


def ideal_indices(play: list[Trajectory]) -> dict[str, list[int]]:
    """Per target task, the play demos whose subtask set is NOT the target's (paper Sec. 5)."""
    return {name: [i for i, tr in enumerate(play) if set(tr.tasks) != set(tasks)]
            for name, tasks in TARGET_TASKS.items()}


# ---- the whole dataset, written atomically ------------------------------------------------

def expert_version() -> str:
    """sha256 (16 hex) of the expert's sources and kitchen/reset.py: a changed expert (or
    reset code) makes a different dataset."""
    import hashlib

    import lit_switch.kitchen.expert as expert

    h = hashlib.sha256()
    files = sorted(Path(expert.__file__).parent.glob("*.py"))
    files.append(Path(expert.__file__).parent.parent / "reset.py")  # the episodes' start states
    for f in files:
        h.update(f.name.encode() + f.read_bytes())
    return h.hexdigest()[:16]


def dataset_spec(*, seed: int, play_demos: int, sets: int, max_steps: int, target_demos: int,
                 chains=(), expert: str = "fake", arm_std: float = DEFAULT_ARM_STD,
                 play_style: dict | None = None, target_style: dict | None = None,
                 crop: dict | None = None) -> dict:
    """Everything that determines the arrays (what the fingerprint hashes).

    ``expert`` names the recorder's version (``expert_version()`` for the real one);
    ``arm_std`` is ``kitchen.reset.arm_std``, the reset perturbation of every episode (part of
    the config fingerprint: a folder made with another std, or before the perturbed reset
    existed, is refused).
    """
    return {"format": FORMAT, "seed": seed, "play": {"demos": play_demos, "sets": sets,
            "max_steps": max_steps, "chains": [",".join(parse_sequence(c) if isinstance(c, str) else c)
                                               for c in chains]},
            "targets": {"demos": target_demos}, "reset": {"arm_std": float(arm_std)}, "expert": expert,
            "style": {"play": play_style, "targets": target_style},
            "crop": crop or {"windows": "table6", "coverage": 0.99}}


def config_fingerprint(spec: dict) -> str:
    """The fingerprint of the config alone (the spec without the expert's version)."""
    return fingerprint({k: v for k, v in spec.items() if k != "expert"})


def check_out(out: Path, spec: dict) -> bool:
    """True when ``out`` already holds this config's dataset; UserError when it holds another.

    A folder made from the same config by another expert version is kept (a note on stderr
    says so and how to regenerate): the config matches, only the code moved on.
    """
    if not out.exists():
        return False
    if not out.is_dir():
        raise UserError(f"out={out} is a file, not a dataset folder: choose another out=... or delete it")
    man = read_manifest(out)
    if man is None:
        if any(out.iterdir()):
            raise UserError(f"out={out} exists but holds no {MANIFEST} (not a complete dataset): "
                            "delete the folder or choose another out=...")
        return False
    cfp = config_fingerprint(spec)
    old_reset = man.get("spec", {}).get("reset")
    if man.get("config_fingerprint") != cfp and old_reset != spec.get("reset"):
        was = ("the fixed reset (made before the perturbed reset existed)" if old_reset is None
               else f"kitchen.reset.arm_std={old_reset.get('arm_std')}")
        raise UserError(f"out={out} holds a dataset recorded from {was}; this config uses "
                        f"kitchen.reset.arm_std={spec.get('reset', {}).get('arm_std')}: delete the folder "
                        f"(rm -r {out}) to regenerate it, or choose another out=...")
    if man.get("config_fingerprint") != cfp:
        raise UserError(f"out={out} holds a different dataset (config fingerprint {man.get('config_fingerprint')}, "
                        f"preset {man.get('preset')}, seed {man.get('seed')}; this config gives {cfp}): "
                        "choose another out=... or delete the folder")
    if man.get("fingerprint") != fingerprint(spec):
        print(f"note: {out} was made by expert version {man.get('spec', {}).get('expert')} (now "
              f"{spec.get('expert')}); delete the folder to regenerate it with this expert", file=sys.stderr)
    return True


def generate_dataset(out: Path, spec: dict, *, workers: int, preset: str | None = None,
                     recorder: Callable | None = None, world: dict | None = None) -> tuple[Path, bool]:
    """Record and write every split to ``out``; (out, False) if it was already there.

    Built in a hidden temp folder next to ``out`` (made before recording, so an unwritable
    place fails at once) and moved into place with one os.replace, the manifest written last
    inside it; an interrupted or failed run removes the temp folder and leaves nothing.
    ``world`` (``data.worlds.world_block``) goes into the manifest as it is.
    """
    out = Path(out).resolve()
    fp = fingerprint(spec)
    if check_out(out, spec):
        return out, False
    t0 = time.time()
    seed = spec["seed"]
    if not isinstance(seed, int) or seed < 0 or seed >= 10**9:
        raise UserError(f"seed={seed!r}: use an integer in 0..999999999")
    groups = plan_groups(seed, spec["play"]["demos"], spec["play"]["sets"], spec["targets"]["demos"],
                         spec["play"]["chains"])
    # the partial folder first: an unwritable or full out= fails now, not after hours of recording
    out.parent.mkdir(parents=True, exist_ok=True)
    tmp = Path(tempfile.mkdtemp(prefix=f".{out.name}.partial-", dir=out.parent))
    umask = os.umask(0)
    os.umask(umask)
    os.chmod(tmp, 0o777 & ~umask)  # mkdtemp makes it 0700; the dataset should read like any folder
    try:
        style = spec.get("style") or {}
        tally: dict = {}
        got, used = record_groups(groups, seed, max_steps=spec["play"]["max_steps"], workers=workers,
                                  recorder=recorder, arm_std=spec["reset"]["arm_std"],
                                  styles={PLAY_STREAM: style.get("play"), TARGET_STREAM: style.get("targets")},
                                  tally=tally)
        play = [tr for g in groups if g.stream == PLAY_STREAM for tr in got[g.name]]
        crop = dict(spec.get("crop") or {"windows": "table6", "coverage": 0.99})
        windows, fitted_on = crop_windows(play, crop)
        crop.update({"table": {s: list(w) for s, w in windows.items()}, "fitted_on": fitted_on})
        splits: dict[str, list[Trajectory]] = {"play": play, "subtask_local": subtask_local(play, "play",
                                                                                            windows=windows)}
        for g in groups:
            if g.stream == TARGET_STREAM:
                splits[g.name] = got[g.name]
        (tmp / "cache").mkdir()
        manifest_splits: dict[str, dict] = {}
        for name, trajs in splits.items():
            write_minari(trajs, tmp, name, f"lit-switch {name} split (preset {preset}, seed {seed})")
            save_cache(trajs, tmp / "cache" / f"{name}.npz")
            manifest_splits[name] = {"minari_id": dataset_id(name), "cache": f"cache/{name}.npz",
                                     "episodes": len(trajs), "steps": int(sum(len(t) for t in trajs))}
        for task, idx in ideal_indices(play).items():
            manifest_splits[f"ideal-{task}"] = {"of": "play", "indices": idx, "episodes": len(idx),
                                                "steps": int(sum(len(play[i]) for i in idx))}
        from lit_switch.data.realism import realism

        targets = [tr for g in groups if g.stream == TARGET_STREAM for tr in got[g.name]]
        manifest = {"fingerprint": fp, "config_fingerprint": config_fingerprint(spec), "preset": preset, "seed": seed, "spec": spec,
                    "crop": crop,
                    "sets": [",".join(g.tasks) for g in groups if g.stream == PLAY_STREAM],
                    "splits": manifest_splits,
                    "attempts": {"play": sum(v for k, v in used.items() if k.startswith("play/")),
                                 "targets": sum(v for k, v in used.items() if k.startswith("targets-"))},
                    "expert_bar": tally, "world": world, "realism": realism(play, targets, tally),
                    "seconds": round(time.time() - t0, 1)}
        (tmp / MANIFEST).write_text(json.dumps(manifest, indent=1))
        if out.exists():
            out.rmdir()  # empty (check_out refused anything else)
        os.replace(tmp, out)
    except BaseException:
        shutil.rmtree(tmp, ignore_errors=True)
        raise
    return out, True
