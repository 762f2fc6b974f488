"""A sample of human-world episodes against the realism criteria (docs/notes/human-world.md).

Records N expert episodes of the five paper tasks and every third canonical chain (seeds
SEED, SEED+1, ...), from perturbed resets, executed labels, noise 0.05, with the human
demonstrator's parameters of ``--version`` changed by ``--set key=value`` (values read as JSON):

    .venv/bin/python docs/notes/scripts/human_world_sample.py -n 60 --set carry=1.4 lift_ahead=0.06

Prints the success share, the mean play length (through the last reward's Table 6 window) and,
per subtask, the share of episodes whose onset and release lie in the Table 6 window
(``data.realism.table6_inside``). The last line is one JSON object.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import multiprocessing as mp
import warnings

import numpy as np


def _one(job):
    tasks, seed, world, version, changes = job
    warnings.filterwarnings("ignore")
    import lit_switch.kitchen.expert.human as H
    from lit_switch.data.generation import record_to_trajectory
    from lit_switch.kitchen.expert import record_episode
    from lit_switch.kitchen.expert.style import Style

    H.VERSIONS[version] = dataclasses.replace(H.VERSIONS[version], **changes)
    style = (Style(noise=0.05, labels="executed", world="human", world_version=version) if world == "human"
             else Style(noise=0.05, labels="executed"))
    rec = record_episode(tasks, seed, max_steps=320, style=style)
    return rec.success, record_to_trajectory(rec, "play")


def main(argv: list[str] | None = None) -> int:
    from lit_switch.data.realism import table6_inside
    from lit_switch.kitchen.tasks import TARGET_TASKS, canonical_chains

    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("-n", type=int, default=60)
    ap.add_argument("--seed", type=int, default=9000)
    ap.add_argument("--version", type=int, default=1)
    ap.add_argument("--world", choices=("human", "default"), default="human", help="default: the plain expert")
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--set", nargs="*", default=[], metavar="KEY=VALUE")
    args = ap.parse_args(argv)
    changes = {}
    for kv in args.set:
        k, v = kv.split("=", 1)
        v = json.loads(v)
        changes[k] = tuple(v) if isinstance(v, list) else v
    chains = list(TARGET_TASKS.values()) + canonical_chains(4)[::3]
    jobs = [(chains[i % len(chains)], args.seed + i, args.world, args.version, changes) for i in range(args.n)]
    with mp.get_context("forkserver").Pool(args.workers) as pool:
        got = pool.map(_one, jobs, chunksize=1)
    ok = [tr for success, tr in got if success]
    inside = table6_inside(ok)
    out = {"name": "human_world_sample", "episodes": args.n, "success": round(float(np.mean([s for s, _ in got])), 4),
           "mean_length": round(float(np.mean([len(tr) for tr in ok])), 1), "table6_inside": inside,
           "changes": {k: list(v) if isinstance(v, tuple) else v for k, v in changes.items()}}
    print(f"success {out['success']}, mean play length {out['mean_length']}, worst Table 6 share "
          f"{min(inside.values()):.2f} ({min(inside, key=inside.get)})")
    print(json.dumps(out))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
