"""Simulation of the iCub in MuJoCo (optional: ``pip install icubkin[sim]``).

Importing this package imports neither MuJoCo nor matplotlib; the names below
load their module on first use. MuJoCo is imported after an offscreen OpenGL
backend is chosen (``egl``, then ``osmesa``; see :func:`gl_backend`). Tests drive that choice through
:func:`choose_gl_backend` (with a stand-in probe), :func:`fresh_gl_choice` and :func:`rendering_error`.
"""

from importlib import import_module

_EXPORTS = {
    "Simulation": "simulation",
    "SimLog": "simulation",
    "qpos_from_q": "simulation",
    "q_from_qpos": "simulation",
    "gl_backend": "_backend",
    "choose_gl_backend": "_backend",
    "probe_gl_backend": "_backend",
    "fresh_gl_choice": "_backend",
    "rendering_error": "_backend",
    "import_mujoco": "_backend",
    "RenderingUnavailable": "_backend",
    "SimUnavailable": "_backend",
    "DEBIAN_GL_PACKAGES": "_backend",
    "save_png": "render",
    "save_gif": "render",
    "render_pose": "render",
    "render_log": "render",
    "CircleRun": "circle",
    "StepResponse": "circle",
    "default_circle": "circle",
    "circle_trajectory": "circle",
    "simulate_circle": "circle",
    "step_response": "circle",
    "plot_circle": "circle",
    "plot_step": "circle",
    "reference_q": "circle",
    "OfficialSim": "official_sim",
    "ServoSettings": "official_sim",
    "ContactSettings": "official_sim",
    "official_spec": "official_sim",
    "BalanceSettings": "balance",
    "BalanceRun": "balance",
    "run_balance": "balance",
}

__all__ = list(_EXPORTS)


def __getattr__(name):
    if name in _EXPORTS:
        value = getattr(import_module(f".{_EXPORTS[name]}", __name__), name)
        globals()[name] = value
        return value
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


def __dir__():
    return __all__
