"""The report of a sweep: rates, distributions and failing runs (``sweep.json``), the table.

Rates over the runs that ran (completed or diverged), each with its Wilson 95% interval:
collision-free (pymunk saw no contact and the run completed), connectivity kept
(``links_lost == 0``), formation reached (final error below the scenario's
``expect.formation_error_below``, else :data:`DEFAULT_FORMATION_TOLERANCE`) and passed
(every expectation of the scenario). A run without a result (an invalid draw, an error, a
crashed worker) is in no rate: ``not_ran`` counts those apart, by status, so that an
invalid draw never reads as a collision or a lost link (it still fails the sweep).
"""

from __future__ import annotations

import json
import math
import os
import shlex
from collections import Counter
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from sim.batch.rows import ROWS_FILE, outcomes, unlimited, unlimited_warning
from sim.batch.stats import distribution, proportion
from sim.core.errors import ExitCode
from sim.core.io import atomic_path
from sim.sweep.explain import by_parameter, diagnoses, theorem_check

__all__ = ["DEFAULT_FORMATION_TOLERANCE", "PLOT_FILE", "REPORT_FILE", "SweepReport",
           "aggregate", "replay_command", "write_report"]

#: Formation error below which a run counts as "formation reached" when the scenario's
#: ``expect.formation_error_below`` is not set.
DEFAULT_FORMATION_TOLERANCE = 0.05
REPORT_FILE, PLOT_FILE = "sweep.json", "sweep.png"
#: Failing runs printed by :meth:`SweepReport.table` (all are in ``sweep.json``).
TABLE_FAILURES = 20
#: Statuses of runs that simulated (their None metrics mean "beyond the audit radius" or
#: "never settled", not "unknown").
_RAN = ("completed", "diverged")
_RATE_LABELS = {"collision_free": "collision-free", "connectivity_kept": "connectivity kept",
                "formation_reached": "formation reached", "passed": "passed"}
_FAILING_KEYS = ("index", "seed", "status", "collision_free", "min_clearance", "contacts",
                 "links_lost", "final_error", "reason", "drawn", "mu3", "mu3_needed",
                 "mu3_met", "reachable", "stalls")


def replay_command(path: str | os.PathLike[str], seed: int | None) -> str:
    """The shell command that replays one run (a run without a seed is replayed by its file
    alone)."""
    cmd = f"rectform run {shlex.quote(str(path))}"
    return cmd if seed is None else f"{cmd} --seed {int(seed)}"


def _severity(row: Mapping[str, Any]) -> tuple[bool, float, int]:
    """Sort key, worst first: not collision-free before collision-free, then by minimum
    clearance; runs without any result (error, invalid, crashed) first of all."""
    clr = row["min_clearance"]
    if row["status"] not in _RAN:
        key = -math.inf
    else:
        key = math.inf if clr is None else float(clr)
    return (row["collision_free"] is True, key, int(row["index"]))


def aggregate(rows: Sequence[Mapping[str, Any]], tolerance: float,
              path: str) -> dict[str, Any]:
    """The statistics of ``sweep.json`` over ``rows``.

    Parameters
    ----------
    rows : sequence of Mapping
        Every row of the sweep (at least one).
    tolerance : float
        Formation error below which a run counts as "formation reached".
    path : str
        The scenario file (for the replay commands).

    Returns
    -------
    dict
        ``rates`` (over the runs that ran), ``not_ran`` (``count`` and ``by_status`` of the
        runs without a result), ``statuses``, ``distributions`` (min_clearance, settle_time),
        ``theorem_check``, ``diagnoses`` and ``by_parameter`` (:mod:`sim.sweep.explain`),
        ``failing`` (worst first, each with its replay ``command``) and ``unlimited``
        (the runs whose process was not held to the baseline CPU target,
        :func:`sim.batch.rows.unlimited`).
    """
    done = [r for r in rows if r["status"] in _RAN]
    rates = {name: proportion(sum(1 for r in done if test(r)), len(done))
             for name, test in outcomes(tolerance).items()}
    skipped = Counter(r["status"] for r in rows if r["status"] not in _RAN)
    failing = sorted((r for r in rows if not r["passed"]), key=_severity)
    dists = {}
    for key, none_means in (("min_clearance", "beyond_audit_radius"),
                            ("settle_time", "never_settled")):
        dist = distribution(r[key] for r in rows)
        ran = sum(1 for r in rows if r[key] is None and r["status"] in _RAN)
        dists[key] = {**dist, none_means: ran, "no_result": dist["missing"] - ran}
    return {
        "rates": rates,
        "not_ran": {"count": sum(skipped.values()), "by_status": dict(skipped.most_common())},
        "statuses": dict(Counter(r["status"] for r in rows).most_common()),
        "distributions": dists,
        "theorem_check": theorem_check(rows),
        "diagnoses": diagnoses(rows),
        "by_parameter": by_parameter(rows, tolerance),
        "failing": [{**{k: r[k] for k in _FAILING_KEYS},
                     "command": replay_command(path, r["seed"])} for r in failing],
        "unlimited": unlimited(rows),
    }


def write_report(path: Path, data: Mapping[str, Any]) -> None:
    """Write ``sweep.json`` (atomic; non-finite numbers are refused)."""
    with atomic_path(path) as tmp:
        tmp.write_text(json.dumps(data, indent=2, allow_nan=False) + "\n", encoding="utf-8")


@dataclass(frozen=True)
class SweepReport:
    """What a sweep produced.

    Attributes
    ----------
    data : dict
        The content of ``sweep.json``: scenario, seeds, backend, ``rates`` (count, runs, rate
        and Wilson 95% ``ci95`` of collision_free, connectivity_kept, formation_reached,
        passed), ``statuses``, ``distributions`` (min_clearance, settle_time),
        ``theorem_check`` (collision-free rate with mu3 above and below the bound of
        docs/paper.md §4), ``diagnoses`` (runs predicted unreachable, runs that stalled),
        ``by_parameter`` (outcome rates per bin of each drawn
        parameter), ``failing`` (worst first, each with its replay ``command``),
        ``unlimited`` (runs whose process was not held to the baseline CPU target).
    rows : tuple of dict
        The ``runs`` rows, by index.
    out : pathlib.Path
        The output folder.
    """

    data: dict[str, Any]
    rows: tuple[dict[str, Any], ...]
    out: Path

    @property
    def passed(self) -> bool:
        """Every run passed."""
        return all(r["passed"] for r in self.rows)

    @property
    def exit_code(self) -> int:
        """0 if every run passed, else 1."""
        return ExitCode.OK if self.passed else ExitCode.FAILED

    @property
    def rates(self) -> dict[str, dict[str, Any]]:
        """``data["rates"]``: count, runs, rate and ci95 of each rate."""
        return self.data["rates"]

    @property
    def failing(self) -> list[dict[str, Any]]:
        """``data["failing"]``: the failing runs, worst first, with their replay commands."""
        return self.data["failing"]

    def table(self) -> str:
        """The printed report."""
        d = self.data
        lines = [f"sweep {d['scenario']}: {d['runs']} runs ({d['resumed']} resumed), "
                 f"{d['backend']}, {d['wall_time']:.1f} s", ""]
        lines += _rate_lines(d)
        lines.append("")
        lines += _theorem_lines(d)
        lines.append("")
        lines += _distribution_lines(d)
        lines.append("")
        lines += _failing_lines(d)
        lines.append("")
        warning = unlimited_warning(self.rows)
        if warning is not None:
            lines += [warning, ""]
        lines.append(f"rows: {self.out / ROWS_FILE}; report: {self.out / REPORT_FILE}, "
                     f"{self.out / PLOT_FILE}")
        return "\n".join(lines)


def _rate_lines(d: Mapping[str, Any]) -> list[str]:
    lines = [f"{'':<30}{'runs':^9}  {'rate':>7}  95% CI (Wilson)"]
    for name, r in d["rates"].items():
        label = _RATE_LABELS[name]
        if name == "formation_reached":
            label += f" (< {d['formation_tolerance']:g})"
        cells = f"{'-':>7}"
        if r["ci95"] is not None:
            lo, hi = r["ci95"]
            cells = f"{100 * r['rate']:6.1f}%  [{100 * lo:.1f}%, {100 * hi:.1f}%]"
        lines.append(f"{label:<30}{r['count']:>4}/{r['runs']:<4}  {cells}")
    skipped = d["not_ran"]
    if skipped["count"]:
        kinds = ", ".join(f"{k} {c}" for k, c in skipped["by_status"].items())
        lines.append(f"{skipped['count']} run(s) without a result, in no rate ({kinds}); "
                     "see the failing runs")
    return lines


def _theorem_lines(d: Mapping[str, Any]) -> list[str]:
    check = d["theorem_check"]
    lines = [f"theorem check, collision-free runs by mu3 (docs/paper.md §4: {check['bound']})"]
    for key, label in (("met", "mu3 met the bound"), ("not_met", "mu3 below the bound")):
        r = check[key]
        if r["runs"]:
            lo, hi = r["ci95"]
            cells = f"{100 * r['rate']:6.1f}%  [{100 * lo:.1f}%, {100 * hi:.1f}%]"
        else:
            cells = f"{'-':>7}"
        lines.append(f"  {label:<28}{r['count']:>4}/{r['runs']:<4}  {cells}")
    if check["unknown"]:
        lines.append(f"  ({check['unknown']} run(s) without a result have no margin)")
    diag = d["diagnoses"]
    if diag["predicted_unreachable"] or diag["stalled"]:
        lines.append(f"formation predicted unreachable in {diag['predicted_unreachable']} of "
                     f"{d['runs']} runs; {diag['stalled']} run(s) stalled")
    return lines


def _distribution_lines(d: Mapping[str, Any]) -> list[str]:
    heads = ("min", "p5", "median", "p95", "max")
    lines = [f"{'':<30}" + "".join(f"{h:>10}" for h in heads)]
    notes = {"beyond_audit_radius": f"beyond the audit radius {d['audit_radius']:g} m",
             "never_settled": "never settled", "no_result": "no result"}
    for name, label in (("min_clearance", "min clearance (m, pymunk)"),
                        ("settle_time", "settle time (s)")):
        dist = d["distributions"][name]
        cells = "".join(f"{dist[h]:>10.4g}" if dist[h] is not None else f"{'-':>10}"
                        for h in heads)
        extra = "; ".join(f"{text}: {dist[k]}" for k, text in notes.items() if dist.get(k))
        lines.append(f"{label:<30}{cells}" + (f"  ({extra})" if extra else ""))
    return lines


def _failing_lines(d: Mapping[str, Any]) -> list[str]:
    fails = d["failing"]
    if not fails:
        return [f"all {d['runs']} runs passed"]
    lines = [f"{len(fails)} failing run(s), worst first:"]
    for f in fails[:TABLE_FAILURES]:
        clr = "-" if f["min_clearance"] is None else f"{f['min_clearance']:.4f}"
        why = "; ".join(_hints(f))
        why = f" ({why})" if why else ""
        lines.append(f"  run {f['index']:<5} {f['status']:<9} min clearance {clr:>8}  "
                     f"{f['command']}{why}")
    if len(fails) > TABLE_FAILURES:
        lines.append(f"  ... and {len(fails) - TABLE_FAILURES} more in {REPORT_FILE}")
    return lines


def _hints(f: Mapping[str, Any]) -> list[str]:
    """What a failing run's row says about why: its reason, a mu3 below the bound, a
    formation predicted unreachable, stalls."""
    hints = [f["reason"]] if f["reason"] else []
    if f["mu3_met"] is False:
        hints.append(f"mu3 {f['mu3']:.3g} below the {f['mu3_needed']:.3g} needed")
    if f["reachable"] is False:
        hints.append("formation predicted unreachable")
    if f["stalls"]:
        hints.append(f"{f['stalls']} stall(s)")
    return hints
