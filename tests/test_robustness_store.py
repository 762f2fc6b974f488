"""The tracking store missing, read-only or locked, two pretrains writing to it at once, and a
full or unwritable output folder: one line naming the fix (lit_switch/faults.py), exit 1,
nothing half-written (no RUNNING run, no version, no partial dataset).
"""

from __future__ import annotations

import errno
import os
import sqlite3
import subprocess
import sys
import threading
from pathlib import Path

import mlflow
import pytest
from conftest import fake_recorder

import lit_switch.data.generation as G
from lit_switch.cli import main
from lit_switch.registry.listing import list_versions

PRETRAIN = ("pretrain", "preset=smoke", "components=[gcbc]", "gcbc.max_steps=2", "trainer.progress_bar=false")


def one_error_line(capfd, argv, code: int = 1) -> str:
    """Run the CLI in-process; expect ``code``, no traceback and one ``lit-switch:`` line, the last on
    stderr (read at the fd level, so MLflow's own logging counts too; progress bars may precede it)."""
    capfd.readouterr()
    assert main(list(argv)) == code
    err = capfd.readouterr().err.strip().splitlines()
    ours = [line for line in err if line.startswith("lit-switch:")]
    assert len(ours) == 1 and err[-1] == ours[0] and "Traceback" not in "\n".join(err), err
    return ours[0]


def all_runs() -> list:
    return mlflow.search_runs(search_all_experiments=True, output_format="list")


def test_a_missing_store_is_created_on_first_use(tmp_path, monkeypatch, capsys):
    db = tmp_path / "nowhere" / "yet" / "mlflow.db"
    monkeypatch.setenv("MLFLOW_TRACKING_URI", f"sqlite:///{db}")
    monkeypatch.delenv("MLFLOW_REGISTRY_URI", raising=False)   # one set outside the test would point the registry elsewhere
    assert main(["models", "list", "--json"]) == 0
    assert capsys.readouterr().out.strip().splitlines()[-1] == "[]" and db.is_file()


@pytest.fixture
def read_only_sqlite(monkeypatch):
    """Open every SQLite DB read-only (``mode=ro``), as SQLite does for a file its user may not write:
    root writes through chmod, so this is how the read-only store is tested as root too."""
    real = sqlite3.connect

    def connect(database, *args, **kwargs):
        if isinstance(database, str) and database not in ("", ":memory:") and not database.startswith("file:"):
            kwargs["uri"] = True
            database = f"file:{database}?mode=ro"
        return real(database, *args, **kwargs)

    monkeypatch.setattr(sqlite3, "connect", connect)
    monkeypatch.setattr(sqlite3.dbapi2, "connect", connect)   # what SQLAlchemy's pysqlite calls


def test_read_only_store_reads_and_refuses_writes_in_one_line(mlflow_store, fake_dataset, read_only_sqlite, capfd):
    assert main(["models", "list"]) == 0                        # reading needs no write access
    msg = one_error_line(capfd, [*PRETRAIN, f"out={fake_dataset}"])
    assert msg.startswith(f"lit-switch: error: the tracking store {mlflow_store / 'mlflow.db'} is read-only: ")
    assert "chmod u+w" in msg and "MLFLOW_TRACKING_URI" in msg


@pytest.mark.skipif(os.geteuid() == 0, reason="root writes through chmod; "
                    "test_read_only_store_reads_and_refuses_writes_in_one_line simulates it")
def test_chmod_read_only_store_refuses_writes_in_one_line(mlflow_store, fake_dataset, capfd):
    os.chmod(mlflow_store / "mlflow.db", 0o444)
    os.chmod(mlflow_store, 0o555)
    try:
        msg = one_error_line(capfd, [*PRETRAIN, f"out={fake_dataset}"])
    finally:
        os.chmod(mlflow_store, 0o755)
        os.chmod(mlflow_store / "mlflow.db", 0o644)
    assert "is read-only" in msg or "cannot be opened or created" in msg


def hold_lock(db: Path, seconds: float | None):
    """An exclusive SQLite lock on ``db`` from another connection; released after ``seconds`` (None: by the caller)."""
    con = sqlite3.connect(db, isolation_level=None, check_same_thread=False)
    con.execute("BEGIN EXCLUSIVE")
    if seconds is not None:
        threading.Timer(seconds, lambda: (con.execute("ROLLBACK"), con.close())).start()
    return con


def test_locked_store_is_one_line_and_a_short_lock_is_waited_out(mlflow_store, fake_dataset, capfd):
    con = hold_lock(mlflow_store / "mlflow.db", None)
    try:
        msg = one_error_line(capfd, [*PRETRAIN, f"out={fake_dataset}"])    # after MLflow's wait (5-20 s)
    finally:
        con.execute("ROLLBACK")
        con.close()
    assert "is locked by another process" in msg and "then rerun" in msg
    assert all(r.info.status != "RUNNING" for r in all_runs())
    hold_lock(mlflow_store / "mlflow.db", 2.0)                      # another process's short write
    assert main([*PRETRAIN, f"out={fake_dataset}"]) == 0
    assert [r.info.status for r in all_runs()] == ["FINISHED"]


@pytest.mark.slow  # 47 s: the default run sat at 15.1 min on 2 cores (make test-slow runs it)
def test_two_pretrains_at_once_record_every_run_and_version(mlflow_store, smoke_cfg, fake_dataset, tmp_path):
    env = {k: v for k, v in os.environ.items() if k != "LIT_SWITCH_VERBOSE"}
    args = [*PRETRAIN[:2], "components=[gcbc,bc]", "gcbc.max_steps=2", "bc.max_steps=2", "trainer.progress_bar=false",
            f"out={fake_dataset}"]
    procs = [subprocess.Popen([sys.executable, "-m", "lit_switch.cli", *args, f"seed={s}"], cwd=tmp_path, env=env,
                              stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True) for s in (0, 1)]
    outs = [p.communicate(timeout=300) for p in procs]
    assert [p.returncode for p in procs] == [0, 0], outs
    runs = all_runs()
    assert len(runs) == 4 and {r.info.status for r in runs} == {"FINISHED"}
    versions = list_versions(smoke_cfg())
    assert sorted((v["component"], v["version"]) for v in versions) == [("bc", 1), ("bc", 2), ("gcbc", 1), ("gcbc", 2)]
    assert {v["run_id"] for v in versions} == {r.info.run_id for r in runs}
    assert all(v["tags"].get("dataset_fingerprint") for v in versions)


def sys_is_unwritable() -> bool:
    try:
        os.mkdir("/sys/lit-switch-probe")
    except OSError as e:
        return e.errno in (errno.EPERM, errno.EACCES, errno.EROFS)
    os.rmdir("/sys/lit-switch-probe")
    return False


@pytest.mark.skipif(not sys_is_unwritable(), reason="needs Linux's /sys, where even root may not make a folder")
def test_generate_into_an_unwritable_folder_fails_before_recording(capfd, monkeypatch):
    calls = []
    monkeypatch.setattr(G, "_default_recorder", lambda: calls.append(1) or fake_recorder)
    msg = one_error_line(capfd, ["data", "generate", "preset=smoke", "out=/sys/lit-switch-test/data"])
    assert msg.startswith("lit-switch: error: Operation not permitted writing /sys/lit-switch-test")
    assert "choose a writable folder" in msg and calls == []     # nothing recorded first


def test_disk_full_while_writing_a_dataset_leaves_nothing(tmp_path, capfd, monkeypatch):
    def full(trajs, file):
        raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC), str(file))

    monkeypatch.setattr(G, "_default_recorder", lambda: fake_recorder)
    monkeypatch.setattr(G, "save_cache", full)
    msg = one_error_line(capfd, ["data", "generate", "preset=smoke", f"out={tmp_path / 'data'}", "workers=1"])
    assert msg.startswith("lit-switch: error: No space left on device writing ") and "free some space" in msg
    assert list(tmp_path.iterdir()) == []                          # no data/, no .data.partial-*
