"""The alias rule (registry/aliases.py): the default preset keeps the plain names; any other
preset, and the ideal dataset, qualify them, so a quick run never takes @pretrained."""

from __future__ import annotations

import pytest

from lit_switch.config import load_config
from lit_switch.registry.aliases import finetuned_alias, pretrained_alias, source_alias


@pytest.mark.parametrize(("overrides", "pre", "ft"), [
    ([], "pretrained", "task1-1demo-s0"),
    (["preset=smoke"], "pretrained-smoke", "task1-1demo-s0-smoke"),
    (["experiment=paper", "seed=2", "demos=3"], "pretrained-paper", "task1-3demo-s2-paper"),
    (["dataset=ideal", "task=task1"], "pretrained-ideal-task1", "task1-1demo-s0-ideal"),
    (["preset=smoke", "dataset=ideal", "task=task1"], "pretrained-smoke-ideal-task1", "task1-1demo-s0-smoke-ideal"),
    (["preset=smoke", "registry.alias=base"], "base-smoke", "task1-1demo-s0-smoke"),
])
def test_alias_rule_composes_preset_and_dataset(overrides, pre, ft):
    cfg = load_config(overrides)
    assert pretrained_alias(cfg, "task1") == pre
    assert finetuned_alias(cfg, "task1") == ft
    assert source_alias(cfg, "task1") == pre                      # what fine-tuning and evaluation start from


def test_an_explicit_source_alias_wins():
    cfg = load_config(["preset=smoke", "finetune.source_alias=pretrained"])
    assert source_alias(cfg, "task1") == "pretrained"
