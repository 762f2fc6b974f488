"""Bad input through the CLI: exit 2, one line on stderr naming problem and fix, nothing written."""

from __future__ import annotations

import json

import h5py
import numpy as np
import pytest
from test_data_readers import write_d4rl

from lit_switch.cli import main


def run(capsys, *argv) -> str:
    capsys.readouterr()
    assert main(list(argv)) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1, err
    return err[0]


@pytest.mark.parametrize("chain, words", [("MW-K-OV-HC", "unknown subtask 'OV'"),
                                          ("MW-K-K-HC", "repeats kettle")])
def test_bad_chain_is_refused_before_any_work(tmp_path, capsys, chain, words):
    out = tmp_path / "out"
    msg = run(capsys, "data", "generate", "preset=smoke", f"out={out}", f"data.play.chains=[{chain}]")
    assert words in msg
    assert list(tmp_path.iterdir()) == []


def test_out_holding_another_dataset(tmp_path, capsys):
    out = tmp_path / "out"
    out.mkdir()
    (out / "manifest.json").write_text(json.dumps({"fingerprint": "0123", "config_fingerprint": "0123", "preset": "x",
                                                   "seed": 9, "spec": {"reset": {"arm_std": 0.1}}}))
    msg = run(capsys, "data", "generate", "preset=smoke", f"out={out}")
    assert "holds a different dataset" in msg and "out=" in msg and "delete" in msg
    (out / "manifest.json").write_text(json.dumps({"fingerprint": "0123", "config_fingerprint": "0123", "preset": "x", "seed": 9}))
    msg = run(capsys, "data", "generate", "preset=smoke", f"out={out}")
    assert "recorded from the fixed reset" in msg and "rm -r" in msg          # made before the perturbed reset
    assert sorted(p.name for p in tmp_path.iterdir()) == ["out"]
    assert [p.name for p in out.iterdir()] == ["manifest.json"]


def test_out_holding_something_else(tmp_path, capsys):
    (tmp_path / "out").mkdir()
    (tmp_path / "out" / "notes.txt").write_text("mine")
    assert "no manifest.json" in run(capsys, "data", "generate", "preset=smoke", f"out={tmp_path / 'out'}")


def test_corrupt_and_truncated_files(tmp_path, capsys):
    bad = tmp_path / "garbage.hdf5"
    bad.write_bytes(b"not an hdf5 file at all" * 10)
    assert "truncated or not HDF5" in run(capsys, "data", "stats", str(bad))
    good = tmp_path / "k.hdf5"
    write_d4rl(good)
    data = good.read_bytes()
    cut = tmp_path / "cut.hdf5"
    cut.write_bytes(data[: len(data) // 3])
    msg = run(capsys, "data", "stats", str(cut))
    assert "truncated" in msg


def test_missing_keys(tmp_path, capsys):
    p = tmp_path / "k.hdf5"
    write_d4rl(p, keys=("observations", "rewards"))
    msg = run(capsys, "data", "stats", str(p))
    assert "lacks actions, terminals" in msg


def test_observation_width_of_neither_layout(tmp_path, capsys):
    p = tmp_path / "k.hdf5"
    write_d4rl(p, width=61)
    assert "width (61,)" in run(capsys, "data", "stats", str(p))


def test_empty_split_after_cropping(tmp_path):
    """Training's read of subtask_local refuses a file whose demos complete nothing (``data stats``
    describes it: tests/test_robustness_data.py)."""
    from lit_switch.data.store import load_split
    from lit_switch.errors import UserError

    p = tmp_path / "idle.hdf5"
    with h5py.File(p, "w") as f:   # demos that never bring a subtask within 0.3 of its goal
        f["observations"] = np.zeros((40, 60), np.float32)
        f["actions"] = np.zeros((40, 9), np.float32)
        f["terminals"] = np.eye(40, dtype=np.float32)[[19, 39]].sum(0)
    assert len(load_split(p, "play")) == 2
    with pytest.raises(UserError, match="subtask_local of .* is empty: no demo completes a subtask"):
        load_split(p, "subtask_local")


def test_missing_path(tmp_path, capsys):
    assert "no dataset at" in run(capsys, "data", "stats", str(tmp_path / "nowhere"))
