"""Import MuJoCo lazily, with an offscreen OpenGL backend chosen first.

MuJoCo reads ``MUJOCO_GL`` once, when it is first imported, and PyOpenGL fixes
its platform at the same time, so the backend is chosen before that import:

1. ``MUJOCO_GL`` already set: it is used as is (``egl``, ``osmesa``, ``glfw``, ``disable``).
2. Otherwise each candidate (``egl``, then ``osmesa``, then ``glfw`` when a display
   exists) is tried in a short subprocess that makes a 16x16 context; the first that
   works is written into ``os.environ`` (so child processes inherit it).
3. None works: simulation still runs (``MUJOCO_GL=disable``); rendering raises
   :class:`RenderingUnavailable` with what each candidate said and what to install.

On Debian 12 the packages are ``libegl1 libegl-mesa0 libgl1-mesa-dri libopengl0``
for EGL (Mesa's software rasterizer, llvmpipe, renders without a GPU or display)
or ``libosmesa6`` for OSMesa.
"""

from __future__ import annotations

import os
import subprocess
import sys

from ..errors import IcubkinError

__all__ = ["DEBIAN_GL_PACKAGES", "RenderingUnavailable", "SimUnavailable", "gl_backend", "import_mujoco"]

#: Debian packages for offscreen rendering: EGL (first choice), OSMesa (fallback).
DEBIAN_GL_PACKAGES = {"egl": ("libegl1", "libegl-mesa0", "libgl1-mesa-dri", "libopengl0"), "osmesa": ("libosmesa6",)}

_PROBE = "import mujoco\nc = mujoco.GLContext(16, 16)\nc.make_current()\nc.free()\n"
_state: dict = {"backend": None, "tried": {}}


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


def _probe(backend: str) -> str | None:
    """None when ``backend`` makes a context in a fresh interpreter, else the reason."""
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


def _choose() -> str:
    if os.environ.get("MUJOCO_GL"):
        return os.environ["MUJOCO_GL"].strip().lower()
    candidates = ["egl", "osmesa"]
    if os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY"):
        candidates.append("glfw")
    for c in candidates:
        why = _probe(c)
        if why is None:
            os.environ.update({k: v for k, v in _env_for(c).items() if k in ("MUJOCO_GL", "PYOPENGL_PLATFORM")})
            return c
        _state["tried"][c] = why
    os.environ["MUJOCO_GL"] = "disable"
    return "disable"


def import_mujoco():
    """The ``mujoco`` module, imported once, after the GL backend is chosen."""
    if "mujoco" in sys.modules:
        if _state["backend"] is None:
            _state["backend"] = os.environ.get("MUJOCO_GL", "glfw").strip().lower() or "glfw"
        return sys.modules["mujoco"]
    backend = _choose()
    try:
        import mujoco
    except ImportError as exc:
        raise SimUnavailable(f"MuJoCo is not installed ({exc}); pip install 'icubkin[sim]'") from None
    except RuntimeError as exc:  # MuJoCo refuses the MUJOCO_GL value
        raise RenderingUnavailable(f"{exc} (use egl, osmesa, glfw or disable)") from None
    _state["backend"] = backend
    return mujoco


def gl_backend() -> str:
    """The OpenGL backend MuJoCo renders with (``egl``, ``osmesa``, ``glfw``) or ``disable``."""
    import_mujoco()
    return _state["backend"]


def rendering_error(detail: str = "") -> RenderingUnavailable:
    tried = "; ".join(f"{k}: {v}" for k, v in _state["tried"].items())
    pk = DEBIAN_GL_PACKAGES
    return RenderingUnavailable(
        f"no OpenGL backend renders offscreen (MUJOCO_GL={_state['backend']}"
        + (f"; tried {tried}" if tried else "")
        + (f"; {detail}" if detail else "")
        + "): on Debian install "
        f"{' '.join(pk['egl'])} (EGL) or {' '.join(pk['osmesa'])} (OSMesa), or set MUJOCO_GL"
    )
