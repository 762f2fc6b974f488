"""Where the push plans (light switch, slide cabinet) close their fingers: data.expert.push."""

from __future__ import annotations

import numpy as np
import pytest

from lit_switch.errors import UserError
from lit_switch.kitchen.expert import record_episode
from lit_switch.kitchen.expert.style import Style

TASKS = ("slide cabinet", "light switch")  # the second transit starts where a push plan ended


def _attempts(rec, task):
    return [entry for t, entry, _ in rec.info["log"] if t == task and isinstance(entry, list)]


@pytest.fixture(scope="module")
def records():
    style = dict(noise=0.1, labels="intended")
    return {p: record_episode(TASKS, 5, max_steps=160, style=Style(push=p, **style)) for p in ("approach", "transit")}


def test_approach_closes_on_the_way_in_and_opens_on_the_retreat(records):
    rec = records["approach"]
    assert rec.success
    g = rec.executed[:, 7]
    for task in TASKS:
        ph = rec.info["phases"][task]
        first = _attempts(rec, task)[-1]
        pre, approach = first[0], first[1]
        assert pre[0] == "pre" and approach[0] == "approach"
        assert (g[:ph["plan"]][-3:] > 0).all()                 # the transit ends with open fingers
        close = ph["plan"] + int(np.flatnonzero(g[ph["plan"]:] < 0)[0])
        assert pre[2] <= close < approach[2]                   # closed on the way into the pre-point
        assert ph["contact"] == close                          # the crop's contact onset: inside the crop
        assert (g[approach[2]:first[2][3]] < 0).all()          # shut through the approach and the push
        assert g[ph["end"] - 1] > 0                            # open again on the retreat


def test_transit_closes_before_the_plan_and_stays_closed(records):
    rec = records["transit"]
    assert rec.success
    g = rec.executed[:, 7]
    for task in TASKS:
        ph = rec.info["phases"][task]
        assert g[ph["plan"] - 1] < 0 and g[ph["end"] - 1] < 0  # closed in the transit, into the next one
        assert ph["contact"] == _attempts(rec, task)[-1][2][2]  # the push's first step


def test_bad_push_is_a_user_error():
    with pytest.raises(UserError, match="push='grab'"):
        Style(push="grab")
