"""Import MuJoCo lazily, with an offscreen OpenGL backend chosen first.

MuJoCo reads ``MUJOCO_GL`` once, when it is first imported, and PyOpenGL fixes
its platform at the same time, so the backend is chosen before that import:

1. ``MUJOCO_GL`` already set: it is used as is (``egl``, ``osmesa``, ``glfw``, ``disable``).
2. Otherwise each candidate (``egl``, then ``osmesa``, then ``glfw`` when a display
   exists) is tried in a short subprocess that makes a 16x16 context; the first that
   works is written into ``os.environ`` (so child processes inherit it).
3. None works: simulation still runs (``MUJOCO_GL=disable``); rendering raises
   :class:`RenderingUnavailable` with what each candidate said and what to install.
4. MuJoCo already imported by someone else, ``MUJOCO_GL`` unset and no display: MuJoCo took GLFW,
   which cannot render here (and can abort the process if tried); icubkin records ``disable`` and
   says why.

On Debian 12 the packages are ``libegl1 libegl-mesa0 libgl1-mesa-dri libopengl0``
for EGL (Mesa's software rasterizer, llvmpipe, renders without a GPU or display)
or ``libosmesa6`` for OSMesa.

Tests drive the choice without MuJoCo or a GPU through the public hook: :func:`choose_gl_backend`
with a stand-in ``probe``, inside :func:`fresh_gl_choice` (the process's own choice is put back
afterwards), and :func:`rendering_error` for the message a failed choice gives.
"""

from __future__ import annotations

import contextlib
import os
import subprocess
import sys
from collections.abc import Callable, Iterator
from dataclasses import dataclass, field

from ..errors import IcubkinError

__all__ = [
    "DEBIAN_GL_PACKAGES",
    "RenderingUnavailable",
    "SimUnavailable",
    "choose_gl_backend",
    "fresh_gl_choice",
    "gl_backend",
    "import_mujoco",
    "probe_gl_backend",
    "rendering_error",
]

#: Debian packages for offscreen rendering: EGL (first choice), OSMesa (fallback).
DEBIAN_GL_PACKAGES = {"egl": ("libegl1", "libegl-mesa0", "libgl1-mesa-dri", "libopengl0"), "osmesa": ("libosmesa6",)}

_PROBE = "import mujoco\nc = mujoco.GLContext(16, 16)\nc.make_current()\nc.free()\n"


@dataclass
class _Choice:
    """The process's backend choice: the backend chosen (None before any), and why each failed candidate failed."""

    backend: str | None = None
    tried: dict[str, str] = field(default_factory=dict)


_state = _Choice()


class SimUnavailable(IcubkinError, ImportError):
    """MuJoCo is not installed (``pip install icubkin[sim]``)."""


class RenderingUnavailable(IcubkinError, RuntimeError):
    """No OpenGL backend can render offscreen here."""


def _env_for(backend: str) -> dict:
    env = dict(os.environ, MUJOCO_GL=backend)
    if backend in ("egl", "osmesa"):
        env["PYOPENGL_PLATFORM"] = backend
    else:
        env.pop("PYOPENGL_PLATFORM", None)
    return env


def probe_gl_backend(backend: str) -> str | None:
    """None when ``backend`` makes a 16x16 context in a fresh interpreter (a subprocess), else the reason."""
    try:
        r = subprocess.run(
            [sys.executable, "-c", _PROBE],
            env=_env_for(backend),
            capture_output=True,
            text=True,
            timeout=60,
            check=False,
        )
    except (OSError, subprocess.TimeoutExpired) as exc:
        return str(exc)
    if r.returncode == 0:
        return None
    lines = [ln for ln in (r.stderr or r.stdout).strip().splitlines() if ln.strip()]
    return lines[-1] if lines else f"exit code {r.returncode}"


def choose_gl_backend(probe: Callable[[str], str | None] = probe_gl_backend) -> str:
    """Choose the backend MuJoCo is to be imported with (steps 1 to 3 of the module's docstring) and record it.

    ``MUJOCO_GL`` set: its value, lower case, and no candidate is probed. Otherwise the first candidate
    for which ``probe(name)`` returns None is written into ``os.environ`` (``MUJOCO_GL``, and
    ``PYOPENGL_PLATFORM`` for ``egl`` and ``osmesa``); each that fails is recorded with the reason ``probe``
    gave (for :func:`rendering_error`); none works: ``MUJOCO_GL=disable``. ``probe``: default
    :func:`probe_gl_backend` (a subprocess per candidate); a test passes a stand-in.
    """
    if os.environ.get("MUJOCO_GL"):
        chosen = os.environ["MUJOCO_GL"].strip().lower()
    else:
        candidates = ["egl", "osmesa"]
        if os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY"):
            candidates.append("glfw")
        chosen = "disable"
        for c in candidates:
            why = probe(c)
            if why is None:
                os.environ.update({k: v for k, v in _env_for(c).items() if k in ("MUJOCO_GL", "PYOPENGL_PLATFORM")})
                chosen = c
                break
            _state.tried[c] = why
        else:
            os.environ["MUJOCO_GL"] = "disable"
    _state.backend = chosen
    return chosen


@contextlib.contextmanager
def fresh_gl_choice() -> Iterator[None]:
    """Inside: no backend chosen and no candidate tried, as when the process starts (for tests of the choice).

    On exit the process's own choice and failures are back, so what a test chose cannot decide the
    backend of later code. ``os.environ`` is not saved: :func:`choose_gl_backend` writes into it.
    """
    global _state
    saved, _state = _state, _Choice()
    try:
        yield
    finally:
        _state = saved


def import_mujoco():
    """The ``mujoco`` module, imported once, after the GL backend is chosen."""
    if "mujoco" in sys.modules:
        if _state.backend is None:
            _state.backend = os.environ.get("MUJOCO_GL", "glfw").strip().lower() or "glfw"
            if _state.backend == "glfw" and not (os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY")):
                # imported before icubkin chose: MuJoCo took GLFW, which cannot work without a display,
                # and MuJoCo's GLFW path can abort the process; icubkin then renders nothing
                _state.backend = "disable"
                _state.tried["glfw"] = (
                    "mujoco was imported before icubkin with MUJOCO_GL unset and no display; "
                    "set MUJOCO_GL=egl (or osmesa) before importing mujoco"
                )
        return sys.modules["mujoco"]
    choose_gl_backend()
    try:
        import mujoco
    except ImportError as exc:
        raise SimUnavailable(f"MuJoCo is not installed ({exc}); pip install 'icubkin[sim]'") from None
    except RuntimeError as exc:  # MuJoCo refuses the MUJOCO_GL value
        raise RenderingUnavailable(f"{exc} (use egl, osmesa, glfw or disable)") from None
    return mujoco


def gl_backend() -> str:
    """The OpenGL backend MuJoCo renders with (``egl``, ``osmesa``, ``glfw``) or ``disable``."""
    import_mujoco()
    if _state.backend is None:  # import_mujoco records one whenever it returns
        raise RenderingUnavailable("MuJoCo is imported but no OpenGL backend was recorded")
    return _state.backend


def rendering_error(detail: str = "") -> RenderingUnavailable:
    """The error to raise when nothing renders: the backend, each candidate's failure, ``detail``, what to install."""
    tried = "; ".join(f"{k}: {v}" for k, v in _state.tried.items())
    pk = DEBIAN_GL_PACKAGES
    return RenderingUnavailable(
        f"no OpenGL backend renders offscreen (MUJOCO_GL={_state.backend}"
        + (f"; tried {tried}" if tried else "")
        + (f"; {detail}" if detail else "")
        + "): on Debian install "
        f"{' '.join(pk['egl'])} (EGL) or {' '.join(pk['osmesa'])} (OSMesa), or set MUJOCO_GL"
    )
