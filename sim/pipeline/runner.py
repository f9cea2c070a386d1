"""``sim.run``: one scenario from start to end, with its files (summary, trajectory, video,
plot), built on :class:`sim.pipeline.simulation.Simulation`."""

from __future__ import annotations

import contextlib
import sys
import threading
from pathlib import Path
from typing import Any

from sim.pipeline.simulation import Simulation, SimulationError, resolve
from sim.record.results import Result
from sim.scenario import Scenario, Setup
from sim.scenario.dynamics import limits
from sim.video.frames import Frames, open_video, scene, write_png

#: Seconds the first step of a run with progress may take before the run says why.
SLOW_FIRST_STEP = 3.0


def run(scenario: str | Path | Scenario | Setup, *, seed: int | None = None,
        out: str | Path | None = None, video: str | Path | None = None,
        plot: str | Path | None = None, progress: bool = False,
        margins: bool = False) -> Result:
    """Simulate a scenario in pymunk under the composite law and audit it.

    Parameters
    ----------
    scenario : path, Scenario or Setup
    seed : int, optional
        Overrides the scenario's seed (reproduces one run of a sweep).
    out : path, optional
        Folder for ``summary.json`` and ``trajectory.npz`` (written atomically).
    video : path, optional
        MP4 to write (streamed, atomically; none is left behind if the run fails).
    plot : path, optional
        PNG of trajectories and metrics.
    progress : bool
        Show a progress bar (only when stdout is a terminal), and say on stderr why the
        first step is slow when it takes more than :data:`SLOW_FIRST_STEP` seconds.
    margins : bool
        Record the predicted latency margin and compass-bias limit in ``summary.json``
        (:mod:`sim.diagnose.margins`).

    Returns
    -------
    Result
        Partial when the state diverged (``status == "diverged"``) or on Ctrl-C
        (``"interrupted"``, raised as ``KeyboardInterrupt(result)`` after the files are
        written); what was recorded until then is kept and written.
    """
    sim = Simulation(resolve(scenario, seed), margins=margins)
    setup = sim.setup
    try:
        with contextlib.ExitStack() as stack:
            frames = open_video(stack, setup, video) if video is not None else None
            _loop(sim, frames, progress)
        if frames is not None and frames.poster is not None and video is not None:
            write_png(Path(video).with_suffix(".poster.png"), frames.poster)
    except SimulationError:
        pass  # the Simulation reports it as status "diverged"
    except KeyboardInterrupt:
        sim.interrupt()
    result = sim.result()
    if out is not None:
        result.write(out)
    if plot is not None and sim.recorder.k > 1:
        from sim.video.plots import plot_run
        lim = limits(setup.dynamics)
        plot_run(plot, scene(setup), result.trajectory, stalls=result.summary["stalls"],
                 wheels=lim if "wheel_radius" in lim else None)
    if result.status == "interrupted":
        raise KeyboardInterrupt(result)
    return result


def _loop(sim: Simulation, frames: Frames | None, progress: bool) -> None:
    bar = _progress(sim.steps, sim.setup.name) if progress else None
    notice = _slow_start(sim.setup.name, bar) if progress else None
    try:
        while not sim.done:
            info = sim.step()
            if notice is not None:
                notice.cancel()
                notice = None
            if frames is not None:
                rec = sim.recorder
                wheels = sim.world.dynamics.summary().get("wheel_saturated")
                frames.advance(info, max(rec.worst_entry, rec.worst_entry_obstacle),
                               None if wheels is None else wheels["agent_substeps"])
            if bar is not None:
                bar.update(1)
    finally:
        if notice is not None:
            notice.cancel()
        if bar is not None:
            bar.close()


def _slow_start(name: str, bar: Any) -> threading.Timer:
    """A started timer that says, unless the first step ends within :data:`SLOW_FIRST_STEP`
    seconds, what that step is doing (it loads the compiled kernels, and compiles them first
    after a fresh install or an edit of their sources)."""
    message = (f"{name}: the first step loads the law's compiled kernels (numba); after a "
               "fresh install or an edit of their sources it compiles them first, once, "
               "and later runs load them from the cache (docs/performance.md: the JIT)")

    def say() -> None:
        if bar is not None:
            bar.write(message, file=sys.stderr)
        else:
            print(message, file=sys.stderr, flush=True)

    timer = threading.Timer(SLOW_FIRST_STEP, say)
    timer.daemon = True
    timer.start()
    return timer


def _progress(total: int, name: str) -> Any:
    if not sys.stdout.isatty():
        return None
    try:
        from tqdm import tqdm
    except ImportError:
        return None
    return tqdm(total=total + 1, desc=name, unit="step", leave=False)


__all__ = ["Result", "SimulationError", "resolve", "run"]
