"""Rollout videos: an evaluated episode rendered offscreen to MP4, one frame per env step.

The positions view of an observation (robot qpos 9 + object qpos 21) is the whole of
FrankaKitchen-v1's qpos (nq = 30), so an episode is rendered after the fact from the states the
rollout kept: no renderer in the env workers, and nothing to pay when videos are off. Each frame
shows the step, the subtasks done so far and the policy that acted (skill / gcbc / ...).
MuJoCo renders with ``MUJOCO_GL=osmesa`` on a CPU (Debian's ``libosmesa6``; set by
``kitchen.env`` where the library exists) or ``egl`` on a GPU machine.
"""

from __future__ import annotations

import functools
from pathlib import Path

import numpy as np

from lit_switch.errors import UserError

CAMERA = {"distance": 2.2, "azimuth": 70.0, "elevation": -35.0, "lookat": (-0.2, 0.5, 2.0)}  # the env's default view
FPS = 12  # the env acts at 12.5 Hz (frame_skip 40 x 2 ms)


@functools.cache
def _kitchen_model():
    """FrankaKitchen-v1's MjModel, built once per process (the env stays alive: it owns the model)."""
    from lit_switch.kitchen.env import make_env

    env = make_env(["microwave"])
    return env, env.unwrapped.model


def _open_renderer(mujoco, model, width: int, height: int):
    """``mujoco.Renderer(model, height, width)``, released again if it fails half-built.

    Without a GL library the render context fails inside ``Renderer.__init__``, after a GL
    context may have been made and before ``_mjr_context`` exists; the half-built object's
    ``__del__`` (``close()``) then raised AttributeError at garbage collection, printed as
    "Exception ignored in: <function Renderer.__del__ ...>" under our one-line error. So the two
    attributes ``close()`` reads are set before ``__init__`` runs, and ``close()`` frees what it made.
    """
    renderer = mujoco.Renderer.__new__(mujoco.Renderer)
    renderer._gl_context = renderer._mjr_context = None  # mujoco 3.3 renderer.py: all that close() reads
    try:
        renderer.__init__(model, height=height, width=width)
    except BaseException:
        renderer.close()
        raise
    return renderer


def _renderer(width: int, height: int):
    try:
        import mujoco

        _, model = _kitchen_model()
        renderer = _open_renderer(mujoco, model, width, height)
    except Exception as e:  # no GL backend: say which library to install
        raise UserError(f"cannot render offscreen ({type(e).__name__}: {str(e).splitlines()[0] if str(e) else ''}): "
                        "install Debian's libosmesa6 (CPU) or set MUJOCO_GL=egl on a GPU machine") from None
    cam = mujoco.MjvCamera()
    cam.distance, cam.azimuth, cam.elevation = CAMERA["distance"], CAMERA["azimuth"], CAMERA["elevation"]
    cam.lookat[:] = CAMERA["lookat"]
    return model, mujoco.MjData(model), renderer, cam


def caption(step: int, done: list[str], policy: str) -> str:
    return f"step {step}  policy {policy}  done: {', '.join(done) if done else '-'}"


def render_frames(positions: np.ndarray, episode: dict, width: int = 320, height: int = 240):
    """Frames (T, H, W, 3) uint8 of the qpos rows ``positions`` (T, 30), captioned from ``episode``."""
    import mujoco
    from PIL import Image, ImageDraw

    model, data, renderer, cam = _renderer(width, height)
    if positions.shape[1] != model.nq:
        raise UserError(f"video needs the positions view ({model.nq} values per state), got {positions.shape[1]}")
    policy = episode["trace"]["policy"]
    done_at = sorted((int(t), s) for s, t in episode["completed"])
    frames = []
    try:
        for t, q in enumerate(positions):
            data.qpos[:] = q
            mujoco.mj_forward(model, data)
            renderer.update_scene(data, camera=cam)
            img = Image.fromarray(renderer.render())
            draw = ImageDraw.Draw(img)
            done = [s for at, s in done_at if at < t]
            draw.rectangle([0, 0, width, 14], fill=(0, 0, 0))
            draw.text((3, 1), caption(t, done, policy[t] if t < len(policy) else "-"), fill=(255, 255, 255))
            frames.append(np.asarray(img))
    finally:
        renderer.close()
    return np.stack(frames)


def write_mp4(frames: np.ndarray, path: Path, fps: int = FPS) -> Path:
    """``frames`` to an H.264 MP4 at ``path`` (imageio-ffmpeg's bundled ffmpeg); returns the path."""
    import imageio.v2 as imageio

    path.parent.mkdir(parents=True, exist_ok=True)
    with imageio.get_writer(path, fps=fps, codec="libx264", macro_block_size=8, quality=7) as w:
        for f in frames:
            w.append_data(f)
    return path
