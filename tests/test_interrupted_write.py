"""A Ctrl-C that lands inside one of MLflow's SQLite writes: the run is still marked FAILED and
the store stays writable (``signals.release_unwound``), in a plain write and in a fit.

The signal is made to land at the worst point without a timer: inside sqlite3's ``execute`` of
the second statement of a write transaction (the first has taken SQLite's write lock), by a
parameter whose ``__conform__`` (sqlite3 calls it while binding) raises KeyboardInterrupt.
"""

from __future__ import annotations

import sqlite3

import pytest
from sqlalchemy.engine import default

from lit_switch.signals import release_unwound


class _Cut:
    def __conform__(self, protocol):
        raise KeyboardInterrupt


@pytest.fixture
def cut_write(monkeypatch):
    """``arm(when)``: the next write statement for which ``when(statement, parameters)`` holds, and
    that is not the first of its transaction, is interrupted inside sqlite3's execute."""
    orig = default.DefaultDialect.do_execute
    state = {"when": None, "writes": 0}

    def hook(self, cursor, statement, parameters, context=None):
        if statement.lstrip().upper().startswith(("INSERT", "UPDATE")):
            state["writes"] += 1
            when = state["when"]
            if when is not None and state["writes"] >= 2 and when(statement, parameters):
                state["when"] = None
                parameters = (_Cut(), *parameters[1:])
        elif statement.lstrip().upper().startswith(("COMMIT", "ROLLBACK")):
            state["writes"] = 0
        return orig(self, cursor, statement, parameters, context)

    monkeypatch.setattr(default.DefaultDialect, "do_execute", hook)

    def arm(when=lambda statement, parameters: True):
        state["when"], state["writes"] = when, 0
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


def test_an_interrupted_write_keeps_the_lock_until_released_then_the_run_is_marked_failed(mlflow_store, cut_write):
    from mlflow.tracking import MlflowClient

    c = MlflowClient()
    run = c.create_run(c.create_experiment("x")).info.run_id
    cut_write()
    with pytest.raises(KeyboardInterrupt) as info:
        c.log_metric(run, "m", 1.0)  # metrics, then latest_metrics: cut in the second
    db = mlflow_store / "mlflow.db"
    assert _locked(db)  # what made the FAILED mark wait 20 s and fail "database is locked"
    release_unwound(info.value)
    assert not _locked(db)
    c.set_terminated(run, "FAILED")
    assert c.get_run(run).info.status == "FAILED"


def test_a_fit_interrupted_inside_its_loggers_write_is_marked_failed(mlflow_store, smoke_cfg, fake_dataset, cut_write):
    from mlflow.tracking import MlflowClient

    from lit_switch.pipelines.pretrain import pretrain

    cfg = smoke_cfg(f"out={fake_dataset}", "components=[bc]", "bc.max_steps=200", "trainer.log_every_n_steps=5")
    cut_write(lambda statement, params: "latest_metrics" in statement and any(
        isinstance(p, str) and p.startswith("train/") for p in params))
    with pytest.raises(SystemExit):  # Lightning's exit after a KeyboardInterrupt in fit
        pretrain(cfg)
    c = MlflowClient()
    runs = c.search_runs([e.experiment_id for e in c.search_experiments()])
    fits = [r for r in runs if r.data.tags.get("component") == "bc" or "bc" in (r.info.run_name or "")]
    assert fits and all(r.info.status == "FAILED" for r in fits), [(r.info.run_name, r.info.status) for r in runs]
    assert not _locked(mlflow_store / "mlflow.db")
