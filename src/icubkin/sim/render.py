"""Offscreen pictures: a PNG of a pose, a GIF of a logged run (Pillow writes both)."""

from __future__ import annotations

from pathlib import Path

import numpy as np

__all__ = ["render_log", "render_pose", "save_gif", "save_png"]


def save_png(image: np.ndarray, path) -> Path:
    """Write an RGB image (H, W, 3) uint8 as PNG."""
    from PIL import Image

    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    Image.fromarray(np.asarray(image, dtype=np.uint8)).save(path)
    return path


def save_gif(frames, path, fps: float = 15.0) -> Path:
    """Write RGB frames (each (H, W, 3) uint8) as a looping GIF (Pillow; 128 colours per frame)."""
    from PIL import Image

    frames = [
        Image.fromarray(np.asarray(f, dtype=np.uint8)).quantize(128, method=Image.Quantize.FASTOCTREE) for f in frames
    ]
    if not frames:
        raise ValueError("no frames to write")
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    frames[0].save(
        path, save_all=True, append_images=frames[1:], duration=round(1000.0 / fps), loop=0, optimize=True, disposal=1
    )
    return path


def render_pose(
    sim, q=None, path=None, *, camera: str = "front", width: int = 640, height: int = 480, markers=()
) -> np.ndarray:
    """Render ``sim`` at ``q`` (default: as it is); write a PNG when ``path`` is given."""
    if q is not None:
        sim.set_q_kinematic(q)
    img = sim.render(camera, width, height, markers)
    if path is not None:
        save_png(img, path)
    return img


def render_log(
    sim,
    log,
    path=None,
    *,
    camera: str = "front",
    width: int = 480,
    height: int = 360,
    fps: float = 12.0,
    speed: float = 2.0,
    markers=(),
    trace: str | None = None,
    shadows: bool = False,
) -> list[np.ndarray]:
    """Replay a :class:`~icubkin.sim.SimLog` (its MuJoCo states) into frames; a GIF when ``path`` is given.

    ``speed``: simulated seconds per second of animation. ``trace``: a logged tip whose path so far
    is drawn as small dots. Shadows are off by default (three times faster in software).
    """
    t = np.asarray(log.t)
    stamps = np.arange(t[0], t[-1] + 1e-9, speed / fps)
    rows = np.searchsorted(t, stamps).clip(0, len(t) - 1)
    saved = (sim.data.qpos.copy(), sim.data.qvel.copy())
    frames = []
    try:
        for r in rows:
            sim.data.qpos[:] = log.qpos[r]
            sim.mujoco.mj_kinematics(sim.model, sim.data)
            extra = list(markers)
            if trace is not None:
                extra += [(p, (0.1, 0.35, 0.9, 1.0), 0.004) for p in log.tips[trace][: r + 1 : 25, :3, 3]]
            frames.append(sim.render(camera, width, height, extra, shadows))
    finally:
        sim.data.qpos[:], sim.data.qvel[:] = saved
        sim.mujoco.mj_forward(sim.model, sim.data)
    if path is not None:
        save_gif(frames, path, fps)
    return frames
