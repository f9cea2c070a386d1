"""The runs of ``rectform run --controls``: each claimed certificate's negative controls
and the scenario itself on the same perturbed starts, on the batch layer's process pool
(:mod:`sim.batch`)."""

from __future__ import annotations

import warnings
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any

from controllers.registry import row
from sim.batch.backends import make_backend
from sim.batch.execute import run_rows
from sim.batch.rows import run_seed
from sim.batch.task import Task, guarded_row
from sim.certificates.verdict import BREAKS, CERTIFICATES, PERTURBATION, RUNS, TURNING_CONTACT
from sim.core.summary import Summary
from sim.pipeline.runner import run
from sim.scenario import Scenario, ScenarioWarning, loads
from sim.scenario.dynamics import DynamicsSpec, limits

__all__ = ["Control", "certify", "claimed", "controls", "work"]


@dataclass(frozen=True)
class Control:
    """One negative control: what it changes and what breaks the certificate.

    Attributes
    ----------
    certificate : str
        ``collision_free``, ``connectivity_maintained`` or ``turning_contact``.
    label : str
        What is switched off, as a scenario reads (``gains.avoidance: false``).
    gains : dict
        Fields of ``gains:`` to replace.
    kind : str or None
        A controller to run instead (the kind a filter filters: ``nominal`` for ``cbf``).
    dynamics : dict or None
        A ``dynamics:`` block to run instead (the double integrator, for
        ``turning_contact``).
    breaks : str
        ``contact``, ``obstacle_contact``, ``link_lost`` or ``no_contact``.
    """

    certificate: str
    label: str
    gains: Mapping[str, Any] = field(default_factory=dict)
    kind: str | None = None
    dynamics: Mapping[str, Any] | None = None
    breaks: str = "contact"


def claimed(scenario: Scenario) -> list[str]:
    """The certificates the scenario's ``expect:`` block claims: those of
    :data:`CERTIFICATES` expected true, and ``turning_contact`` where a fleet of
    differential-drive boxes expects a contact."""
    out = [name for name in CERTIFICATES if getattr(scenario.expect, name) is True]
    spec = scenario.dynamics
    if (isinstance(spec, DynamicsSpec) and spec.model == "unicycle"
            and scenario.expect.contacts_at_least is not None):
        out.append(TURNING_CONTACT)
    return out


def _sliding(spec: DynamicsSpec) -> dict[str, Any]:
    """The double integrator with the unicycle's speed limit (``max_speed``, or what its
    wheels allow)."""
    speed = float(limits((spec.resolved(),))["max_speed"][0])
    return {"model": "double_integrator", "max_speed": speed}


def controls(scenario: Scenario, certificate: str) -> list[Control]:
    """The negative controls of ``certificate`` in ``scenario`` (empty: none exists), from
    the safety terms of its controller's row (:data:`controllers.registry.BUILTIN`): a filter
    is replaced by the kind it filters; the paper's terms are switched off one at a time
    (maintenance for connectivity; avoidance, and obstacle avoidance where there are
    obstacles, for collisions); a user class or a kind without terms has none. The control
    of ``turning_contact`` is the same fleet as double integrators (:func:`_sliding`),
    which breaks it by touching nobody."""
    if certificate == TURNING_CONTACT:
        assert isinstance(scenario.dynamics, DynamicsSpec)
        block = _sliding(scenario.dynamics)
        return [Control(certificate, f"dynamics: {{model: double_integrator, max_speed: "
                        f"{block['max_speed']:g}}}", dynamics=block, breaks="no_contact")]
    r = row(scenario.controller.kind)
    if r is None:
        return []
    if r.unfiltered is not None:
        return [Control(certificate, f"controller.kind: {r.unfiltered}", kind=r.unfiltered,
                        breaks="contact" if certificate == "collision_free" else "link_lost")]
    if certificate == "connectivity_maintained":
        return ([Control(certificate, "gains.maintenance: false", {"maintenance": False},
                         breaks="link_lost")] if "maintenance" in r.terms else [])
    out = ([Control(certificate, "gains.avoidance: false", {"avoidance": False})]
           if "avoidance" in r.terms else [])
    if scenario.obstacles and "obstacle_avoidance" in r.terms:
        out.append(Control(certificate, "gains.obstacle_avoidance: false",
                           {"obstacle_avoidance": False}, breaks="obstacle_contact"))
    return out


@dataclass(frozen=True)
class _Job(Task):
    """One perturbed start of the scenario (``control`` None) or of one control."""

    control: Control | None = None


def _outcome(summary: Summary) -> dict[str, Any]:
    contacts = summary["contacts"]
    return {"completed": summary["status"] == "completed",
            "contacts": int(summary["contact_count"]),
            "obstacle_contacts": sum(1 for c in contacts if c["kind"] == "agent-obstacle"),
            "links_lost": int(summary["links"]["lost"])}


def work(task: Task) -> dict[str, Any]:
    """What a pool worker does with a job: the run's outcome (contacts, agent-obstacle
    contacts, links lost); a run that raises gives the sweep's failed row."""
    if not isinstance(task, _Job):
        raise TypeError(f"certificate work needs a job, got {type(task).__name__}")

    def simulate() -> dict[str, Any]:
        with warnings.catch_warnings():  # the parent showed the scenario's warnings
            warnings.simplefilter("ignore", ScenarioWarning)
            sc = loads(task.text, task.source).with_randomize(PERTURBATION)
            c = task.control
            if c is not None and c.gains:
                sc = sc.with_gains(**c.gains)
            if c is not None and c.kind is not None:
                sc = sc.with_controller(c.kind)
            if c is not None and c.dynamics is not None:
                sc = sc.with_dynamics(dict(c.dynamics))
            summary = run(sc.build(seed=task.seed)).summary
        return {"index": task.index, "seed": task.seed, "status": summary["status"],
                **_outcome(summary)}

    return guarded_row(task.index, task.seed, simulate)


def _broken(row: Mapping[str, Any], how: str) -> bool | None:
    """Whether a run broke the certificate (``how``); None when it has no result."""
    if row.get("contacts") is None:
        return None
    if how == "link_lost":
        return bool(row["links_lost"] > 0)
    if how == "no_contact":
        return bool(row["contacts"] == 0)
    key = "obstacle_contacts" if how == "obstacle_contact" else "contacts"
    return bool(row[key] > 0) or not row["completed"]


def certify(text: str, source: str, scenario: Scenario, *, seed: int | None = None,
            workers: int | None = None) -> dict[str, Any]:
    """Run the scenario and the controls of its certificates on the perturbed starts.

    Parameters
    ----------
    text, source : str
        The scenario file's text and its path (the workers load it).
    scenario : Scenario
        The same, loaded.
    seed : int, optional
        The base of the seeds (default: the scenario's).
    workers : int, optional
        Worker processes (default: the CPUs, at most the runs).

    Returns
    -------
    dict
        ``perturbation`` (the ``randomize:`` block, the seeds, ``runs``, ``breaks``) and
        ``certificates``: per claimed certificate ``discriminates``, ``control`` (the
        controls' labels, ``;``-separated, or None), ``scenario`` (``{held, runs}``: the
        perturbed starts that kept it) and ``controls`` (each ``{control, broke, runs,
        discriminates}``).

    Raises
    ------
    KeyboardInterrupt
        Ctrl-C; the workers are stopped.
    sim.batch.errors.BatchAborted
        The worker processes cannot start.
    """
    names = claimed(scenario)
    base = scenario.seed if seed is None else seed
    seeds = [run_seed(base, k) for k in range(RUNS)]
    plan = {name: controls(scenario, name) for name in names}
    variants: list[Control | None] = [None] + [c for cs in plan.values() for c in cs]
    jobs = [_Job(text, source, v * RUNS + k, seed, control)
            for v, control in enumerate(variants) for k, seed in enumerate(seeds)]
    found: dict[str, Any] = {"perturbation": {"randomize": PERTURBATION, "seeds": seeds,
                                              "runs": RUNS, "breaks": BREAKS},
                             "certificates": {}}
    if not names:
        return found
    rows = run_rows(make_backend(None, workers, len(jobs), job=work), jobs)

    def runs_of(v: int) -> list[dict[str, Any]]:
        return [rows[v * RUNS + k] for k in range(RUNS)]

    own = runs_of(0)
    out = found["certificates"]
    v = 1
    for name in names:
        how = {"connectivity_maintained": "link_lost",
               TURNING_CONTACT: "no_contact"}.get(name, "contact")
        held = sum(1 for r in own if _broken(r, how) is False)
        checks: list[dict[str, Any]] = []
        for c in plan[name]:
            broke = sum(1 for r in runs_of(v) if _broken(r, c.breaks))
            checks.append({"control": c.label, "broke": broke, "runs": RUNS,
                           "discriminates": broke >= BREAKS})
            v += 1
        out[name] = {
            "discriminates": bool(checks) and held == RUNS
            and all(c["discriminates"] for c in checks),
            "control": "; ".join(c["control"] for c in checks) or None,
            "scenario": {"held": held, "runs": RUNS},
            "controls": checks,
        }
    return found
