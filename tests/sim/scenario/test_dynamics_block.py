"""The ``dynamics:`` block: absent it is the double integrator; a unicycle needs its wheel
figures or a preset; bad values are refused naming the field and what is allowed, and
``rectform validate`` exits 2."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from sim.cli import main
from sim.scenario import ScenarioError, loads
from sim.scenario.dynamics import PRESETS, limits, model_of

UNI = "dynamics: {model: unicycle, projection: 0.1, wheel_radius: 0.05, wheel_base: 0.3, " \
      "max_wheel_speed: 10.0}\n"


def _with(kit, block: str) -> str:
    return kit.HEX + block


def test_absent_block_is_the_double_integrator_and_leaves_the_dump_alone(kit) -> None:
    setup = kit.build_quiet(kit.HEX)
    assert setup.dynamics == () and model_of(setup.dynamics) == "double_integrator"
    assert "dynamics" not in loads(kit.HEX).model_dump(warnings=False)  # digest unchanged
    given = loads(_with(kit, "dynamics: {model: double_integrator}\n"))
    assert given.model_dump(warnings=False)["dynamics"]["model"] == "double_integrator"


def test_unicycle_defaults_come_from_the_wheels(kit) -> None:
    setup = kit.build_quiet(_with(kit, UNI))
    lim = limits(setup.dynamics)
    np.testing.assert_allclose(lim["max_speed"], 0.5)  # 10 rad/s x 0.05 m
    np.testing.assert_allclose(lim["max_angular_speed"], 2 * 0.5 / 0.3)
    assert np.isinf(lim["max_force"]).all() and np.isinf(lim["max_torque"]).all()


def test_gritsbot_preset_and_an_override(kit) -> None:
    setup = kit.build_quiet(_with(kit, "dynamics: {model: unicycle, preset: gritsbot, "
                                       "projection: 0.03}\n"))
    lim = limits(setup.dynamics)
    np.testing.assert_array_equal(lim["projection"], 0.03)
    np.testing.assert_array_equal(lim["wheel_base"], PRESETS["gritsbot"]["wheel_base"])
    np.testing.assert_array_equal(lim["max_speed"], 0.2)
    np.testing.assert_array_equal(lim["max_angular_speed"], 3.64)


def test_a_list_gives_each_agent_its_own(kit) -> None:
    rows = "".join(f"  - {{model: unicycle, preset: gritsbot, projection: {0.01 * (k + 1)}}}\n"
                   for k in range(6))
    setup = kit.build_quiet(_with(kit, "dynamics:\n" + rows))
    np.testing.assert_allclose(limits(setup.dynamics)["projection"], 0.01 * np.arange(1, 7))


BAD = [
    ("dynamics: {model: hovercraft}\n", "dynamics.model", "one of double_integrator, unicycle"),
    ("dynamics: {model: unicycle, preset: khepera}\n", "dynamics.preset", "'gritsbot'"),
    ("dynamics: {model: unicycle, preset: gritsbot, projection: 0.0}\n",
     "dynamics.projection", "greater than 0"),
    ("dynamics: {model: unicycle, preset: gritsbot, projection: -0.1}\n",
     "dynamics.projection", "greater than 0"),
    ("dynamics: {model: unicycle, preset: gritsbot, max_torque: .inf}\n",
     "dynamics.max_torque", "finite"),
    ("dynamics: {model: unicycle, preset: gritsbot, max_wheel_speed: .nan}\n",
     "dynamics.max_wheel_speed", "finite"),
    ("dynamics: {model: unicycle, preset: gritsbot, max_speed: 0.3}\n", "dynamics.max_speed",
     "at most what the wheels allow, max_wheel_speed x wheel_radius = 0.2 m/s"),
    ("dynamics: {model: unicycle, projection: 0.1}\n", "dynamics.max_wheel_speed",
     "a number > 0 for model unicycle"),
    ("dynamics: {model: double_integrator, projection: 0.1}\n", "dynamics.projection",
     "no projection for model double_integrator"),
    ("dynamics: [{model: unicycle, preset: gritsbot}, {model: unicycle, preset: gritsbot}]\n",
     "dynamics", "one block per agent (6)"),
    ("dynamics: 3\n", "dynamics", "a list of them, one per agent"),
]


@pytest.mark.parametrize(("block", "where", "allowed"), BAD)
def test_bad_blocks_are_refused(kit, block: str, where: str, allowed: str) -> None:
    message = kit.error_of(_with(kit, block))
    assert where in message and allowed in message, message


def test_one_model_per_fleet(kit) -> None:
    rows = "".join(["  - {model: unicycle, preset: gritsbot}\n"] * 5
                   + ["  - {model: double_integrator}\n"])
    message = kit.error_of(_with(kit, "dynamics:\n" + rows))
    assert "dynamics[5].model" in message and "one model per fleet" in message


def test_validate_exits_2(kit, tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    path = tmp_path / "bad.yaml"
    path.write_text(_with(kit, "dynamics: {model: unicycle, preset: gritsbot, "
                               "max_wheel_speed: 0.0}\n"))
    assert main(["validate", str(path)]) == 2
    assert "dynamics.max_wheel_speed" in capsys.readouterr().err
    with pytest.raises(ScenarioError):
        loads(path.read_text()).build()
