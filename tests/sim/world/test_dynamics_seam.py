"""A dynamics model is one module and one row of sim.world.dynamics.MODELS: a toy model
added by that row alone is accepted by ``validate``, drives ``run``, ``compare`` and the
negative controls of ``--controls``, and its per-substep hook (one batched read, forces and
torques rewritten) moves the bodies as it says."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import yaml

from controllers.dynamics import ACCELERATION, Model
from controllers.sensing import Rectangles
from sim.cli import main
from sim.core.errors import ExitCode
from sim.world.dynamics import MODELS, Actuation, Bodies, Dynamics, SubstepHook
from sim.world.dynamics.double_integrator import DoubleIntegrator
from sim.world.space import World

K = 5.0  # the toy's drag rate (1/s)


class Damped(Dynamics):
    """Toy: the double integrator with linear drag on both motions, ``F = m (u - K v)`` and
    ``tau = -K I omega``, recomputed before every substep from the state read back then."""

    model = Model("damped", (ACCELERATION,), False)

    def command(self, u: np.ndarray, out: Actuation) -> None:
        self.u = u

    @property
    def substep(self) -> SubstepHook:
        return self._drag

    def _drag(self, h: float, bodies: Bodies, out: Actuation) -> None:
        s = bodies.read()
        out.set(self.fleet.masses * (self.u - K * s.v), -K * self.fleet.moments * s.omega)


@pytest.fixture
def damped(monkeypatch: pytest.MonkeyPatch) -> str:
    monkeypatch.setitem(MODELS, "damped", f"{__name__}:Damped")
    return "damped"


def _world(model: type[Dynamics]) -> World:
    n = 3
    return World(10.0 * np.arange(n) + 0j, np.zeros(n), np.array([1.0, 2j, -1 + 1j]),
                 np.full(n, 0.6), np.full(n, 0.3), np.full(n, 2.0), Rectangles(),
                 clearance_radius=0.5, dynamics=model)


def _spin(world: World, omega: float) -> None:
    for body in world.bodies:
        body.angular_velocity = omega


@pytest.mark.parametrize("substeps", [1, 5])
def test_the_hook_runs_before_every_substep_on_the_state_of_then(substeps: int) -> None:
    dt, h = 0.01, 0.01 / substeps
    toy, plain = _world(Damped), _world(DoubleIntegrator)
    for w in (toy, plain):
        _spin(w, 2.0)
    v0 = toy.state().v
    for _ in range(4):
        for w in (toy, plain):
            w.step(np.zeros(3, complex), dt, substeps)
    decay = (1.0 - K * h) ** (4 * substeps)  # chipmunk: v += h F / m, once per substep
    s = toy.state()
    np.testing.assert_allclose(s.v, v0 * decay, rtol=1e-12)
    np.testing.assert_allclose(s.omega, 2.0 * decay, rtol=1e-12)
    s = plain.state()  # negative control: no drag, no torque
    np.testing.assert_array_equal(s.v, v0)
    np.testing.assert_array_equal(s.omega, np.full(3, 2.0))


def _scenario(tmp_path: Path, data_dir: Path, model: str | None) -> Path:
    doc = yaml.safe_load((data_dir / "tiny.yaml").read_text())
    doc["initial"] = {"v_tilde": [0.4, 0.2]}  # the fleet drifts: drag slows it
    if model is not None:
        doc["dynamics"] = {"model": model}
    out = tmp_path / f"{model}.yaml"
    out.write_text(yaml.safe_dump(doc))
    return out


def test_a_toy_model_validates_and_runs(tmp_path: Path, data_dir: Path, damped: str,
                                        capsys: pytest.CaptureFixture[str]) -> None:
    toy, plain = _scenario(tmp_path, data_dir, damped), _scenario(tmp_path, data_dir, None)
    assert main(["validate", str(toy)]) == ExitCode.OK
    final = {}
    for path in (toy, plain):
        out = tmp_path / path.stem
        assert main(["run", str(path), "--no-video", "--out", str(out)]) == ExitCode.OK
        assert json.loads((out / "tiny" / "summary.json").read_text())["collision_free"]
        final[path.stem] = np.load(out / "tiny" / "trajectory.npz")["p"][-1]
    drift = np.abs(final[damped] - final["None"]).max()
    assert drift > 1e-3  # the toy's drag moved the boxes elsewhere


def test_a_limit_the_toy_does_not_enforce_is_refused(tmp_path: Path, data_dir: Path,
                                                     damped: str,
                                                     capsys: pytest.CaptureFixture[str]) -> None:
    path = _scenario(tmp_path, data_dir, damped)
    doc = yaml.safe_load(path.read_text())
    doc["dynamics"]["max_speed"] = 1.0
    path.write_text(yaml.safe_dump(doc))
    assert main(["validate", str(path)]) == 2
    assert "no max_speed for model damped" in capsys.readouterr().err


def test_an_unknown_model_exits_2_naming_the_table(tmp_path: Path, data_dir: Path,
                                                   damped: str,
                                                   capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["validate", str(_scenario(tmp_path, data_dir, "hovercraft"))]) == 2
    err = capsys.readouterr().err
    assert "dynamics.model" in err and "hovercraft" in err
    assert "one of double_integrator, unicycle, damped" in err


#: The toy model as a module of its own, and the sitecustomize that adds its row of MODELS
#: in every process (the pools' workers of --controls and compare too).
TOY = '''
from controllers.dynamics import ACCELERATION, Model
from sim.world.dynamics import Dynamics


class Drag(Dynamics):
    model = Model("drag", (ACCELERATION,), False)

    def command(self, u, out):
        self.u = u

    @property
    def substep(self):
        return self._drag

    def _drag(self, h, bodies, out):
        s = bodies.read()
        out.set(self.fleet.masses * (self.u - 0.2 * s.v), -0.2 * self.fleet.moments * s.omega)
'''
SITE = 'from sim.world.dynamics import MODELS\nMODELS["drag"] = "toy_drag:Drag"\n'


def _rectform(root: Path, toy: Path, *args: str) -> subprocess.CompletedProcess[str]:
    env = {**os.environ, "PYTHONPATH": os.pathsep.join([str(toy), str(root)])}
    code = f"import sys; from sim.cli import entry; sys.argv = ['rectform', *{args!r}]; entry()"
    return subprocess.run([sys.executable, "-c", code], cwd=root, capture_output=True,
                          text=True, timeout=540, env=env)


@pytest.mark.slow
def test_a_toy_model_added_by_one_row_goes_through_compare_and_controls(
        root: Path, data_dir: Path, tmp_path: Path) -> None:
    toy = tmp_path / "toy"
    toy.mkdir()
    (toy / "toy_drag.py").write_text(TOY)
    (toy / "sitecustomize.py").write_text(SITE)
    scenario = tmp_path / "drag_swap.yaml"
    scenario.write_text((data_dir / "compare_swap.yaml").read_text().replace(
        "name: compare_swap", "name: drag_swap") + "dynamics: {model: drag}\n")

    out = tmp_path / "run"
    res = _rectform(root, toy, "run", str(scenario), "--no-video", "--no-progress",
                    "--controls", "--workers", "2", "--out", str(out))
    # the run keeps its promise; each certificate is judged beside its negative control
    # under the toy's dynamics (one that does not discriminate there fails the run: exit 1)
    assert res.returncode in (0, 1), res.stdout + res.stderr
    assert "certificate collision_free" in res.stdout, res.stdout
    summary = json.loads((out / "drag_swap" / "summary.json").read_text())
    assert summary["contact_count"] == 0
    assert summary["certificates"]["collision_free"]["control"] == "gains.avoidance: false"

    res = _rectform(root, toy, "compare", str(scenario), "--controllers", "paper,nominal",
                    "--no-video", "--no-progress", "--workers", "2", "--out",
                    str(tmp_path / "compare"))
    assert res.returncode in (0, 1), res.stderr
    data = json.loads((tmp_path / "compare" / "compare.json").read_text())
    assert data["controllers"]["paper"]["totals"]["contacts"] == 0
    assert data["controllers"]["nominal"]["totals"]["contacts"] >= 1  # the control fires


def test_a_model_that_applies_its_own_wrench_needs_a_substep_hook() -> None:
    class Unhooked(DoubleIntegrator):
        applies_wrench = True

    with pytest.raises(TypeError, match="applies its wrench in a substep hook but has none"):
        _world(Unhooked)
