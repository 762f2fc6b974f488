"""The whole plan against the data, before the first job runs.

A job that asks for more target demos than the dataset holds fails only when its turn comes
(``data.targets.target_demos``): with a serial plan, after every job before it (about 15
minutes into ``make paper PRESET=smoke``, whose dataset holds 2 demos per task, when Table 1
reached its 10-demo cells). ``check_demos`` refuses such a plan at once, naming the job.
"""

from __future__ import annotations

from lit_switch.errors import UserError
from lit_switch.paper.jobs import Job, option


def held_demos(manifest: dict | None) -> dict[str, int]:
    """Target demos per task in a generated dataset's manifest (``targets-<task>`` splits); {} if none.

    Tasks without a split (the unseen orders, the held-out sequences) and the test protocol's demos
    are recorded by the expert on demand, so they have no limit here.
    """
    splits = (manifest or {}).get("splits", {})
    return {k[len("targets-"):]: int(v["episodes"]) for k, v in splits.items() if k.startswith("targets-")}


def check_demos(jobs: list[Job], held: dict[str, int], where: str) -> None:
    """UserError naming the first job that needs more target demos than ``held`` has for its task."""
    for j in jobs:
        if j.kind == "pretrain" or option(j, "protocol", "development") == "test":
            continue  # the test protocol's demos are recorded on demand (data.targets.test_demos)
        # demos=0 still reads one demo (retrieval), from demo_index on
        need = int(option(j, "demo_index", "0")) + max(1, int(option(j, "demos", "1")))
        have = held.get(j.labels.get("task"))
        if have is not None and have < need:
            raise UserError(f"paper job {j.name} needs {need} target demo(s) of {j.labels['task']} but {where} holds "
                            f"{have}: lower the demos it reads (paper.table1.demos, paper.runs) to fit {have}, or "
                            f"generate a dataset with data.targets.demos>={need}")
