"""The key numbers and the failure messages of one run, read from its summary.

The one place that decides what a run's outcome looks like to a reader: the terminal table
of ``rectform run``, the JUnit properties, the GitHub step summary, the pytest plugin's
failure messages and the HTML report all call these functions.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

from sim.certificates.verdict import problems as certificate_problems

#: Columns of :func:`table_row`.
from sim.core.summary import Summary

COLUMNS = ("scenario", "passed", "min clear (pymunk)", "contacts", "links lost",
           "form. error", "wall s")


def least_clearance(summary: Summary) -> float | None:
    """pymunk's least clearance to agents and obstacles (m); None beyond the audit radius."""
    clr = summary["min_clearance"]
    pm = [x for x in (clr["agents"]["pymunk"], clr["obstacles"]["pymunk"]) if x is not None]
    return min(pm) if pm else None


def clearance_text(summary: Summary) -> str:
    """:func:`least_clearance` to 4 decimals, or ``>R`` with R the audit radius."""
    least = least_clearance(summary)
    return f"{least:.4f}" if least is not None else f">{summary['min_clearance']['audit_radius']}"


def verdict(summary: Summary) -> str:
    """``"passed"``, ``"failed"`` (an expectation failed) or the status of a run that did not
    complete (``"diverged"``, ``"interrupted"``)."""
    if summary["passed"]:
        return "passed"
    return "failed" if summary["status"] == "completed" else str(summary["status"])


def _number(x: Any, spec: str) -> str:
    # float() also reads back summary.json's "inf" / "-inf"; null (NaN) shows as "none".
    return "none" if x is None else format(float(x), spec)


def table_row(summary: Summary) -> list[str]:
    """One row of the terminal table, under :data:`COLUMNS`."""
    word = verdict(summary)
    status = {"passed": "yes", "failed": "NO"}.get(word, word.upper())
    return [summary["scenario"], status, clearance_text(summary),
            str(summary["contact_count"]), str(summary["links"]["lost"]),
            _number(summary["formation"]["final_error"], ".2e"),
            _number(summary["wall_time"], ".1f")]


def key_metrics(summary: Summary) -> dict[str, Any]:
    """The numbers a CI page shows for a run, by name.

    Keys: ``contacts``, ``least_clearance`` (m, pymunk; None beyond the audit radius),
    ``audit_radius``, ``links_lost``, ``final_formation_error``, ``wall_time`` (s),
    ``seed``, ``status``.
    """
    return {
        "contacts": summary["contact_count"],
        "least_clearance": least_clearance(summary),
        "audit_radius": summary["min_clearance"]["audit_radius"],
        "links_lost": summary["links"]["lost"],
        "final_formation_error": summary["formation"]["final_error"],
        "wall_time": summary["wall_time"],
        "seed": summary["seed"],
        "status": summary["status"],
    }


def show(value: Any) -> str:
    """A value as the scenario file would spell it: ``true``, ``none``, 6 significant digits."""
    if isinstance(value, bool):
        return "true" if value else "false"
    if value is None:
        return "none"
    if isinstance(value, float):
        return f"{value:.6g}"
    return str(value)


def failed_expectations(summary: Summary) -> list[Mapping[str, Any]]:
    """The entries of ``summary["expectations"]`` that did not pass, in order."""
    return [e for e in summary["expectations"] if not e["passed"]]


def expectation_message(e: Mapping[str, Any]) -> str:
    """``expectation NAME failed: expected X, observed Y`` for one failed expectation."""
    return (f"expectation {e['name']} failed: expected {show(e['expected'])}, "
            f"observed {show(e['observed'])}")


def problems(summary: Summary) -> list[str]:
    """Why a run did not pass, one line each: how it ended (if it did not complete), then
    every failed expectation, then every certificate that does not discriminate (with
    ``--controls``). Empty for a passing run."""
    lines = []
    if summary["status"] != "completed":
        lines.append(f"run {summary['status']}: {summary['reason']}")
    lines.extend(expectation_message(e) for e in failed_expectations(summary))
    lines.extend(certificate_problems(summary.get("certificates") or {}))
    return lines
