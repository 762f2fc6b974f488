"""A sample of human-world episodes against the realism criteria (docs/notes/human-world.md).

Records N expert episodes (seeds SEED, SEED+1, ...) from perturbed resets, executed labels, noise
0.05, with the human demonstrator's parameters of ``--version`` changed by ``--set key=value``
(values read as JSON):

    .venv/bin/python docs/notes/scripts/human_world_sample.py -n 60 --set carry=1.4 lift_ahead=0.06

The chains are the five paper tasks and every third canonical chain, or with ``--routes`` five
chains that share their transits, N episodes each, so that each transit has enough demos.

Prints the success share, the mean play length (through the last reward's Table 6 window) and,
per subtask, the share of episodes whose onset and release lie in the Table 6 window
(``data.realism.table6_inside``). ``--routes`` adds, per subtask and transit, the route modes that
``data.routes`` finds, the mean silhouette of the modes the demonstrator drew, and how the drawn
modes fall into the found ones. The last line is one JSON object.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import multiprocessing as mp
import warnings

import numpy as np

ROUTE_CHAINS = [("microwave", "kettle", "bottom burner", "light switch"),
                ("microwave", "bottom burner", "top burner", "hinge cabinet"),
                ("kettle", "bottom burner", "light switch", "slide cabinet"),
                ("microwave", "kettle", "slide cabinet", "hinge cabinet"),
                ("kettle", "top burner", "light switch", "hinge cabinet")]


_BASE: dict = {}  # per worker process: the versions as published, before any --set


def sample_style(world: str, version: int, changes: dict):
    """The recording style of a sample (noise 0.05, executed labels), the human world's ``version``
    with ``changes`` applied to its published parameters."""
    import lit_switch.kitchen.expert.human as H
    from lit_switch.kitchen.expert.style import Style

    if world != "human":
        return Style(noise=0.05, labels="executed")
    H.VERSIONS[version] = dataclasses.replace(_BASE.setdefault(version, H.VERSIONS[version]), **changes)
    return Style(noise=0.05, labels="executed", world="human", world_version=version)


def _one(job):
    tasks, seed, world, version, changes = job
    warnings.filterwarnings("ignore")
    from lit_switch.data.generation import record_to_trajectory
    from lit_switch.kitchen.expert import record_episode

    rec = record_episode(tasks, seed, max_steps=320, style=sample_style(world, version, changes))
    return rec.success, record_to_trajectory(rec, "play"), rec.info.get("modes") or []


def parse_changes(pairs: list[str]) -> dict:
    """``key=value`` arguments (values read as JSON; lists as tuples) -> demonstrator field changes."""
    changes = {}
    for kv in pairs:
        k, v = kv.split("=", 1)
        v = json.loads(v)
        changes[k] = tuple(v) if isinstance(v, list) else v
    return changes


def drawn_modes(modes: list) -> dict[str, str]:
    """Per route key, the mode the demonstrator drew: a subtask's last approach draw (a retry
    draws again), a transit's draw into its second subtask."""
    out: dict[str, str] = {}
    for task, kind, mode in modes:
        if kind == "approach":
            out[task] = mode
        else:
            out.setdefault(f"-> {task}", mode)
    return out


def route_table(ok: list) -> dict:
    """Per route key with >= 15 demos: found modes, the drawn modes' silhouette, drawn -> found counts."""
    from lit_switch.data import routes as R

    fk = R.ToolPoints()
    rows: dict[str, list] = {}
    try:
        for tr, modes in ok:
            drawn = drawn_modes(modes)
            for key, path in R.demo_routes(fk, tr).items():
                label = drawn.get("-> " + key.split(" -> ")[1]) if "->" in key else drawn.get(key)
                rows.setdefault(key, []).append((R.features(key, path), label))
    finally:
        fk.close()
    out = {}
    for key, got in sorted(rows.items()):
        if len(got) < 15:
            continue
        x, labels = np.stack([f for f, _ in got]), np.array([str(m) for _, m in got])
        kinds = [str(k) for k in sorted(set(labels))]
        found = R.cluster(x)
        out[key] = {"demos": len(got), "modes": R.modes(x),
                    "drawn_silhouette": round(R.silhouette(x, np.array([kinds.index(m) for m in labels])), 2),
                    "drawn_to_found": {m: np.bincount(found[labels == m], minlength=found.max() + 1).tolist()
                                       for m in kinds}}
    return out


def main(argv: list[str] | None = None) -> int:
    from lit_switch.data.realism import route_met, table6_inside
    from lit_switch.kitchen.tasks import TARGET_TASKS, canonical_chains

    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("-n", type=int, default=60, help="episodes (per chain with --routes)")
    ap.add_argument("--seed", type=int, default=9000)
    ap.add_argument("--version", type=int, default=1)
    ap.add_argument("--world", choices=("human", "default"), default="human", help="default: the plain expert")
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--routes", action="store_true", help="the route-mode table, on ROUTE_CHAINS")
    ap.add_argument("--set", nargs="*", default=[], metavar="KEY=VALUE")
    args = ap.parse_args(argv)
    changes = parse_changes(args.set)
    if args.routes:
        jobs = [(c, args.seed + 100 * j + i, args.world, args.version, changes)
                for j, c in enumerate(ROUTE_CHAINS) for i in range(args.n)]
    else:
        chains = list(TARGET_TASKS.values()) + canonical_chains(4)[::3]
        jobs = [(chains[i % len(chains)], args.seed + i, args.world, args.version, changes) for i in range(args.n)]
    with mp.get_context("forkserver").Pool(args.workers) as pool:
        got = pool.map(_one, jobs, chunksize=1)
    ok = [(tr, modes) for success, tr, modes in got if success]
    inside = table6_inside([tr for tr, _ in ok])
    out = {"name": "human_world_sample", "episodes": len(jobs), "success": round(float(np.mean([g[0] for g in got])), 4),
           "mean_length": round(float(np.mean([len(tr) for tr, _ in ok])), 1), "table6_inside": inside,
           "changes": {k: list(v) if isinstance(v, tuple) else v for k, v in changes.items()}}
    print(f"success {out['success']}, mean play length {out['mean_length']}, worst Table 6 share "
          f"{min(inside.values()):.2f} ({min(inside, key=inside.get)})")
    if args.routes:
        out["routes"] = route_table(ok)
        for key, r in out["routes"].items():
            print(f"{key:34s} {r['demos']:3d} demos, modes {r['modes']}, drawn modes' silhouette "
                  f"{r['drawn_silhouette']:.2f}, drawn -> found {r['drawn_to_found']}")
        for kind, is_transit in (("approaches", False), ("transits", True)):
            rs = [r for key, r in out["routes"].items() if ("->" in key) == is_transit]
            met = sum(route_met(r["modes"]) for r in rs)
            print(f"{kind}: {met} of {len(rs)} with >= 3 modes of >= 15%")
    print(json.dumps(out))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
