"""The benchmark's suites: the manifest, its hash and seeds, and the validated episodes
(docs/benchmark.md, "The suite").

A suite is a YAML manifest shipped in this package (``formation-v1.yaml``): families with
their parameters, tiers (disturbance blocks), robots (dynamics blocks), timing, gains, the
published dev seeds, the number of test seeds and the salt they are derived with, and the
generators' version. Its SHA-256 is taken over the manifest's canonical JSON, so a change
of any of it changes the hash; a released version is frozen, and a change makes the next.

An :class:`Episode` is one cell (family x tier x robot) at one seed: a full scenario
document, drawn by the family's generator (:mod:`sim.benchmark.families`) from a seed
sequence of (seed, family, robot, redraw) and validated (:mod:`sim.benchmark.validation`)
before it counts; a draw that fails is drawn again with the next redraw index, and the
count is kept. The start depends on the family, robot and seed, not on the tier, so the
tiers of one start differ only in what they disturb.
"""

from __future__ import annotations

import copy
import functools
import hashlib
import json
import zlib
from collections.abc import Container, Iterable, Iterator, Mapping, Sequence
from dataclasses import dataclass
from importlib import resources
from pathlib import Path
from typing import Any

import numpy as np
import yaml

from sim.benchmark.episode import Episode, Split
from sim.benchmark.errors import SuiteError
from sim.benchmark.families import GENERATORS, Layout
from sim.benchmark.reference import scenario_text
from sim.benchmark.validation import Verdict, validate
from sim.core.io import atomic_path

__all__ = ["SUITES", "Episode", "Suite", "draw_starts", "episodes", "export", "load_suite",
           "validated_starts"]

#: The suites shipped in this package (name -> manifest file).
SUITES = {"formation-v1": "formation-v1.yaml"}

@dataclass(frozen=True)
class Suite:
    """A suite's manifest, its canonical SHA-256 and its seeds.

    ``families``, ``tiers`` and ``robots`` are the names in the manifest's order;
    ``test_seeds`` are derived from ``manifest_sha256`` and ``salt``
    (:func:`derive_test_seeds`).
    """

    name: str
    version: int
    generator: int
    families: tuple[str, ...]
    tiers: tuple[str, ...]
    robots: tuple[str, ...]
    manifest: dict[str, Any]
    manifest_sha256: str
    dev_seeds: tuple[int, ...]
    test_seeds: tuple[int, ...]
    salt: str

    def family(self, name: str) -> dict[str, Any]:
        """The manifest parameters of family ``name``."""
        return dict(self.manifest["families"][name])


def canonical(manifest: Mapping[str, Any]) -> str:
    """The canonical JSON of a manifest: sorted keys, no spaces, ASCII."""
    return json.dumps(manifest, sort_keys=True, separators=(",", ":"), ensure_ascii=True,
                      allow_nan=False)


def manifest_hash(manifest: Mapping[str, Any]) -> str:
    """SHA-256 (hex) of :func:`canonical` ``manifest``."""
    return hashlib.sha256(canonical(manifest).encode("ascii")).hexdigest()


def derive_test_seeds(sha256: str, salt: str, count: int) -> tuple[int, ...]:
    """The ``count`` test seeds of a suite: the first 4 bytes of
    SHA-256(``"{sha256}:{salt}:{k}"``) for k = 0, 1, ... as unsigned integers. Nobody can
    tune on them before the salt is released, and anyone can recompute them after."""
    return tuple(int.from_bytes(hashlib.sha256(f"{sha256}:{salt}:{k}".encode()).digest()[:4],
                                "big") for k in range(count))


def from_manifest(manifest: Mapping[str, Any]) -> Suite:
    """A :class:`Suite` from a manifest mapping (the generators must know its families)."""
    unknown = [f for f in manifest["families"] if f not in GENERATORS]
    if unknown:
        raise SuiteError(f"suite {manifest['suite']}: families {', '.join(unknown)} have no "
                         f"generator; allowed: {', '.join(GENERATORS)}")
    sha = manifest_hash(manifest)
    seeds = manifest["seeds"]
    return Suite(name=str(manifest["suite"]), version=int(manifest["version"]),
                 generator=int(manifest["generator"]),
                 families=tuple(manifest["families"]), tiers=tuple(manifest["tiers"]),
                 robots=tuple(manifest["robots"]), manifest=copy.deepcopy(dict(manifest)),
                 manifest_sha256=sha, dev_seeds=tuple(int(s) for s in seeds["dev"]),
                 test_seeds=derive_test_seeds(sha, str(manifest["salt"]), int(seeds["test"])),
                 salt=str(manifest["salt"]))


def load_suite(name: str = "formation-v1") -> Suite:
    """The shipped suite ``name`` (:data:`SUITES`); an unknown name raises
    :class:`SuiteError` naming those that exist."""
    if name not in SUITES:
        raise SuiteError(f"suite: got {name!r}; allowed: {', '.join(SUITES)}")
    text = resources.files("sim.benchmark").joinpath(SUITES[name]).read_text("utf-8")
    return from_manifest(yaml.safe_load(text))


def _pick(what: str, given: Iterable[str] | None, known: tuple[str, ...]) -> tuple[str, ...]:
    if given is None:
        return known
    given = tuple(given)
    for g in given:
        if g not in known:
            raise SuiteError(f"{what}: got {g!r}; allowed: {', '.join(known)}")
    return tuple(k for k in known if k in given)  # the manifest's order


def _seeds(suite: Suite, seeds: str | int | Sequence[int]) -> list[tuple[int, Split]]:
    if seeds == "dev":
        return [(s, "dev") for s in suite.dev_seeds]
    if seeds == "test":
        return [(s, "test") for s in suite.test_seeds]
    if isinstance(seeds, bool) or isinstance(seeds, str):
        raise SuiteError(f"seeds: got {seeds!r}; allowed: dev, test, or integers >= 0")
    chosen = [seeds] if isinstance(seeds, int) else list(seeds)
    for s in chosen:
        if isinstance(s, bool) or not isinstance(s, int) or s < 0:
            raise SuiteError(f"seeds: got {s!r}; allowed: dev, test, or integers >= 0")
    dev, test = set(suite.dev_seeds), set(suite.test_seeds)
    return [(s, "dev" if s in dev else "test" if s in test else "custom") for s in chosen]


def _key(name: str) -> int:
    return zlib.crc32(name.encode())


def _stream(suite: Suite, seed: int, *names: str, redraw: int = 0) -> np.random.SeedSequence:
    return np.random.SeedSequence([seed, *(_key(n) for n in (suite.name, *names)), redraw])


def episodes(suite: Suite, *, families: Iterable[str] | None = None,
             tiers: Iterable[str] | None = None, robots: Iterable[str] | None = None,
             seeds: str | int | Sequence[int] = "dev", quick: bool = False) -> list[Episode]:
    """The validated episodes of ``suite``'s selected cells, family by family, then tier,
    robot and seed, in the manifest's order.

    Parameters
    ----------
    families, tiers, robots : names, optional
        The cells (default: all); an unknown name raises :class:`SuiteError` naming it
        and what exists.
    seeds : "dev", "test", int or sequence of int
        The published dev seeds, the derived test seeds, or any seeds (split "custom"
        unless they are dev or test seeds).
    quick : bool
        One seed per cell (the first), and no cell the manifest marks ``quick: false``
        (the 1,000-agent swarm).

    Raises
    ------
    SuiteError
        An unknown name or seed selection, or a draw that fails validation
        ``max_redraws`` times (the last reason in the message).
    """
    fams = _pick("family", families, suite.families)
    tiers_ = _pick("tier", tiers, suite.tiers)
    robots_ = _pick("robot", robots, suite.robots)
    chosen = _seeds(suite, seeds)
    if quick:
        chosen = chosen[:1]
    out = []
    for family in fams:
        params = suite.family(family)
        if quick and params.get("quick", True) is False:
            continue
        for tier in tiers_:
            if tier not in params.get("tiers", suite.tiers):
                continue
            for robot in robots_:
                if robot not in params.get("robots", suite.robots):
                    continue
                for seed, split in (chosen[:1] if params.get("seeds") == 1 else chosen):
                    out.append(_episode(suite, family, tier, robot, seed, split))
    return out


def _episode(suite: Suite, family: str, tier: str, robot: str, seed: int,
             split: Split) -> Episode:
    start = _start(suite, family, robot, seed)
    params = suite.family(family)
    doc = copy.deepcopy(start.document)
    healthy = _apply_tier(suite, doc, tier, family, robot, seed, start)
    doc["name"] = f"{suite.name}-{family}-{tier}-{robot}-{seed}"
    if healthy is not None:
        doc["expect"].pop("formation_error_below", None)  # the faulty agent never forms
    return Episode(suite=suite.name, version=suite.version, family=family, tier=tier,
                   robot=robot, seed=seed, split=split, document=doc,
                   tolerance=float(params["tolerance"]),
                   time_limit=float(params["time_limit"]),
                   judge_after=start.judge_after, healthy=healthy, redraws=start.redraws,
                   episode_id=f"{family}/{tier}/{robot}/{seed}", t_ref=start.t_ref,
                   initial_error=start.initial_error)


@dataclass(frozen=True)
class _Start:
    document: dict[str, Any]
    judge_after: float | None
    protected: tuple[int, ...]
    redraws: int
    t_ref: float
    initial_error: float


#: The validated starts of this process, by (suite hash, family, robot, seed): the
#: reference runs are made once per start, whichever tiers and selections ask for it.
_STARTS: dict[tuple[str, str, str, int], _Start] = {}


def _start(suite: Suite, family: str, robot: str, seed: int) -> _Start:
    key = (suite.manifest_sha256, family, robot, seed)
    if key not in _STARTS:
        known = validated_starts(suite).get(f"{family}/{robot}/{seed}")
        _STARTS[key] = (_draw(suite, family, robot, seed) if known is None
                        else _known(suite, family, robot, seed, known))
    return _STARTS[key]


def validated_starts(suite: Suite) -> dict[str, dict[str, Any]]:
    """The validations shipped beside the manifest (``<suite>.starts.json``, written by
    ``python -m tools.benchmark_starts``): per ``family/robot/seed`` of the dev and test
    seeds, the accepted redraw, ``t_ref`` and ``initial_error``, so that generating the
    released episodes runs no reference. Empty when the file is missing or was made from
    another manifest (its ``manifest_sha256`` differs): every start is then validated here."""
    data = _shipped(suite.name)
    if data.get("manifest_sha256") != suite.manifest_sha256:
        return {}
    return dict(data["starts"])


@functools.cache
def _shipped(name: str) -> dict[str, Any]:
    path = resources.files("sim.benchmark").joinpath(f"{name}.starts.json")
    return json.loads(path.read_text("utf-8")) if path.is_file() else {}


def _drawn(suite: Suite, family: str, robot: str, seed: int,
           redraw: int) -> tuple[Layout, dict[str, Any]]:
    ss = _stream(suite, seed, family, robot, redraw=redraw)
    layout = GENERATORS[family](suite.family(family), np.random.default_rng(ss))
    doc_seed = int(ss.spawn(1)[0].generate_state(1)[0])  # disturbances, weights
    return layout, _document(suite, family, robot, layout, doc_seed)


def _known(suite: Suite, family: str, robot: str, seed: int,
           known: Mapping[str, Any]) -> _Start:
    redraw = int(known["redraws"])
    layout, doc = _drawn(suite, family, robot, seed, redraw)
    return _Start(doc, layout.judge_after, layout.protected, redraw, float(known["t_ref"]),
                  float(known["initial_error"]))


def _draw(suite: Suite, family: str, robot: str, seed: int) -> _Start:
    params = suite.family(family)
    m = suite.manifest
    verdict: Verdict | None = None
    for redraw in range(int(m["max_redraws"]) + 1):
        layout, doc = _drawn(suite, family, robot, seed, redraw)
        verdict = validate(doc, float(params["tolerance"]), float(params["time_limit"]),
                           float(m["reference_fraction"]))
        if verdict.reason is None:
            assert verdict.t_ref is not None
            # nothing counts as formed before it is judged (the corridor: past the gap)
            t_ref = max(verdict.t_ref, layout.judge_after or 0.0)
            return _Start(doc, layout.judge_after, layout.protected, redraw, t_ref,
                          verdict.initial_error)
    assert verdict is not None
    raise SuiteError(f"{suite.name}: {family}/{robot} seed {seed}: no valid draw in "
                     f"{int(m['max_redraws']) + 1}; the last: {verdict.reason}")


def draw_starts(suite: Suite, done: Container[str] = ()) -> Iterator[tuple[str, dict[str, Any]]]:
    """Validate every start of the dev and test seeds here (no shipped validation is
    read), but those named in ``done``: what ``<suite>.starts.json`` holds, as
    ``(family/robot/seed, {redraws, t_ref, initial_error})`` one start at a time."""
    for split in ("dev", "test"):
        for family in suite.families:
            params = suite.family(family)
            chosen = _seeds(suite, split)
            for seed, _ in (chosen[:1] if params.get("seeds") == 1 else chosen):
                for robot in params.get("robots", suite.robots):
                    key = f"{family}/{robot}/{seed}"
                    if key in done:
                        continue
                    start = _draw(suite, family, robot, seed)
                    yield key, {"redraws": start.redraws, "t_ref": start.t_ref,
                                "initial_error": start.initial_error}


def _document(suite: Suite, family: str, robot: str, layout: Layout,
              doc_seed: int) -> dict[str, Any]:
    m, params = suite.manifest, suite.family(family)
    body = layout.document
    tol = float(params["tolerance"])
    doc: dict[str, Any] = {
        "name": f"{suite.name}-{family}-{robot}",
        "description": f"{suite.name} {family} on {robot} (sim.benchmark, generator "
                       f"{suite.generator}; suite sha256 {suite.manifest_sha256[:12]})",
        "seed": doc_seed,
        "agents": body["agents"],
        "formation": body["formation"],
        "sensing": body["sensing"],
    }
    for key in ("communication", "leaders"):
        if key in body:
            doc[key] = body[key]
    doc["gains"] = {**m["gains"], **params.get("gains", {}), **body.get("gains", {})}
    for key in ("initial", "obstacles"):
        if key in body:
            doc[key] = body[key]
    doc["dynamics"] = dict(m["robots"][robot])
    doc["timing"] = {"duration": float(params["time_limit"]), **m["timing"]}
    expect: dict[str, Any] = {"collision_free": True}
    if doc["gains"].get("maintenance", True):
        expect["connectivity_maintained"] = True
    expect["formation_error_below"] = tol
    expect["settle_tolerance"] = tol
    doc["expect"] = expect
    return doc


def _apply_tier(suite: Suite, doc: dict[str, Any], tier: str, family: str, robot: str,
                seed: int, start: _Start) -> tuple[int, ...] | None:
    block = copy.deepcopy(suite.manifest["tiers"][tier])
    fault = block.pop("fault", None)
    if block:
        doc["disturbances"] = block
    if fault is None:
        return None
    n = len(doc["agents"])
    allowed = [k for k in range(n) if k not in start.protected]
    rng = np.random.default_rng(_stream(suite, seed, family, robot, tier, redraw=start.redraws))
    agent = int(allowed[int(rng.integers(len(allowed)))])
    at = round(float(fault["at"]) * float(doc["timing"]["duration"]), 3)
    block["faults"] = [{"agent": agent, "at": at, "kind": fault["kind"]}]
    doc["disturbances"] = block
    return tuple(k for k in range(n) if k != agent)


def export(items: Iterable[Episode], directory: str | Path) -> list[Path]:
    """Write each episode as ``DIRECTORY/<family>/<tier>/<robot>/<seed>.yaml`` (atomically),
    a scenario file ``rectform run`` accepts; returns the paths in order."""
    root = Path(directory)
    paths = []
    for ep in items:
        path = root / f"{ep.episode_id}.yaml"
        header = (f"# {ep.suite} v{ep.version} episode {ep.episode_id} ({ep.split} seed); "
                  f"tolerance {ep.tolerance:g}, time limit {ep.time_limit:g} s, "
                  f"t_ref {ep.t_ref:g} s, redraws {ep.redraws}")
        if ep.judge_after is not None:
            header += f", judged after {ep.judge_after:g} s"
        if ep.healthy is not None:
            header += f", healthy agents {list(ep.healthy)}"
        with atomic_path(path) as tmp:
            tmp.write_text(f"{header}\n{scenario_text(ep.document)}", encoding="utf-8")
        paths.append(path)
    return paths


