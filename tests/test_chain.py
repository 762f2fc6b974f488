"""The chain report (evaluation/chain.py): where a failed episode's chain broke, from hand-made episodes."""

from lit_switch.evaluation.chain import (
    REGRESS_STEPS,
    STALL_STEPS,
    failure,
    first_missed,
    report,
    text,
)

TASKS = ["microwave", "kettle", "light switch", "slide cabinet"]


def ep(index, completed=(), touched=(), success=False, tasks=TASKS):
    return {"tasks": list(tasks), "completed": [list(c) for c in completed], "length": len(index), "success": success,
            "touched": [list(t) for t in touched], "trace": {"index": list(index)}}


def test_the_first_missed_subtask_is_in_the_demos_order():
    assert first_missed(TASKS, [["microwave", 10], ["light switch", 50]]) == "kettle"
    assert first_missed(TASKS, [[t, i] for i, t in enumerate(TASKS)]) is None


def test_stall_regression_time_and_wrong_object():
    climb = list(range(0, 100))
    stall = failure(ep(climb + [99] * STALL_STEPS, completed=[("microwave", 20)]))
    assert stall["mode"] == "stall" and stall["subtask"] == "kettle" and stall["from"] == 21 and stall["furthest"] == 99
    assert failure(ep(climb + [99] * (STALL_STEPS - 1)))["mode"] == "time"  # not yet STALL_STEPS past the furthest
    assert failure(ep(climb))["mode"] == "time"                        # still advancing at the end
    back = failure(ep(climb + [99 - REGRESS_STEPS - 1]))
    assert back["mode"] == "regression" and back["last"] == 88
    assert failure(ep(climb + [99 - REGRESS_STEPS]))["mode"] == "time"  # within the tolerance
    # a non-target object moved on the last stretch: wrong object, whatever the index did
    wrong = failure(ep(climb, completed=[("microwave", 20)], touched=[("hinge cabinet", 60)]))
    assert wrong["mode"] == "wrong object" and wrong["wrong"] == "hinge cabinet"
    # moved before the last completion, or a target object: not this failure's cause
    assert failure(ep(climb, completed=[("microwave", 20)], touched=[("hinge cabinet", 10)]))["mode"] == "time"
    assert failure(ep(climb, touched=[("kettle", 50)]))["mode"] == "time"
    assert failure(ep([-1] * 50))["mode"] == "no index"                # BC: no demo look-up
    assert failure(ep(climb, success=True)) is None


def test_the_report_counts_failures_by_subtask_and_mode():
    eps = [ep(list(range(100)) + [99] * 50), ep(list(range(100)) + [99] * 50, completed=[("microwave", 5)]),
           ep(list(range(50)), completed=[("microwave", 5)]), ep([0] * 10, success=True)]
    got = report(eps)
    assert got == {"episodes": 4, "failed": 3, "modes": {"stall": 2, "time": 1},
                   "subtasks": {"microwave": 1, "kettle": 2}, "by": {"microwave": {"stall": 1}, "kettle": {"stall": 1, "time": 1}}}
    assert text(got) == "3/4 failed: kettle 2 (stall 1, time 1); microwave 1 (stall 1)"
    assert text(report([eps[-1]])) == "0/1 failed"
