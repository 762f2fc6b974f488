"""The terminal: library chatter off by default and on with --verbose; an error is one line, its
traceback only with --debug; the global flags may stand anywhere on the line."""

from __future__ import annotations

import os
import subprocess
import sys

from lit_switch.cli import split_flags

CHATTER = ("GPU available", "TPU available", "Tip:", "AdroitHand", "already exists. Creating a new version")


def _cli(args, cwd, env_extra=None):
    env = {**os.environ, **(env_extra or {})}
    env.pop("LIT_SWITCH_VERBOSE", None)
    return subprocess.run([sys.executable, "-m", "lit_switch.cli", *args], cwd=cwd, env=env, capture_output=True,
                          text=True, timeout=300)


def test_global_flags_are_taken_from_anywhere_on_the_line():
    assert split_flags(["finetune", "--verbose", "task=task1", "--debug"]) == (["finetune", "task=task1"], True, True)
    assert split_flags(["evaluate", "seeds=2"]) == (["evaluate", "seeds=2"], False, False)


def test_pretrain_is_quiet_by_default_and_chatty_with_verbose(mlflow_store, fake_dataset, tmp_path):
    args = ["pretrain", "preset=smoke", f"out={fake_dataset}", "components=[gcbc]", "gcbc.max_steps=2",
            "trainer.progress_bar=false"]
    quiet = _cli(args, tmp_path)
    assert quiet.returncode == 0, quiet.stderr
    out = quiet.stdout + quiet.stderr
    assert not [c for c in CHATTER if c in out], out
    assert "gcbc: trained 2 steps" in out
    loud = _cli([*args, "--verbose"], tmp_path)
    assert loud.returncode == 0 and "GPU available" in loud.stdout + loud.stderr


def test_an_error_is_one_line_and_debug_shows_the_traceback(tmp_path):
    plain = _cli(["evaluate", "task=task9"], tmp_path)
    assert plain.returncode == 2
    assert plain.stderr.strip().splitlines() == [
        "lit-switch: error: unknown target task 'task9': use task1..task5 or a sequence such as MW-BB-TB-SC"]
    debug = _cli(["evaluate", "task=task9", "--debug"], tmp_path)
    assert debug.returncode != 0 and "Traceback" in debug.stderr


def test_a_bar_written_to_a_file_prints_lines_not_redraws():
    import io

    from lit_switch.terminal import LineBar, progress_bar

    t = [0.0]
    buf = io.StringIO()
    bar = LineBar(100, "recording demos", "demo", stream=buf, clock=lambda: t[0])
    for _ in range(100):
        t[0] += 1.0
        bar.update(1)
        bar.set_postfix_str("2 rejected")
    bar.close()
    lines = buf.getvalue().splitlines()
    assert "\r" not in buf.getvalue() and len(lines) == 4  # at 30%, 60% and 90% (30 s apart), and the end
    assert lines[0] == "recording demos: 30/100 demo (30%), 0.5 min elapsed, ETA 1.2 min, 2 rejected"
    assert lines[-1] == "recording demos: 100/100 demo (100%), 1.7 min elapsed, 2 rejected"
    assert isinstance(progress_bar(10, "x", stream=io.StringIO()), LineBar)  # not a terminal
