"""The results protocol without running a job: test-protocol seeds, the run grid, the held-out draw,
rliable's aggregates against hand-computed values, results.json from records, the README block,
the code digest in reuse keys, and the aliases of a run."""

from __future__ import annotations

from types import SimpleNamespace

import numpy as np
import pytest

from lit_switch.config import load_config
from lit_switch.data.generation import episode_seed, plan_sets
from lit_switch.data.protocol import heldout_demo_seeds, heldout_episode_seeds, protocol_seed
from lit_switch.errors import UserError
from lit_switch.evaluation.metrics import wilson
from lit_switch.kitchen.tasks import TARGET_TASKS, short_name
from lit_switch.paper import aggregate as A
from lit_switch.paper import headline
from lit_switch.paper import jobs as J
from lit_switch.paper.heldout import candidates, draw, draw_both
from lit_switch.paper.results import build, matrix
from lit_switch.paper.runs import runs


def test_test_seeds_are_their_own_stream_and_follow_base_sequence_and_index():
    ep = heldout_episode_seeds(0, "MW-K-BB-HC", 0, 10)
    assert len(set(ep)) == 10 and all(2**62 <= s < 2**63 for s in ep)
    assert ep == heldout_episode_seeds(0, "MW-K-BB-HC", 0, 10)                  # pure
    assert not set(ep) & set(heldout_episode_seeds(1, "MW-K-BB-HC", 0, 10))     # another base
    assert not set(ep) & set(heldout_episode_seeds(0, "MW-K-BB-HC", 1, 10))     # another run's episodes
    assert not set(ep) & set(heldout_episode_seeds(0, "MW-K-TB-LS", 0, 10))     # another sequence
    assert not set(heldout_demo_seeds(0, "MW-K-BB-HC", 0)) & set(ep)
    assert max(episode_seed(999, 9, 99, 9999), 10**10) < min(ep)            # apart from every development seed
    assert protocol_seed("a", 1) != protocol_seed("a", "1", 0)


def test_a_run_grid_spreads_runs_over_pretrainings_and_bases_never_share_seeds():
    rs = runs(0, 0, 5, 2)
    assert [r.pretrain_seed for r in rs] == [None, 1, None, 1, None]      # base 0's first: make pretrain's
    assert [r.demo_index for r in rs] == [0, 1, 2, 3, 4] == [r.episode_group for r in rs]
    other = runs(0, 1, 5, 2)
    assert {r.pretrain_seed for r in other} == {1000, 1001}
    assert not {r.finetune_seed for r in other} & {r.finetune_seed for r in rs}
    assert "test_seed=1" in other[0].overrides("test", 1, 10) and "seeds=10" in other[0].overrides("test", 1, 10)
    assert "evaluate.stream=development" in rs[0].overrides("development", 0, 10)
    for n, p, msg in ((0, 1, "at least 1 run"), (2, 3, "give 1..paper.runs"), (2, 0, "give 1..paper.runs")):
        with pytest.raises(UserError, match=msg):
            runs(0, 0, n, p)


def test_the_held_out_draw_is_half_in_play_half_not_disjoint_and_only_what_the_expert_performs():
    chains = plan_sets(0, 24)
    inside, outside = candidates(chains)
    assert len(inside) == 19 and not set(inside) & set(TARGET_TASKS.values())
    assert len(outside) == 840 - 24 and not set(outside) & set(chains)
    refused = {short_name(s) for s in inside[:5] + outside[:100]}
    performs = lambda seq: short_name(seq) not in refused  # noqa: E731
    d = draw_both(chains, 6, 1, 2, performs)
    for proto in ("test", "development"):
        assert len(d[proto]["in_play"]) == 3 and len(d[proto]["not_in_play"]) == 3
        assert all(s in chains for s in d[proto]["in_play"])
        assert all(s not in chains for s in d[proto]["not_in_play"])
        assert not {short_name(s) for v in d[proto].values() for s in v} & refused
    test = {s for v in d["test"].values() for s in v}
    assert not test & {s for v in d["development"].values() for s in v}
    assert draw_both(chains, 6, 1, 2, performs) == d                      # the same seed, the same draw
    assert draw(chains, 6, 3, performs) != d["test"]
    with pytest.raises(UserError, match="held-out sequences could be drawn"):
        draw(chains, 6, 1, lambda seq: False)
    with pytest.raises(UserError, match="both 1"):
        draw_both(chains, 6, 1, 1, performs)


def test_a_cell_interval_is_over_runs_and_a_single_run_keeps_wilson():
    mean, (lo, hi) = A.cell_interval([0.2, 0.4, 0.6, 0.8], [10] * 4, 2000, 0)
    assert mean == pytest.approx(0.5) and 0.2 <= lo < 0.5 < hi <= 0.8
    assert A.cell_interval([0.2, 0.4, 0.6, 0.8], [10] * 4, 2000, 0) == (mean, (lo, hi))  # seeded
    assert A.cell_interval([0.5] * 4, [10] * 4, 500, 0)[1] == wilson(20, 40)  # runs that agree: their episodes' spread
    one, (wlo, whi) = A.cell_interval([0.5], [10], 2000, 0)
    assert one == 0.5 and wlo == pytest.approx(0.2366, abs=1e-3) and whi == pytest.approx(0.7634, abs=1e-3)


def test_runs_that_all_score_0_or_1_keep_the_episodes_binomial_uncertainty():
    lo, hi = wilson(0, 50)
    assert hi > 0.05                                                      # 0 of 50: the rate could be ~7%
    assert A.cell_interval([0.0] * 5, [10] * 5, 2000, 0) == (0.0, (0.0, hi))
    assert A.cell_interval([1.0] * 5, [10] * 5, 2000, 0) == (1.0, wilson(50, 50)) and wilson(50, 50)[0] < 0.95


def test_the_bootstrap_over_runs_stays_the_interval_and_wilson_over_pooled_episodes_is_its_floor():
    def boot(xs):
        return A._interval({"x": np.asarray(xs, dtype=float).reshape(-1, 1)}, A._mean, 2000, 0)["x"][1]

    wide = [0.0, 1.0, 0.2, 0.9, 0.5]                                      # runs spread far more than 10 episodes do
    mean, (lo, hi) = A.cell_interval(wide, [10] * 5, 2000, 0)
    (blo, bhi), (wlo, whi) = boot(wide), wilson(26, 50)
    assert mean == pytest.approx(0.52) and lo <= blo and hi >= bhi and hi - lo >= whi - wlo
    close = [0.4, 0.5, 0.6, 0.5, 0.5]                                     # runs closer than their episodes' noise
    mean, (lo, hi) = A.cell_interval(close, [10] * 5, 2000, 0)
    (blo, bhi), (wlo, whi) = boot(close), wilson(25, 50)
    assert mean == pytest.approx(0.5) and (lo, hi) == (min(blo, wlo), max(bhi, whi)) and (lo, hi) == (wlo, whi)
    assert A.cell_interval([0.0, 0.5], [4, 10], 2000, 0)[1][1] >= wilson(5, 14)[1]  # k and n pooled per run


def test_iqm_and_probability_of_improvement_match_their_definitions():
    x = np.array([[0.0], [0.2], [0.4], [0.6], [0.8], [1.0], [1.0], [1.0]])
    y = np.zeros((8, 1))
    got = A.iqm({"x": x}, 200, 0)["x"]
    assert got["value"] == pytest.approx(np.mean([0.4, 0.6, 0.8, 1.0]))   # the middle half of 8 runs
    poi = A.probability_of_improvement({"x>y": (x, y), "y>x": (y, x)}, 200, 0)
    assert poi["x>y"]["value"] == pytest.approx(7 / 8 + 1 / 16)          # P(X > Y) + P(X = Y) / 2
    assert poi["y>x"]["value"] == pytest.approx(1 - poi["x>y"]["value"])
    prof = A.performance_profiles({"x": x}, np.array([0.0, 0.5, 1.0]), 200, 0)["x"]
    assert prof["profile"] == pytest.approx([7 / 8, 5 / 8, 0.0])


def test_the_probability_of_improvement_is_rliables_estimator():
    from rliable import metrics

    rng = np.random.default_rng(0)
    for n, m, tasks in [(5, 5, 1), (5, 5, 5), (3, 7, 2), (20, 20, 6)]:
        for _ in range(20):
            x = rng.integers(0, 11, (n, tasks)) / 10          # success rates over 10 episodes: many ties
            y = rng.integers(0, 11, (m, tasks)) / 10
            assert A.improvement(x, y) == pytest.approx(metrics.probability_of_improvement(x, y), abs=1e-12)
            assert A.improvement(x, x) == pytest.approx(0.5)


def _record(group, task, run, agent_success, ps="null", **labels):
    ov = (f"demo_index={run}", f"seed={run}", f"pretrain_seed={ps}")
    eps = {a: [{"success": s, "reward": 4.0 * s, "skill_steps": 0, "length": 10, "completed": [],
                "trace": {"policy": []}} for s in ss] for a, ss in agent_success.items()}
    job = J.Job(group, "finetune", ov, {"task": task, "run": run, **labels})
    return SimpleNamespace(job=job, run_id=f"{group}-{task}-{run}", result={"agents": {}, "alpha": {}}, episodes=eps,
                           wall_s=1.0, reused=False, commit="abc")


def test_a_declared_variant_heads_the_readme_block_from_its_own_evaluation_jobs(tmp_path):
    """paper.declared may name a rule of paper.variants: its cells come from the variant jobs
    (main_variants), and the block's row and probabilities of improvement are its."""
    cfg = load_config(["paper.tasks=[task1,task4]", "paper.runs=2", "paper.pretrainings=1", "paper.bootstrap.reps=50",
                       "paper.variants=[switch_vae_stall]", "paper.declared=switch_vae_stall"])
    recs = [_record("main", t, r, {"gcbc": [0, 0], "fist": [0, 0], "switch_vae": [1, 0], "switch_cls": [0, 0],
                                   "switch_oldvae": [0, 0], "replay": [0, 0]}) for t in ("task1", "task4") for r in range(2)]
    recs += [_record("main_variants", t, r, {"switch_vae_stall": [1, 1]}) for t in ("task1", "task4") for r in range(2)]
    for r in recs:
        for i, e in enumerate(r.episodes.get("switch_vae_stall", [])):
            e["switches"] = 3 * i + 2 * r.job.labels["run"]  # runs 0, 1: 0 and 3, then 2 and 5: a mean of 2.5
    res = build(cfg, recs, world="w", draws={}, sigma=None, task_names=lambda ts: [str(t) for t in ts])
    assert res["tables"]["policy_changes"]["task1"] == {"switch_vae": 0.0, "switch_cls": 0.0, "switch_oldvae": 0.0,
                                                        "switch_vae_stall": 2.5}
    from lit_switch.paper.document import document

    doc = document(cfg, res, recs, "make paper", 1.0, [], docs="")
    assert "| task1 | 0.0 | 0.0 | 0.0 | 2.5 |" in doc.split("## Changes of policy per episode")[1]
    assert res["protocol"]["declared"] == "switch_vae_stall"
    assert res["tables"]["table2"]["task1"]["switch_vae_stall"]["mean"] == 1.0
    text = "\n".join(headline.lines(res))
    assert "| declared: Switch (VAE, stall) | 100% [" in text
    assert "P(Switch (VAE, stall) > GCBC) = 1.00" in text


def test_results_json_holds_runs_means_intervals_and_aggregates_and_the_readme_block_reads_it(tmp_path):
    cfg = load_config(["paper.tasks=[task1,task4]", "paper.runs=3", "paper.pretrainings=1", "paper.bootstrap.reps=50",
                       "paper.declared=switch_vae"])
    recs = [_record("main", t, r, {"gcbc": [1, 0], "fist": [0, 0], "switch_vae": [1, 1], "switch_cls": [0, 1],
                                   "switch_oldvae": [0, 0], "replay": [0, 0]})
            for t in ("task1", "task4") for r in range(3)]
    res = build(cfg, recs, world="w", draws={}, sigma=None, task_names=lambda ts: [str(t) for t in ts])
    cell = res["tables"]["table2"]["task1"]["gcbc"]
    assert cell["mean"] == 0.5 and len(cell["runs"]) == 3 and cell["ci95"] == list(wilson(3, 6))  # 3 of 6 episodes
    assert cell["ci95_runs"] == list(wilson(3, 6))  # one pretraining: the two levels are one
    assert cell["runs"][1] == {"run": 1, "base": 0, "pretrain_seed": None, "demo": 1, "finetune_seed": 1,
                               "run_id": "main-task1-1", "success": 0.5, "reward": 2.0, "episodes": 2}
    assert list(res["tables"]["table4"]) == ["task4"] and res["tables"]["table3"] == {}
    agg = res["aggregates"]
    assert agg["best_switch"] == {"task1": "switch_vae", "task4": "switch_vae"}
    assert agg["iqm"]["switch_vae"]["value"] == 1.0 and agg["probability_of_improvement"]["switch_vae>fist"]["value"] == 1.0
    assert agg["probability_of_improvement_per_task"]["task4"]["switch_vae>gcbc"]["value"] == 1.0
    assert res["commit"] == "abc" and res["protocol"]["runs"] == 3
    assert matrix([res["tables"]["table2"], res["tables"]["table4"]], "gcbc").shape == (3, 2)
    readme = tmp_path / "README.md"
    readme.write_text(f"# x\n{headline.BEGIN}\nold\n{headline.END}\nafter\n")
    headline.write(readme, res)
    text = readme.read_text()
    assert "old" not in text and text.endswith(f"{headline.END}\nafter\n")
    assert "| declared: Switch (VAE) | 100% [61, 100] | 100% [61, 100] |" in text  # 6 of 6 episodes
    assert "| paper: GCBC | 70% | 0% |" in text and "main-task1" not in text  # no run ids in the README
    assert "Partial" not in text
    headline.write(readme, {**res, "missing": ["main/task=task1/run=3", "frozen/task=task1/run=3"]})
    assert "**Partial**: 2 jobs of the plan are not done yet" in readme.read_text()
    readme.write_text("no block\n")
    with pytest.raises(UserError, match="no '<!-- results:begin -->'"):
        headline.write(readme, res)
    # one block per world: the human world's table goes to its own block, the default's stays
    human_begin, human_end = headline.markers("results-human")
    readme.write_text(f"{headline.BEGIN}\nkept\n{headline.END}\n{human_begin}\nold\n{human_end}\n")
    headline.write(readme, res, "results-human")
    text = readme.read_text()
    assert text.startswith(f"{headline.BEGIN}\nkept\n{headline.END}\n{human_begin}\n| |") and "old" not in text


def test_a_readme_without_the_worlds_block_fails_before_any_job(tmp_path, monkeypatch):
    """paper.readme names a README without the block: the one-line error comes before any data or job."""
    import lit_switch.pipelines.paper as P

    monkeypatch.setattr(P, "load_dataset", lambda *a, **k: pytest.fail("the check must come before the data"))
    readme = tmp_path / "README.md"
    readme.write_text(f"{headline.BEGIN}\n{headline.END}\n")  # the default world's block only
    monkeypatch.setattr(P, "readme_of", lambda cfg, out: readme)
    with pytest.raises(UserError, match="no '<!-- results-human:begin -->' ... '<!-- results-human:end -->' block"):
        P.paper(["preset=human"])
    assert load_config(["preset=human"]).paper.readme_block == "results-human"
    assert load_config(["preset=default"]).paper.readme_block == "results"


def test_a_report_outside_the_project_or_outside_the_bases_leaves_the_readme_alone(tmp_path):
    from lit_switch.config import project_root
    from lit_switch.pipelines.paper import readme_of

    cfg = load_config(["preset=default"])
    assert readme_of(cfg, project_root() / "docs") == project_root().resolve() / "README.md"
    assert readme_of(cfg, tmp_path / "trial") is None          # paper.out=/tmp/...: a trial, not the repo's results
    assert readme_of(load_config(["preset=default", "paper.readme=null"]), project_root() / "docs") is None
    rerun = load_config(["preset=default", "paper.seed=1", "paper.out=docs/rerun-seed1"])
    # a base of paper.bases: the block is the pool's, whichever base ran; a folder outside them is a rerun
    assert readme_of(rerun, project_root() / "docs" / "rerun-seed1") == project_root().resolve() / "README.md"
    assert readme_of(rerun, project_root() / "docs" / "rerun-seed7") is None
    alone = load_config(["preset=default", "paper.bases=[]", "paper.seed=1"])
    assert readme_of(alone, project_root() / "docs") is None  # no bases named: base 0's alone is the headline
    assert readme_of(load_config(["preset=default", "paper.bases=[]"]), project_root() / "docs") is not None


def test_the_code_digest_follows_every_file_of_src_and_configs(tmp_path):
    from lit_switch.provenance import digest_of

    for d in ("src/pkg", "configs"):
        (tmp_path / d).mkdir(parents=True)
    (tmp_path / "src/pkg/a.py").write_text("x = 1\n")
    (tmp_path / "configs/base.yaml").write_text("seed: 0\n")
    first = digest_of(tmp_path)
    (tmp_path / "docs").mkdir()
    (tmp_path / "docs/x.md").write_text("docs do not count\n")
    (tmp_path / "src/pkg/__pycache__").mkdir()
    (tmp_path / "src/pkg/__pycache__/a.pyc").write_bytes(b"\0")
    assert digest_of(tmp_path) == first
    (tmp_path / "configs/base.yaml").write_text("seed: 1\n")
    assert digest_of(tmp_path) != first


def test_a_job_key_and_a_fine_tuning_key_hold_the_code_unless_reuse_is_any(mlflow_store, monkeypatch):
    from lit_switch.paper import runner
    from lit_switch.stages import finetune as F

    job = J.Job("main", "finetune", ("task=task1", "demos=1"))
    base = ["preset=smoke"]
    k = runner.job_key(base, job, "w")
    ft = F.finetune_key(load_config(base), "gcbc", "models:/x/1", "demo", "data")
    monkeypatch.setattr(runner, "code_digest", lambda: "other code")
    monkeypatch.setattr(F, "code_digest", lambda: "other code")
    assert runner.job_key(base, job, "w") != k
    assert F.finetune_key(load_config(base), "gcbc", "models:/x/1", "demo", "data") != ft
    anyk = runner.job_key([*base, "paper.reuse=any"], job, "w")
    monkeypatch.setattr(runner, "code_digest", lambda: "third code")
    assert runner.job_key([*base, "paper.reuse=any"], job, "w") == anyk


def test_reuse_any_finds_the_run_older_code_made_and_reuse_code_runs_it_again(mlflow_store, monkeypatch):
    """A job finished under ``reuse=code`` carries its code in its key; ``reuse=any`` must still find it
    after a code change (it recomputes the key with the run's own ``paper.code``), ``reuse=code`` must not."""
    from lit_switch.paper import runner
    from lit_switch.registry.store import client

    job = J.Job("main", "finetune", ("task=task1", "demos=1"), labels={"task": "task1", "run": 0})
    other = J.Job("main", "finetune", ("task=task2", "demos=1"), labels={"task": "task2", "run": 0})
    base, anyb = ["preset=smoke"], ["preset=smoke", "paper.reuse=any"]
    monkeypatch.setattr(runner, "code_digest", lambda: "old code")
    cfg, anycfg = runner.job_config(base, job), runner.job_config(anyb, job)
    c = client(cfg)

    def made(b, j):
        run = c.create_run(runner.experiments(cfg)[0])
        for k, v in {"paper.job": j.name, "paper.code": "old code", "paper.key": runner.job_key(b, j, "w")}.items():
            c.set_tag(run.info.run_id, k, v)
        c.set_terminated(run.info.run_id)
        return run.info.run_id

    strict, loose = made(base, job), made(anyb, other)
    assert runner.find_run(cfg, job, "w").info.run_id == strict
    twin = J.Job("demo_main", "finetune", job.overrides, labels={"task": "task1", "run": 0})  # same settings, other name
    assert runner.find_run(cfg, twin, "w").info.run_id == strict        # one job's run serves the other
    assert runner.find_run(anycfg, twin, "w").info.run_id == strict
    assert runner.find_run(runner.job_config(base, other), other, "w").info.run_id == loose  # same code
    monkeypatch.setattr(runner, "code_digest", lambda: "new code")
    assert runner.find_run(cfg, job, "w") is None                       # other code: run again
    assert runner.find_run(runner.job_config(base, other), other, "w") is None
    assert runner.find_run(anycfg, job, "w").info.run_id == strict      # reuse=any: the old code's run
    assert runner.find_run(runner.job_config(anyb, other), other, "w").info.run_id == loose
    assert runner.find_run(anycfg, job, "other world") is None          # but never another world's
    assert runner.find_run(runner.job_config([*anyb, "evaluate.max_steps=100"], job), job, "w") is None


def test_a_run_registers_under_aliases_of_its_own():
    from lit_switch.registry.aliases import finetuned_alias, pretrained_alias

    cfg = load_config(["protocol=test", "test_seed=1", "demo_index=3", "seed=1003", "pretrain_seed=1001"])
    assert finetuned_alias(cfg, "task1") == "task1-1demo-s1003-d3-t1-p1001"
    assert pretrained_alias(cfg) == "pretrained-p1001"
    assert finetuned_alias(load_config(), "task1") == "task1-1demo-s0" and pretrained_alias(load_config()) == "pretrained"
    assert pretrained_alias(load_config(["preset=smoke", "pretrain_seed=1", "dataset=ideal", "task=task2"])) == \
        "pretrained-p1-smoke-ideal-task2"


def test_a_bad_protocol_or_demo_index_is_one_line():
    from lit_switch.stages.resolve import check_settings

    with pytest.raises(UserError, match="protocol='final': use one of development, test"):
        check_settings(load_config(["protocol=final"]))
    with pytest.raises(UserError, match=r"demo_index=-1: give 0 or more"):
        check_settings(load_config(["demo_index=-1"]))


def test_rerun_stability_counts_cells_whose_means_lie_in_each_others_interval(tmp_path):
    import json

    from conftest import load_script

    def res(mean_gcbc, ci_gcbc):
        return {"tables": {"table2": {"task1": {"gcbc": {"mean": mean_gcbc, "ci95": ci_gcbc},
                                                "fist": {"mean": 0.5, "ci95": [0.3, 0.7]}}}, "table4": {}}}

    a, b = tmp_path / "a.json", tmp_path / "b.json"
    a.write_text(json.dumps(res(0.9, [0.8, 1.0])))
    b.write_text(json.dumps(res(0.5, [0.3, 0.85])))  # a's 0.9 lies outside b's interval
    mod = load_script("rerun_stability")
    assert mod.main([str(a), str(b)]) == 0
    assert mod.main([str(a), str(tmp_path / "missing.json")]) == 2
    from lit_switch.paper.compare import agreement

    got = agreement(json.loads(a.read_text()), json.loads(b.read_text()))
    assert got == {"cells": 2, "agree": 1, "share": 0.5, "disagree": ["table2/task1/gcbc"]}


def test_the_difference_criterion_holds_zero_only_where_two_reruns_differ_beyond_their_runs():
    from lit_switch.paper.compare import difference_agreement, difference_holds_zero

    assert difference_holds_zero([1.0, 0.9, 1.0, 1.0, 0.8], [0.9, 1.0, 1.0, 0.7, 1.0])
    assert not difference_holds_zero([1.0, 0.9, 1.0, 1.0, 0.9], [0.1, 0.0, 0.2, 0.0, 0.1])
    assert difference_holds_zero([0.0] * 5, [0.0] * 5)  # every run at 0 in both: the same

    def res(runs):
        return {"tables": {"table2": {"task1": {"gcbc": {"mean": 0, "ci95": [0, 1], "runs": [{"success": x} for x in runs]},
                                                "fist": {"mean": 0, "ci95": [0, 1]}}}, "table4": {}}}

    got = difference_agreement(res([1.0] * 5), res([0.0, 0.1, 0.0, 0.2, 0.0]))
    assert got == {"cells": 1, "agree": 0, "share": 0.0, "disagree": ["table2/task1/gcbc"]}  # fist has no runs: left out


def test_a_rerun_with_one_success_in_50_episodes_agrees_with_one_at_0_of_50():
    from lit_switch.paper.compare import agreement
    from lit_switch.paper.results import cell

    boot = SimpleNamespace(reps=2000, seed=0)

    def rerun(episodes_of_runs):
        recs = [_record("main", "task2", r, {"replay": eps}) for r, eps in enumerate(episodes_of_runs)]
        return {"tables": {"table2": {"task2": {"replay": cell(recs, "replay", boot)}}, "table4": {}}}

    zero = rerun([[0] * 10] * 5)
    one = rerun([[0] * 10] * 4 + [[1] + [0] * 9])                      # base B's replay on task2
    assert agreement(zero, one) == {"cells": 1, "agree": 1, "share": 1.0, "disagree": []}


def test_held_out_jobs_fill_their_tables_by_protocol_and_kind():
    cfg = load_config(["paper.tasks=[task1]", "paper.runs=2", "paper.pretrainings=1", "paper.bootstrap.reps=50",
                       "paper.heldout.protocols=[test,development]"])
    draws = {"test": {"in_play": [TARGET_TASKS["task2"]], "not_in_play": [("kettle", "microwave", "top burner", "hinge cabinet")]},
             "development": {"in_play": [], "not_in_play": [("light switch", "kettle", "microwave", "top burner")]}}
    jobs = J.heldout_jobs(cfg.paper, 0, draws)
    assert {(j.group, j.labels["task"], j.labels["where"]) for j in jobs} == {
        ("heldout", "MW-K-LS-SC", "in_play"), ("heldout", "K-MW-TB-HC", "not_in_play"),
        ("heldout_dev", "LS-K-MW-TB", "not_in_play")} and len(jobs) == 6
    assert all(J.option(j, "protocol") == ("test" if j.group == "heldout" else "development") for j in jobs)
    recs = [_record(j.group, j.labels["task"], j.labels["run"], {"gcbc": [1, 0], "fist": [0, 0], "switch_vae": [1, 1]},
                    where=j.labels["where"]) for j in jobs]
    res = build(cfg, recs, world="w", draws=draws, sigma=None, task_names=lambda ts: [str(t) for t in ts])
    T = res["tables"]
    assert list(T["heldout_in_play"]) == ["MW-K-LS-SC"] and list(T["heldout_not_in_play"]) == ["K-MW-TB-HC"]
    assert list(T["heldout_dev_not_in_play"]) == ["LS-K-MW-TB"] and T["heldout_dev_in_play"] == {}
    assert T["heldout_in_play"]["MW-K-LS-SC"]["switch_vae"]["mean"] == 1.0
    assert res["aggregates"]["heldout_probability_of_improvement"]["switch_vae>fist"]["value"] == 1.0
    assert "heldout_dev_iqm" in res["aggregates"]
    kind = res["aggregates"]["heldout_not_in_play_probability_of_improvement"]  # that kind's sequences alone
    assert kind["switch_vae>fist"]["value"] == 1.0 and kind["switch_vae>gcbc"]["value"] == 1.0
    assert "heldout_dev_not_in_play_iqm" in res["aggregates"] and "heldout_dev_in_play_iqm" not in res["aggregates"]
    assert res["heldout"]["test"] == {"in_play": ["MW-K-LS-SC"], "not_in_play": ["K-MW-TB-HC"]}
    dev = load_config(["paper.runs=2", "paper.pretrainings=1", "paper.heldout.protocols=[development]"])
    assert {j.group for j in J.heldout_jobs(dev.paper, 0, draws)} == {"heldout_dev"}  # no test sequence is read
    lacks = load_config(["paper.runs=2", "paper.pretrainings=1", "paper.heldout.where=[not_in_play]"])
    assert {j.labels["where"] for j in J.heldout_jobs(lacks.paper, 0, draws)} == {"not_in_play"}


def test_the_expert_check_of_a_held_out_sequence_runs_once_and_is_cached(tmp_path, monkeypatch):
    import lit_switch.kitchen.expert as expert
    from lit_switch.pipelines import paper as P

    calls = []

    def fake(seq, seed, **kw):
        calls.append((seq, seed))
        return SimpleNamespace(success=seq[0] != "hinge cabinet")

    monkeypatch.setattr(expert, "record_episode", fake)
    cfg = load_config([f"out={tmp_path}", "paper.heldout.check_episodes=2"])
    performs = P.expert_performs(cfg)
    assert performs(TARGET_TASKS["task1"]) and not performs(("hinge cabinet", "kettle", "microwave", "top burner"))
    assert len(calls) == 3  # the failing one stops at its first failure
    assert P.expert_performs(cfg)(TARGET_TASKS["task1"]) and len(calls) == 3  # read from heldout-check.json
    assert (tmp_path / "heldout-check.json").is_file()


def test_the_expert_check_of_a_held_out_sequence_runs_the_worlds_own_demonstrator(tmp_path, monkeypatch):
    """The check asks the demonstrator that records the world's test demos (the human one in a human
    world), and a default-world answer is never read for it."""
    import json

    import lit_switch.kitchen.expert as expert
    from lit_switch.kitchen.expert.style import Style
    from lit_switch.pipelines import paper as P

    styles = []

    def fake(seq, seed, style=None, **kw):
        styles.append(style)
        return SimpleNamespace(success=style.world == "default")  # the human demonstrator fails it

    monkeypatch.setattr(expert, "record_episode", fake)
    cfg = load_config([f"out={tmp_path}", "paper.heldout.check_episodes=2"])
    assert P.expert_performs(cfg)(TARGET_TASKS["task1"]) and styles == [Style(), Style()]  # no manifest: the default
    human = {"noise": 0.05, "labels": "executed", "grasp": "visible", "push": "approach", "world": "human",
             "world_version": 3}
    (tmp_path / "manifest.json").write_text(json.dumps({"spec": {"style": {"targets": human}}}))
    assert not P.expert_performs(cfg)(TARGET_TASKS["task1"]) and styles[-1] == Style(**human)
    tags = json.loads((tmp_path / "heldout-check.json").read_text())
    assert len(tags) == 2 and sorted(v["MW-K-BB-HC"] for v in tags.values()) == [False, True]


def test_the_measured_part_of_results_json_leaves_out_what_one_store_alone_fixes():
    from lit_switch.paper.document import measured_json

    res = {"commit": "abc", "tables": {"probe": {"task1": {"models": {"gcbc": "models:/lit-switch-gcbc/3"},
                                                        "run_id": "r1", "wall_s": 3.0, "success": 0.5}}}}
    # a version number is the order of registration, which side-by-side jobs do not fix
    assert measured_json(res) == {"tables": {"probe": {"task1": {"success": 0.5}}}}


def test_the_variants_evaluate_each_runs_fine_tuned_models_and_join_the_paper_rows():
    """paper.variants: one evaluate job per run of Tables 2/4 and the held-out sequences, on the
    fine-tuning job's own overrides with its agents replaced; its cells join the same rows."""
    from lit_switch.pipelines.paper import plan

    cfg = load_config(["preset=smoke"])
    assert list(cfg.paper.variants) == ["switch_cls_hyst", "switch_cls_dwell", "switch_rel"]
    draws = {"test": {"in_play": [("microwave", "kettle", "bottom burner", "light switch")], "not_in_play": []},
             "development": {}}
    jobs = {j.name: j for j in plan(cfg, draws)}
    fits = [j for j in jobs.values() if j.kind == "finetune" and j.group in ("main", "heldout")]
    assert fits
    for f in fits:
        v = jobs[f.name.replace(f.group, J.VARIANT_GROUPS[f.group], 1)]
        assert v.kind == "evaluate" and f.name in v.needs                      # reads the run's fine-tuned alias
        assert [o for o in v.overrides if not o.startswith("agents=")] == [o for o in f.overrides if not o.startswith("agents=")]
        assert "agents=[switch_cls_hyst,switch_cls_dwell,switch_rel]" in v.overrides
    assert not J.variant_jobs(load_config(["preset=smoke", "paper.variants=[]"]).paper, fits)
    with pytest.raises(UserError, match="unknown agent"):
        from lit_switch.pipelines.paper import _check
        _check(load_config(["preset=smoke", "paper.variants=[switch_nope]"]))

    cfg = load_config(["paper.tasks=[task1]", "paper.runs=2", "paper.pretrainings=1", "paper.bootstrap.reps=50"])
    recs = [_record("main", "task1", r, {"gcbc": [0, 0], "fist": [0, 1], "switch_vae": [1, 0]}) for r in range(2)]
    recs += [_record("main_variants", "task1", r, {"switch_rel": [1, 1]}) for r in range(2)]
    res = build(cfg, recs, world="w", draws={}, sigma=None, task_names=lambda ts: [str(t) for t in ts])
    row = res["tables"]["table2"]["task1"]
    assert set(row) == {"gcbc", "fist", "switch_vae", "switch_rel"} and row["switch_rel"]["mean"] == 1.0
    poi = res["aggregates"]["probability_of_improvement"]
    assert poi["switch_rel>gcbc"]["value"] == 1.0 and "switch_vae>gcbc" in poi
    assert res["aggregates"]["best_switch"] == {"task1": "switch_vae"}       # the paper's max stays over its three


def test_the_variant_columns_stand_only_in_the_tables_their_jobs_measure():
    """results.md: the variants beside the paper's rows in Table 2/4, not in the unseen orders' table."""
    from lit_switch.paper.document import document

    cfg = load_config(["paper.tasks=[task1]", "paper.unseen=[task2]", "paper.runs=1", "paper.pretrainings=1",
                       "paper.bootstrap.reps=50"])
    recs = [_record("main", "task1", 0, {"gcbc": [1], "switch_vae": [1]}),
            _record("main_variants", "task1", 0, {"switch_rel": [0]}),
            _record("unseen", "task2", 0, {"gcbc": [0]})]
    res = build(cfg, recs, world="w", draws={}, sigma=None, task_names=lambda ts: [str(t) for t in ts])
    text = document(cfg, res, recs, "make paper", 1.0, [])
    table2 = text.split("## Table 2")[1].split("\n## ")[0]
    unseen = text.split("## Unseen orders")[1].split("\n## ")[0]
    assert "Switch (relative scan)" in table2 and "| GCBC" in unseen and "Switch (relative scan)" not in unseen


def test_every_link_of_results_md_resolves_from_the_folder_it_is_written_to():
    """docs/results.md, docs/human/results.md, docs/human/base2/results.md and its development draw's
    (base2/dev) link the same guide pages, each from its own folder."""
    import re

    from lit_switch.config import project_root
    from lit_switch.paper.document import document
    from lit_switch.pipelines.paper import docs_from

    cfg = load_config(["paper.tasks=[task1]", "paper.runs=1", "paper.pretrainings=1", "paper.bootstrap.reps=50",
                       "paper.variants=[switch_rel]"])
    recs = [_record("main", "task1", 0, {"gcbc": [1], "switch_vae": [1]}),
            _record("main_variants", "task1", 0, {"switch_rel": [0]})]
    res = build(cfg, recs, world="w", draws={}, sigma=None, task_names=lambda ts: [str(t) for t in ts])
    res["world_standing"] = {"name": "human", "version": 3, "missed": ["route_modes"], "accepted": ["route_modes"]}
    human = project_root() / "docs" / "human"
    for folder in (project_root() / "docs", human, human / "base2", human / "base2" / "dev"):
        text = document(cfg, res, recs, "make paper", 1.0, [], docs=docs_from(folder))
        links = [t.split("#")[0] for t in re.findall(r"\]\(([^)]+)\)", text) if not t.startswith(("http", "img/"))]
        assert len(links) >= 4 and all((folder / t).exists() for t in links), (folder, links)
