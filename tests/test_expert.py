"""The scripted expert: pure helpers, record layout, determinism, success, and the eval CLI."""

from __future__ import annotations

import json

import numpy as np
import pytest

from lit_switch.cli import main
from lit_switch.config import load_config
from lit_switch.errors import UserError
from lit_switch.kitchen.expert import EpisodeRecord, record_episode
from lit_switch.kitchen.expert.controller import R_FWD, rot_y, rot_z, rotation_error
from lit_switch.kitchen.expert.segments import _stalled
from lit_switch.kitchen.expert.style import Style
from lit_switch.kitchen.expert.transit import uses_via
from lit_switch.kitchen.reset import DEFAULT_ARM_STD
from lit_switch.kitchen.tasks import SUBTASKS, completions_from_object_qpos
from lit_switch.pipelines.expert_eval import parse_chains

LS = ("light switch",)


@pytest.fixture(scope="module")
def ls_record() -> EpisodeRecord:
    return record_episode(LS, 0, max_steps=60)


# ---- pure helpers -------------------------------------------------------------------------
def test_rotation_error_is_axis_angle() -> None:
    np.testing.assert_allclose(rotation_error(rot_z(0.3), np.eye(3)), [0, 0, 0.3], atol=1e-9)
    np.testing.assert_allclose(rotation_error(rot_y(-0.5) @ R_FWD, R_FWD), [0, -0.5, 0],
                               atol=1e-9)
    assert np.allclose(rotation_error(R_FWD, R_FWD), 0.0)


def test_r_fwd_points_the_tool_at_the_kitchen() -> None:
    # site x = world +z, site y = world +x, site z = world +y
    np.testing.assert_array_equal(R_FWD[:, 0], [0, 0, 1])
    np.testing.assert_array_equal(R_FWD[:, 1], [1, 0, 0])
    np.testing.assert_array_equal(R_FWD[:, 2], [0, 1, 0])


def test_stall_rule() -> None:
    # earlier best 0.100; the last three must reach below 0.0985 to count as progress
    assert _stalled([0.2, 0.1, 0.099, 0.0990, 0.0989], 3)
    assert not _stalled([0.2, 0.1, 0.099, 0.0990, 0.0984], 3)
    assert not _stalled([0.2, 0.19, 0.18], 3)  # too short to judge


def test_via_rule() -> None:
    assert uses_via("microwave", "kettle")
    assert uses_via("bottom burner", "hinge cabinet")
    assert uses_via("top burner", "hinge cabinet")
    assert uses_via("hinge cabinet", "light switch")  # only in non-canonical orders
    assert not uses_via("kettle", "bottom burner")
    assert not uses_via(None, "microwave")


# ---- record layout -------------------------------------------------------------------------
def test_record_shapes_and_dtypes(ls_record: EpisodeRecord) -> None:
    r = ls_record
    assert r.observations.shape == (61, 59) and r.observations.dtype == np.float32
    assert r.actions.shape == (60, 9) and r.actions.dtype == np.float32
    assert r.rewards.shape == (60,) and r.rewards.dtype == np.float32
    assert r.completions.shape == (60, 7) and r.completions.dtype == bool
    assert r.object_state.shape == (61, 21) and r.object_state.dtype == np.float32
    assert np.all(np.abs(r.actions) <= 1.0)
    assert r.tasks == LS and r.seed == 0


def test_completions_match_rewards_and_reward_steps(ls_record: EpisodeRecord) -> None:
    r = ls_record
    np.testing.assert_array_equal(r.rewards, r.completions.sum(axis=1))
    j = SUBTASKS.index("light switch")
    t = r.reward_steps["light switch"]
    assert r.completions[:, j].sum() == 1 and r.completions[t, j]
    assert 10 < t < 60  # the switch needs a pre-point, an approach and a sweep
    assert r.length == t + 1 and r.success
    # the env's test agrees with the noise-free object state: not done before t, done after
    done = completions_from_object_qpos(r.object_state)[:, j]
    assert not done[t] and done[t + 1]
    # observation[18:39] is the object qpos plus at most 5e-5 noise
    assert np.max(np.abs(r.observations[:, 18:39] - r.object_state)) < 1e-3


def test_same_seed_same_arrays_other_seed_other_actions(ls_record: EpisodeRecord) -> None:
    again = record_episode(LS, 0, max_steps=60)
    for name in ("observations", "actions", "rewards", "completions", "object_state"):
        np.testing.assert_array_equal(getattr(ls_record, name), getattr(again, name))
    other = record_episode(LS, 1, max_steps=60)
    assert np.abs(other.actions - ls_record.actions).mean() > 0.01


def test_short_chain_succeeds_and_holds() -> None:
    r = record_episode(("light switch", "slide cabinet"), 5, max_steps=130)
    assert r.success and r.held
    ls, sc = r.reward_steps["light switch"], r.reward_steps["slide cabinet"]
    assert ls < sc < 130 and r.length == sc + 1
    # after the last subtask the expert holds with the gripper open
    assert np.all(r.actions[sc + 15:, 7:] == 1.0)


def test_blocked_knob_approach_is_retried() -> None:
    # seed 1001 from the env's fixed reset (arm_std=0): a finger hits the bottom knob on both
    # approaches, the roll misses, and the plan is rebuilt once from the scene
    # (the timer expert, whose grasp this seed's scene was found with; tests/test_starts.py covers the visible one)
    r = record_episode(("bottom burner",), 1001, max_steps=120, arm_std=0.0, style=Style(grasp="timer"))
    kinds = [entry[1] for entry in r.info["log"]]
    assert "retry" in kinds
    assert r.success and 80 < r.reward_steps["bottom burner"] < 120


def test_noncanonical_order_runs() -> None:
    r = record_episode(("slide cabinet", "light switch"), 0, max_steps=40)
    assert r.actions.shape == (40, 9)


@pytest.mark.parametrize("tasks", [("microwave", "oven"), ("kettle", "kettle"), ()])
def test_bad_sequences_raise(tasks) -> None:
    with pytest.raises(UserError):
        record_episode(tasks, 0)


# ---- eval CLI -----------------------------------------------------------------------------
def test_parse_chains() -> None:
    assert len(parse_chains(None)) == 35
    assert parse_chains("none") == []
    assert parse_chains("MW-K-BB-HC;light switch,slide cabinet") == [
        ("microwave", "kettle", "bottom burner", "hinge cabinet"),
        ("light switch", "slide cabinet"),
    ]
    with pytest.raises(UserError):
        parse_chains("MW-XX")


def test_expert_eval_json(capsys: pytest.CaptureFixture) -> None:
    chain = "top burner,light switch,slide cabinet,hinge cabinet"
    rc = main(["expert", "eval", "--episodes", "1", "--chains", chain, "--workers", "1",
               "--json"])
    assert rc == 0
    out = json.loads(capsys.readouterr().out.strip().splitlines()[-1])
    assert set(out) == {"arm_std", "style", "subtasks", "chains"}
    assert out["arm_std"] == DEFAULT_ARM_STD  # kitchen.reset.arm_std of configs/kitchen.yaml
    cfg = load_config()
    assert out["style"]["noise"] == cfg.data.play.noise and out["style"]["grasp"] == cfg.data.expert.grasp
    assert list(out["subtasks"]) == list(SUBTASKS)
    for s in out["subtasks"].values():
        assert set(s) == {"success_rate", "mean_steps_to_reward"}
        assert s["success_rate"] == 1.0 and 10 < s["mean_steps_to_reward"] < 120
    c = out["chains"][chain]
    assert set(c) == {"success_rate", "mean_length", "held_rate", "max_length"}
    assert c["success_rate"] == 1.0 and c["held_rate"] == 1.0
    assert 100 < c["mean_length"] == c["max_length"] < 280


def test_expert_eval_bad_input_exits_2(capsys: pytest.CaptureFixture) -> None:
    assert main(["expert", "eval", "--episodes", "0", "--chains", "none"]) == 2
    assert "--episodes" in capsys.readouterr().err
    assert main(["expert", "eval", "--episodes", "1", "--chains", "none", "--arm-std", "-0.1"]) == 2
    assert "--arm-std" in capsys.readouterr().err
