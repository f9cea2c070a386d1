"""Seeds and the randomize: block: bit-identical replays, redraws of invalid draws, the
errors no draw can fix, and what a run drew (Setup.drawn)."""

from __future__ import annotations

import warnings

import numpy as np
import pytest

import sim.scenario.builder as builder
from controllers.geometry import signed_distance
from sim.scenario import RandomizeSpec, ScenarioWarning, loads
from sim.scenario.randomize import Draw, draw, magnitudes


def test_same_seed_is_bit_identical_and_seeds_differ(kit):
    s = loads(kit.RAND)
    a, b = s.build(), loads(kit.RAND).build()
    assert kit.fingerprint(a) == kit.fingerprint(b)
    assert a.seed == 11
    c = s.build(seed=12)
    fa, fc = kit.fingerprint(a), kit.fingerprint(c)
    for name in ("p0", "phi0", "v0", "lengths", "widths", "s", "alpha", "gains"):
        assert fa[name] != fc[name], name
    assert c.seed == 12
    assert kit.fingerprint(s.build(seed=12)) == fc
    # the draws are within their bounds
    assert 4.0 <= c.gains.mu3 <= 6.0 and 1.5 <= c.law.alpha <= 2.5
    assert np.all((c.lengths >= 0.45) & (c.lengths <= 0.55))


def test_invalid_draws_are_redrawn(kit, monkeypatch):
    calls = []
    real = builder.draw

    def counting(*args, **kwargs):
        calls.append(1)
        return real(*args, **kwargs)

    monkeypatch.setattr(builder, "draw", counting)
    text = kit.HEX + "randomize:\n  position: {dist: normal, sigma: 0.9}\n"
    s = loads(text)
    attempts = []
    for seed in range(12):
        calls.clear()
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", ScenarioWarning)
            setup = s.build(seed=seed)
        attempts.append(len(calls))
        p, phi, ln, w = setup.p0, setup.phi0, setup.lengths, setup.widths
        i, j = np.triu_indices(6, 1)
        assert signed_distance(p[i], phi[i], ln[i], w[i], p[j], phi[j], ln[j], w[j])[0].min() > 0
    assert max(attempts) > 1  # some seeds needed a redraw


def test_randomize_that_overlaps_at_every_draw_is_a_clear_error(kit):
    text = kit.HEX + "randomize:\n  size: {dist: uniform, low: 5, high: 6}\n  max_attempts: 7\n"
    msg = kit.error_of(text)
    assert msg.startswith(f"bad.yaml:{kit.line_of(text, 'randomize:')}: randomize: ")
    assert "no valid draw in 7 attempts (overlap: 7)" in msg
    assert "allowed: a randomize block that can produce a valid scenario" in msg
    assert "overlap at t=0" in msg


def test_errors_that_no_draw_can_fix_are_not_wrapped(kit):
    text = (kit.edit(kit.HEX, "  mu1: 4.0392", "  mu1: 5.2")
            + "randomize:\n  position: {dist: normal, sigma: 0.1}\n")
    msg = kit.error_of(text)
    assert "randomize" not in msg and "gains.mu1: got 5.2" in msg


def test_drawn_gain_out_of_range_names_the_draw(kit):
    text = (kit.HEX + "randomize:\n  gains:\n    mu1: {dist: uniform, low: 5, high: 6}\n"
            "  max_attempts: 2\n")
    msg = kit.error_of(text)
    assert "no valid draw in 2 attempts (gains: 2)" in msg
    assert "randomize.gains.mu1: got 5." in msg and "(drawn by randomize.gains)" in msg


def test_setup_drawn_reports_what_the_randomize_block_drew(kit):
    nominal = loads(kit.RAND.split("randomize:")[0]).build()  # the generators' own stream
    assert nominal.drawn == {}
    for seed in range(4):
        s = loads(kit.RAND).build(seed)
        base = loads(kit.RAND.split("randomize:")[0]).build(seed)
        d = s.drawn
        assert list(d) == ["position_rms", "position_max", "velocity_rms", "velocity_max",
                           "heading_rms", "heading_max", "size_rms", "size_max", "alpha",
                           "mu3"]
        assert all(type(x) is float for x in d.values())
        for name, delta in (("position", s.p0 - base.p0), ("velocity", s.v0 - base.v0),
                            ("heading", s.phi0 - base.phi0)):
            assert d[f"{name}_rms"] == pytest.approx(np.sqrt(np.mean(np.abs(delta) ** 2)))
            assert d[f"{name}_max"] == pytest.approx(np.abs(delta).max())
        factors = np.concatenate([s.lengths / base.lengths, s.widths / base.widths])
        assert d["size_rms"] == pytest.approx(np.sqrt(np.mean((factors - 1) ** 2)))
        assert d["size_max"] == pytest.approx(np.abs(factors - 1).max())
        assert d["mu3"] == s.gains.mu3 and d["alpha"] == s.law.alpha
        assert d["position_max"] <= 0.3 * np.sqrt(2) and d["size_max"] <= 0.1


def test_setup_drawn_names_only_the_entries_of_the_block(kit):
    assert loads(kit.HEX).build().drawn == {}  # no randomize block
    only_heading = loads(kit.HEX + "randomize:\n  heading: {dist: normal, sigma: 0.1}\n").build()
    assert list(only_heading.drawn) == ["heading_rms", "heading_max"]
    only_gain = loads(kit.HEX + "randomize:\n  gains:\n    mu4: {dist: uniform, low: 1, "
                      "high: 2}\n").build(3)
    assert only_gain.drawn == {"mu4": only_gain.gains.mu4} and 1 <= only_gain.gains.mu4 < 2
    nothing = loads(kit.HEX + "randomize:\n  max_attempts: 3\n").build()
    assert nothing.drawn == {}


def test_draws_do_not_depend_on_key_order():
    a = RandomizeSpec.model_validate({"heading": {"dist": "normal", "sigma": 1},
                                      "position": {"dist": "uniform", "low": 0, "high": 1},
                                      "gains": {"mu4": {"dist": "normal", "sigma": 1},
                                                "mu3": {"dist": "normal", "sigma": 1}}})
    b = RandomizeSpec.model_validate({"gains": {"mu3": {"dist": "normal", "sigma": 1},
                                                "mu4": {"dist": "normal", "sigma": 1}},
                                      "position": {"dist": "uniform", "low": 0, "high": 1},
                                      "heading": {"dist": "normal", "sigma": 1}})
    da, db = draw(a, 5, np.random.default_rng(1)), draw(b, 5, np.random.default_rng(1))
    for name in ("position", "velocity", "heading", "size"):
        np.testing.assert_array_equal(getattr(da, name), getattr(db, name))
    assert dict(da.gains) == dict(db.gains) and magnitudes(a, da) == magnitudes(b, db)
    identity = Draw.identity(5)
    assert magnitudes(a, identity) == {"position_rms": 0.0, "position_max": 0.0,
                                       "heading_rms": 0.0, "heading_max": 0.0}
