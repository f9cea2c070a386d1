"""Fuzzing: mutated valid documents give a Setup or a ScenarioError, nothing else."""

from __future__ import annotations

import copy
from pathlib import Path

import yaml
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from sim.scenario import ScenarioError, Setup

DATA = Path(__file__).resolve().parents[2] / "data"
BASES = [yaml.safe_load((DATA / f).read_text())
         for f in ("hexagon.yaml", "leaders.yaml", "randomized.yaml")]

SCALARS = st.one_of(
    st.none(),
    st.booleans(),
    st.integers(-3, 12),
    st.floats(allow_nan=True, allow_infinity=True),
    st.sampled_from([0, -1, 1e9, 1e12, 2**40, 1e-300, "auto", "random", "ring", "grid",
                     "formation", "linear", "waypoints", "normal", "uniform", "#00ff00", ""]),
    st.text(max_size=8),
)
VALUES = st.recursive(
    SCALARS,
    lambda inner: st.lists(inner, max_size=4) | st.dictionaries(st.text(max_size=6), inner,
                                                                max_size=3),
    max_leaves=8,
)
KEYS = st.one_of(st.text(max_size=8), st.sampled_from(sorted(
    {k for b in BASES for k in b} | {"generator", "points", "radius", "edges", "circulant"})))


def _paths(node, path=()):
    yield path
    if isinstance(node, dict):
        for k, v in node.items():
            yield from _paths(v, (*path, k))
    elif isinstance(node, list):
        for i, v in enumerate(node):
            yield from _paths(v, (*path, i))


def _get(node, path):
    for el in path:
        node = node[el]
    return node


@st.composite
def mutated_documents(draw):
    doc = copy.deepcopy(draw(st.sampled_from(BASES)))
    for _ in range(draw(st.integers(1, 3))):
        path = draw(st.sampled_from(list(_paths(doc))))
        op = draw(st.sampled_from(["delete", "replace", "insert"]))
        if not path:
            if op == "replace" and draw(st.booleans()):
                doc = draw(VALUES)
            continue
        parent = _get(doc, path[:-1])
        if op == "delete":
            del parent[path[-1]]
        elif op == "replace":
            parent[path[-1]] = draw(VALUES)
        else:
            target = _get(doc, path)
            if isinstance(target, dict):
                target[draw(KEYS)] = draw(VALUES)
            elif isinstance(target, list):
                target.insert(draw(st.integers(0, len(target))), draw(VALUES))
            else:
                parent[path[-1]] = draw(VALUES)
        if not isinstance(doc, dict | list):
            break
    return yaml.safe_dump(doc, sort_keys=False, allow_unicode=True)


@settings(max_examples=200, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(mutated_documents())
def test_fuzzed_documents_give_a_setup_or_a_scenario_error(kit, text):
    try:
        setup = kit.build_quiet(text, source="fuzz.yaml")
    except ScenarioError as e:
        assert str(e).startswith("fuzz.yaml")
        assert all(i.message for i in e.issues)
    else:
        assert isinstance(setup, Setup) and setup.p0.size == setup.law.n
