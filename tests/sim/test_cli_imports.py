"""``rectform validate`` imports what its checks need, nothing of a run: scipy, numba, the
physics, the renderer and the CBF filter stay unloaded (each costs start-up time)."""

from __future__ import annotations

import subprocess
import sys

NOT_FOR_VALIDATE = ("scipy", "numba", "matplotlib", "pymunk", "pygame", "imageio",
                    "controllers.kernels", "controllers.cbf", "controllers.qp",
                    "sim.pipeline.simulation")

CODE = f"""
import sys
from sim.cli import main
code = main(["validate", "scenarios/theorem1_swap.yaml"])
heavy = {NOT_FOR_VALIDATE!r}
loaded = sorted(m for m in sys.modules if m in heavy or m.startswith(tuple(h + "." for h in heavy)))
print("loaded:", loaded)
sys.exit(code)
"""


def test_validate_of_a_small_scenario_loads_none_of_the_run(root):
    res = subprocess.run([sys.executable, "-c", CODE], cwd=root, capture_output=True,
                         text=True, timeout=120)
    assert res.returncode == 0, res.stderr
    assert res.stdout.splitlines()[-1] == "loaded: []"



def _command(root, *args: str) -> subprocess.CompletedProcess[str]:
    """``rectform ARGS`` through its entry point, ``sim.cli:entry``."""
    code = f"import sys; from sim.cli import entry; sys.argv = ['rectform', *{args!r}]; entry()"
    return subprocess.run([sys.executable, "-c", code], cwd=root, capture_output=True,
                          text=True, timeout=120)


def test_the_command_exits_with_mains_status_and_output(root, tmp_path):
    # entry is main, then the collector frozen before the exit: the status and what was
    # printed stay main's
    bad = tmp_path / "bad.yaml"
    bad.write_text("name: x\nagents: 3\n")
    res = _command(root, "validate", str(bad))
    assert res.returncode == 2 and "agents" in res.stderr
    res = _command(root, "validate", "scenarios/theorem1_swap.yaml")
    assert res.returncode == 0 and "theorem1_swap" in res.stdout, res.stderr
    assert _command(root).returncode == 2  # no command: the usage error


PROBE = """
import gc, sys
import sim.pipeline.runner as runner
import sim.scenario
seen = []
load, simulate = sim.scenario.load, runner.simulate
def probe_load(*a, **k):
    seen.append(("load", gc.isenabled(), gc.get_freeze_count() > 0))
    return load(*a, **k)
def probe_simulate(*a, **k):
    seen.append(("simulate", gc.isenabled(), gc.get_freeze_count() > 0))
    return simulate(*a, **k)
sim.scenario.load, runner.simulate = probe_load, probe_simulate
from sim.cli import entry, main
argv = ["run", "scenarios/theorem1_swap.yaml", "--no-video", "--no-progress", "--seed", "3"]
if sys.argv[1] == "main":
    code = main(argv)
    print(seen, gc.isenabled(), gc.get_freeze_count() > 0)
    sys.exit(code)
sys.argv = ["rectform", *argv]
try:
    entry()
finally:
    print(seen)
"""


def _probe(root, how: str) -> subprocess.CompletedProcess[str]:
    return subprocess.run([sys.executable, "-c", PROBE, how], cwd=root, capture_output=True,
                          text=True, timeout=300)


def test_a_run_starts_up_with_the_collector_off_and_runs_with_it_on(root):
    # rectform's own process: the start-up's objects live until the exit, so the collector
    # skips them (off while loading, frozen before the first scenario runs), and it is on
    # for the run itself
    res = _probe(root, "entry")
    assert res.returncode == 0, res.stderr
    assert res.stdout.splitlines()[-1] == (
        "[('load', False, False), ('simulate', True, True)]")


def test_main_called_from_python_leaves_the_collector_alone(root):
    res = _probe(root, "main")
    assert res.returncode == 0, res.stderr
    assert res.stdout.splitlines()[-1] == (
        "[('load', True, False), ('simulate', True, False)] True False")
