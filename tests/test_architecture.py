"""The layout a newcomer relies on: controllers/ is pure numpy, sim/ imports controllers and
never the reverse, the packages of sim/ form the layers docs/design.md states and import
only layers below their own, no import cycles, modules and functions small enough to
read, and tests/ laid out as the packages are."""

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


#: What tests/ holds beside the mirrors of the packages: the inputs of the tests.
TEST_DATA = ("data",)


def _unmirrored(tests: Path, root: Path) -> list[str]:
    """Where ``tests`` does not mirror the packages under ``root``: a folder with no package
    (or folder) of that path, or, in the folder of a package with sub-packages, a test
    module not named for one of its modules or sub-packages (``tests/sim/test_cli_x.py``
    for ``sim/cli.py``; a test of ``sim/world/`` goes in ``tests/sim/world/``).
    The test modules at the top of ``tests`` are the repository's own (layout, install,
    README)."""
    bad = []
    for folder in sorted(p for p in tests.rglob("*") if p.is_dir()):
        rel = folder.relative_to(tests)
        if rel.parts[0] in TEST_DATA or "__pycache__" in rel.parts:
            continue
        if not (root / rel).is_dir():
            bad.append(f"tests/{rel.as_posix()}/: no folder {rel.as_posix()}/")
            continue
        subs = {d.name for d in (root / rel).iterdir()
                if d.is_dir() and d.name != "__pycache__"}
        if not subs:
            continue  # a package of modules only: its tests are named by behaviour
        names = subs | {m.stem for m in (root / rel).glob("*.py") if m.stem != "__init__"}
        for test in sorted(folder.glob("test_*.py")):
            name = test.stem.removeprefix("test_")
            if not any(name == m or name.startswith(m + "_") for m in names):
                bad.append(f"tests/{rel.as_posix()}/{test.name}: names no module or "
                           f"sub-package of {rel.as_posix()}/")
    return bad


def test_tests_mirror_the_packages():
    assert _unmirrored(ROOT / "tests", ROOT) == []


def test_the_mirror_check_fires_on_a_misplaced_test(tmp_path):
    # Negative control: a folder for no package, and a test of a sub-package left beside it.
    for d in ("sim/world", "sim/video", "tests/sim/world", "tests/sim/ghost", "tests/data"):
        (tmp_path / d).mkdir(parents=True)
    for f in ("sim/cli.py", "sim/world/space.py", "tests/sim/test_cli_main.py",
              "tests/sim/test_unicycle.py", "tests/sim/world/test_anything.py"):
        (tmp_path / f).write_text("")
    assert _unmirrored(tmp_path / "tests", tmp_path) == [
        "tests/sim/test_unicycle.py: names no module or sub-package of sim/",
        "tests/sim/ghost/: no folder sim/ghost/"]


def test_every_test_file_the_docs_name_exists():
    # the docs and the docstrings point at the test that shows a claim: it must be there
    texts = [ROOT / "README.md", *sorted((ROOT / "docs").glob("*.md")), *MODULES.values(),
             *sorted((ROOT / "tools").rglob("*.py"))]
    named = {(f.relative_to(ROOT).as_posix(), m) for f in texts
             for m in re.findall(r"tests/[\w/]+\.py", f.read_text(encoding="utf-8"))}
    assert sorted((f, m) for f, m in named if not (ROOT / m).is_file()) == []
