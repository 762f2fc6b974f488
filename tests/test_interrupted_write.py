"""A SIGINT that lands inside one of MLflow's SQLite writes: the cut connection is rolled back
(``registry.store.roll_back_interrupted_writes``), so the FAILED mark that follows is written at
once, and the CLI ends with its one-line interrupted message.

The signal is made to land at the worst point without a timer: inside sqlite3's ``execute`` of
the second statement of a write transaction (the first has taken SQLite's write lock), by a
parameter whose ``__conform__`` (sqlite3 calls it while binding) sends SIGINT to this process;
``signals.unwinding``'s handler raises the KeyboardInterrupt right there.
"""

from __future__ import annotations

import signal
import sqlite3

import pytest
from sqlalchemy.engine import default

from lit_switch.cli import main
from lit_switch.registry.store import roll_back_interrupted_writes
from lit_switch.signals import unwinding


class _Cut:
    def __conform__(self, protocol):
        signal.raise_signal(signal.SIGINT)


@pytest.fixture
def cut_write(monkeypatch):
    """``arm(when)``: the next write statement for which ``when(statement, parameters)`` holds, and
    that is not the first of its transaction, gets SIGINT inside sqlite3's execute.
    ``state["cut"]`` counts the writes cut."""
    orig = default.DefaultDialect.do_execute
    state = {"when": None, "writes": 0, "cut": 0}

    def hook(self, cursor, statement, parameters, context=None):
        if statement.lstrip().upper().startswith(("INSERT", "UPDATE")):
            state["writes"] += 1
            when = state["when"]
            if when is not None and state["writes"] >= 2 and when(statement, parameters):
                state["when"] = None
                state["cut"] += 1
                parameters = (_Cut(), *parameters[1:])
        elif statement.lstrip().upper().startswith(("COMMIT", "ROLLBACK")):
            state["writes"] = 0
        return orig(self, cursor, statement, parameters, context)

    monkeypatch.setattr(default.DefaultDialect, "do_execute", hook)

    def arm(when=lambda statement, parameters: True):
        state["when"], state["writes"] = when, 0
    arm.state = state
    return arm


def _locked(db) -> bool:
    con = sqlite3.connect(db, timeout=0.1)
    try:
        con.execute("BEGIN IMMEDIATE")
        con.rollback()
        return False
    except sqlite3.OperationalError as e:
        assert "locked" in str(e)
        return True
    finally:
        con.close()


def test_an_interrupted_write_is_rolled_back_and_the_run_marked_failed(mlflow_store, cut_write):
    from mlflow.tracking import MlflowClient

    roll_back_interrupted_writes()
    c = MlflowClient()
    run = c.create_run(c.create_experiment("x")).info.run_id
    cut_write()
    with unwinding() as caught, pytest.raises(KeyboardInterrupt):
        c.log_metric(run, "m", 1.0)  # metrics, then latest_metrics: cut in the second
    assert caught.signum == signal.SIGINT and cut_write.state["cut"] == 1
    assert not _locked(mlflow_store / "mlflow.db")  # without the rollback: locked until the frames go
    c.set_terminated(run, "FAILED")
    got = c.get_run(run)
    assert got.info.status == "FAILED" and got.data.metrics == {}  # the cut write left nothing half-done


def test_pretrain_interrupted_inside_its_loggers_write_says_so_and_is_marked_failed(
        mlflow_store, fake_dataset, cut_write, capsys):
    from mlflow.tracking import MlflowClient

    cut_write(lambda statement, params: "latest_metrics" in statement and any(
        isinstance(p, str) and p.startswith("train/") for p in params))
    rc = main(["pretrain", "preset=smoke", f"out={fake_dataset}", "components=[bc]", "bc.max_steps=200",
               "trainer.log_every_n_steps=5", "trainer.progress_bar=false"])
    err = capsys.readouterr().err.strip().splitlines()
    assert cut_write.state["cut"] == 1
    assert rc == 130 and err[-1].startswith("lit-switch: interrupted by SIGINT: a run in progress is marked FAILED"), err
    assert not any("locked" in line or "Traceback" in line for line in err), err
    c = MlflowClient()
    runs = c.search_runs([e.experiment_id for e in c.search_experiments()])
    fits = [r for r in runs if r.data.tags.get("component") == "bc"]
    assert fits and all(r.info.status == "FAILED" for r in fits), [(r.info.run_name, r.info.status) for r in runs]
    assert not _locked(mlflow_store / "mlflow.db")
