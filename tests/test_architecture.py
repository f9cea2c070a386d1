"""The layout a newcomer relies on: controllers/ is pure numpy, sim/ imports controllers and
never the reverse, the packages of sim/ form the layers docs/design.md states and import
only layers below their own, no import cycles, and modules and functions small enough to
read."""

from __future__ import annotations

import ast
import re
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
PACKAGES = ("controllers", "sim")
MAX_MODULE_LINES = 600
MAX_FUNCTION_LINES = 80
# controllers/ may use numpy and scipy and the standard library, nothing of the world.
FORBIDDEN_IN_CONTROLLERS = {"sim", "pymunk", "pygame", "imageio", "imageio_ffmpeg", "yaml",
                            "pydantic", "matplotlib"}


def _modules() -> dict[str, Path]:
    out = {}
    for pkg in PACKAGES:
        for path in sorted((ROOT / pkg).rglob("*.py")):
            rel = path.relative_to(ROOT).with_suffix("")
            parts = rel.parts[:-1] if rel.name == "__init__" else rel.parts
            out[".".join(parts)] = path
    return out


MODULES = _modules()


def _runtime_nodes(tree: ast.AST) -> list[ast.AST]:
    """Every node of ``tree`` but those under ``if TYPE_CHECKING:`` (never run)."""
    out, todo = [], [tree]
    while todo:
        node = todo.pop()
        out.append(node)
        for child in ast.iter_child_nodes(node):
            if (isinstance(child, ast.If) and isinstance(child.test, ast.Name)
                    and child.test.id == "TYPE_CHECKING"):
                todo.extend(child.orelse)
            else:
                todo.append(child)
    return out


def _imports(name: str, path: Path, known: set[str] | None = None, *,
             typing: bool = True) -> set[str]:
    """Every module ``name`` imports, at any depth of the file (lazy imports count too; those
    under ``if TYPE_CHECKING:`` unless ``typing`` is False); ``from pkg import x`` is an
    import of ``pkg.x`` alone when that is one of ``known``."""
    found: set[str] = set()
    package = name if path.name == "__init__.py" else name.rpartition(".")[0]
    tree = ast.parse(path.read_text())
    for node in ast.walk(tree) if typing else _runtime_nodes(tree):
        if isinstance(node, ast.Import):
            found.update(alias.name for alias in node.names)
        elif isinstance(node, ast.ImportFrom):
            base = node.module or ""
            if node.level:
                up = package.split(".")[: len(package.split(".")) - node.level + 1]
                base = ".".join([*up, base]) if base else ".".join(up)
            subs = {f"{base}.{alias.name}" for alias in node.names}
            found.update(subs & (known or set()) or {base})
            found.update(subs)
    return found


def _cycles(modules: dict[str, Path]) -> list[str]:
    """Every import cycle among ``modules``, as ``a -> b -> a``."""
    # a module's own enclosing packages are initialised before it in any case: not an edge
    graph = {name: {m for m in _imports(name, path, set(modules))
                    if m in modules and m != name and not name.startswith(m + ".")}
             for name, path in modules.items()}
    state: dict[str, int] = {}
    stack: list[str] = []
    cycles: list[str] = []

    def visit(u: str) -> None:
        state[u] = 1
        stack.append(u)
        for v in sorted(graph[u]):
            if state.get(v) == 1:
                cycles.append(" -> ".join([*stack[stack.index(v):], v]))
            elif v not in state:
                visit(v)
        stack.pop()
        state[u] = 2

    for u in sorted(graph):
        if u not in state:
            visit(u)
    return cycles


def _layers(design: str) -> list[list[str]]:
    """The layers of docs/design.md's table, bottom first: the packages (``sim.core``) and
    modules (``sim.cli``; ``sim`` for sim/__init__.py) of each numbered row."""
    rows = []
    for line in design.splitlines():
        m = re.match(r"\| (\d+) \| ([^|]*)\|", line)
        if m:
            names = re.findall(r"`([\w/.]+)`", m.group(2))
            rows.append((int(m.group(1)), [n.removesuffix("/").removesuffix("/__init__.py")
                                           .removesuffix(".py").replace("/", ".")
                                           for n in names]))
    assert [k for k, _ in rows] == list(range(1, len(rows) + 1)), "layers numbered 1, 2, ..."
    return [names for _, names in rows]


LAYERS = _layers((ROOT / "docs" / "design.md").read_text(encoding="utf-8"))


def _home(module: str) -> str:
    """The package of the layer table that holds ``module``: ``sim.x`` for sim/x/...,
    ``controllers`` for controllers/..."""
    parts = module.split(".")
    return "controllers" if parts[0] == "controllers" else ".".join(parts[:2])


def _upward(modules: dict[str, Path], layers: list[list[str]]) -> list[str]:
    """Every import (lazy ones included, type-only ones not) of a package at its own layer
    or above, as ``a imports b (layer i -> j)``."""
    rank = {pkg: k for k, names in enumerate(layers, 1) for pkg in names}
    bad = []
    for name, path in modules.items():
        src = _home(name)
        for m in sorted(_imports(name, path, set(modules), typing=False)):
            dst = _home(m)
            if m in modules and dst != src and rank[dst] >= rank[src]:
                bad.append(f"{name} imports {m} (layer {rank[src]} -> {rank[dst]})")
    return bad


def test_every_package_has_one_layer():
    homes = sorted({_home(name) for name in MODULES})
    placed = sorted(pkg for names in LAYERS for pkg in names)
    assert placed == homes


def test_packages_import_only_the_layers_below():
    assert _upward(MODULES, LAYERS) == []


def test_the_layer_check_fires_on_an_import_upward(tmp_path):
    # Negative control: a lower package importing a higher one lazily, and two packages of
    # one layer importing each other; a type-only import upward is no edge.
    (tmp_path / "low.py").write_text("def f():\n    from sim.high import g\n")
    (tmp_path / "high.py").write_text("from sim.low import f\n")
    (tmp_path / "side.py").write_text("import sim.high\n")
    (tmp_path / "typed.py").write_text("from typing import TYPE_CHECKING\n"
                                       "if TYPE_CHECKING:\n    from sim.high import g\n")
    fake = {f"sim.{n}": tmp_path / f"{n}.py" for n in ("low", "high", "side", "typed")}
    layers = [["sim.typed"], ["sim.low"], ["sim.high", "sim.side"]]
    assert _upward(fake, layers) == ["sim.low imports sim.high (layer 2 -> 3)",
                                     "sim.side imports sim.high (layer 3 -> 3)"]


def test_controllers_import_nothing_of_the_world():
    bad = []
    for name, path in MODULES.items():
        if name.split(".")[0] == "controllers":
            for m in _imports(name, path):
                if m.split(".")[0] in FORBIDDEN_IN_CONTROLLERS:
                    bad.append(f"{name} imports {m}")
    assert not bad, bad


def test_no_import_cycles():
    assert not _cycles(MODULES)


def test_the_cycle_check_fires_on_a_cycle(tmp_path):
    # Negative control: two modules that import each other, one of them lazily.
    (tmp_path / "a.py").write_text("from sim import b\n")
    (tmp_path / "b.py").write_text("def f():\n    import sim.a\n")
    fake = {"sim.a": tmp_path / "a.py", "sim.b": tmp_path / "b.py"}
    assert _cycles(fake) == ["sim.a -> sim.b -> sim.a"]


@pytest.mark.parametrize("name", sorted(MODULES))
def test_modules_and_functions_stay_readable(name):
    path = MODULES[name]
    text = path.read_text()
    lines = text.count("\n")
    assert lines <= MAX_MODULE_LINES, f"{path.relative_to(ROOT)}: {lines} lines"
    long = []
    for node in ast.walk(ast.parse(text)):
        if isinstance(node, ast.FunctionDef | ast.AsyncFunctionDef):
            size = (node.end_lineno or node.lineno) - node.lineno + 1
            if size > MAX_FUNCTION_LINES:
                long.append(f"{node.name} ({size} lines)")
    assert not long, f"{path.relative_to(ROOT)}: {long}"
