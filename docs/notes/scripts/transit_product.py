"""Does the transit probe account for the chain? Per task and agent: the product of the transit
probe's per-subtask success rates (each subtask from the step after the previous reward) against
the whole episode's success of the same run (run 0: the probe's models and demo) and the cell's mean.

    .venv/bin/python docs/notes/scripts/transit_product.py docs/human/base2/results.json

If the transits fail independently and the episode's time limit does not bind, the product
predicts run 0's success; the probe gives each transit twice the demo's own steps, so it is an
upper bound where time binds.
"""

from __future__ import annotations

import json
import math
import sys


def main(path: str) -> None:
    res = json.load(open(path))
    tables = res["tables"]
    probe = tables["probe_transits"]
    print(f"{'task':<7} {'agent':<18} {'product of transits':>20} {'run 0':>7} {'5 runs':>7}  transits")
    for task, p in probe.items():
        table = "table2" if task in tables["table2"] else "table4"
        cells = tables[table].get(task, {})
        for agent, subtasks in p["agents"].items():
            if agent not in cells:
                continue
            rates = [subtasks[s]["success_rate"] for s in p["tasks"]]
            run0 = next(r["success"] for r in cells[agent]["runs"] if r["run"] == 0)
            print(f"{task:<7} {agent:<18} {math.prod(rates):>19.0%} {run0:>7.0%} {cells[agent]['mean']:>7.0%}  "
                  + " ".join(f"{x:.0%}" for x in rates))


if __name__ == "__main__":
    main(sys.argv[1] if len(sys.argv) > 1 else "docs/human/base2/results.json")
