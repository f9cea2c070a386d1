"""rectform as a user installs it: the wheel alone, without the repository around it.

The wheel is built from the package sources, installed with ``--no-deps`` into a fresh venv
that reuses this interpreter's packages (a ``.pth`` file naming its site-packages), and
every ``rectform`` subcommand runs from an empty temporary folder, where no path of the
repository resolves. A module that reads the repository's docs/, scenarios/ or videos/
fails here. Beside it, a scan of the installed packages' sources for paths derived from
``__file__`` that leave their own package, with its negative control.
"""

from __future__ import annotations

import ast
import os
import resource
import shutil
import subprocess
import sys
import sysconfig
import venv
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
PACKAGES = ("sim", "controllers")  # what pyproject.toml installs
#: CPU seconds of every process the build, the install and the subcommands start (the
#: machine may be shared: their wall time is not this test's to bound).
BUDGET = 90.0
SCENARIO = (ROOT / "tests" / "data" / "tiny.yaml").read_text(encoding="utf-8") + """
randomize:
  position: {dist: normal, sigma: 0.05}
"""


def _escapes(source: str, relpath: Path) -> list[str]:
    """Where ``source`` (the file at ``relpath`` from the repository's top) derives a path
    from ``__file__`` above its top-level package, or in a way this scan cannot follow."""
    tree = ast.parse(source)
    parents = {child: node for node in ast.walk(tree) for child in ast.iter_child_nodes(node)}
    allowed = len(relpath.parts) - 1  # levels up from the file to its top-level package
    found = []
    for node in ast.walk(tree):
        if not (isinstance(node, ast.Name) and node.id == "__file__"):
            continue
        up, cur = 0, parents[node]
        if not (isinstance(cur, ast.Call) and isinstance(cur.func, ast.Name)
                and cur.func.id == "Path"):
            found.append(f"{relpath}:{node.lineno}: __file__ outside Path(...)")
            continue
        while True:
            nxt = parents.get(cur)
            if isinstance(nxt, ast.Attribute) and nxt.attr in ("resolve", "absolute",
                                                                "with_name", "with_suffix"):
                cur = parents[nxt]  # the call of the method: the same folder
            elif isinstance(nxt, ast.Attribute) and nxt.attr == "parent":
                up, cur = up + 1, nxt
            elif (isinstance(nxt, ast.Attribute) and nxt.attr == "parents"
                  and isinstance(parents.get(nxt), ast.Subscript)
                  and isinstance(parents[nxt].slice, ast.Constant)):  # type: ignore[attr-defined]
                cur = parents[nxt]
                up += int(cur.slice.value) + 1  # type: ignore[attr-defined]
            else:
                break
        if up > allowed:
            found.append(f"{relpath}:{node.lineno}: {up} folders up from the file, "
                         f"above its package ({allowed})")
    return found


def test_no_installed_module_derives_a_path_outside_its_package():
    found = [line for pkg in PACKAGES for f in sorted((ROOT / pkg).rglob("*.py"))
             for line in _escapes(f.read_text(encoding="utf-8"), f.relative_to(ROOT))]
    assert found == []


def test_the_scan_finds_the_repository_above_a_package():
    # the negative control: what the workshop modules did before they left the package
    rel = Path("sim/certificates/record.py")
    assert _escapes("SCENARIOS = Path(__file__).resolve().parents[2] / 'scenarios'\n", rel)
    assert _escapes("ROOT = Path(__file__).parent.parent.parent\n", rel)
    assert _escapes("import os\nROOT = os.path.dirname(__file__)\n", rel)
    assert not _escapes("VIDEO = Path(__file__).resolve().parents[1] / 'video'\n", rel)
    assert not _escapes("S = Path(__file__).with_name('scenario.schema.json')\n", rel)


def _cpu_seconds() -> float:
    """User and system time of the finished child processes of this one (theirs included)."""
    use = resource.getrusage(resource.RUSAGE_CHILDREN)
    return use.ru_utime + use.ru_stime


def _wheel(dest: Path) -> Path:
    """The wheel built from a copy of what pyproject.toml packages (nothing written here)."""
    src = dest / "src"
    src.mkdir()
    for name in ("pyproject.toml", "README.md"):
        shutil.copy(ROOT / name, src / name)
    for pkg in PACKAGES:
        shutil.copytree(ROOT / pkg, src / pkg,
                        ignore=shutil.ignore_patterns("__pycache__", "*.nbi", "*.nbc"))
    subprocess.run([sys.executable, "-m", "pip", "wheel", "--quiet", "--no-deps",
                    "--no-build-isolation", "--wheel-dir", str(dest), str(src)],
                   check=True, cwd=dest)
    (wheel,) = dest.glob("rectform-*.whl")
    return wheel


def _venv(dest: Path, wheel: Path) -> Path:
    """A venv with the wheel alone installed, seeing this interpreter's packages (the locked
    ones) through a .pth file; the bin folder."""
    venv.EnvBuilder(with_pip=False).create(dest)
    bindir = dest / "bin"
    python = bindir / "python"
    site = Path(subprocess.run([python, "-c", "import sysconfig; print(sysconfig.get_path("
                                "'purelib'))"], check=True, capture_output=True,
                               text=True).stdout.strip())
    (site / "locked.pth").write_text(sysconfig.get_path("purelib") + "\n", encoding="utf-8")
    subprocess.run([sys.executable, "-m", "pip", "--python", str(python), "install", "--quiet",
                    "--no-deps", "--no-index", str(wheel)], check=True)
    return bindir


@pytest.mark.slow
def test_every_subcommand_runs_from_the_installed_wheel(tmp_path):
    start = _cpu_seconds()
    bindir = _venv(tmp_path / "venv", _wheel(tmp_path))
    work = tmp_path / "work"
    work.mkdir()
    (work / "tiny.yaml").write_text(SCENARIO, encoding="utf-8")
    env = {k: v for k, v in os.environ.items() if k != "PYTHONPATH"}
    env.update(MPLBACKEND="Agg", SDL_VIDEODRIVER="dummy")

    def rectform(*args: str, code: int = 0) -> str:
        done = subprocess.run([str(bindir / "rectform"), *args], cwd=work, env=env,
                              capture_output=True, text=True, timeout=600)
        assert done.returncode == code, (args, done.stdout, done.stderr)
        return done.stdout

    located = subprocess.run([str(bindir / "python"), "-c", "import sim, controllers; "
                              "print(sim.__file__, controllers.__file__)"], cwd=work, env=env,
                             capture_output=True, text=True, check=True).stdout
    assert str(ROOT) not in located and str(tmp_path / "venv") in located
    assert "pymunk" in rectform("--version")
    assert rectform("schema").lstrip().startswith("{")
    rectform("schema", "--fresh")
    assert "ok: tiny.yaml" in rectform("validate", "tiny.yaml", "--margins")
    rectform("run", "tiny.yaml", "--out", "out", "--video-dir", "videos", "--no-progress",
             "--report")
    assert (work / "videos" / "tiny.mp4").stat().st_size > 0
    assert (work / "out" / "tiny" / "summary.json").is_file()
    rectform("report", "out", "--video-dir", "videos")
    rectform("render", "out/tiny", "--video", "videos/again.mp4")
    assert ((work / "videos" / "again.mp4").read_bytes()
            == (work / "videos" / "tiny.mp4").read_bytes())
    rectform("sweep", "tiny.yaml", "--runs", "2", "--workers", "1", "--out", "sweep",
             "--no-progress")
    rectform("compare", "tiny.yaml", "--controllers", "paper,nominal", "--out", "compare",
             "--size", "160x96", "--no-progress")
    assert (work / "compare" / "compare.mp4").stat().st_size > 0
    rectform("robustness", "tiny.yaml", "--vary", "comms.latency=0:0.02:2", "--runs", "1",
             "--controllers", "paper", "--workers", "1", "--out", "robustness")
    assert "per agent-step" in rectform("bench", "--sizes", "10", "--steps", "2",
                                       "--controller-sizes", "--stage-sizes")
    rectform("validate", "missing.yaml", code=2)
    assert sorted(p.name for p in work.iterdir()) == [
        "compare", "out", "robustness", "sweep", "tiny.yaml", "videos"]
    assert _cpu_seconds() - start < BUDGET
