"""The realism criteria (data/realism.py), the route modes (data/routes.py) and the human demonstrator."""

import numpy as np
import pytest

from lit_switch.data.generation import Group, expert_bar
from lit_switch.data.realism import checks, contact_span, table6_inside, targets_fit
from lit_switch.data.routes import approach_shape, last_inside, modes, route_spans, shape
from lit_switch.data.trajectory import Trajectory
from lit_switch.errors import UserError
from lit_switch.kitchen.expert.style import Style
from lit_switch.kitchen.tasks import SUBTASKS


def _traj(T, rewards, phases, grip):
    comp = np.zeros((T, len(SUBTASKS)), dtype=bool)
    for s, t in rewards.items():
        comp[t, SUBTASKS.index(s)] = True
    act = np.zeros((T, 9), dtype=np.float32)
    act[:, 7] = grip
    return Trajectory(observations=np.zeros((T + 1, 59), np.float32), actions=act, rewards=comp.sum(1).astype(np.float32),
                      completions=comp, object_state=None, tasks=tuple(rewards), meta={"phases": phases})


def test_contact_span_reads_the_onset_and_the_first_open_command_after_it():
    grip = np.ones(60)
    grip[20:35] = -1  # closed from step 20, opened at 35
    tr = _traj(60, {"kettle": 30}, {"kettle": {"plan": 5, "approach": 12, "contact": 20, "end": 50}}, grip)
    assert contact_span(tr, "kettle") == (20, 35)
    # kettle window (-15, 34): onset 20 >= 30 - 15 and release 35 <= 64: inside
    assert table6_inside([tr]) == {"kettle": 1.0}
    late = _traj(60, {"kettle": 36}, {"kettle": {"plan": 5, "approach": 12, "contact": 20, "end": 50}}, grip)
    assert table6_inside([tr, late]) == {"kettle": 0.5}  # 20 < 36 - 15: the onset is cut out
    assert contact_span(_traj(60, {"kettle": 30}, {}, grip), "kettle") is None


def test_targets_fit_counts_demos_done_before_the_episode_limit():
    ok = _traj(300, {"kettle": 100}, {}, np.ones(300))
    late = _traj(300, {"kettle": 285}, {}, np.ones(300))
    assert targets_fit([ok, late]) == 0.5 and targets_fit([]) is None


def test_shape_removes_the_chord_and_modes_count_well_separated_routes():
    t = np.linspace(0, 1, 25)[:, None]
    line = t * np.array([0.4, 0.2, 0.0])
    assert np.allclose(shape(line), 0.0, atol=1e-9)
    rng = np.random.default_rng(0)
    bumps = [np.array([0, 0, 0.1]), np.array([0, -0.12, 0]), np.zeros(3)]
    paths = [line + np.sin(np.pi * t) * bumps[i % 3] + rng.normal(0, 0.004, (25, 3)) for i in range(60)]
    assert modes(np.stack([shape(p) for p in paths])) == [pytest.approx(1 / 3, abs=0.01)] * 3
    blob = [line + np.sin(np.pi * t) * rng.normal(0, 0.02, 3) for _ in range(60)]
    assert modes(np.stack([shape(p) for p in blob])) == [1.0]  # one Gaussian spread: no structure


def test_route_spans_name_subtasks_and_transits_in_order():
    phases = {"microwave": {"plan": 5, "approach": 12, "contact": 20, "end": 40},
              "kettle": {"plan": 48, "approach": 60, "contact": 70, "end": 100}}
    tr = _traj(120, {"microwave": 30, "kettle": 80}, phases, np.ones(120))
    # a subtask's lead-in runs from the previous subtask's end (the start, for the first) to its contact
    assert route_spans(tr) == {"microwave": (0, 21), "kettle": (40, 71), "microwave -> kettle": (40, 49)}
    push = {"light switch": {"plan": 5, "approach": 14, "contact": 11, "end": 30}}  # fingers closed on the way in
    assert route_spans(_traj(40, {"light switch": 20}, push, np.ones(40))) == {"light switch": (0, 15)}


def _approach(direction, n=40, dither=0):
    """A straight approach from 30 cm out along ``direction`` to the origin, then ``dither`` steps of
    1 cm jitter around it (a grasp settling), ending at the origin."""
    rng = np.random.default_rng(len(direction) + n + dither)
    u = np.asarray(direction, float) / np.linalg.norm(direction)
    path = np.linspace(0.3, 0.0, n)[:, None] * u
    jitter = rng.normal(0, 0.01, (dither, 3))
    return np.concatenate([path, jitter, np.zeros((1, 3))])


def test_last_inside_starts_where_the_path_last_entered_the_ball():
    path = np.array([[0.0, 0, 0], [0.3, 0, 0], [0.2, 0, 0], [0.1, 0, 0], [0.0, 0, 0]])  # out, then back in
    assert np.array_equal(last_inside(path, 0.15), path[2:])  # from its last point outside
    assert np.array_equal(last_inside(path[2:], 0.25), path[2:])  # never outside: all of it


def test_approach_shape_reads_the_direction_and_ignores_dithering_at_the_contact():
    plain, dithered = approach_shape(_approach([0, -1, 0])), approach_shape(_approach([0, -1, 0], dither=30))
    assert np.allclose(plain.reshape(-1, 3)[0], [0, -0.15, 0], atol=1e-6)  # the first point: 15 cm out, where it came from
    assert np.allclose(plain.reshape(-1, 3)[:9], dithered.reshape(-1, 3)[:9], atol=0.005)  # outside the jitter: the same
    dirs = [[0, -1, 0], [0, -1, 1], [1, -1, 0]]  # front, above, side
    rng = np.random.default_rng(1)
    shapes = [approach_shape(_approach(np.array(dirs[i % 3]) + rng.normal(0, 0.05, 3), dither=i % 7)) for i in range(60)]
    assert modes(np.stack(shapes)) == [pytest.approx(1 / 3, abs=0.01)] * 3


def test_expert_bar_pools_the_attempts_a_dataset_used():
    g = [Group("play/0", ("microwave", "kettle"), 0, 0, 2), Group("targets-x", ("microwave", "kettle"), 1, 1, 1)]
    done = {"play/0": {0: (True, ("microwave", "kettle")), 1: (False, ("microwave",)), 2: (True, ("microwave", "kettle")),
                       3: (True, ("microwave", "kettle"))},
            "targets-x": {0: (True, ("microwave", "kettle"))}}
    bar = expert_bar(g, done, {"play/0": 3, "targets-x": 1})  # attempt 3 came after the last kept one
    assert bar == {"chains": {"microwave,kettle": 0.75}, "subtasks": {"kettle": 0.75, "microwave": 1.0}, "attempts": 4}


def _block(**kw):
    block = {"table6_inside": {"kettle": 0.96, "microwave": 1.0}, "removed_share": 0.3, "mean_play_length": 230.0,
             "targets_fit": 1.0, "route_modes": {"kettle": [0.4, 0.3, 0.3]},
             "expert_bar": {"subtasks": {"kettle": 0.99}, "chains": {"a": 0.96}}}
    return {**block, **kw}


def test_checks_meet_and_miss_each_criterion():
    assert all(checks(_block()).values())
    assert checks(_block(table6_inside={"kettle": 0.26}))["table6_inside"] is False
    assert checks(_block(removed_share=0.239))["removed_share"] is False
    assert checks(_block(mean_play_length=217.4))["mean_play_length"] is False
    assert checks(_block(route_modes={"kettle": [0.5, 0.4, 0.1]}))["route_modes"] is False  # third mode under 15%
    assert checks(_block(expert_bar={"subtasks": {"kettle": 0.97}, "chains": {"a": 0.99}}))["expert_bar"] is False
    unknown = checks(_block(table6_inside={}, route_modes={}, expert_bar=None, targets_fit=None))
    assert unknown["table6_inside"] is unknown["route_modes"] is unknown["expert_bar"] is unknown["targets_fit"] is None


def test_style_world_is_checked_and_the_default_world_keeps_its_fingerprint_dict():
    assert "world" not in Style().to_dict()  # a default-world dataset spec is unchanged by the key
    assert Style(world="human").to_dict()["world"] == "human"
    with pytest.raises(UserError, match="data.world='robot': use one of default, human"):
        Style(world="robot")


def test_the_human_demonstrator_varies_routes_and_is_deterministic():
    from lit_switch.kitchen.expert import record_episode

    style = Style(noise=0.05, labels="executed", world="human")
    tasks = ("microwave", "kettle")
    a = record_episode(tasks, 11, max_steps=200, style=style)
    b = record_episode(tasks, 11, max_steps=200, style=style)
    np.testing.assert_array_equal(a.actions, b.actions)
    assert a.success
    kinds = [(task, kind) for task, kind, _ in a.info["modes"]]
    assert kinds == [("microwave", "approach"), ("microwave", "transit"), ("kettle", "approach"), ("kettle", "transit")]
    np.testing.assert_array_equal(a.actions, a.executed)  # labels: the executed actions
    plain = record_episode(tasks, 11, max_steps=200, style=Style(noise=0.05, labels="executed"))
    assert "modes" not in plain.info and not np.array_equal(plain.actions, a.actions)


def test_human_world_v1_is_pinned():
    """A world is never edited in place: a changed parameter is a new entry of VERSIONS."""
    from lit_switch.data.store import fingerprint
    from lit_switch.kitchen.expert.human import VERSIONS

    assert fingerprint(VERSIONS[1].to_dict()) == "8ec418080eb5ae71", (
        "the human world's version 1 changed: restore it and add the new parameters as a new version")
    assert fingerprint(VERSIONS[2].to_dict()) == "273ee91683e265ad", (
        "the human world's version 2 changed: restore it and add the new parameters as a new version")
    assert fingerprint(VERSIONS[3].to_dict()) == "81c77a4c8b5546e9", (
        "the human world's version 3 changed: restore it and add the new parameters as a new version")


def test_the_line_up_parameters_bend_the_path_before_a_straight_insertion():
    """Parameters version 1 leaves unset (left out of its ``to_dict``): the pre-point moved to
    ``insertion`` before the approach's end, the line-up via ``line_up_dist`` from it at ``line_up_angle``."""
    from dataclasses import replace

    from lit_switch.kitchen.expert.human import HUMAN_V1, Demonstrator
    from lit_switch.kitchen.expert.segments import Move, Plan

    assert "insertion" not in HUMAN_V1.to_dict() and replace(HUMAN_V1, insertion=0.06).to_dict()["insertion"] == 0.06
    rot = np.array([[1.0, 0, 0], [0, 0, 1], [0, -1, 0]])  # the tool's z axis, the approach direction, is +y
    segs = [Move(np.array([0.0, -0.13, 0.0]), rot, 1.0, 0.02, 0.05, role="pre"),
            Move(np.zeros(3), rot, 1.0, 0.01, 0.03, role="approach")]
    plan = Plan("microwave", segs, 0, segs[0].target, rot, 1.0)
    params = replace(HUMAN_V1, insertion=0.06, line_up_dist=0.15, line_up_angle=50.0, approach_modes=("above",),
                     overshoot_p=0.0, regrasp_p=0.0)
    varied = Demonstrator(np.random.default_rng(0), params).vary(plan)
    via, pre = varied.segments[0], next(s for s in varied.segments if s.role == "pre")
    np.testing.assert_allclose(pre.target, [0, -0.06, 0])  # 6 cm of straight insertion kept
    a = np.radians(50.0)
    np.testing.assert_allclose(via.target, [0, -0.06 - 0.15 * np.cos(a), 0.15 * np.sin(a)])  # above, 50 degrees off
    v1 = Demonstrator(np.random.default_rng(0), replace(HUMAN_V1, overshoot_p=0.0, regrasp_p=0.0)).vary(plan)
    np.testing.assert_allclose(next(s for s in v1.segments if s.role == "pre").target, [0, -0.13, 0])  # v1: unmoved


def test_home_after_keeps_the_joint_homing_only_after_the_named_subtasks(monkeypatch):
    from dataclasses import replace
    from types import SimpleNamespace

    import lit_switch.kitchen.expert.human as H
    from lit_switch.kitchen.expert.segments import Move, Plan

    homed, moved = [], []
    monkeypatch.setattr(H, "transit", lambda runner, prev, plan: homed.append(prev) or "home")
    monkeypatch.setattr(H, "run_move", lambda seg, runner: moved.append(seg.role) or ("ok", 0.0))
    runner = SimpleNamespace(ctrl=SimpleNamespace(tool_pose=lambda: (np.zeros(3), np.eye(3))), hold=lambda n, g: None)
    lead = Move(np.ones(3), np.eye(3), 1.0, 0.05, 0.05, role="via")
    plan = Plan("top burner", [lead], 0, np.ones(3), np.eye(3), 1.0)
    params = replace(H.HUMAN_V1, home_after=("kettle",), transit_end="line-up", pause_p=0.0)
    for prev in ("kettle", "bottom burner"):
        H.Demonstrator(np.random.default_rng(0), params).transit(runner, prev, plan)
    assert homed == ["kettle"]  # after the burner the hand goes on in Cartesian space
    assert moved.count("via") >= 2  # each transit ran on to the line-up via
    H.Demonstrator(np.random.default_rng(0), replace(params, home_after=None)).transit(runner, "bottom burner", plan)
    assert homed == ["kettle", "bottom burner"]  # unset: the expert's transit always

    stops = []  # transit_end "near": on toward the pre-point, stopping transit_stop short of it
    monkeypatch.setattr(H, "run_move", lambda seg, runner: stops.append((seg.target, seg.tol)) or ("ok", 0.0))
    pre = Move(np.full(3, 2.0), np.eye(3), 1.0, 0.02, 0.05, role="pre")
    near = replace(params, transit_end="near", transit_stop=0.15)
    H.Demonstrator(np.random.default_rng(0), near).transit(runner, "bottom burner", Plan("top burner", [pre], 0, pre.target,
                                                                                         np.eye(3), 1.0))
    assert np.array_equal(stops[-1][0], pre.target) and stops[-1][1] == 0.15
    none = H.Demonstrator(np.random.default_rng(0), replace(H.HUMAN_V1, approach_modes=("none",), overshoot_p=0.0))
    varied = none.vary(Plan("top burner", [pre, Move(np.zeros(3), np.eye(3), 1.0, 0.01, 0.03, role="approach")], 0,
                            pre.target, np.eye(3), 1.0))
    assert [s.role for s in varied.segments] == ["pre", "approach"]  # "none": no line-up via


def test_an_axis_transit_ends_in_front_of_the_reach_point_and_bulges_off_its_chord(monkeypatch):
    """transit_end "axis": the transit ends ``transit_stop`` before where the hand reaches the object
    (a push's pre-point, a grasp's approach target), on the approach axis; route_frame "chord": "over"
    and "wide" vias lie off the chord's midpoint, perpendicular to the chord (up, toward the room)."""
    from dataclasses import replace
    from types import SimpleNamespace

    import lit_switch.kitchen.expert.human as H
    from lit_switch.kitchen.expert.segments import Move, Plan

    up, room = H._chord_frame(np.zeros(3), np.array([0.3, 0.0, 0.4]))  # a chord rising along x
    np.testing.assert_allclose(up, [-0.8, 0, 0.6], atol=1e-12)
    np.testing.assert_allclose(room, [0, -1, 0], atol=1e-12)
    up, room = H._chord_frame(np.zeros(3), np.array([0.0, 0.0, 1.0]))  # vertical: up is the perpendicular nearest -y
    np.testing.assert_allclose(up, [0, -1, 0], atol=1e-12)
    np.testing.assert_allclose(room, [-1, 0, 0], atol=1e-12)

    rot = np.array([[1.0, 0, 0], [0, 0, 1], [0, -1, 0]])  # approach along +y
    grasp = [Move(np.array([0.5, 0.4, 0.0]), rot, 1.0, 0.02, 0.05, role="pre"),
             Move(np.array([0.5, 0.5, 0.0]), rot, 1.0, 0.01, 0.03, role="approach")]
    push = [replace(grasp[0], close_within=0.06), grasp[1]]
    moves = []
    monkeypatch.setattr(H, "run_move", lambda seg, runner: moves.append(seg.target) or ("ok", 0.0))
    runner = SimpleNamespace(ctrl=SimpleNamespace(tool_pose=lambda: (np.zeros(3), np.eye(3))), hold=lambda n, g: None)
    params = replace(H.HUMAN_V1, transit_end="axis", transit_stop=0.18, route_frame="chord", home_after=("kettle",),
                     pause_p=0.0, over_height=(0.1, 0.1), wide_reach=(0.1, 0.1))
    seen = {}
    for seed in range(12):
        for name, segs in (("grasp", grasp), ("push", push)):
            moves.clear()
            d = H.Demonstrator(np.random.default_rng(seed), params)
            kind = d.transit(runner, "bottom burner", Plan("top burner", segs, 0, segs[0].target, rot, 1.0))
            reach = segs[0].target if name == "push" else segs[1].target
            np.testing.assert_allclose(moves[-1], reach - [0, 0.18, 0])  # the end: on the axis, 18 cm out
            mode = kind.split("-")[1]
            seen[mode] = True
            if mode == "direct":
                assert len(moves) == 1
            else:  # the chord is horizontal: "over" goes straight up, "wide" toward the room, square to the chord
                end = moves[-1]
                room = np.array([end[1], -end[0], 0.0]) / np.hypot(end[0], end[1])
                np.testing.assert_allclose(moves[0] - 0.5 * end, 0.1 * (np.array([0, 0, 1.0]) if mode == "over" else room))
    assert set(seen) == {"direct", "over", "wide"}

    homed = []  # after the kettle the homing runs, then the stop; after the microwave neither the homing nor the
    monkeypatch.setattr(H, "transit", lambda runner, prev, plan: homed.append(prev) or "home")  # expert's via
    for prev in ("kettle", "microwave"):
        moves.clear()
        H.Demonstrator(np.random.default_rng(1), params).transit(runner, prev, Plan("top burner", grasp, 0,
                                                                                    grasp[0].target, rot, 1.0))
        np.testing.assert_allclose(moves[-1], grasp[1].target - [0, 0.18, 0])
    assert homed == ["kettle"]


def test_approach_modes_per_subtask_and_a_tighter_pre_point():
    from dataclasses import replace

    from lit_switch.kitchen.expert.human import HUMAN_V1, Demonstrator
    from lit_switch.kitchen.expert.segments import Move, Plan

    rot = np.array([[1.0, 0, 0], [0, 0, 1], [0, -1, 0]])
    segs = [Move(np.array([0.0, -0.13, 0.0]), rot, 1.0, 0.02, 0.05, role="pre"),
            Move(np.zeros(3), rot, 1.0, 0.01, 0.03, role="approach")]
    params = replace(HUMAN_V1, insertion=0.06, pre_tol=0.01, line_up_dist=0.08, line_up_angle=90.0, overshoot_p=0.0,
                     regrasp_p=0.0, approach_modes={"*": ("front",), "microwave": ("below",)})
    got = {}
    for task in ("microwave", "kettle"):
        varied = Demonstrator(np.random.default_rng(0), params).vary(Plan(task, segs, 0, segs[0].target, rot, 1.0))
        pre = next(s for s in varied.segments if s.role == "pre")
        assert pre.tol == 0.01
        got[task] = varied.segments[0].target - pre.target
    np.testing.assert_allclose(got["microwave"], [0, 0, -0.08], atol=1e-12)  # below, 90 degrees off the axis
    np.testing.assert_allclose(got["kettle"], [0, -0.08, 0], atol=1e-12)  # "*": front
    assert params.to_dict()["approach_modes"] == {"*": ["front"], "microwave": ["below"]}
    assert hash(params) is not None  # the per-subtask modes are frozen with the rest of the version
    for bad, match in (({"approach_modes": ("sideways",)}, "unknown mode"),
                       ({"approach_modes": {"kettle": ("front",)}}, '"\\*" entry'),
                       ({"transit_end": "axis"}, "needs transit_stop"),
                       ({"transit_end": "halfway"}, "transit_end='halfway'"),
                       ({"route_frame": "world"}, "route_frame='world'")):
        with pytest.raises(ValueError, match=match):
            replace(HUMAN_V1, **bad)


def test_the_manifest_records_the_world_and_its_fingerprint(smoke_cfg, tmp_path):
    import json

    from conftest import fake_recorder

    from lit_switch.pipelines.generate import generate

    worlds = {}
    for name, extra in (("human", ()), ("human", ("test_seed=5",)), ("default", ())):
        out = tmp_path / f"{name}-{len(worlds)}"
        generate(smoke_cfg(f"data.world={name}", f"out={out}", *extra), recorder=fake_recorder)
        man = json.loads((out / "manifest.json").read_text())
        worlds[(name, extra)] = man
    human, reseeded, default = worlds.values()
    assert human["world"]["name"] == "human" and human["world"]["version"] == 3
    assert human["spec"]["world"]["params"]["tempo_sigma"] == 0.15
    assert human["spec"]["style"]["play"]["world"] == "human" and human["spec"]["style"]["play"]["world_version"] == 3
    assert default["world"]["params"] is None and "world" not in default["spec"]
    # the test protocol's seeds belong to the world: another test_seed, another world fingerprint
    assert reseeded["world"]["fingerprint"] != human["world"]["fingerprint"]
    assert reseeded["fingerprint"] == human["fingerprint"]  # ... from the same arrays


def test_a_world_version_that_does_not_exist_is_refused():
    assert Style(world="human").world_version == 3  # the current version, written into the dataset spec
    with pytest.raises(UserError, match="data.world_version=7: the human world has version"):
        Style(world="human", world_version=7)


def test_the_release_is_the_final_opening_and_a_hand_closed_at_the_cut_has_none():
    grip = np.ones(60)
    grip[20:24] = -1  # the first close, opened for a regrasp at 24
    grip[27:46] = -1  # closed again; released at 46
    phases = {"microwave": {"plan": 5, "approach": 12, "contact": 20, "end": 50}}
    tr = _traj(60, {"microwave": 30}, phases, grip)
    assert contact_span(tr, "microwave") == (20, 46)
    assert table6_inside([tr]) == {"microwave": 0.0}  # window (-25, 14): 46 > 30 + 14 (the regrasp opened at 24)
    cut = np.ones(45)
    cut[20:] = -1  # still closed where the demo was cut
    held = _traj(45, {"microwave": 30}, {"microwave": {"plan": 5, "contact": 20, "end": 50}}, cut)
    assert contact_span(held, "microwave") == (20, None) and table6_inside([held]) == {"microwave": 0.0}


def test_style_dicts_carry_the_world_version_through_a_round_trip():
    d = Style(noise=0.05, labels="executed", world="human").to_dict()
    assert Style(**d) == Style(noise=0.05, labels="executed", world="human", world_version=3)
    assert Style(**Style(noise=0.1).to_dict()).to_dict() == {"noise": 0.1, "labels": "executed", "grasp": "visible",
                                                              "push": "approach"}


def test_a_draft_human_world_is_refused_to_agents_unless_asked(tmp_path):
    import json

    from lit_switch.data.worlds import check_fixed

    def folder(name, world, checks, version=1):
        f = tmp_path / name
        f.mkdir()
        man = {"world": {"name": world, "version": version}}
        if checks is not None:
            man["realism"] = {"checks": checks}
        (f / "manifest.json").write_text(json.dumps(man))
        return f

    all_met = dict.fromkeys(("table6_inside", "removed_share", "mean_play_length", "targets_fit", "route_modes",
                             "expert_bar"), True)
    check_fixed(folder("fixed", "human", all_met))
    check_fixed(folder("default", "default", {**all_met, "route_modes": False}))  # no claim to be human-like
    draft = folder("draft", "human", {**all_met, "route_modes": False, "expert_bar": False, "targets_fit": None})
    with pytest.raises(UserError, match="human world v1, which misses expert_bar, route_modes of the realism "
                                        "criteria .* set data.draft_world=true"):
        check_fixed(draft)
    check_fixed(draft, allow_draft=True)
    with pytest.raises(UserError, match="has no realism block"):
        check_fixed(folder("old", "human", None))
    check_fixed(tmp_path / "a-d4rl-file.hdf5")  # not a generated folder: nothing to check


def test_a_version_fixed_with_named_misses_runs_and_any_other_miss_is_refused(tmp_path):
    """Version 3 is fixed without the expert bar and the route modes (FIXED_MISSING): those two
    misses let agents run, one more is refused, and the results header names them."""
    import json

    from lit_switch.data.worlds import check_fixed, standing
    from lit_switch.kitchen.expert.human import CURRENT, FIXED_MISSING
    from lit_switch.paper.document import _standing_line

    assert CURRENT == 3 and FIXED_MISSING[3] == ("expert_bar", "route_modes")

    def folder(name, version, missed):
        f = tmp_path / name
        f.mkdir()
        checks = {k: k not in missed for k in ("table6_inside", "removed_share", "mean_play_length", "targets_fit",
                                               "route_modes", "expert_bar")}
        man = {"world": {"name": "human", "version": version}, "realism": {"checks": checks}}
        (f / "manifest.json").write_text(json.dumps(man))
        return f

    fixed = folder("v3", 3, {"route_modes", "expert_bar"})
    check_fixed(fixed)
    st = standing(fixed)
    assert st == {"name": "human", "version": 3, "missed": ["expert_bar", "route_modes"],
                  "accepted": ["expert_bar", "route_modes"]}
    assert _standing_line(st, "../") == ["- **World**: the human world v3 misses expert_bar, route_modes of the realism "
                                  "criteria (its version is fixed with them missed; "
                                  "[worlds.md](../worlds.md#where-the-worlds-stand))."]
    with pytest.raises(UserError, match="human world v3, which misses mean_play_length of the realism criteria"):
        check_fixed(folder("v3-long", 3, {"route_modes", "expert_bar", "mean_play_length"}))
    with pytest.raises(UserError, match="human world v1, which misses expert_bar, route_modes"):
        check_fixed(folder("v1", 1, {"route_modes", "expert_bar"}))  # the same misses make version 1 a draft
    assert "a draft" in _standing_line(standing(tmp_path / "v1"), "")[0]
    assert _standing_line(standing(folder("all-met", 3, set())), "") == []
    assert standing(tmp_path / "a-d4rl-file.hdf5") is None
