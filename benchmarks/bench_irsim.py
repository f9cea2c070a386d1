"""rectform's formation_10 run against IR-SIM's ORCA run of 10 rectangles, in one go.

    .venv/bin/python benchmarks/bench_irsim.py [--repeat R] [--venv DIR]

IR-SIM (``ir-sim`` and ``pyrvo``, its ORCA backend) is installed into a temporary venv
(or ``--venv DIR``, reused if it exists); it is not a dependency of rectform. Both sides
simulate 20 s: rectform ``benchmarks/formation_10.yaml`` (10 boxes 0.6 x 0.3, the
composite law, 2000 control steps of 0.01 s, 10 physics substeps each, no video) and IR-SIM
10 omnidirectional rectangles 0.6 x 0.3 under ORCA swapping across a circle (200 steps of
0.1 s, no plotting). "process" is what a user waits for: the whole process, timed from
outside, rectform ``rectform run FILE --no-video --no-plot --no-progress --out DIR`` (the
CLI, with its warm compile cache and bytecode, its summary and trajectory written) and
IR-SIM a Python process importing ``irsim`` and running ``irsim.make`` plus the steps; "run"
is the same after the imports (rectform ``sim.run(path)``). The two alternate, ``--repeat``
times each in fresh processes; each figure is the median, the ratio the median of the
per-pair ratios.
One more rectform process then times the run stage by stage, and ``numba_floor.py`` the
first call of a one-line kernel in a process of its own: numba's start-up, which the first
compiled call pays before rectform's kernels load (less ``scipy.linalg``, which rectform's
process does not import: ``controllers/kernels/startup.py``).
"""

from __future__ import annotations

import argparse
import compileall
import json
import os
import statistics
import subprocess
import sys
import tempfile
import textwrap
import time
from pathlib import Path

from numba_floor import start_up

ROOT = Path(__file__).resolve().parents[1]
IRSIM = "ir-sim==2.12.0"

WORLD = """\
world:
  height: 10
  width: 10
  step_time: 0.1
  sample_time: 0.1
  offset: [-5, -5]
robot:
  - number: 10
    kinematics: {name: 'omni'}
    shape: {name: 'rectangle', length: 0.6, width: 0.3}
    distribution: {name: 'circle', radius: 2.1}
    vel_max: [1, 1]
    vel_min: [-1, -1]
    group_behavior: {name: 'orca', neighborDist: 3.0, maxNeighbors: 10, timeHorizon: 2.0,
                     timeHorizonObst: 2.0, safe_radius: 0.1}
"""

IRSIM_RUN = """\
import json, sys, time
import irsim
t0 = time.perf_counter()
env = irsim.make(sys.argv[1], display=False, disable_all_plot=True, log_level="ERROR")
t1 = time.perf_counter()
for _ in range(200):
    env.step()
t2 = time.perf_counter()
print(json.dumps({"run": t2 - t0, "make": t1 - t0, "steps": t2 - t1}))
"""

RECTFORM_RUN = """\
import json, sys, time
from sim.pipeline.runner import run
t0 = time.perf_counter()
res = run(sys.argv[1])
t1 = time.perf_counter()
print(json.dumps({"run": t1 - t0, "passed": bool(res.passed),
                  "steps": res.summary["timing"]["steps"] if "timing" in res.summary else None}))
"""

STAGES = """\
import json, sys, time
from sim.pipeline.simulation import Simulation, resolve
t0 = time.perf_counter()
setup = resolve(sys.argv[1])
t1 = time.perf_counter()
sim = Simulation(setup)
t2 = time.perf_counter()
sim.step()
t3 = time.perf_counter()
while not sim.done:
    sim.step()
t4 = time.perf_counter()
sim.result()
t5 = time.perf_counter()
print(json.dumps({"build": t1 - t0, "simulation": t2 - t1, "first": t3 - t2,
                  "steps": t4 - t3, "more": sim.steps, "result": t5 - t4}))
"""


def _venv(where: Path) -> Path:
    """A venv with IR-SIM and pyrvo at ``where`` (created if missing): its python."""
    python = where / "bin" / "python"
    if not python.exists():
        print(f"installing {IRSIM} and pyrvo into {where} ...", flush=True)
        subprocess.run([sys.executable, "-m", "venv", str(where)], check=True)
        subprocess.run([str(python), "-m", "pip", "install", "-q", IRSIM, "pyrvo"],
                       check=True)
    return python


def _bytecode() -> None:
    """Python's bytecode of rectform's own modules, as a user's first run leaves it. An
    editable install writes none, and where ``PYTHONDONTWRITEBYTECODE`` is set no process
    does, so each would compile rectform's modules from source (IR-SIM's bytecode came with
    its install)."""
    for package in ("controllers", "sim"):
        compileall.compile_dir(ROOT / package, quiet=1)


def _timed(python: str, code: str, arg: str, cwd: Path) -> dict[str, float]:
    env = dict(os.environ, MPLBACKEND="Agg")
    out = subprocess.run([python, "-c", code, arg], check=True, capture_output=True,
                         text=True, cwd=cwd, env=env).stdout
    return json.loads(out.strip().splitlines()[-1])


def _process(argv: list[str], cwd: Path) -> float:
    """Wall seconds of one whole process (start-up, imports, run, exit)."""
    env = dict(os.environ, MPLBACKEND="Agg")
    t0 = time.perf_counter()
    subprocess.run(argv, check=True, capture_output=True, cwd=cwd, env=env)
    return time.perf_counter() - t0


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--venv", help="venv for IR-SIM (kept; default: a temporary one)")
    args = ap.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        irsim_python = str(_venv(Path(args.venv) if args.venv else Path(tmp) / "venv"))
        world = Path(tmp) / "orca_10.yaml"
        world.write_text(WORLD, encoding="utf-8")
        scenario = str(ROOT / "benchmarks" / "formation_10.yaml")
        print(f"{os.cpu_count()} cores, load average "
              f"{' '.join(f'{x:.2f}' for x in os.getloadavg())}", flush=True)
        ours, theirs, whole, whole_irsim = [], [], [], []
        cli = [sys.executable, "-c", "from sim.cli import entry; entry()", "run", scenario,
               "--no-video", "--no-plot", "--no-progress", "--out", str(Path(tmp) / "out")]
        irsim_process = [irsim_python, "-c", IRSIM_RUN, str(world)]
        _bytecode()
        _process(cli, ROOT)  # the compile cache warm
        for _ in range(args.repeat):  # alternate, so that load hits both alike
            ours.append(_timed(sys.executable, RECTFORM_RUN, scenario, ROOT))
            theirs.append(_timed(irsim_python, IRSIM_RUN, str(world), Path(tmp)))
            whole.append(_process(cli, ROOT))
            whole_irsim.append(_process(irsim_process, Path(tmp)))
        med = statistics.median
        r, i = med(x["run"] for x in ours), med(x["run"] for x in theirs)
        pr, pi = med(whole), med(whole_irsim)
        ratio = med(a / b for a, b in zip(whole, whole_irsim, strict=True))
        ratio_run = med(a["run"] / b["run"] for a, b in zip(ours, theirs, strict=True))
        print(textwrap.dedent(f"""\
            rectform formation_10 (2000 control steps, 20000 pymunk steps): process {pr:.3f} s
                (each: {', '.join(f"{x:.3f}" for x in whole)}), run {r:.3f} s
                (each: {', '.join(f"{x['run']:.3f}" for x in ours)}; passed {ours[0]['passed']})
            IR-SIM ORCA, 10 rectangles (200 steps): process {pi:.3f} s
                (each: {', '.join(f"{x:.3f}" for x in whole_irsim)}), run {i:.3f} s
                (each: {', '.join(f"{x['run']:.3f}" for x in theirs)}; make \
{med(x['make'] for x in theirs):.3f} s, steps {med(x['steps'] for x in theirs):.3f} s)
            ratio rectform / IR-SIM: process {ratio:.2f}x, run {ratio_run:.2f}x \
(medians of the pairs)"""))
        st = _timed(sys.executable, STAGES, scenario, ROOT)
        floor = start_up()
        print(textwrap.dedent(f"""\
            rectform, stage by stage (one more run): load and build {st['build']:.3f} s; \
Simulation (world, predicted outcome) {st['simulation']:.3f} s;
                first step {st['first']:.3f} s (numba's start-up, a one-line kernel in its \
own process: {floor:.3f} s); {st['more']} more steps {st['steps']:.3f} s \
({1e6 * st['steps'] / st['more']:.0f} us each); result {st['result']:.3f} s"""))
        print(f"load average after: {' '.join(f'{x:.2f}' for x in os.getloadavg())}")


if __name__ == "__main__":
    main()
