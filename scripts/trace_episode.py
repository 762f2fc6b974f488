"""Print what an agent did in one evaluated episode: policy, retrieved demo index, subgoal, score.

Reads ``evaluation/episodes.json`` of an evaluation run (the fine-tuning run or a
``lit-switch evaluate`` run) and prints one line per stretch of steps with the same policy
(first/last step, the retrieved demo index at both ends, the mean score) and the steps at
which the target subtasks were completed. The default run is the newest evaluation.

    .venv/bin/python scripts/trace_episode.py [--run RUN_ID] --agent gcbc [--episode 0] [--every 10]
    .venv/bin/python scripts/trace_episode.py [--run RUN_ID] --summary   # every agent: completions, indices
"""

from __future__ import annotations

import argparse
import json
import os

os.environ.setdefault("MLFLOW_DISABLE_TELEMETRY", "true")

import numpy as np  # noqa: E402

from lit_switch.config import load_config  # noqa: E402
from lit_switch.registry.store import client  # noqa: E402


def newest_evaluation(c) -> str:
    exps = [e.experiment_id for e in c.search_experiments()]
    runs = c.search_runs(exps, "", order_by=["attributes.start_time DESC"], max_results=50)
    runs = [r for r in runs if r.data.tags.get("kind") in ("evaluation", "finetune")]
    for r in runs:
        if any(a.path == "evaluation" for a in c.list_artifacts(r.info.run_id)):
            return r.info.run_id
    raise SystemExit("no evaluation run in the store: run `lit-switch evaluate` or `lit-switch finetune` first")


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--run", default=None)
    p.add_argument("--agent", default=None)
    p.add_argument("--summary", action="store_true", help="per agent: subtasks completed, median last / furthest index")
    p.add_argument("--episode", type=int, default=0)
    p.add_argument("--every", type=int, default=0, help="also print every N-th step")
    a = p.parse_args()
    c = client(load_config())
    run = a.run or newest_evaluation(c)
    path = c.download_artifacts(run, "evaluation/episodes.json")
    everything = json.load(open(path))
    if a.summary:
        print(f"{'agent':<14} {'median last index':>17} {'median furthest':>15}  subtasks completed")
        for name, es in everything.items():
            done: dict[str, int] = {}
            for e in es:
                for task, _ in e["completed"]:
                    done[task] = done.get(task, 0) + 1
            last = np.median([e["trace"]["index"][-1] for e in es])
            far = np.median([max(e["trace"]["index"]) for e in es])
            print(f"{name:<14} {last:>17.0f} {far:>15.0f}  {done} of {len(es)} episodes")
        return
    if a.agent is None:
        raise SystemExit("give --agent NAME or --summary")
    eps = everything[a.agent]
    ep = eps[a.episode]
    tr = ep["trace"]
    print(f"run {run} agent {a.agent} episode {a.episode} seed {ep['seed']}: completed {ep['completed']} "
          f"length {ep['length']} skill steps {ep['skill_steps']}")
    pol = tr["policy"]
    start = 0
    for t in range(1, len(pol) + 1):
        if t == len(pol) or pol[t] != pol[start]:
            sc = [s for s in tr["score"][start:t] if s is not None]
            print(f"  steps {start:>3}-{t - 1:>3} {pol[start]:<6} index {tr['index'][start]:>3} -> {tr['index'][t - 1]:>3}"
                  f"  goal {tr['goal'][start]:>3} -> {tr['goal'][t - 1]:>3}" + (f"  score {np.mean(sc):.3g}" if sc else ""))
            start = t
    if a.every:
        for t in range(0, len(pol), a.every):
            print(f"  t={t:>3} {pol[t]:<6} index {tr['index'][t]:>3} goal {tr['goal'][t]:>3} score {tr['score'][t]}")


if __name__ == "__main__":
    main()
