"""Rollout videos: frames rendered from the kept states with their caption, an MP4 and a still
logged to the evaluation run with video=1, and nothing kept when video=0 (the default); the
training curves and the success chart logged as images."""

from __future__ import annotations

import ctypes.util
import os

import numpy as np
import pytest

from lit_switch.evaluation.video import caption
from lit_switch.stages.resolve import evaluate_spec

needs_gl = pytest.mark.skipif(not ctypes.util.find_library("OSMesa") and "MUJOCO_GL" not in os.environ,
                              reason="offscreen rendering needs Debian's libosmesa6 (or MUJOCO_GL=egl on a GPU)")


def test_caption_names_step_policy_and_subtasks_done():
    assert caption(7, ["microwave", "kettle"], "gcbc") == "step 7  policy gcbc  done: microwave, kettle"
    assert caption(0, [], "skill") == "step 0  policy skill  done: -"


def test_no_video_by_default_but_curves_and_the_success_chart_are_logged_as_images(pretrained):
    from lit_switch.pipelines.evaluate import evaluate
    from lit_switch.registry.store import client

    cfg = pretrained("agents=[replay,gcbc]", "demos=0")
    res = evaluate(evaluate_spec(cfg))
    c = client(cfg)
    assert "videos" not in res
    assert {a.path for a in c.list_artifacts(res["run_id"], "evaluation")} >= {"evaluation/success.png"}
    assert not c.list_artifacts(res["run_id"], "evaluation/videos")
    pre = c.search_runs([c.get_experiment_by_name("lit-switch-pretrain").experiment_id], "tags.component = 'gcbc'")
    assert "curves.png" in {a.path for a in c.list_artifacts(pre[0].info.run_id)}


@needs_gl
def test_video_one_renders_an_mp4_and_a_still_into_the_evaluation_run(pretrained):
    from lit_switch.pipelines.evaluate import evaluate
    from lit_switch.registry.store import client

    cfg = pretrained("agents=[gcbc]", "demos=0", "video=1", "evaluate.max_steps=3", "evaluate.video_size=[64,48]")
    res = evaluate(evaluate_spec(cfg))
    assert len(res["videos"]) == 1 and res["videos"][0].endswith(".mp4")
    names = {a.path for a in client(cfg).list_artifacts(res["run_id"], "evaluation/videos")}
    mp4 = next(n for n in names if n.endswith(".mp4"))
    assert mp4.replace(".mp4", ".png") in names
    local = client(cfg).download_artifacts(res["run_id"], mp4)
    import imageio.v2 as imageio

    frames = [f for f in imageio.get_reader(local)]
    assert len(frames) == 4 and frames[0].shape[:2] == (48, 64)  # 3 steps: 4 states
    assert np.std(frames[-1]) > 5  # a rendered scene, not a blank frame


def test_a_renderer_that_cannot_start_is_one_user_error_and_leaves_no_destructor_traceback(monkeypatch):
    """Without libosmesa6 MuJoCo's Renderer fails half-built and its __del__ raised at garbage
    collection ("Exception ignored in: <function Renderer.__del__ ...>" after our one line). The
    failure is simulated where the real one happens (the GL render context), so this runs with
    or without a GL library."""
    import gc
    import sys

    import mujoco

    from lit_switch.errors import UserError
    from lit_switch.evaluation import video

    def no_gl(*args, **kwargs):
        raise mujoco.FatalError("an OpenGL platform library has not been loaded into this process (simulated)")

    unraisable = []
    monkeypatch.setattr(mujoco._render, "MjrContext", no_gl)
    monkeypatch.setattr(sys, "unraisablehook", unraisable.append)
    with pytest.raises(UserError, match="libosmesa6"):
        video._renderer(64, 48)
    gc.collect()
    assert [str(u.exc_value) for u in unraisable] == []
