"""The chain report: where a failed episode's chain broke, and how.

For each failed episode: the first target subtask (in the demo's order) it did not complete, and
how it failed on the stretch after its last completed subtask (the whole episode where it
completed none), read from the episode's trace (the retrieved demo index per step) and the
objects it moved:

- **wrong object**: on that stretch a non-target object moved more than ``TOUCH`` (in its
  subtask's joint space, from where the episode found it) before the episode ended;
- **regression**: the retrieved demo index ended more than ``REGRESS_STEPS`` demo steps behind
  the furthest it had reached on the stretch (the agent went back along the demo);
- **stall**: the furthest index did not advance over the stretch's last ``STALL_STEPS`` steps or
  more (the agent stopped on the demo's path);
- **time**: still advancing when the episode ended (more steps might have done it);
- **no index**: an agent with no demo look-up (BC): only wrong object can be told.

Pure: episode dicts (``episode.Episode.to_dict``) in, counts out.
"""

from __future__ import annotations

from collections import Counter

STALL_STEPS = 40  # env steps without a new furthest demo index: a stall (1/7 of the 280-step episode)
REGRESS_STEPS = 10  # demo steps behind the furthest index reached: a regression
TOUCH = 0.1  # joint-space distance a non-target object must move for "wrong object" (a third of the env's 0.3 success threshold)
MODES = ("wrong object", "regression", "stall", "time", "no index")


def first_missed(tasks: list[str], completed: list) -> str | None:
    """The first subtask of ``tasks`` (the demo's order) not in ``completed`` ([name, step] pairs)."""
    done = {c[0] for c in completed}
    return next((t for t in tasks if t not in done), None)


def failure(ep: dict, stall_steps: int = STALL_STEPS, regress_steps: int = REGRESS_STEPS) -> dict | None:
    """``{"subtask", "mode", "from", "furthest", "last"}`` of a failed episode (None for a success):
    the subtask it missed, how (the module docstring), the step its last stretch began, the furthest
    and the last retrieved demo index on it."""
    if ep["success"]:
        return None
    tasks, completed, length = list(ep["tasks"]), ep["completed"], int(ep["length"])
    start = max((int(s) + 1 for _, s in completed), default=0)
    touched = [(t, int(s)) for t, s in ep.get("touched", []) if t not in tasks and start <= int(s) < length]
    index = [int(i) for i in ep.get("trace", {}).get("index", [])][start:length]
    furthest = last = None
    if touched:
        mode = "wrong object"
    elif not index or max(index) < 0:
        mode = "no index"
    else:
        run_max, best, since = -1, [], 0
        for i in index:
            run_max = max(run_max, i)
            best.append(run_max)
        furthest, last = best[-1], index[-1]
        since = next((k for k in range(len(best)) if best[k] == furthest), 0)  # the step the furthest was first reached
        if furthest - last > regress_steps:
            mode = "regression"
        elif len(index) - 1 - since >= stall_steps:
            mode = "stall"
        else:
            mode = "time"
    return {"subtask": first_missed(tasks, completed), "mode": mode, "from": start, "furthest": furthest,
            "last": last, "wrong": touched[0][0] if touched else None}


def report(episodes: list[dict], stall_steps: int = STALL_STEPS, regress_steps: int = REGRESS_STEPS) -> dict:
    """``{"episodes", "failed", "modes": {mode: n}, "subtasks": {subtask: n}, "by": {subtask: {mode: n}}}``."""
    fails = [f for e in episodes if (f := failure(e, stall_steps, regress_steps)) is not None]
    by: dict[str, Counter] = {}
    for f in fails:
        by.setdefault(f["subtask"], Counter())[f["mode"]] += 1
    return {"episodes": len(episodes), "failed": len(fails), "modes": dict(Counter(f["mode"] for f in fails)),
            "subtasks": dict(Counter(f["subtask"] for f in fails)), "by": {k: dict(v) for k, v in by.items()}}


def text(rep: dict) -> str:
    """One cell: ``7/10 failed: kettle 5 (stall 4, time 1); light switch 2 (regression 2)``."""
    if not rep["failed"]:
        return f"0/{rep['episodes']} failed"
    parts = [f"{s} {n} (" + ", ".join(f"{m} {k}" for m, k in sorted(rep["by"][s].items(), key=lambda x: -x[1])) + ")"
             for s, n in sorted(rep["subtasks"].items(), key=lambda x: -x[1])]
    return f"{rep['failed']}/{rep['episodes']} failed: " + "; ".join(parts)
