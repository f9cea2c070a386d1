"""The formation-v1 suite: deterministic episodes, a hash that follows the manifest, test
seeds from the hash and the salt, validated draws (a bad one is redrawn), exports that
``rectform`` runs, and unknown names refused with what exists."""

from __future__ import annotations

import copy
import json
import subprocess
import sys
from pathlib import Path
from typing import Any

import numpy as np
import pytest
import yaml

from sim.benchmark import families as fam
from sim.benchmark import suite as suite_mod
from sim.benchmark.errors import SuiteError
from sim.benchmark.reference import scenario_text
from sim.benchmark.suite import (
    derive_test_seeds,
    episodes,
    export,
    from_manifest,
    load_suite,
    manifest_hash,
)
from sim.core.errors import ExitCode
from sim.pipeline.simulation import Simulation
from sim.scenario import load, loads

SMALL = {"families": ["swap"], "robots": ["double_integrator"], "quick": True}


def _rows(items: list[suite_mod.Episode]) -> str:
    return json.dumps([{**ep.__dict__, "healthy": ep.healthy} for ep in items], sort_keys=True)


def test_same_manifest_same_episodes_bit_for_bit(monkeypatch: pytest.MonkeyPatch) -> None:
    suite = load_suite()
    first = _rows(episodes(suite, **SMALL))  # from the shipped validations
    monkeypatch.setattr(suite_mod, "_STARTS", {})  # draw and validate again from scratch
    monkeypatch.setattr(suite_mod, "validated_starts", lambda suite: {})
    assert _rows(episodes(load_suite(), **SMALL)) == first
    again = episodes(suite, **SMALL)
    assert [e.episode_id for e in again] == [
        "swap/ideal/double_integrator/0", "swap/realistic/double_integrator/0",
        "swap/harsh/double_integrator/0"]
    ideal, realistic, harsh = again
    # one start for every tier: the tiers differ only in what they disturb
    assert ideal.document["agents"] == realistic.document["agents"] == harsh.document["agents"]
    assert "disturbances" not in ideal.document
    assert realistic.document["disturbances"]["comms"] == {"latency": [0.033, 0.1],
                                                           "loss": 0.05}
    fault = harsh.document["disturbances"]["faults"][0]
    assert harsh.healthy == tuple(k for k in range(6) if k != fault["agent"])
    assert ideal.healthy is None and ideal.t_ref == harsh.t_ref > 0
    assert ideal.initial_error >= 5 * ideal.tolerance


def test_manifest_hash_follows_every_parameter() -> None:
    suite = load_suite()
    assert suite.manifest_sha256 == manifest_hash(suite.manifest)
    changed = copy.deepcopy(suite.manifest)
    changed["families"]["swap"]["noise"] = 0.11
    other = from_manifest(changed)
    assert other.manifest_sha256 != suite.manifest_sha256
    assert set(other.test_seeds).isdisjoint(suite.test_seeds)
    # the test seeds are the hash and the released salt, nothing else
    assert suite.test_seeds == derive_test_seeds(suite.manifest_sha256, suite.salt, 5)
    assert derive_test_seeds(suite.manifest_sha256, "another salt", 5) != suite.test_seeds
    assert not set(suite.test_seeds) & set(suite.dev_seeds)


def test_seed_selections_name_their_split() -> None:
    suite = load_suite()
    chosen = suite_mod._seeds(suite, [suite.dev_seeds[1], suite.test_seeds[0], 12345])
    assert chosen == [(suite.dev_seeds[1], "dev"), (suite.test_seeds[0], "test"),
                      (12345, "custom")]


@pytest.mark.parametrize(("kwargs", "named", "allowed"), [
    ({"families": ["swapp"]}, "family: got 'swapp'", "swap"),
    ({"tiers": ["easy"]}, "tier: got 'easy'", "ideal, realistic, harsh"),
    ({"robots": ["drone"]}, "robot: got 'drone'", "double_integrator, unicycle"),
    ({"seeds": "train"}, "seeds: got 'train'", "dev, test"),
    ({"seeds": -1}, "seeds: got -1", "dev, test"),
])
def test_unknown_names_exit_2_naming_what_exists(kwargs: dict[str, Any], named: str,
                                                 allowed: str) -> None:
    with pytest.raises(SuiteError) as err:
        episodes(load_suite(), **kwargs)
    assert err.value.exit_code == ExitCode.INVALID
    assert named in str(err.value) and allowed in str(err.value)


def test_unknown_suite_exits_2() -> None:
    with pytest.raises(SuiteError, match="suite: got 'formation-v0'; allowed: formation-v1"):
        load_suite("formation-v0")


def test_a_bad_draw_is_redrawn_and_counted(monkeypatch: pytest.MonkeyPatch) -> None:
    calls: list[int] = []

    def first_overlaps(params: Any, rng: np.random.Generator) -> fam.Layout:
        layout = fam.swap(params, rng)
        calls.append(1)
        if len(calls) == 1:  # every box on one spot: the start is not collision-free
            for agent in layout.document["agents"]:
                agent["pose"][:2] = [0.0, 0.0]
        return layout

    monkeypatch.setattr(suite_mod, "_STARTS", {})
    monkeypatch.setattr(suite_mod, "validated_starts", lambda suite: {})
    monkeypatch.setitem(suite_mod.GENERATORS, "swap", first_overlaps)
    (ep,) = episodes(load_suite(), families=["swap"], tiers=["ideal"],
                     robots=["double_integrator"], quick=True)
    assert ep.redraws == 1 and len(calls) == 2
    monkeypatch.setattr(suite_mod, "_STARTS", {})
    monkeypatch.setitem(suite_mod.GENERATORS, "swap", fam.swap)
    (clean,) = episodes(load_suite(), families=["swap"], tiers=["ideal"],
                        robots=["double_integrator"], quick=True)
    assert clean.redraws == 0 and clean.document != ep.document


def test_a_draw_that_never_validates_is_refused_with_its_reason() -> None:
    manifest = copy.deepcopy(load_suite().manifest)
    manifest["max_redraws"] = 2
    manifest["families"]["swap"]["tolerance"] = 1.0  # no start is 5 tolerances off
    with pytest.raises(SuiteError, match=r"no valid draw in 3; the last: initial formation "
                       r"error .*; allowed: at least 5 x the tolerance 1"):
        episodes(from_manifest(manifest), families=["swap"], quick=True)


def test_export_round_trips_through_validate_and_run(tmp_path: Path) -> None:
    items = episodes(load_suite(), families=["swap"], robots=["unicycle"], quick=True)
    paths = export(items, tmp_path)
    assert [p.relative_to(tmp_path).as_posix() for p in paths] == [
        f"swap/{t}/unicycle/0.yaml" for t in ("ideal", "realistic", "harsh")]
    assert not list(tmp_path.rglob("*.part*"))
    done = subprocess.run([sys.executable, "-m", "sim.cli", "validate", *map(str, paths)],
                          capture_output=True, text=True, check=False)
    assert done.returncode == 0, done.stdout + done.stderr
    for ep, path in zip(items, paths, strict=True):
        assert yaml.safe_load(path.read_text(encoding="utf-8")) == ep.document
    ep, path = items[1], paths[1]
    digests = []
    for scenario in (load(path), loads(scenario_text(ep.document))):
        sim = Simulation(scenario)
        while not sim.done:
            sim.step()
        digests.append(sim.result().summary["trajectory_sha256"])
    assert digests[0] == digests[1]


def test_the_shipped_validations_belong_to_the_manifest() -> None:
    suite = load_suite()
    shipped = suite_mod.validated_starts(suite)  # empty if the manifest changed since
    expected = {f"{f}/{r}/{s}" for f in suite.families
                for r in suite.family(f).get("robots", suite.robots)
                for split in (suite.dev_seeds, suite.test_seeds)
                for s in (split[:1] if suite.family(f).get("seeds") == 1 else split)}
    assert set(shipped) == expected
    assert all(v["t_ref"] > 0 and 0 <= v["redraws"] <= 20 for v in shipped.values())
    changed = copy.deepcopy(suite.manifest)
    changed["max_redraws"] = 19
    assert suite_mod.validated_starts(from_manifest(changed)) == {}
