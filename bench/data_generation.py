"""Benchmark: env steps/s with the scripted expert in the loop vs the same env with random actions.

One process pinned to one core; times are the process's CPU time (time.process_time), so a
busy machine slows both sides without skewing the figures. For each chain, alternately: ``record_episode`` (builds the env, runs
320 steps) and a fresh env with the same number of uniformly random actions, so both sides pay
the same env construction and see the same machine load. Prints a table and, as the LAST line,
one JSON object: name, value (expert steps/s), baseline (random steps/s), ratio, target (0.8),
plus an estimate of the default preset's generation time on 2 cores from the measured rate.

    .venv/bin/python bench/data_generation.py [--repeats 2] [--seed 0]
"""

from __future__ import annotations

import argparse
import json
import os
import time
import warnings

os.environ.setdefault("OMP_NUM_THREADS", "1")
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
os.environ.setdefault("MKL_NUM_THREADS", "1")

import numpy as np  # noqa: E402

from lit_switch.kitchen.env import make_env  # noqa: E402
from lit_switch.kitchen.expert import episode as expert_episode  # noqa: E402
from lit_switch.kitchen.expert import record_episode  # noqa: E402
from lit_switch.kitchen.tasks import SHORT, TARGET_TASKS  # noqa: E402

MAX_STEPS = 320
TARGET = 0.8
DEFAULT_EPISODES = 600 + 5 * 10  # default preset: 600 play demos + 10 demos per target task
CORES = 2


def _random_run(tasks: tuple[str, ...], steps: int, seed: int) -> float:
    t0 = time.process_time()
    env = make_env(tasks, max_episode_steps=steps, terminate=False)
    env.reset(seed=seed)
    rng = np.random.default_rng(seed)
    for _ in range(steps):
        env.step(rng.uniform(-1.0, 1.0, 9).astype(np.float32))
    env.close()
    return time.process_time() - t0


def _expert_run(tasks: tuple[str, ...], steps: int, seed: int) -> tuple[float, bool]:
    expert_episode._ENV_CACHE.clear()  # pay the env construction, as the random side does
    t0 = time.process_time()
    rec = record_episode(tasks, seed, max_steps=steps)
    return time.process_time() - t0, rec.success


def main() -> None:
    warnings.filterwarnings("ignore")
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeats", type=int, default=2, help="episodes per target chain and side")
    ap.add_argument("--seed", type=int, default=0)
    args = ap.parse_args()
    try:
        os.sched_setaffinity(0, {min(os.sched_getaffinity(0))})  # one core
    except (AttributeError, OSError):
        pass
    _expert_run(("light switch",), 20, 0)  # warm-up: first imports and caches, not timed
    _random_run(("light switch",), 20, 0)
    t_exp = t_rand = 0.0
    n = ok = 0
    rows = []
    for r in range(args.repeats):
        for name, tasks in TARGET_TASKS.items():
            seed = args.seed + r
            te, success = _expert_run(tasks, MAX_STEPS, seed)
            tr = _random_run(tasks, MAX_STEPS, seed)
            t_exp, t_rand, n, ok = t_exp + te, t_rand + tr, n + 1, ok + success
            rows.append((name, "-".join(SHORT[t] for t in tasks), seed, te, tr))
    steps = n * MAX_STEPS
    value, baseline = steps / t_exp, steps / t_rand
    est_min = DEFAULT_EPISODES * MAX_STEPS / (value * CORES) / 60.0
    print(f"{'task':<7}{'chain':<14}{'seed':>5}{'expert cpu s':>14}{'random cpu s':>14}")
    for name, short, seed, te, tr in rows:
        print(f"{name:<7}{short:<14}{seed:>5}{te:>14.2f}{tr:>14.2f}")
    print(f"\nexpert {value:.0f} steps/s, random {baseline:.0f} steps/s, ratio {value / baseline:.2f}"
          f" (target >= {TARGET}); {ok}/{n} episodes succeeded")
    print(f"default preset estimate: {DEFAULT_EPISODES} episodes x {MAX_STEPS} steps on {CORES}"
          f" cores at this rate = {est_min:.1f} min")
    print(json.dumps({"name": "data_generation", "value": round(value, 1),
                      "baseline": round(baseline, 1), "ratio": round(value / baseline, 3),
                      "target": TARGET, "unit": "env steps per CPU second (1 core)", "episodes": n,
                      "expert_success": ok / n, "default_preset_minutes_2_cores": round(est_min, 1)}))


if __name__ == "__main__":
    main()
