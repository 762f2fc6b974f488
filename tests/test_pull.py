"""``lit-switch models pull``: the folder (MLflow model + weights-only form + model.json), the
weights-only rebuild of all five components with bit-identical outputs, evaluation from pulled
folders, the README's plain-Python snippet, and the errors (one line, nothing half-written).

All tests share one store in which the five components were pretrained once on the smoke preset
(about 30 s), registered as @pretrained-smoke.
"""

from __future__ import annotations

import errno
import json
import os
import re
import shutil
import subprocess
import sys
from pathlib import Path
from types import SimpleNamespace

import mlflow
import pytest
import torch

from lit_switch.cli import main
from lit_switch.config import load_config
from lit_switch.errors import UserError
from lit_switch.registry import pull as P
from lit_switch.registry.load import load_component
from lit_switch.registry.weights import from_weights
from lit_switch.stages.resolve import evaluate_spec
from lit_switch.stages.resolve_fits import pretrain_spec

ALL = ("skill_vae", "distance", "gcbc", "bc", "classifier")
ROOT = Path(__file__).resolve().parents[1]


@pytest.fixture(scope="module")
def trained(tmp_path_factory, mlflow_template, fake_dataset):
    """A store of this module with the five smoke components at version 1 (@pretrained-smoke)."""
    from lit_switch.stages.pretrain import pretrain

    tmp = tmp_path_factory.mktemp("pull-store")
    store = tmp / "mlruns"
    store.mkdir()
    shutil.copy(mlflow_template, store / "mlflow.db")
    uri = f"sqlite:///{store / 'mlflow.db'}"
    with pytest.MonkeyPatch.context() as mp:
        mp.setenv("MLFLOW_TRACKING_URI", uri)
        mp.setenv("MLFLOW_REGISTRY_URI", uri)
        mp.chdir(tmp)
        mlflow.set_tracking_uri(uri)
        mlflow.set_registry_uri(uri)
        overrides = ["preset=smoke", "trainer.progress_bar=false", f"out={fake_dataset}"]
        pretrain(pretrain_spec(load_config(overrides)))
        yield SimpleNamespace(overrides=overrides, uri=uri, data=fake_dataset)


def outputs(comp: str, m, d: int) -> list[torch.Tensor]:
    """What the agents call on each component, on fixed random inputs."""
    g = torch.Generator().manual_seed(0)
    s, goal = torch.randn(4, d, generator=g), torch.randn(4, d, generator=g)
    if comp == "skill_vae":
        H = int(m.hparams.horizon)
        states, actions = torch.randn(4, H + 1, d, generator=g), torch.randn(4, H, 9, generator=g)
        z = m.infer_z(s, goal, sample=False)
        return [m.encode(states, actions)[0], z, m.decode(s, z), m.reconstruction_error(states, actions)]
    if comp == "distance":
        return [m.embed(s), m.distance(s, goal)]
    if comp == "bc":
        return [m.act(s)]
    if comp == "gcbc":
        return [m.act(s, goal)]
    return [m.score(s, goal)]


def _pull(spec: str, dst: Path, capsys) -> dict:
    assert main(["models", "pull", spec, "--to", str(dst), "--json"]) == 0
    return json.loads(capsys.readouterr().out.strip().splitlines()[-1])


def test_pull_writes_both_forms_and_weights_rebuild_bit_identical(trained, tmp_path, capsys):
    for comp in ALL:
        dst = tmp_path / "pulled" / comp
        info = _pull(f"{comp}@pretrained-smoke", dst, capsys)
        assert sorted(p.name for p in dst.iterdir()) == ["mlflow_model", "model.json", "weights.pt"]
        assert info == json.loads((dst / "model.json").read_text())
        assert (info["component"], info["name"], info["version"], info["aliases"]) == (
            comp, f"lit-switch-{comp}", 1, ["pretrained-smoke"])
        assert info["tags"]["preset"] == "smoke" and info["run_id"] == info["tags"]["run_id"]
        assert info["uri"] == f"models:/lit-switch-{comp}/1"

        ref = load_component(f"models:/lit-switch-{comp}/1")            # the registry's (unpickled) module
        w = torch.load(dst / "weights.pt", weights_only=True)            # a plain dict, no code
        assert (w["component"], w["class"]) == (comp, type(ref).__name__)
        assert torch.equal(w["normalizer"]["state_mean"], ref.state_mean)
        assert torch.equal(w["normalizer"]["state_std"], ref.state_std)
        for got in (P.load_pulled(dst, comp), from_weights(w), load_component(str(dst))):
            assert type(got) is type(ref) and dict(got.hparams) == dict(ref.hparams)
            assert not got.training and not any(p.requires_grad for p in got.parameters())
            d = int(ref.hparams.state_dim)
            for a, b in zip(outputs(comp, ref, d), outputs(comp, got, d), strict=True):
                assert torch.equal(a, b), comp                           # bit-identical
        mf = mlflow.pytorch.load_model(str(dst / "mlflow_model"))        # the MLflow folder loads too
        assert torch.equal(outputs(comp, mf, d)[0], outputs(comp, ref, d)[0])

    by_version = _pull("gcbc/1", tmp_path / "v1", capsys)                 # by number, and as a models:/ URI
    assert by_version["aliases"] == ["pretrained-smoke"]
    assert _pull("models:/lit-switch-gcbc/1", tmp_path / "uri", capsys)["version"] == 1
    (tmp_path / "empty").mkdir()                                           # an empty folder is fine
    assert _pull("lit-switch-bc@pretrained-smoke", tmp_path / "empty", capsys)["component"] == "bc"


def test_pull_errors_are_one_line_and_leave_nothing_behind(trained, tmp_path, capsys, monkeypatch):
    def fails(argv, words, rc=2):
        assert main(argv) == rc
        err = capsys.readouterr().err.strip().splitlines()
        assert len(err) == 1 and words in err[0], err

    to = ["--to", str(tmp_path / "out")]
    fails(["models", "pull", "gcbc", *to], "write NAME@ALIAS (gcbc@pretrained) or NAME/VERSION")
    fails(["models", "pull", "oven@pretrained", *to], "no registered model lit-switch-oven")
    fails(["models", "pull", "gcbc@pretrained", *to], "has no alias @pretrained (aliases: @pretrained-smoke)")
    fails(["models", "pull", "gcbc/7", *to], "lit-switch-gcbc has no version 7 (versions: 1)")
    (tmp_path / "full").mkdir()
    (tmp_path / "full" / "keep.txt").write_text("mine")
    fails(["models", "pull", "gcbc/1", "--to", str(tmp_path / "full")], "already exists and is not an empty folder")
    assert os.listdir(tmp_path / "full") == ["keep.txt"]

    def disk_full(*a, **k):
        raise OSError(errno.ENOSPC, "No space left on device")

    monkeypatch.setattr(P, "save_weights", disk_full)                     # the weights fail after the download
    fails(["models", "pull", "gcbc/1", *to], "cannot write")

    def interrupted(*a, **k):
        raise KeyboardInterrupt

    monkeypatch.setattr(P, "save_weights", interrupted)
    fails(["models", "pull", "gcbc/1", *to], "interrupted", rc=130)
    assert sorted(os.listdir(tmp_path)) == ["full"]                         # no out/, no *.partial


def test_a_pulled_folder_of_another_component_or_format_is_refused(trained, tmp_path, capsys):
    gcbc = tmp_path / "gcbc"
    _pull("gcbc@pretrained-smoke", gcbc, capsys)
    with pytest.raises(UserError, match=r"holds a gcbc \(lit-switch-gcbc version 1\), not a skill_vae: pull a skill_vae"):
        P.load_pulled(gcbc, "skill_vae")
    with pytest.raises(UserError, match="is not a folder written by `lit-switch models pull`"):
        P.load_pulled(tmp_path / "nowhere")
    bad = tmp_path / "bad"
    bad.mkdir()
    torch.save(torch.nn.Linear(2, 2), bad / "weights.pt")                  # a pickled module: never unpickled
    with pytest.raises(UserError, match="cannot read .* as weights only"):
        P.load_pulled(bad)
    torch.save({"state_dict": {}}, bad / "weights.pt")
    with pytest.raises(UserError, match="not a lit-switch weights.pt"):
        P.load_pulled(bad)
    (bad / "weights.pt").write_bytes(b"\x00truncated")
    with pytest.raises(UserError, match="cannot read"):
        P.load_pulled(bad)


def test_evaluate_takes_pulled_folders_and_matches_the_registry(trained, tmp_path, capsys):
    from lit_switch.pipelines.evaluate import evaluate

    for comp in ("gcbc", "skill_vae"):
        _pull(f"{comp}@pretrained-smoke", tmp_path / comp, capsys)
    base = [*trained.overrides, "task=task1", "demos=0", "agents=[gcbc,switch_oldvae]", "seeds=2",
            "evaluate.max_steps=8", "evaluate.workers=1"]
    folders = [f"evaluate.models.{role}={tmp_path / comp}"
               for role, comp in (("gcbc", "gcbc"), ("skills", "skill_vae"), ("scan_oldvae", "skill_vae"))]
    reg = evaluate(evaluate_spec(load_config(base)))
    local = evaluate(evaluate_spec(load_config([*base, *folders])))
    assert local["models"]["gcbc"] == str(tmp_path / "gcbc") and reg["models"]["gcbc"] == "models:/lit-switch-gcbc/1"
    assert local["agents"] == reg["agents"]                               # same weights, same episodes
    assert local["alpha"] == reg["alpha"]
    with pytest.raises(UserError, match=r"holds a gcbc .*not a skill_vae"):   # wrong component for the role
        evaluate(evaluate_spec(load_config([*base, f"evaluate.models.skills={tmp_path / 'gcbc'}"])))
    with pytest.raises(UserError, match="is not a folder written by"):
        evaluate(evaluate_spec(load_config([*base, f"evaluate.models.gcbc={tmp_path / 'typo'}"])))


def test_readme_weights_only_snippet_runs_as_printed(trained, tmp_path, capsys):
    """The README's plain-Python snippet, verbatim, in a fresh Python with no store anywhere."""
    readme = (ROOT / "README.md").read_text()
    pull_line = next(ln for ln in readme.splitlines() if ln.startswith("lit-switch models pull gcbc@pretrained --to "))
    folder = pull_line.split("--to ")[1].split()[0]                        # the README's own folder
    _pull("gcbc@pretrained-smoke", tmp_path / folder, capsys)              # the smoke preset's alias, same folder
    block = next(b for b in re.findall(r"```python\n(.*?)```", readme, re.S) if "weights_only=True" in b)
    env = {k: v for k, v in os.environ.items() if not k.startswith("MLFLOW_")}
    out = subprocess.run([sys.executable, "-c", block], cwd=tmp_path, env=env, capture_output=True, text=True,
                         timeout=300)
    assert out.returncode == 0, out.stderr[-2000:]
    assert "GCBC" in out.stdout and "gcbc 30" in out.stdout
    assert sorted(os.listdir(tmp_path)) == [folder.split("/")[0]]          # no mlflow.db, no mlruns/
