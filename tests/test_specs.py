"""The stage specs: built once from a config, frozen, bad input refused with its one-line message,
and the stages taking them rather than the config tree."""

from __future__ import annotations

import dataclasses
import inspect

import pytest

from lit_switch.agents.build import roles_of
from lit_switch.config import load_config
from lit_switch.errors import UserError
from lit_switch.specs.evaluation import EvaluationSpec
from lit_switch.specs.stages import EvaluateSpec, FinetuneSpec, PretrainSpec, ProbeSpec
from lit_switch.stages.resolve import evaluate_spec, probe_spec
from lit_switch.stages.resolve_fits import finetune_spec, pretrain_spec


def test_an_evaluate_spec_holds_the_resolved_values_of_its_config():
    spec = evaluate_spec(load_config(["task=MW-BB-TB-SC", "agents=[gcbc,fist]", "seeds=3", "demos=1"]))
    ev = spec.evaluation
    assert ev.task_name == spec.inputs.task_name and ev.tasks == ("microwave", "bottom burner", "top burner",
                                                                  "slide cabinet")
    assert ev.agents == ("gcbc", "fist") and ev.roles == tuple(roles_of(["gcbc", "fist"], ev.agent.metric))
    assert len(ev.seeds) == 3 and all(isinstance(s, int) for s in ev.seeds)
    assert ev.models.wants_finetuned and ev.models.finetuned.endswith("1demo-s0") and ev.models.source == "pretrained"
    assert spec.inputs.demos == 1 and spec.threads.num_threads >= 0


def test_the_specs_are_frozen():
    spec = evaluate_spec(load_config(["task=task1", "demos=0"]))
    for part in (spec, spec.evaluation, spec.evaluation.models, spec.evaluation.agent, spec.inputs, spec.inputs.dataset):
        assert dataclasses.is_dataclass(part)
        with pytest.raises(dataclasses.FrozenInstanceError):
            setattr(part, dataclasses.fields(part)[0].name, None)


@pytest.mark.parametrize("build", [evaluate_spec, probe_spec, finetune_spec])
@pytest.mark.parametrize("bad, msg", [
    ("seeds=0", "seeds=0: evaluate at least 1 episode per agent"),
    ("evaluate.stream=nope", "evaluate.stream='nope': use one of evaluation, development"),
    ("agents=[gcbc,oracle]", r"unknown agent\(s\) \['oracle'\]"),
    ("task=K-K-MW-BB", "kettle"),
    ("demos=-1", "demos=-1: give 0"),
])
def test_bad_input_fails_while_the_spec_is_built(build, bad, msg):
    with pytest.raises(UserError, match=msg):
        build(load_config(["task=task1", bad]))


def test_the_stage_specific_checks_fail_in_their_builders():
    with pytest.raises(UserError, match="trials=0: run at least 1 episode"):
        probe_spec(load_config(["task=task1", "trials=0"]))
    with pytest.raises(UserError, match=r"finetune.skill_vae.demo_share=1.5 is outside \(0, 1\]"):
        finetune_spec(load_config(["task=task1", "finetune.skill_vae.demo_share=1.5"]))
    with pytest.raises(UserError, match=r"unknown component\(s\) \['oven'\]"):
        pretrain_spec(load_config(["components=[gcbc,oven]"]))
    assert pretrain_spec(load_config(["preset=smoke"])).fit.config.registry.alias == "pretrained-smoke"
    assert finetune_spec(load_config(["task=task1", "finetune.evaluate=false"])).evaluation is None


def test_the_stages_take_specs_not_the_config():
    from lit_switch.evaluation.callback import EvaluationCallback
    from lit_switch.pipelines.evaluate import evaluate
    from lit_switch.pipelines.probe import probe
    from lit_switch.stages.finetune import finetune
    from lit_switch.stages.pretrain import pretrain

    def first(fn):
        return inspect.get_annotations(fn, eval_str=True)[next(iter(inspect.signature(fn).parameters))]

    assert first(evaluate) is EvaluateSpec and first(probe) is ProbeSpec
    assert first(finetune) is FinetuneSpec and first(pretrain) is PretrainSpec
    assert inspect.get_annotations(EvaluationCallback.__init__, eval_str=True)["spec"] is EvaluationSpec
    with pytest.raises(AttributeError):
        evaluate(load_config(["task=task1"]))  # the config tree is not a spec


@pytest.mark.parametrize("demos", [0, 2])
def test_the_inputs_hold_the_used_demos_fingerprint_and_the_tags_stay_the_datasets(smoke_cfg, fake_dataset, demos):
    from lit_switch.data.targets import demo_fingerprint
    from lit_switch.stages.inputs import dataset_tags, load_dataset, read_demos, read_inputs
    from lit_switch.stages.resolve import inputs_of

    spec = inputs_of(smoke_cfg(f"out={fake_dataset}", "task=task1", f"demos={demos}"))
    got = read_inputs(spec)
    assert len(got.demos) == max(1, demos) and got.folder == fake_dataset
    assert got.demo_fingerprint == (demo_fingerprint(read_demos(spec)[:demos]) if demos else "")
    offline, tags = load_dataset(spec.dataset)
    assert len(got.offline) == len(offline) > 0
    assert dataset_tags(spec.dataset, got.folder, len(got.offline)) == tags
    assert tags["dataset_path"] == str(fake_dataset) and tags["episodes"] == str(len(offline))


def test_the_evaluation_stage_resolves_the_versions_once_and_hands_them_on(smoke_cfg, fake_dataset, monkeypatch):
    from lit_switch.evaluation import assemble, callback
    from lit_switch.stages.evaluate import run_evaluation

    calls, handed = [], []

    def resolve(models, roles):
        calls.append(tuple(roles))
        return {r: f"models:/lit-switch-{r}/1" for r in roles}

    monkeypatch.setattr(assemble, "resolve_uris", resolve)
    monkeypatch.setattr(callback, "resolve_uris", resolve)
    monkeypatch.setattr(callback.EvaluationCallback, "run", lambda self, uris: handed.append((self, uris)))
    spec = evaluate_spec(smoke_cfg(f"out={fake_dataset}", "task=task1", "agents=[gcbc]", "demos=1"))
    assert run_evaluation(spec) is None
    assert calls == [spec.evaluation.roles]                   # once, before the data is read
    (cb, uris), = handed
    assert uris == {r: f"models:/lit-switch-{r}/1" for r in spec.evaluation.roles}
    assert cb.demo_fingerprint and cb.demo is not None and len(cb.offline) > 0
