"""The architecture, enforced by reading the imports: data flows one way, and no package reaches into
another's private names.

Layers, lowest first (docs/design.md draws them): a module may import its own package and the layers
below it, never a layer above, nor another package of its own layer. Imports inside functions count
too: a lazy import is still a dependency.
"""

from __future__ import annotations

import ast
import pathlib

import pytest

SRC = pathlib.Path(__file__).resolve().parents[1] / "src" / "icubkin"

#: package -> rank; equal ranks are siblings that must not import each other
LAYERS = {
    "errors": 0,
    "options": 1,
    "spatial": 2,
    "model": 3,
    "kernels": 4,
    "kinematics": 5,
    "ik": 6,
    "control": 7,
    "io": 7,
    "dask": 7,  # distributed batch calls: over kinematics and ik
    "wholebody": 7,  # whole-body differential IK and balance: over kinematics (and ik's result reasons)
    "robots": 8,
    "walking": 8,  # pattern generation (footsteps, LIPM/DCM CoM, ZMP, swing feet): over wholebody.support
    "gaze": 8,  # fixation, look_at, stereo and iKin's gaze controller: over ik's result and control.minjerk
    "maps": 8,  # reachability maps: over dask; the CLI passes the robot's choices in
    "sim": 9,
    "viz": 9,
    "report": 10,
    "cli": 11,
    "__main__": 12,
}
ROOT = "__init__"  # the package root wires the layers together and may import any of them


def _package(path: pathlib.Path) -> str:
    rel = path.relative_to(SRC)
    head = rel.parts[0]
    name = head[:-3] if head.endswith(".py") else head
    if name.startswith("cli"):  # cli.py, cli_*.py or the cli/ package: one layer
        return "cli"
    return name


def _modules() -> list[pathlib.Path]:
    return sorted(p for p in SRC.rglob("*.py") if "__pycache__" not in p.parts)


def _resolve(path: pathlib.Path, node: ast.ImportFrom) -> list[str]:
    """The icubkin module path parts a ``from ... import`` names (relative or absolute)."""
    if node.level == 0:
        mod = node.module or ""
        if not mod.startswith("icubkin"):
            return []
        return mod.split(".")[1:]
    base = list(path.relative_to(SRC).parent.parts)
    if node.level > 1:
        base = base[: len(base) - (node.level - 1)]
    return base + (node.module.split(".") if node.module else [])


def _imports(path: pathlib.Path, source: str | None = None):
    """(target package, imported names, line, module parts) for every icubkin import of ``path``."""
    tree = ast.parse(path.read_text() if source is None else source, str(path))
    for node in ast.walk(tree):
        if isinstance(node, ast.ImportFrom):
            parts = _resolve(path, node)
            if node.level == 0 and not (node.module or "").startswith("icubkin"):
                continue
            names = [a.name for a in node.names]
            if not parts:  # from . import x, y (the package root): each name is a package or a root name
                for n in names:
                    yield n, [n], node.lineno, parts + [n]
            else:
                yield parts[0], names, node.lineno, parts
        elif isinstance(node, ast.Import):
            for a in node.names:
                if a.name.startswith("icubkin."):
                    parts = a.name.split(".")[1:]
                    yield parts[0], [], node.lineno, parts


def _pkg_of(parts: list[str]) -> str:
    head = parts[0]
    return "cli" if head.startswith("cli") else head


def test_every_package_has_a_layer():
    packages = {_package(p) for p in _modules()} - {ROOT}
    assert packages <= set(LAYERS), f"packages without a layer: {sorted(packages - set(LAYERS))}"


def upward_imports(path: pathlib.Path, source: str | None = None) -> list[str]:
    """The imports of ``path`` that point up or sideways in :data:`LAYERS`."""
    own = _package(path)
    if own == ROOT:
        return []
    bad = []
    for _target, _names, line, parts in _imports(path, source):
        tgt = _pkg_of(parts)
        if tgt in (own, ROOT, "__version__") or tgt not in LAYERS:
            continue
        if LAYERS[tgt] >= LAYERS[own]:
            bad.append(f"line {line}: {own} (layer {LAYERS[own]}) imports {'.'.join(parts)} (layer {LAYERS[tgt]})")
    return bad


def private_uses(path: pathlib.Path, source: str | None = None) -> list[str]:
    """Private names (``_x``) of another package that ``path`` imports or reads as attributes."""
    own = _package(path)
    text = path.read_text() if source is None else source
    tree = ast.parse(text, str(path))
    bad = []
    aliases: dict[str, str] = {}  # local name -> the icubkin package it is a module of
    for _target, names, line, parts in _imports(path, text):
        tgt = _pkg_of(parts)
        if tgt == own:
            continue
        private_module = [p for p in parts if p.startswith("_") and not p.startswith("__")]
        if private_module:
            bad.append(f"line {line}: imports the private module {'.'.join(parts)}")
        for n in names:
            if n.startswith("_") and not n.startswith("__"):
                bad.append(f"line {line}: imports the private name {n} from {'.'.join(parts)}")
            aliases[n] = tgt
    for node in ast.walk(tree):
        if isinstance(node, ast.alias) and node.asname and node.name in aliases:
            aliases[node.asname] = aliases[node.name]
    for node in ast.walk(tree):
        if (
            isinstance(node, ast.Attribute)
            and isinstance(node.value, ast.Name)
            and node.value.id in aliases
            and node.attr.startswith("_")
            and not node.attr.startswith("__")
        ):
            bad.append(f"line {node.lineno}: uses {node.value.id}.{node.attr}, private to {aliases[node.value.id]}")
    return bad


@pytest.mark.parametrize("path", _modules(), ids=lambda p: str(p.relative_to(SRC)))
def test_imports_point_down(path):
    bad = upward_imports(path)
    assert not bad, "\n".join(bad)


@pytest.mark.parametrize("path", _modules(), ids=lambda p: str(p.relative_to(SRC)))
def test_no_private_names_of_another_package(path):
    bad = private_uses(path)
    assert not bad, "\n".join(bad)


def test_the_checker_sees_a_violation():
    """The checkers themselves, on sources that break the rules (else the tests above prove nothing)."""
    probe = SRC / "model" / "probe.py"  # never written: the source is given
    assert upward_imports(probe, "from ..ik.position import solve_default\n") == [
        "line 1: model (layer 3) imports ik.position (layer 6)"
    ]
    assert upward_imports(probe, "def f():\n    import icubkin.sim.render\n") == [
        "line 2: model (layer 3) imports sim.render (layer 9)"
    ]
    assert len(private_uses(SRC / "report" / "probe.py", "from ..sim import _backend\n")) == 1
    assert len(private_uses(SRC / "report" / "probe.py", "from .. import sim\nsim._backend.x()\n")) == 1
    viz = SRC / "viz" / "probe.py"
    assert upward_imports(viz, "from ..sim import render\n")  # a sibling of the same layer
    assert not upward_imports(probe, "from .joint import Joint\nfrom ..errors import ModelError\n")
    assert not private_uses(SRC / "model" / "probe.py", "from ._names import JointSet\n")  # its own package


def test_no_repository_paths_in_the_package():
    """``Path(__file__).parents[n]`` finds the repository only in a checkout; an installed package has none."""
    bad = []
    for path in _modules():
        text = path.read_text()
        if "__file__).parents[" in text or "__file__).resolve().parents[" in text:
            bad.append(str(path.relative_to(SRC)))
    assert not bad, f"modules that look for repository files above the package: {bad}"


def test_files_stay_readable():
    """No module over about 500 lines, unless it says why (a numba kernel's speed)."""
    long = []
    for path in _modules():
        lines = path.read_text().splitlines()
        if len(lines) > 520 and not any("longer than 500 lines because" in ln for ln in lines[:40]):
            long.append(f"{path.relative_to(SRC)}: {len(lines)} lines")
    assert not long, "\n".join(long)
