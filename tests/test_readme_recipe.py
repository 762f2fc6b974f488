"""The README's "use your own data" block, run as printed on small files in the D4RL and the Minari
kitchen layouts: `data stats`, `pretrain`, `finetune` and `evaluate`, each through the CLI.

The block's `PLAY=` / `DEMO=` lines are replaced by the small files (the Minari case by the ids
the README names, under ``MINARI_DATASETS_PATH``); every command but `data stats` gets
``preset=smoke`` and a few-step evaluation appended, so the whole recipe runs in seconds.
"""

from __future__ import annotations

import json
import re
import shlex
import warnings
from pathlib import Path

import h5py
import numpy as np
import pytest

from lit_switch.cli import main
from lit_switch.kitchen.tasks import (
    OBS_ELEMENT_GOALS,
    OBS_ELEMENT_INDICES,
    SUBTASKS,
    parse_sequence,
)

ROOT = Path(__file__).resolve().parents[1]
SMOKE = ["preset=smoke", "workers=1", "seeds=1", "evaluate.max_steps=5", "evaluate.workers=1", "trainer.progress_bar=false"]
# play: 8 demos over 4 sets that hold every subtask; each subtask done at rows 25, 50, 75, 100
PLAY_SETS = [("MW", "K", "BB", "LS"), ("MW", "BB", "TB", "SC"), ("K", "LS", "SC", "HC"), ("BB", "TB", "LS", "HC")]
ROWS = 130


def readme_lines() -> list[str]:
    """The lines of the README's "Use your own data" block, as printed."""
    text = (ROOT / "README.md").read_text()
    section = text.split("## Use your own data", 1)[1].split("\n## ", 1)[0]
    (body,) = re.findall(r"```sh\n(.*?)```", section, flags=re.S)
    return [line for line in body.splitlines() if line.strip()]


def readme_block() -> list[str]:
    """The block's commands, one per line, comments dropped."""
    return [re.sub(r"\s+#.*$", "", line).strip() for line in readme_lines()]


def object_rows(short: tuple[str, ...], rng) -> np.ndarray:
    """(ROWS, 21) object qpos whose subtasks reach their goals one after another, in ``short``'s order."""
    tasks = parse_sequence("-".join(short))
    obj = np.zeros((ROWS, 21)) + rng.normal(scale=0.01, size=(ROWS, 21))
    for k, task in enumerate(tasks):
        idx = np.asarray(OBS_ELEMENT_INDICES[task]) - 9
        done = 25 * (k + 1)
        ramp = np.clip((np.arange(ROWS) - (done - 12)) / 12.0, 0, 1)[:, None]   # at the goal from row `done`
        obj[:, idx] = ramp * np.asarray(OBS_ELEMENT_GOALS[task])
    return obj


def demos(sets, seed: int) -> list[tuple[np.ndarray, np.ndarray, np.ndarray]]:
    """[(robot qpos (ROWS, 9), object qpos (ROWS, 21), actions (ROWS, 9))], two demos per set."""
    rng = np.random.default_rng(seed)
    out = []
    for short in sets:
        for _ in range(2):
            robot = np.cumsum(rng.normal(scale=0.02, size=(ROWS, 9)), axis=0)
            out.append((robot, object_rows(short, rng), rng.uniform(-1, 1, (ROWS, 9))))
    return out


def write_d4rl(path: Path, data) -> Path:
    """A D4RL kitchen hdf5: flat (N, 60) observations = robot qpos, object qpos, a constant goal block."""
    obs = np.concatenate([np.hstack([r, o, np.full((ROWS, 30), 0.5)]) for r, o, _ in data]).astype(np.float32)
    ends = np.zeros(len(obs), np.float32)
    ends[np.arange(1, len(data) + 1) * ROWS - 1] = 1
    with h5py.File(path, "w") as f:
        f["observations"] = obs
        f["actions"] = np.concatenate([a for _, _, a in data]).astype(np.float32)
        f["rewards"] = np.zeros(len(obs), np.float32)
        f["terminals"] = ends
        f["timeouts"] = np.zeros(len(obs), bool)
    return path


def write_minari(dataset_id: str, data) -> None:
    """A Minari dataset in the released ``D4RL/kitchen/*-v2`` layout: dict observations (the 59-d
    FrankaKitchen-v1 observation, achieved / desired goals), under ``MINARI_DATASETS_PATH``."""
    import gymnasium as gym
    import minari
    from minari.data_collector import EpisodeBuffer

    box = lambda k: gym.spaces.Box(-np.inf, np.inf, (k,), np.float64)  # noqa: E731
    goals = {t: box(len(OBS_ELEMENT_GOALS[t])) for t in SUBTASKS}
    space = gym.spaces.Dict({"observation": box(59), "achieved_goal": gym.spaces.Dict(goals),
                             "desired_goal": gym.spaces.Dict(goals)})
    buffers = []
    for i, (robot, obj, actions) in enumerate(data):
        obs = np.zeros((ROWS, 59))
        obs[:, 0:9], obs[:, 18:39] = robot, obj
        g = {t: np.tile(OBS_ELEMENT_GOALS[t], (ROWS, 1)) for t in SUBTASKS}
        buffers.append(EpisodeBuffer(
            id=i, observations={"observation": obs, "achieved_goal": g, "desired_goal": g},
            actions=actions[:-1], rewards=np.zeros(ROWS - 1), terminations=np.zeros(ROWS - 1, bool),
            truncations=np.eye(ROWS - 1, dtype=bool)[-1]))
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        minari.create_dataset_from_buffers(dataset_id=dataset_id, buffer=buffers, env=None, observation_space=space,
                                           action_space=gym.spaces.Box(-1, 1, (9,), np.float32))


def test_the_block_runs_stats_pretrain_finetune_evaluate():
    cmds = readme_block()
    assert cmds[0] == "source .venv/bin/activate"
    assert [c.split("=")[0] for c in cmds[1:3]] == ["PLAY", "DEMO"]
    assert [" ".join(shlex.split(c)[:2]) for c in cmds[3:]] == [
        "lit-switch data", "lit-switch pretrain", "lit-switch finetune", "lit-switch evaluate"]


@pytest.mark.parametrize("layout", ["d4rl", "minari"])
def test_the_readme_recipe_runs_on_files_in_the_real_layouts(layout, mlflow_store, monkeypatch, capsys):
    play, demo = demos(PLAY_SETS, seed=0), demos([("MW", "K", "BB", "LS")], seed=1)
    cmds = readme_block()
    if layout == "d4rl":
        values = {"PLAY": str(write_d4rl(mlflow_store / "kitchen_mixed-v0.hdf5", play)),
                  "DEMO": str(write_d4rl(mlflow_store / "kitchen_complete-v0.hdf5", demo))}
    else:
        monkeypatch.setenv("MINARI_DATASETS_PATH", str(mlflow_store / "minari"))
        values = dict(re.findall(r"# or (\w+)=(\S+)", "\n".join(readme_lines())))  # the ids its comments name
        assert sorted(values) == ["DEMO", "PLAY"], values
        write_minari(values["PLAY"], play)
        write_minari(values["DEMO"], demo)
    outs = []
    for cmd in cmds[3:]:
        argv = shlex.split(re.sub(r"\$(\w+)", lambda m: values[m.group(1)], cmd))[1:]
        if argv[0] != "data":  # the overrides go before the flags (--json)
            flags = [a for a in argv if a.startswith("--")]
            argv = [*(a for a in argv if not a.startswith("--")), *SMOKE, *flags]
        assert main(argv) == 0, (cmd, capsys.readouterr().err)
        outs.append(capsys.readouterr().out)
    assert "microwave" in outs[0]                                       # data stats described the play data
    result = json.loads(outs[-1].strip().splitlines()[-1])             # evaluate --json: its last line
    assert result["task"] == "MW-K-BB-LS" and result["seeds"] == 1 and result["agents"]
