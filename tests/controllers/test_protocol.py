"""The controller protocol: the paper's law behind it, the observation, the example class."""

from __future__ import annotations

import re

import numpy as np
import pytest

from controllers.cbf import CbfController
from controllers.composite import CompositeController, Rectangles
from controllers.examples.speed_cap import SpeedCap
from controllers.formation import FormationLaw, LocalAgent
from controllers.kernels import CompiledController
from controllers.kernels.controller import CompiledProximity
from controllers.paper import NominalController, PaperController
from controllers.protocol import Sensor, Task
from controllers.registry import make_controller
from controllers.sensing import Proximity
from sim.pipeline.bench import GAINS, grid_controller

OBSTACLES = Rectangles(np.array([3.5 + 3.5j, 1.2 + 2.4j]), np.array([0.4, 0.1]),
                       np.array([1.0, 0.5]), np.array([0.5, 0.3]))


def grid_task(n: int, report_radius: float = 1.0) -> tuple[Task, np.ndarray, np.ndarray]:
    ctrl, p, phi = grid_controller(n)
    task = Task(ctrl.law, GAINS, ctrl.lengths, ctrl.widths, ctrl.links, OBSTACLES,
                dt=0.01, report_radius=report_radius, v_tilde0=np.full(n, 0.3 + 0j))
    return task, p, phi


def leader_task() -> Task:
    """Two leaders (0, 1) and a follower that senses both."""
    law = FormationLaw.build(np.array([0, 1, 0.5 + 1j]), [(2, 0), (2, 1)], leaders=[0, 1])
    return Task(law, GAINS, np.full(3, 0.6), np.full(3, 0.3), dt=0.01, report_radius=0.6)


def leader_ref(t: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    v = np.array([0.5, -0.5], complex)
    return np.array([-2.0 + 0.05j, 2.0]) + v * t, v, np.zeros(2, complex)


def composite_for(task: Task, law_class: type[CompositeController] = CompositeController
                  ) -> CompositeController:
    ctrl = law_class(task.law, task.gains, task.lengths, task.widths,
                               task.obstacles, task.links, report_radius=task.report_radius,
                               leader_kp=task.leader_kp, leader_kd=task.leader_kd)
    ctrl.reset(task.p_tilde0, task.v_tilde0)
    return ctrl


def drift(rng: np.random.Generator, p: np.ndarray, v: np.ndarray, a: np.ndarray,
          dt: float) -> tuple[np.ndarray, np.ndarray]:
    """One double-integrator step plus noise, so that pairs come and go."""
    n = len(p)
    v = v + dt * a
    return p + dt * v + 0.02 * (rng.standard_normal(n) + 1j * rng.standard_normal(n)), v


@pytest.mark.parametrize("engine", ["numpy", "compiled"])
@pytest.mark.parametrize("case", ["grid", "leaders"])
def test_paper_controller_is_bit_identical_to_the_composite_law(case, engine):
    law_class, proximity = ((CompositeController, Proximity) if engine == "numpy"
                            else (CompiledController, CompiledProximity))
    if case == "grid":
        task, p, phi = grid_task(64)
        refs = None
    else:
        task, p, phi = leader_task(), np.array([-2.0, 2.0, 5j]), np.zeros(3)
        refs = leader_ref
    ref = composite_for(task, law_class)
    ctrl, sensor = PaperController(engine=law_class), Sensor(task, proximity)
    ctrl.reset(task)
    v = np.zeros(task.n, complex)
    rng = np.random.default_rng(3)
    for k in range(60):
        lr = None if refs is None else refs(0.01 * k)
        msg = ctrl.broadcast()
        assert msg["p_tilde"].tobytes() == ref.p_tilde.tobytes()
        assert msg["v_tilde"].tobytes() == ref.v_tilde.tobytes()
        a, report = ctrl.step(sensor.observe(0.01 * k, p, phi, v, msg, lr))
        a_ref, diag = ref.step(p, phi, v, 0.01, lr)
        assert a.tobytes() == a_ref.tobytes()
        for name in diag.__dataclass_fields__:
            assert (np.asarray(getattr(report.detail, name)).tobytes()
                    == np.asarray(getattr(diag, name)).tobytes()), name
        assert report.counts == {"avoid_violations": diag.avoid_violations,
                                 "maint_violations": diag.maint_violations}
        p, v = drift(rng, p, v, a, 0.01)


def test_observation_is_enough_for_each_agent_to_compute_the_formation_law():
    # Each agent computes eq. (4) from its own rows alone: the relative positions of the
    # agents it senses and the messages it hears; the result is the vectorized law's.
    task, p, phi = grid_task(25)
    law, ctrl, sensor = task.law, NominalController(), Sensor(task)
    ctrl.reset(task)
    agents = [LocalAgent.from_law(law, i) for i in range(law.n)]
    v = 0.1 * np.exp(1j * np.arange(law.n))
    rng = np.random.default_rng(4)
    for k in range(20):
        msg = ctrl.broadcast()  # each agent's own p~_i, v~_i, as it sends them
        obs = sensor.observe(0.01 * k, p, phi, v, msg)
        u_local = np.zeros(law.n, complex)
        for ag in agents:
            i = ag.i
            rows = obs.sensing[:, 0] == i  # what i senses, in law order
            hear = obs.channels[:, 0] == i
            heard = dict(zip(obs.channels[hear, 1].tolist(),
                             zip(obs.inbox["p_tilde"][hear], obs.inbox["v_tilde"][hear],
                                 strict=True), strict=True))
            # messages conj(s_ji) p~_j from every j that senses i (s_ji is j's weight)
            into = np.flatnonzero(law.sensing[:, 1] == i)
            inbox = [np.conj(law.s[e]) * heard[int(law.sensing[e, 0])][0] for e in into]
            u_local[i] = ag.rates(p[i], v[i], msg["p_tilde"][i], msg["v_tilde"][i],
                                  obs.sensed[rows],
                                  [heard[int(j)][1] for j in ag.heard], inbox)[0]
        a, _ = ctrl.step(obs)
        np.testing.assert_allclose(u_local, a, rtol=0, atol=1e-12)
        p, v = drift(rng, p, v, a, 0.01)


def test_sensor_reports_pairs_within_the_radius_and_routes_messages():
    task, p, phi = grid_task(36)
    sensor = Sensor(task)
    v = np.exp(1j * np.arange(36))
    msg = {"x": np.arange(36) + 0j}
    obs = sensor.observe(0.0, p, phi, v, msg)
    assert obs.radius == 1.0 and len(obs.near.i) > 0 and len(obs.near.oi) > 0
    np.testing.assert_array_equal(obs.near_dv, v[obs.near.i] - v[obs.near.j])
    np.testing.assert_array_equal(obs.sensed, p[task.law.sensing[:, 1]]
                                  - p[task.law.sensing[:, 0]])
    # i hears j: its communication neighbours and the agents that sense it
    rows = {tuple(r) for r in obs.channels.tolist()}
    assert {tuple(r) for r in task.law.comm.tolist()} <= rows
    assert {(j, i) for i, j in task.law.sensing.tolist()} <= rows
    np.testing.assert_array_equal(obs.inbox["x"], obs.channels[:, 1])
    with pytest.raises(ValueError, match=r"broadcast\(\)\['x'\] must have shape \(36,\)"):
        sensor.observe(0.0, p, phi, v, {"x": np.zeros(3)})


def test_task_rejects_bad_sizes_and_time_step():
    task, _, _ = grid_task(9)
    with pytest.raises(ValueError, match=r"Task\.lengths must be 9 positive sizes"):
        Task(task.law, GAINS, np.zeros(9), task.widths)
    with pytest.raises(ValueError, match=r"Task\.dt = 0 must be a positive time step"):
        Task(task.law, GAINS, task.lengths, task.widths, dt=0)


def test_speed_cap_example_caps_speed_and_is_the_nominal_law_below_it():
    task, p, phi = grid_task(16)
    cap, nominal = SpeedCap(v_max=0.2), NominalController()
    cap.reset(task)
    nominal.reset(task)
    sensor = Sensor(task)
    v = np.zeros(16, complex)
    capped = 0
    for k in range(150):
        obs = sensor.observe(0.01 * k, p, phi, v, cap.broadcast())
        a, report = cap.step(obs)
        a_nom, _ = nominal.step(obs)
        free = ~report.active
        assert a[free].tobytes() == a_nom[free].tobytes()
        v = v + 0.01 * a
        assert np.abs(v).max() <= 0.2 * (1 + 1e-12)
        capped += report.counts["capped"]
        p = p + 0.01 * v
    assert capped > 0  # the cap acted: the check above was not vacuous


def test_docs_show_the_example_class_verbatim(root):
    doc = (root / "docs" / "controllers.md").read_text()
    source = (root / "controllers" / "examples" / "speed_cap.py").read_text()
    blocks = re.findall(r"```python\n(.*?)```", doc, flags=re.S)
    assert source in blocks


def test_make_controller_builds_builtins_and_user_classes():
    assert isinstance(make_controller("paper"), PaperController)
    assert isinstance(make_controller("nominal"), NominalController)
    user = make_controller("python", "controllers.examples.speed_cap:SpeedCap", {"v_max": 1})
    assert isinstance(user, SpeedCap) and user.v_max == 1.0
    cbf = make_controller("cbf", options={"a1": 3.0}, engine=CompiledController)
    assert isinstance(cbf, CbfController) and cbf.options.a1 == 3.0
    assert cbf.nominal.engine is CompiledController


@pytest.mark.parametrize(("args", "message"), [
    (("lqr",), "controller kind 'lqr': allowed paper, cbf, nominal, orca, python"),
    (("python",), "needs target"),
    (("python", "controllers.examples.speed_cap"), "expected 'package.module:Class'"),
    (("python", "no_such_module:X"), "cannot import 'no_such_module'"),
    (("python", "controllers.formation:FormationLaw"), "is not a subclass"),
    (("paper", "controllers.examples.speed_cap:SpeedCap"), "only for kind 'python'"),
    (("paper", None, {"gain": 1}), r"controller paper \(PaperController\) options \['gain'\]"),
    (("cbf", None, {"a3": 1}), r"unknown option \(known: a1, a2,"),
    (("cbf", None, {"engine": "numba"}), "'engine' is not a scenario option"),
    (("python", "controllers.examples.speed_cap:SpeedCap", {"v_max": -1}), "v_max = -1"),
])
def test_make_controller_errors_name_the_field(args, message):
    with pytest.raises(ValueError, match=message):
        make_controller(*args)
