"""The disturbance stages' compiled arithmetic returns numpy's bits.

Wind's drag (where numpy's ``arctan2``, ``sin`` and ``cos`` are the C library's), the rate
limit, the saturation and the Gaussian noise each run one compiled loop; each is compared
byte for byte with its numpy form on random values with signed zeros, agents at rest in
the air and values on both sides of every limit. Each comparison is shown to fail for
the obvious scalar formula that rounds otherwise (the negative controls: the values are
ones where numpy's own rounding shows).
"""

from __future__ import annotations

import itertools
import json
import os
import re
import subprocess
import sys
import warnings
from pathlib import Path

import numpy as np
import pytest

from controllers.kernels import barrier
from sim.pipeline import actuation, environment
from sim.pipeline.noise import added
from sim.pipeline.simulation import Simulation
from sim.scenario import loads

SIZES = (0, 1, 7, 100)
SWAP = (Path(__file__).resolve().parents[2] / "data" / "compare_swap.yaml").read_text()


def _complex(rng: np.random.Generator, n: int, scale: float = 3.0) -> np.ndarray:
    z = scale * (rng.standard_normal(n) + 1j * rng.standard_normal(n))
    if n >= 4:  # signed zeros: where numpy's complex product has its own signs
        z[:4] = [complex(0.0, 0.0), complex(-0.0, 0.0), complex(0.0, -0.0),
                 complex(-0.0, -0.0)]
    return z


def _same(a: np.ndarray, b: np.ndarray) -> bool:
    return a.dtype == b.dtype and a.shape == b.shape and a.tobytes() == b.tobytes()


@pytest.mark.parametrize("n", SIZES)
def test_wind_drag_compiled_is_numpy_bit_for_bit(n: int) -> None:
    if not barrier.LIBM:
        pytest.skip("numpy's dispatch is free here: the stage calls numpy's drag")
    rng = np.random.default_rng(n)
    air = complex(2.0, 0.5)
    for trial in range(20):
        v = _complex(rng, n)
        if n >= 8 and trial % 2:
            v[4:8] = air  # at rest in the air: no relative wind, no force
        phi = rng.uniform(-20.0, 20.0, n)
        lengths, widths = rng.uniform(0.1, 2.0, n), rng.uniform(0.1, 1.0, n)
        masses = rng.uniform(0.5, 5.0, n)
        ref = environment.drag(air, v, phi, lengths, widths, masses, 0.6)
        push, peak = environment._drag(air, v, phi, lengths, widths, masses, 0.6)
        assert _same(push, ref), trial
        assert peak == np.abs(ref).max(initial=0.0)
        if n == 100:  # the force divided per axis, not by numpy's complex division
            force = environment.drag(air, v, phi, lengths, widths, np.ones(n), 0.6)
            naive = np.empty(n, complex)
            naive.real, naive.imag = force.real / masses, force.imag / masses
            assert not _same(push, naive)


def test_wind_stage_gives_the_same_push_on_either_path(
        monkeypatch: pytest.MonkeyPatch) -> None:
    text = re.sub(r"duration: [0-9.]+", "duration: 0.2", SWAP) + (
        "disturbances:\n  environment: {wind: [1.5, -0.5], gust: {std: 0.5, tau: 1.0}}\n")

    def pushes() -> tuple[list[bytes], float]:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            s = Simulation(loads(text, "windy.yaml"))
        out = []
        while not s.done:
            s.step()
            assert s._step.push is not None
            out.append(s._step.push.tobytes())
        return out, s.result().summary["disturbances"]["environment"]["peak_accel"]

    compiled = pushes()
    monkeypatch.setattr(barrier, "LIBM", False)
    assert pushes() == compiled
    assert len(compiled[0]) > 10 and compiled[1] > 0


@pytest.mark.parametrize("n", SIZES)
def test_rate_limit_and_saturation_compiled_are_numpy_bit_for_bit(n: int) -> None:
    rng = np.random.default_rng(10 + n)
    for _ in range(20):
        u, prev = _complex(rng, n), _complex(rng, n, 1.0)
        if n >= 5:
            prev[4] = u[4]  # no change: d = 0
        for bound in (0.0, 0.5, 2.0, 1e3):  # every agent over, some, none
            for compiled, ref in (
                    (actuation._rate_limited(u, prev, bound),
                     actuation.rate_limited(u, prev, bound)),
                    (actuation._saturated(u, bound), actuation.saturated(u, bound))):
                assert _same(compiled[0], ref[0]) and compiled[1] == ref[1]
                if not ref[1]:  # nothing limited: u itself, as numpy's form returns it
                    assert compiled[0] is u
        if n == 100:  # |u| as libm's hypot, not numpy's absolute
            m = np.hypot(u.real, u.imag)
            assert not _same(actuation._saturated(u, 2.0)[0],
                             np.where(m > 2.0, u * (2.0 / np.where(m > 2.0, m, 1.0)), u))


@pytest.mark.parametrize("n", SIZES)
def test_noise_compiled_is_numpys_sum_bit_for_bit(n: int) -> None:
    rng = np.random.default_rng(20 + n)
    for _ in range(20):
        z = _complex(rng, n)
        x, y = rng.standard_normal((2, n))
        if n >= 4:
            x[:2], y[1:3] = [0.0, -0.0], [-0.0, 0.0]
        for std in (0.05, 1.0):
            assert _same(added(z, std, x, y), z + std * (x + 1j * y))


def test_noise_compiled_keeps_numpys_signed_zeros() -> None:
    # Where a product is zero (a zero draw, an underflow) numpy's complex product gives its
    # zero terms signs that a sum per axis does not.
    grid = np.array(list(itertools.product([0.0, -0.0], [0.0, -0.0], [0.0, -0.0, 1.0, -1.0],
                                           [0.0, -0.0, 1.0, -1.0])))
    z, x, y = grid[:, 0] + 1j * grid[:, 1], grid[:, 2], grid[:, 3]
    for std in (0.0, 1e-300):
        ref = z + std * (x + 1j * y)
        assert _same(added(z, std, x, y), ref)
        naive = np.empty(len(z), complex)
        naive.real, naive.imag = z.real + std * x, z.imag + std * y
        assert not _same(naive, ref)


def test_the_limits_and_the_noise_round_as_numpy_does_with_its_dispatch_free() -> None:
    # With numpy's dispatch free (RECTFORM_CPU_DISPATCH=free) its complex loops fuse their
    # multiply-adds on an FMA CPU, and the compiled limits and noise follow them there too.
    probe = ("import controllers, numpy as np, controllers.kernels.arith as a, json\n"
             "from sim.pipeline import actuation as m\n"
             "from sim.pipeline.noise import added\n"
             "r = np.random.default_rng(3); ok = True\n"
             "for n in (1, 100, 2000):\n"
             "    u = 3 * (r.standard_normal(n) + 1j * r.standard_normal(n))\n"
             "    p = r.standard_normal(n) + 1j * r.standard_normal(n)\n"
             "    x, y = r.standard_normal((2, n))\n"
             "    for b in (0.5, 2.0):\n"
             "        for c, f in ((m._rate_limited(u, p, b), m.rate_limited(u, p, b)),\n"
             "                     (m._saturated(u, b), m.saturated(u, b))):\n"
             "            ok &= c[1] == f[1] and c[0].tobytes() == f[0].tobytes()\n"
             "    ok &= added(u, 0.05, x, y).tobytes() == (u + 0.05 * (x + 1j * y)).tobytes()\n"
             "print(json.dumps([a.FUSED, bool(ok)]))\n")
    env = {k: v for k, v in os.environ.items()
           if k not in ("NPY_DISABLE_CPU_FEATURES", "NUMBA_CPU_NAME")}
    out = subprocess.run([sys.executable, "-c", probe],
                         env=env | {"RECTFORM_CPU_DISPATCH": "free"}, check=True,
                         capture_output=True, text=True, timeout=300).stdout
    fused, same = json.loads(out)
    assert same, fused
    cpu = Path("/proc/cpuinfo")
    assert fused == (cpu.exists() and " fma " in cpu.read_text())  # the loops did fuse
