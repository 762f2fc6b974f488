"""SIGINT / SIGTERM in the middle of pretraining, fine-tuning, evaluation and data generation.

Each test runs the CLI in a subprocess (tests/signal_child.py, which marks the point to signal
at: a fit past its step-10 checkpoint, an evaluation after its first agent, a generation with
one split in its partial folder) and checks what survives: exit 128 + signal with one
``lit-switch: interrupted by SIG...`` line and no traceback, the MLflow run FAILED, no version
registered, existing datasets untouched, and ``resume=true`` continuing from the checkpoint.
"""

from __future__ import annotations

import hashlib
import os
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

import mlflow
import pytest
from test_pretrain import _FirstStep

from lit_switch.registry.listing import list_versions
from lit_switch.stages import pretrain as P
from lit_switch.stages.resolve_fits import pretrain_spec

CHILD = Path(__file__).with_name("signal_child.py")
FIT = ("trainer.progress_bar=false", "trainer.checkpoint_every_n_steps=10")


def interrupt(cwd: Path, sig: int, *args: str) -> str:
    """Run ``lit-switch ARGS`` in a child, send ``sig`` once it marks the point; return its stderr."""
    marker = cwd / "signal-now"
    marker.unlink(missing_ok=True)
    env = {k: v for k, v in os.environ.items() if k != "LIT_SWITCH_VERBOSE"}
    proc = subprocess.Popen([sys.executable, str(CHILD), str(marker), *args], cwd=cwd, env=env,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    deadline = time.monotonic() + 300
    while not marker.exists():
        if proc.poll() is not None or time.monotonic() > deadline:
            proc.kill()
            out, err = proc.communicate()
            pytest.fail(f"the child ended (rc {proc.returncode}) before the point to signal:\n{out}\n{err}")
        time.sleep(0.05)
    proc.send_signal(sig)
    _, err = proc.communicate(timeout=120)
    name = signal.Signals(sig).name
    assert proc.returncode == 128 + sig, err
    assert err.strip().splitlines()[-1].startswith(f"lit-switch: interrupted by {name}: a run in progress is "
                                                   "marked FAILED"), err
    assert "Traceback" not in err, err
    return err


def runs(**tags) -> list:
    found = mlflow.search_runs(search_all_experiments=True, output_format="list")
    return [r for r in found if all(r.data.tags.get(k) == v for k, v in tags.items())]


def tree_digest(folder: Path) -> str:
    h = hashlib.sha256()
    for p in sorted(folder.rglob("*")):
        if p.is_file():
            h.update(str(p.relative_to(folder)).encode() + p.read_bytes())
    return h.hexdigest()


@pytest.mark.parametrize("sig", [signal.SIGINT, signal.SIGTERM], ids=["SIGINT", "SIGTERM"])
def test_pretrain_signalled_is_failed_then_resumes_from_its_checkpoint(sig, mlflow_store, smoke_cfg,
                                                                       fake_dataset, tmp_path, monkeypatch):
    over = (f"out={fake_dataset}", "components=[gcbc]", "gcbc.max_steps=40", *FIT)
    interrupt(tmp_path, sig, "pretrain", "preset=smoke", *over)
    cfg = smoke_cfg(*over, "resume=true")
    (run,) = runs(component="gcbc")
    assert run.info.status == "FAILED" and list_versions(cfg) == []

    probe = _FirstStep()
    build = P.build_trainer
    monkeypatch.setattr(P, "build_trainer", lambda c, n, d, lg, cbs=(): build(c, n, d, lg, [*cbs, probe]))
    (res,) = P.pretrain(pretrain_spec(cfg))
    assert res["resumed"] and res["run_id"] == run.info.run_id and res["version"] == 1
    assert probe.first == 10                                   # from the step-10 checkpoint, not 0
    assert [r.info.status for r in runs(component="gcbc")] == ["FINISHED"]


def test_finetune_signalled_marks_both_runs_failed_and_registers_nothing(registered, fake_dataset, tmp_path):
    before = list_versions(registered)
    interrupt(tmp_path, signal.SIGTERM, "finetune", "preset=smoke", f"out={fake_dataset}", "task=task1", "demos=1",
              "finetune.components=[gcbc]", "finetune.gcbc.max_steps=40", "finetune.evaluate=false", *FIT)
    (parent,) = runs(kind="finetune")
    (child,) = runs(**{"mlflow.parentRunId": parent.info.run_id})
    assert parent.info.status == "FAILED" and child.info.status == "FAILED"
    assert list_versions(registered) == before                  # no version, no alias moved


def test_evaluate_signalled_logs_no_run_and_leaves_the_registry(registered, fake_dataset, tmp_path):
    before = list_versions(registered)
    interrupt(tmp_path, signal.SIGTERM, "evaluate", "preset=smoke", f"out={fake_dataset}", "task=task1", "demos=0",
              "agents=[replay,gcbc]", "seeds=1", "evaluate.max_steps=5", "evaluate.workers=1",
              "trainer.progress_bar=false")
    assert runs(kind="evaluation") == [] and all(r.info.status != "RUNNING" for r in runs())
    assert list_versions(registered) == before


@pytest.mark.parametrize("sig", [signal.SIGINT, signal.SIGTERM], ids=["SIGINT", "SIGTERM"])
def test_generate_signalled_while_writing_leaves_no_partial_and_other_datasets_untouched(sig, fake_dataset, tmp_path):
    work = tmp_path / "data"
    shutil.copytree(fake_dataset, work / "old")
    before = tree_digest(work / "old")
    interrupt(tmp_path, sig, "data", "generate", "preset=smoke", f"out={work / 'new'}", "workers=1")
    assert sorted(p.name for p in work.iterdir()) == ["old"]    # no new/, no .new.partial-*
    assert tree_digest(work / "old") == before
