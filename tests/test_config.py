"""Config merging: presets, the experiment= alias, struct mode, every preset instantiates."""

import pytest

from lit_switch.config import load_config, presets
from lit_switch.errors import UserError


def test_presets_exist():
    assert {"smoke", "default", "paper"} <= set(presets())


@pytest.mark.parametrize("name", ["smoke", "default", "paper"])
def test_every_preset_resolves(name):
    cfg = load_config([f"preset={name}"])
    assert cfg.preset == name
    from omegaconf import OmegaConf

    OmegaConf.to_container(cfg, resolve=True)  # every interpolation resolves


def test_experiment_is_an_alias_of_preset_and_overrides_apply():
    cfg = load_config(["experiment=smoke", "seed=7"])
    assert cfg.preset == "smoke" and cfg.seed == 7
    assert cfg.data.play.demos < load_config([]).data.play.demos


@pytest.mark.parametrize("bad", ["no_such_key=1", "data.play.nope=3", "preset=huge", "seed"])
def test_bad_overrides_are_user_errors(bad):
    with pytest.raises(UserError) as e:
        load_config([bad])
    assert "\n" not in str(e.value)


def test_cli_reports_bad_override_on_one_line(capsys):
    from lit_switch.cli import main

    assert main(["config", "no_such_key=1"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("lit-switch: error:")
