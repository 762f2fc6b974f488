"""Where the agents stop on held-out sequences, and which of their transitions the play sets hold.

For each sequence of a held-out table in a ``results.json`` that ``lit-switch paper`` wrote, reads
every run's ``evaluation/episodes.json`` from the store and counts, per agent, the episodes
(over all runs) that completed each subtask of the sequence. Then, from the dataset's manifest,
how many play sets hold each of the sequence's transitions (in order) and how many start with its
first subtask. ``--sequences`` gives those play counts alone for named sequences, with no store.
Last line: one JSON object.

    PYTHONPATH=src .venv/bin/python docs/notes/scripts/heldout_stops.py /tmp/heldout-dev/results.json
    PYTHONPATH=src .venv/bin/python docs/notes/scripts/heldout_stops.py --sequences MW-TB-SC-HC K-BB-LS-SC
"""

from __future__ import annotations

import argparse
import json
from itertools import pairwise

AGENTS = ("gcbc", "fist", "switch_cls", "switch_oldvae", "switch_vae")


def play_transitions(sets: list[str], tasks: list[str]) -> dict:
    """How many play sets hold each ordered pair of ``tasks`` and start with its first."""
    chains = [s.split(",") for s in sets]
    return {"transitions": [sum(pair in pairwise(c) for c in chains) for pair in pairwise(tasks)],
            "first": sum(c[0] == tasks[0] for c in chains), "sets": len(chains)}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("results", nargs="?", help="results.json of a paper run with held-out sequences")
    ap.add_argument("--sequences", nargs="*", default=None, help="only the play counts of these sequences")
    ap.add_argument("--table", default="heldout_dev_not_in_play", help="its held-out table (default: %(default)s)")
    args = ap.parse_args()

    from lit_switch.config import load_config
    from lit_switch.data.store import read_manifest
    from lit_switch.kitchen.tasks import resolve_task
    from lit_switch.paper.runner import read_evaluation
    from lit_switch.stages.resolve import output_dir

    cfg = load_config(["preset=default"])
    sets = read_manifest(output_dir(cfg))["sets"]
    if args.sequences is not None:
        out = {seq: play_transitions(sets, list(resolve_task(seq)[1])) for seq in args.sequences}
        for seq, play in out.items():
            print(f"{seq}: play sets holding its transitions {play['transitions']}, starting with its first {play['first']}")
        print(json.dumps({"name": "heldout_stops", "play": out}))
        return
    if args.results is None:
        ap.error("give a results.json, or --sequences")
    table = json.loads(open(args.results).read())["tables"][args.table]
    out = {}
    for seq, cells in table.items():
        tasks = list(resolve_task(seq)[1])
        done = {a: [0] * len(tasks) for a in AGENTS}
        n = 0
        for run in cells["gcbc"]["runs"]:  # one fine-tuning job per run evaluates every agent
            eps = read_evaluation(cfg, run["run_id"])[1]
            n += len(eps["gcbc"])
            for a in AGENTS:
                for ep in eps[a]:
                    for t, _ in ep["completed"]:
                        done[a][tasks.index(t)] += 1
        play = play_transitions(sets, tasks)
        print(f"{seq}: episodes per agent {n}; play sets holding its transitions {play['transitions']}, "
              f"starting with {tasks[0]} {play['first']} of {play['sets']}")
        print("| agent | " + " | ".join(tasks) + " |\n|---|" + "---|" * len(tasks))
        for a in AGENTS:
            print(f"| {a} | " + " | ".join(str(k) for k in done[a]) + " |")
        out[seq] = {"episodes": n, "completed": done, "play": play}
    print(json.dumps({"name": "heldout_stops", "table": args.table, "sequences": out}))


if __name__ == "__main__":
    main()
