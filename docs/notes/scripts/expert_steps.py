"""Where a human-world demo's steps go, and whether its line-up vias are reached (docs/notes/human-world.md).

Records N expert episodes of one chain (seeds SEED, SEED+1, ...) from perturbed resets, executed
labels, noise 0.05, with the human demonstrator's parameters of ``--version`` changed by
``--set key=value`` (values read as JSON), as ``human_world_sample.py`` does:

    .venv/bin/python docs/notes/scripts/expert_steps.py -n 40 --set pause_p=0 overshoot_p=0

Prints the share of episodes whose four rewards all come before step 280, the mean step of the
last reward, and the mean steps per episode spent in each segment role (``home`` is the joint
homing). ``--line-ups`` adds, per subtask and approach mode (front included: its via lies on the axis),
how often the line-up via move ended within its tolerance ("ok", not a stall) and its mean final error: a mode whose via the
arm cannot reach stalls short of it. The last line is one JSON object.
"""

from __future__ import annotations

import argparse
import json
import multiprocessing as mp
import warnings
from collections import Counter, defaultdict

import numpy as np
from human_world_sample import (  # this folder is on the path when the script runs
    parse_changes,
    sample_style,
)

TASK1 = ("microwave", "kettle", "bottom burner", "hinge cabinet")


_PATCHED: dict = {}  # per worker process: the counters the wrapped moves write to, reset for each episode


def _patch_once() -> dict:
    """Wrap the segment runners once per process: steps per role, the line-up vias' outcomes."""
    if _PATCHED:
        return _PATCHED
    import lit_switch.kitchen.expert.episode as E
    import lit_switch.kitchen.expert.human as H
    import lit_switch.kitchen.expert.segments as SG
    import lit_switch.kitchen.expert.transit as T

    state = _PATCHED
    move, home, vary = SG.run_move, T.home, H.Demonstrator.vary

    def marked_vary(self, plan):  # the line-up via is the varied plan's leading "via" segment
        out = vary(self, plan)
        lead = out.segments[0] if out.segments else None
        if getattr(lead, "role", "") == "via":
            state["leads"][id(lead)] = (lead, f"{plan.task}/{self.modes[-1][2]}")  # held, so no id is reused
        return out

    def timed_move(seg, runner, *a, **k):
        t0 = runner.t
        status, err = move(seg, runner, *a, **k)
        state["steps"][seg.role or "move"] += runner.t - t0
        if id(seg) in state["leads"]:
            state["vias"].append((state["leads"][id(seg)][1], status, float(err)))
        return status, err

    def timed_home(runner, nxt):
        t0 = runner.t
        out = home(runner, nxt)
        state["steps"]["home"] += runner.t - t0
        return out

    for m in (H, SG, E, T):
        m.run_move = timed_move
    T.home = timed_home
    H.Demonstrator.vary = marked_vary
    return state


def _one(job):
    tasks, seed, version, changes = job
    warnings.filterwarnings("ignore")
    from lit_switch.kitchen.expert import record_episode

    state = _patch_once()
    state.update(steps=Counter(), vias=[], leads={})
    rec = record_episode(tasks, seed, max_steps=320, style=sample_style("human", version, changes))
    last = max(rec.reward_steps.values()) if len(rec.reward_steps) == len(tasks) else None
    return rec.success, last, dict(state["steps"]), list(state["vias"])


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("-n", type=int, default=40, help="episodes")
    ap.add_argument("--chain", nargs="+", default=list(TASK1), metavar="SUBTASK")
    ap.add_argument("--seed", type=int, default=9500)
    ap.add_argument("--version", type=int, default=1)
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--line-ups", action="store_true", help="the line-up vias' reach per subtask and mode")
    ap.add_argument("--set", nargs="*", default=[], metavar="KEY=VALUE")
    args = ap.parse_args(argv)
    changes = parse_changes(args.set)
    jobs = [(tuple(args.chain), args.seed + i, args.version, changes) for i in range(args.n)]
    with mp.get_context("forkserver").Pool(args.workers) as pool:
        got = pool.map(_one, jobs, chunksize=1)
    total = Counter()
    for g in got:
        total.update(g[2])
    lasts = [g[1] for g in got if g[1] is not None]
    out = {"name": "expert_steps", "chain": args.chain, "episodes": args.n,
           "success": round(float(np.mean([g[0] for g in got])), 4),
           "mean_last_reward": round(float(np.mean(lasts)), 1) if lasts else None,
           "steps_per_role": {k: round(v / args.n, 1) for k, v in total.most_common()},
           "changes": {k: list(v) if isinstance(v, tuple) else v for k, v in changes.items()}}
    print(f"success within 280 steps {out['success']}, mean last reward at step {out['mean_last_reward']}")
    print("steps per episode by role:", out["steps_per_role"])
    if args.line_ups:
        reach = defaultdict(list)
        for g in got:
            for key, status, err in g[3]:
                reach[key].append((status == "ok", err))
        out["line_ups"] = {k: {"moves": len(v), "ok": round(float(np.mean([o for o, _ in v])), 2),
                               "error_m": round(float(np.mean([e for _, e in v])), 3)} for k, v in sorted(reach.items())}
        for k, r in out["line_ups"].items():
            print(f"{k:28s} {r['moves']:3d} line-up moves, ok {r['ok']:.2f}, mean final error {r['error_m']:.3f} m")
    print(json.dumps(out))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
