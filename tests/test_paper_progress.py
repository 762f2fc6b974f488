"""make paper's driver display (paper.progress) and the jobs' log files (paper.joblog): a fake clock,
fake records, real file descriptors; no Ray."""

import io
import os
import subprocess
import sys
from types import SimpleNamespace

from lit_switch.config import load_config, project_root
from lit_switch.paper.joblog import captured, log_path, tail
from lit_switch.paper.progress import Progress, summary


class Clock:
    def __init__(self):
        self.t = 0.0

    def __call__(self):
        return self.t


def test_without_a_terminal_one_line_per_job_and_the_eta_from_what_ran():
    clock, lines = Clock(), []
    p = Progress({"a": 60.0, "b": 60.0, "c": 120.0, "d": 60.0}, tty=False, say=lines.append, heartbeat_s=120, clock=clock)
    p.finish("a", "reused run r1", reused=True)  # reused: no rate yet
    assert lines[-1] == "paper: [1/4] a: reused run r1; 20% of the estimate, ETA –"
    p.start("b")
    clock.t = 30.0
    p.finish("b", "ran in 30.0 s on node n (run r2)", reused=False)  # 60 s of estimate in 30 s of wall: ratio 0.5
    assert p.eta_s() == 90.0  # (120 + 60) x 0.5 on the one worker measured
    assert lines[-1].startswith("paper: [2/4] b: ran in 30.0 s on node n (run r2); 40% of the estimate, ETA 1.5 min")
    p.start("c")
    clock.t = 130.0
    p.tick()  # c has used more than its 60 s: nothing left of it, d's 30 s
    assert lines[-1] == "paper: 2.2 min elapsed, 2/4 jobs, 40% of the estimate, ETA 0.5 min; running: c"
    n = len(lines)
    clock.t = 140.0
    p.tick()  # less than a heartbeat since the last
    assert len(lines) == n
    p.add("d", 99.0)  # already known: its estimate stays
    p.add("e", 60.0)
    assert p.total == 360.0 and len(p.est) == 5
    p.fail("c", "/x/c.log", [f"line {i}" for i in range(30)])
    assert lines[-21] == "paper: job c failed; its log: /x/c.log" and lines[-1] == "  | line 29" and lines[-20] == "  | line 10"


def test_the_eta_weighs_each_group_by_its_own_measured_ratio_over_the_workers_measured():
    clock = Clock()
    est = {"pretrain/a": 100.0, "pretrain/b": 100.0, "main/1": 10.0, "main/2": 10.0, "main/3": 10.0, "frozen/1": 10.0}
    p = Progress(est, tty=False, say=lambda _: None, clock=clock)
    assert p.eta_s() is None
    p.start("pretrain/a"), p.start("pretrain/b")
    clock.t = 200.0
    p.finish("pretrain/a", "ran", reused=False, wall_s=200.0)  # twice its estimate, beside another job: 2 workers
    assert p.eta_s() == (4 * 10 * 2.0) / 2                    # b has used its 200 s; the groups not seen at 2x
    p.finish("pretrain/b", "ran", reused=False, wall_s=200.0)
    p.start("main/1"), p.start("main/2")
    clock.t = 205.0
    p.finish("main/1", "ran", reused=False, wall_s=5.0)        # the main group at 0.5, whatever pretraining's 2
    workers = (405.0 + 5.0) / 205.0                              # job-seconds measured (and running) over the elapsed
    assert abs(p.eta_s() - (0.0 + 5.0 + 10 * (405 / 210)) / workers) < 1e-9  # main/2: used its 5 s; frozen: the overall 405/210


def test_the_workers_are_measured_from_the_first_start_not_from_the_store_look_ups_before_it():
    clock = Clock()
    p = Progress({"a": 60.0, "b": 60.0, "c": 60.0, "d": 60.0}, tty=False, say=lambda _: None, clock=clock)
    p.finish("d", "reused run r0", reused=True)
    clock.t = 60.0  # a minute of look-ups in the store, no job running
    p.start("a"), p.start("b")
    clock.t = 90.0
    p.finish("a", "ran", reused=False, wall_s=30.0)  # ratio 0.5; b has used its 30 s; c: 30 s on the 2 workers
    assert p.eta_s() == 15.0
    q = Progress({"a": 60.0, "b": 60.0}, tty=False, say=lambda _: None, clock=clock)
    q.start("a")  # seen starting late (the driver was still looking jobs up): its own wall is longer
    clock.t += 1.0
    q.finish("a", "ran", reused=False, wall_s=30.0)  # 30 job-seconds in 1 s would be 30 workers: one was seen
    assert q.peak == 1 and q.eta_s() == 30.0


def test_a_groups_kinds_keep_their_own_ratios_and_a_resumed_job_sets_none():
    # base 2's Table 1 rerun: two pretrainings resumed from their checkpoints (8 min of 24 each)
    # while a third ran from scratch; the resumed walls had the group's ratio at a third, and
    # the display said 0.7 min with the fresh 24-min pretraining half done
    clock = Clock()
    pre = [f"table1/task=task{i}/dataset=ideal" for i in (1, 2, 3)]
    evals = [f"table1/task=task{i}/dataset=ideal/demos=0/run=0" for i in (1, 2, 3)]
    kinds = {**dict.fromkeys(pre, "pretrain"), **dict.fromkeys(evals, "evaluate"), "main/1": "finetune"}
    p = Progress({**dict.fromkeys(pre, 1440.0), **dict.fromkeys(evals, 60.0), "main/1": 100.0}, kinds=kinds,
                 tty=False, say=lambda _: None, clock=clock)
    for n in pre:
        p.start(n)
    clock.t = 480.0
    p.finish(pre[0], "ran", reused=False, wall_s=480.0, resumed=True)
    p.finish(pre[1], "ran", reused=False, wall_s=480.0, resumed=True)
    p.start(evals[0])
    clock.t = 510.0
    p.finish(evals[0], "ran", reused=False, wall_s=30.0)  # evaluations at 0.5; no pretraining measured
    assert p.measured == {("table1", "evaluate"): [30.0, 60.0]}
    # left: task3's pretraining at the overall 0.5 less its 510 s, nothing, 2 evaluations at 0.5, main at 0.5
    left = max(1440 * 0.5 - 510, 0.0) + 2 * 30.0 + 50.0
    workers = min((960.0 + 30.0 + 510.0) / 510.0, 3)
    assert abs(p.eta_s() - left / workers) < 1e-9
    p.finish(pre[2], "ran", reused=False, wall_s=1440.0)  # at its estimate: the pretrain kind at 1.0
    p.start("main/1")
    assert p._ratio()("main/1") == (30 + 1440) / (60 + 1440)  # no finetune measured: every job's
    q = Progress({"pretrain/a": 100.0, "table1/x": 100.0}, kinds={"pretrain/a": "pretrain", "table1/x": "pretrain"},
                 tty=False, say=lambda _: None, clock=clock)
    q.finish("pretrain/a", "ran", reused=False, wall_s=200.0)
    assert q._ratio()("table1/x") == 2.0  # its group has none of its kind yet: its kind's, from another group


def test_on_a_terminal_one_bar_redraws_in_place():
    buf = io.StringIO()
    p = Progress({"a": 1.0, "b": 1.0}, tty=True, stream=buf, clock=Clock())
    p.start("a")
    p.finish("a", "ran", reused=False)
    p.close()
    out = buf.getvalue()
    assert "paper" in out and "1/2 jobs" in out and "\r" in out and "[1/2] a" not in out


def test_the_summary_counts_jobs_and_job_minutes_per_group():
    def rec(name, group, wall, reused):
        return SimpleNamespace(job=SimpleNamespace(name=name, group=group), wall_s=wall, reused=reused)

    recs = [rec("m1", "main", 120.0, False), rec("m2", "main", 60.0, False), rec("f1", "frozen", 30.0, True)]
    got = summary(recs, {"m1": 60.0, "m2": 60.0, "f1": 30.0}, 600.0, failed=1)
    assert got[0] == "paper: 3 jobs: 2 ran, 1 reused, 1 failed; 10.0 min wall, 3.0 job-minutes against 2.0 estimated (1.50)"
    assert got[1:] == ["paper:   main: 3.0 job-min against 2.0 estimated (1.50)"]


def test_a_jobs_output_at_the_descriptor_level_goes_to_its_log_and_nowhere_else(tmp_path, capfd):
    path = log_path(tmp_path / "logs", "main/task=task1/run=0")
    assert path.name == "main__task=task1__run=0.log"
    print("before")
    with captured(path):
        print("from python")
        os.write(2, b"from C on fd 2\n")
        sys.stderr.write("progress 1\rprogress 2\n")
        subprocess.run([sys.executable, "-c", "print('from a child process')"], check=True)
    print("after")
    out, err = capfd.readouterr()
    assert "from python" not in out + err and out == "before\nafter\n"
    text = path.read_text()
    for line in ("from python", "from C on fd 2", "from a child process"):
        assert line in text
    assert tail(path, 2) == ["progress 2", "from a child process"] and tail(tmp_path / "none.log") == []


def test_a_smoke_paper_writes_no_tracked_file():
    """make paper PRESET=smoke: its results, figures and logs go where git ignores them, and no README block."""
    cfg = load_config(["preset=smoke"])
    assert cfg.paper.readme is None and not cfg.paper.bases
    out = str(cfg.paper.out)
    for rel in (f"{out}/results.md", f"{out}/results.json", f"{out}/img/success.png", f"{cfg.paper.logs}/smoke/base0/x.log"):
        assert subprocess.run(["git", "check-ignore", "-q", rel], cwd=project_root()).returncode == 0, rel
    tracked = subprocess.run(["git", "ls-files", out], cwd=project_root(), capture_output=True, text=True).stdout
    assert tracked == ""
