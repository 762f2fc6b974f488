"""How often a timed Ctrl-C inside a stream of MLflow SQLite writes leaves the store locked for
the FAILED mark that follows: with nothing done (``none``), with the cut connection rolled back
(``rollback``: ``registry.store.roll_back_interrupted_writes``), with the unwound frames freed
(``release``: ``signals.release_unwound``) and with both (``both``, what the project does).

    .venv/bin/python docs/notes/scripts/interrupted_writes.py [--tries 40] [--seed 0] [--modes none,rollback,release,both]

Each mode runs in its own process (the rollback listener is process-wide).

Each try: a run, ``log_metric`` in a loop, SIGINT after U(0, 0.3) s, then ``set_terminated(FAILED)``
(a lock is waited out for MLflow's 20 s busy timeout, then fails). Prints one JSON line per mode.
"""

from __future__ import annotations

import argparse
import json
import os
import random
import signal
import subprocess
import sys
import tempfile
import threading
import time


def trial(mode: str, tries: int, seed: int) -> dict:
    from mlflow.tracking import MlflowClient

    from lit_switch.registry.store import roll_back_interrupted_writes
    from lit_switch.signals import release_unwound as release

    if mode in ("rollback", "both"):
        roll_back_interrupted_writes()  # process-wide: each mode runs in a process of its own

    with tempfile.TemporaryDirectory() as tmp:
        os.chdir(tmp)
        c = MlflowClient(f"sqlite:///{tmp}/mlflow.db")
        exp = c.create_experiment("x")
        rng = random.Random(seed)
        locked, slow = 0, 0.0
        for _ in range(tries):
            run = c.create_run(exp).info.run_id
            threading.Timer(rng.uniform(0.0, 0.3), lambda: os.kill(os.getpid(), signal.SIGINT)).start()
            try:
                k = 0
                while True:
                    c.log_metric(run, "m", k, step=k)
                    k += 1
            except KeyboardInterrupt as e:
                if mode in ("release", "both"):
                    release(e)
                t0 = time.perf_counter()
                try:
                    c.set_terminated(run, "FAILED")
                except Exception as err:  # noqa: BLE001 - counted
                    if "locked" not in str(err):
                        raise
                    locked += 1
                    release(e)  # so that the next try starts from a writable store
                    c.set_terminated(run, "FAILED")
                    continue
                slow = max(slow, time.perf_counter() - t0)
    return {"mode": mode, "tries": tries, "seed": seed, "locked": locked, "slowest_mark_s": round(slow, 3)}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--tries", type=int, default=40)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--modes", default="none,rollback,release,both")
    ap.add_argument("--mode", default=None, help=argparse.SUPPRESS)  # one mode, in this process
    a = ap.parse_args()
    if a.mode:
        print(json.dumps(trial(a.mode, a.tries, a.seed)), flush=True)
        return
    for mode in a.modes.split(","):
        subprocess.run([sys.executable, __file__, "--tries", str(a.tries), "--seed", str(a.seed), "--mode", mode],
                       check=True, stderr=subprocess.DEVNULL)


if __name__ == "__main__":
    main()
