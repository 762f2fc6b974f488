"""Subtask definitions: names, canonical order, parsing, the env's success test."""

import numpy as np
import pytest

from lit_switch.errors import UserError
from lit_switch.kitchen import tasks as T


def test_canonical_chains_are_the_35_four_subsets_in_order():
    chains = T.canonical_chains(4)
    assert len(chains) == 35
    assert len(set(chains)) == 35
    for c in chains:
        assert list(c) == sorted(c, key=T.SUBTASKS.index)


def test_target_tasks_are_canonical_and_distinct():
    assert len(T.TARGET_TASKS) == 5
    for seq in T.TARGET_TASKS.values():
        assert T.canonical_order(seq) == seq
    assert T.TARGET_TASKS["task1"] == ("microwave", "kettle", "bottom burner", "hinge cabinet")


def test_parse_sequence_accepts_env_and_short_names():
    assert T.parse_sequence("microwave,kettle") == ("microwave", "kettle")
    assert T.parse_sequence("MW-K-BB-HC") == T.TARGET_TASKS["task1"]
    assert T.sequence_key(("a b", "c")) == "a b,c"


@pytest.mark.parametrize("bad", [("microwave", "oven"), ("kettle", "kettle"), ()])
def test_bad_sequences_raise_one_line_user_errors(bad):
    with pytest.raises(UserError) as e:
        T.validate_sequence(bad)
    assert "\n" not in str(e.value)


def test_success_test_matches_threshold():
    obj = np.zeros((2, 21))
    # microwave joint is object index 22 - 9 = 13; goal -0.75, threshold 0.3
    obj[0, 13] = -0.44  # 0.31 away: not done
    obj[1, 13] = -0.46  # 0.29 away: done
    done = T.completions_from_object_qpos(obj)[:, T.SUBTASKS.index("microwave")]
    assert done.tolist() == [False, True]
    qpos = np.zeros(30)
    qpos[22] = -0.46
    assert T.task_done(qpos, "microwave") and not T.task_done(qpos, "kettle")
