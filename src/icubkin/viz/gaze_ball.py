"""The viewer's gaze ball (``icubkin view --version v2 --gaze``): drag a ball, the iCub looks at it.

A draggable red ball in the viewer's scene (the robot's root frame, metres); each move solves
:func:`icubkin.gaze.look_at` from the shown configuration (neck and eyes only; the torso and arms
keep their values) and shows the answer, with the fixation point as a small dot and the two eyes'
optical axes as lines to it. The panel says whether the ball is fixated (within 1 mm) or, if it is
out of reach, how far the best effort is. Needs a model with iKin's eye chains (``v1``, ``v2``,
``v2.5``): the seed's 2008 model has none and is refused with the gaze module's error.
"""

from __future__ import annotations

import threading

import numpy as np

from .. import gaze
from .viewer import _pose

__all__ = ["GazeBall"]

_BALL = (220, 30, 30)
_AXES = (30, 90, 220)


class GazeBall:
    """A gaze ball for a :class:`~icubkin.viz.viewer.Viewer` (attribute ``last``: the last ``IKResult``)."""

    def __init__(self, viewer, distance: float = 0.5):
        self.viewer = viewer
        robot = viewer.robot
        self.head = gaze.head_of(robot)  # refuses a model without eye chains (ModelError)
        q = viewer.q
        mid = 0.5 * (robot.fk(q, "l_eye")[:3, 3] + robot.fk(q, "r_eye")[:3, 3])
        start = mid + np.array([-distance, 0.0, 0.0])  # ahead: the root frame's x points backward
        s = viewer.server.scene
        self._control = s.add_transform_controls("/gaze/ball", scale=0.08, line_width=2.0, position=tuple(start))
        self._ball = s.add_icosphere("/gaze/ball/marker", radius=0.02, color=_BALL)
        self._fix = s.add_icosphere("/gaze/fixation", radius=0.006, color=_AXES)
        self._axes = s.add_line_segments(
            "/gaze/axes", points=np.zeros((2, 2, 3), np.float32), colors=_AXES, thickness=0.002
        )
        self._status = viewer.server.gui.add_markdown("**gaze**: drag the red ball")
        self._lock = threading.RLock()
        self.last = None
        self._control.on_update(lambda event: self._on_drag(event))
        self.look(start)

    def look(self, point):
        """Look at ``point`` (3,) [m, root frame]; returns the ``IKResult`` and shows its ``q``."""
        with self._lock:
            p = np.asarray(point, dtype=np.float64).reshape(3)
            res = gaze.look_at(self.viewer.robot, p, q0=self.viewer.q)
            q = self.viewer.set_q(res.q, move_targets=False)
            self.last = res
            robot = self.viewer.robot
            eyes = [robot.fk(q, f)[:3, 3] for f in ("l_eye", "r_eye")]
            try:
                fp = gaze.fixation_point(robot, q)
            except gaze.ParallelAxesError:
                fp = p
            self._fix.position = tuple(fp)
            self._axes.points = np.asarray([[eyes[0], fp], [eyes[1], fp]], dtype=np.float32)
            verdict = (
                f"fixated ({1000 * res.pos_error:.2f} mm)"
                if res.success
                else f"**not fixated**: {res.reason}, best {1000 * res.pos_error:.0f} mm away"
            )
            self._status.content = f"**gaze**: ball at ({p[0]:.3f}, {p[1]:.3f}, {p[2]:.3f}) m, {verdict}"
            return res

    def _on_drag(self, event) -> None:
        if getattr(event, "phase", "update") == "start":
            return
        h = event.target
        self.look(_pose(h.wxyz, h.position)[:3, 3])
