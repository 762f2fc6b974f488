"""``lit-switch paper shard=I/N`` on two "machines" (processes with their own local folders)
against one local ``mlflow server``: every job runs exactly once, shard 2 waits for the main
job shard 1 runs, and ``report=true`` then writes results.md from the server alone."""

from __future__ import annotations

import os
import subprocess
import sys
from collections import Counter

import pytest
from test_paper import TINY

from lit_switch.config import load_config
from lit_switch.pipelines.paper import plan


def _cli(*args: str) -> list[str]:
    return [sys.executable, "-m", "lit_switch.cli", *args]


@pytest.mark.slow
def test_two_shards_through_a_server_run_every_job_once_and_report_true_completes(tracking_server, tmp_path,
                                                                                  fake_dataset):
    from mlflow.tracking import MlflowClient

    url, _ = tracking_server
    env = {**os.environ, "MLFLOW_TRACKING_URI": url, "PYTHONWARNINGS": "ignore"}
    env.pop("MLFLOW_REGISTRY_URI", None)  # a previous test's store, left by mlflow.set_registry_uri
    common = ["preset=smoke", f"out={fake_dataset}", "trainer.progress_bar=false", "workers=1"]
    done = subprocess.run(_cli("pretrain", *common, f"paths.mlruns={tmp_path / 'machine0'}"), env=env,
                          cwd=tmp_path, capture_output=True, text=True, timeout=900)
    assert done.returncode == 0, done.stderr[-3000:]

    base = [*common, *TINY, f"paper.out={tmp_path / 'docs'}", "paper.poll_s=2", "paper.wait_s=900"]
    logs = [open(tmp_path / f"shard{i}.log", "w") for i in (1, 2)]
    shards = [subprocess.Popen(_cli("paper", *base, f"shard={i}/2", f"paths.mlruns={tmp_path / f'machine{i}'}"),
                               env=env, cwd=tmp_path, stdout=log, stderr=subprocess.STDOUT)
              for i, log in zip((1, 2), logs, strict=True)]
    try:
        codes = [p.wait(timeout=1500) for p in shards]
    finally:
        for p in shards:
            if p.poll() is None:
                p.kill()
        for log in logs:
            log.close()
    out = [(tmp_path / f"shard{i}.log").read_text() for i in (1, 2)]
    assert codes == [0, 0], "\n".join(o[-3000:] for o in out)
    assert "main/task=task1/seed=0: done by another shard" in out[1]  # frozen, sensitivity, look-up wait for it
    assert not (tmp_path / "docs" / "results.md").exists()            # a shard only runs its jobs

    c = MlflowClient(url)
    exps = [c.get_experiment_by_name(n).experiment_id for n in ("lit-switch-finetune", "lit-switch-evaluate")]
    runs = c.search_runs(exps, "attributes.status = 'FINISHED'", max_results=1000)
    keys = Counter(r.data.tags["paper.key"] for r in runs if "paper.key" in r.data.tags)
    jobs = plan(load_config(["preset=smoke", *TINY]))
    assert set(keys.values()) == {1} and len(keys) == sum(j.kind != "pretrain" for j in jobs) + 1  # + the look-up
    ideal = [v for v in c.search_model_versions("name='lit-switch-skill_vae'")
             if v.tags.get("dataset_split") == "ideal" and "finetuned_from" not in v.tags]
    assert len(ideal) == 1                                             # the ideal pretraining: once

    report = subprocess.run(_cli("paper", *base, "report=true", f"paths.mlruns={tmp_path / 'machine3'}"), env=env,
                            cwd=tmp_path, capture_output=True, text=True, timeout=900)
    assert report.returncode == 0, report.stderr[-3000:]
    text = (tmp_path / "docs" / "results.md").read_text()
    assert "## Table 2" in text and "## Look-up" in text and text.count("| yes |") == len(jobs) + 1  # all reused
