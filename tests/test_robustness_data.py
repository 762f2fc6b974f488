"""Bad dataset files through the CLI: NaN / inf refused at load naming file, field and fix;
random play (no subtask completed) described by ``data stats`` and refused only by training.

Every refusal is exit 2 and one line on stderr, and leaves the file and the store untouched.
"""

from __future__ import annotations

import hashlib
import json
import shutil

import h5py
import mlflow
import numpy as np
import pytest
import test_data_readers
from test_data_errors import run as refused  # exit 2, one stderr line: that line
from test_data_readers import write_d4rl, write_minari_kitchen

from lit_switch.cli import main


def digest(path) -> str:
    return hashlib.sha256(path.read_bytes()).hexdigest()


def no_runs() -> bool:
    return mlflow.search_runs(search_all_experiments=True, output_format="list") == []


@pytest.mark.parametrize("field", ["observations", "actions"])
@pytest.mark.parametrize("value", [np.nan, np.inf])
def test_non_finite_d4rl_file_is_refused_at_load(tmp_path, capsys, field, value):
    p = tmp_path / "k.hdf5"
    write_d4rl(p)
    with h5py.File(p, "r+") as f:
        f[field][7, 3] = value
    before = digest(p)
    msg = refused(capsys, "data", "stats", str(p))
    assert msg.startswith(f"lit-switch: error: {p}: {field} holds 1 NaN/inf value (first in row 7)")
    assert "re-download it" in msg
    assert digest(p) == before


def test_non_finite_minari_episode_is_refused_at_load(tmp_path, monkeypatch, capsys):
    folder = write_minari_kitchen(tmp_path, monkeypatch)
    main_data = folder / "data" / "main_data.hdf5"
    with h5py.File(main_data, "r+") as f:
        f["episode_1/actions"][2, 0] = np.nan
    msg = refused(capsys, "data", "stats", str(folder))
    assert f"{main_data}:episode_1: actions holds 1 NaN/inf value" in msg and "regenerate or re-download" in msg
    with h5py.File(main_data, "r+") as f:
        f["episode_1/actions"][2, 0] = 0.0
        f["episode_0/observations/observation"][4] = -np.inf
    msg = refused(capsys, "data", "stats", "D4RL/kitchen/mixed-v2")
    assert "episode_0: observations/observation holds 59 NaN/inf values (first in row 4)" in msg


def test_non_finite_generated_folder_is_refused_before_training(tmp_path, fake_dataset, mlflow_store, capsys):
    data = tmp_path / "data"
    shutil.copytree(fake_dataset, data)
    cache = data / "cache" / "subtask_local.npz"
    arrays = dict(np.load(cache))
    arrays["observations"][10, 0] = np.nan
    np.savez(cache, **arrays)
    msg = refused(capsys, "pretrain", "preset=smoke", f"out={data}", "components=[gcbc]")
    assert f"{cache}: observations holds 1 NaN/inf value (first in row 10)" in msg
    assert f"delete {data} and generate it again" in msg
    assert no_runs() and not (mlflow_store / "checkpoints").exists()


def random_play_d4rl(path) -> None:
    """Two demos (20 rows each) whose objects never move: no subtask is completed."""
    with h5py.File(path, "w") as f:
        f["observations"] = np.zeros((40, 60), np.float32)
        f["actions"] = np.zeros((40, 9), np.float32)
        f["terminals"] = np.eye(40, dtype=np.float32)[[19, 39]].sum(0)


def test_random_play_d4rl_is_described_and_refused_only_by_training(tmp_path, mlflow_store, capsys):
    p = tmp_path / "random.hdf5"
    random_play_d4rl(p)
    capsys.readouterr()
    assert main(["data", "stats", str(p), "--json"]) == 0
    out = json.loads(capsys.readouterr().out.strip().splitlines()[-1])["splits"]
    assert out["play"]["trajectories"] == 2 and out["play"]["steps"] == 38
    assert out["subtask_local"]["trajectories"] == 0 and out["subtask_local"]["crops"] == 0
    msg = refused(capsys, "pretrain", "preset=smoke", f"out={p}", "components=[gcbc]")
    assert "no demo completes a subtask" in msg and "subtask_local" in msg and "is empty" in msg
    assert "use a dataset whose demos complete subtasks" in msg
    assert no_runs()


def test_random_play_minari_is_described(tmp_path, monkeypatch, capsys):
    still = [np.zeros((30, 21), np.float32), np.zeros((25, 21), np.float32)]
    monkeypatch.setattr(test_data_readers, "object_rows", lambda: still)
    folder = write_minari_kitchen(tmp_path, monkeypatch)
    capsys.readouterr()
    assert main(["data", "stats", str(folder)]) == 0
    table = capsys.readouterr().out
    assert "crops 0, kept 0 of 53 play steps" in table
    row = next(line for line in table.splitlines() if line.startswith("play"))
    assert row.split()[1:3] == ["2", "53"]
