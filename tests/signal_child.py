"""A ``lit-switch`` command line slowed down where a test wants to signal it, marking that point.

``python tests/signal_child.py MARKER ARGS...`` runs ``lit_switch.cli.main(ARGS)`` (with its
SIGINT / SIGTERM handling) after patching, so that tests/test_robustness_signals.py can send a
signal at a known point instead of after a guessed sleep:

- every fit (pretrain, finetune) sleeps 0.05 s per optimiser step, touches MARKER once past
  step 12 (the step-10 checkpoint is then complete on disk) and waits there for the signal;
- data generation records with conftest's ``fake_recorder`` (no MuJoCo) and, when it has
  written its first split into the ``.partial-*`` folder, touches MARKER and sleeps;
- evaluation touches MARKER after the first agent's episodes and sleeps.
"""

from __future__ import annotations

import sys
import time
from pathlib import Path

from lightning.pytorch.callbacks import Callback

sys.path.insert(0, str(Path(__file__).parent))
from conftest import fake_recorder  # noqa: E402

import lit_switch.data.generation as G  # noqa: E402
import lit_switch.evaluation.callback as E  # noqa: E402
import lit_switch.stages.finetune as F  # noqa: E402
import lit_switch.stages.pretrain as P  # noqa: E402
from lit_switch.cli import main  # noqa: E402

MARKER = Path(sys.argv[1])


def mark_and_wait() -> None:
    MARKER.touch()
    time.sleep(60)


class Slow(Callback):
    """0.05 s per optimiser step; marks once past step 12 (a chunk of steps_per_call may jump over 12)."""

    def on_train_batch_end(self, trainer, *args) -> None:
        if MARKER.exists():  # signalled any moment now: stay inside the fit, even on a busy machine
            time.sleep(10.0)
            return
        time.sleep(0.05 * max(1, trainer.global_step - getattr(self, "last", 0)))
        self.last = trainer.global_step
        if trainer.global_step >= 12:
            # wait here, so the signal lands at this known point (a signal inside the logger's
            # SQLite write is its own case: tests/test_interrupted_write.py)
            MARKER.touch()
            time.sleep(10.0)


def slowed(build):
    return lambda cfg, name, d, logger, callbacks=(): build(cfg, name, d, logger, [*callbacks, Slow()])


def once_then_wait(real, after: int):
    calls = {"n": 0}

    def wrapper(*a, **kw):
        calls["n"] += 1
        if calls["n"] > after:
            mark_and_wait()
        return real(*a, **kw)

    return wrapper


P.build_trainer = slowed(P.build_trainer)
F.build_trainer = slowed(F.build_trainer)
G._default_recorder = lambda: fake_recorder
G.write_minari = once_then_wait(G.write_minari, 1)
E.run_episodes = once_then_wait(E.run_episodes, 1)

if __name__ == "__main__":
    sys.exit(main(sys.argv[2:]))
