"""The key numbers and the failure messages of one run, read from its summary.

The one place that decides what a run's outcome looks like to a reader: the terminal table
of ``rectform run``, the JUnit properties, the GitHub step summary, the pytest plugin's
failure messages and the HTML report all call these functions (and lay the rows out with
:mod:`sim.core.table`).
"""

from __future__ import annotations

from typing import Any

from sim.certificates.verdict import problems as certificate_problems
from sim.core.summary import Expectation, Summary

#: Columns of :func:`table_row`.
COLUMNS = ("scenario", "passed", "min clear (pymunk)", "contacts", "links lost",
           "form. error", "peak speed", "mu3 needed / set", "stalls", "wall s")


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
    # A fixed-point cell of a huge value (a run on its way to diverging) keeps its width.
    if x is None:
        return "none"
    value = float(x)
    return format(value, ".3g" if spec.endswith("f") and abs(value) >= 1e6 else spec)


def peak_speed(summary: Summary) -> float | None:
    """The largest speed of any agent (m/s); None in a summary without it."""
    peak = summary.get("peak_speed")
    return None if peak is None else peak["value"]


def mu3_text(summary: Summary) -> str:
    """``needed / set``: the mu3 the worst entry at R_a needed (v^2 / (4 (R_a - r_a)),
    docs/paper.md) beside the scenario's; ``!`` when it needed more."""
    entry = summary["entry_speed"]
    needed, have = entry["mu3_bound"], entry["mu3"]
    short = "" if needed is None or float(needed) <= have else " !"
    return f"{_number(needed, '.3g')} / {have:g}{short}"


def stalls_text(summary: Summary) -> str:
    """``none``, or how many stalls and when the first started."""
    stalls = summary["stalls"]
    if not stalls:
        return "none"
    return f"{len(stalls)} from {stalls[0]['start']:.1f} s"


def table_row(summary: Summary) -> list[str]:
    """One row of the table, under :data:`COLUMNS`; the measured cells of a run that did
    not complete are partial (its status says so)."""
    word = verdict(summary)
    status = {"passed": "yes", "failed": "NO"}.get(word, word.upper())
    if "measured_until" in summary:
        status += f" at {summary['measured_until']:.4g} s"
    return [summary["scenario"], status, clearance_text(summary),
            str(summary["contact_count"]), str(summary["links"]["lost"]),
            _number(summary["formation"]["final_error"], ".2e"),
            _number(peak_speed(summary), ".2f"), mu3_text(summary), stalls_text(summary),
            _number(summary["wall_time"], ".1f")]


def key_metrics(summary: Summary) -> dict[str, Any]:
    """The numbers a CI page shows for a run, by name.

    Keys: ``contacts``, ``least_clearance`` (m, pymunk; None beyond the audit radius),
    ``audit_radius``, ``links_lost``, ``final_formation_error``, ``peak_speed`` (m/s),
    ``mu3_needed`` (by the worst entry at R_a), ``mu3_set``, ``stalls`` (how many),
    ``wall_time`` (s), ``seed``, ``status`` and, for a run that did not complete,
    ``measured_until`` (s: every other figure is measured up to then).
    """
    out = {
        "contacts": summary["contact_count"],
        "least_clearance": least_clearance(summary),
        "audit_radius": summary["min_clearance"]["audit_radius"],
        "links_lost": summary["links"]["lost"],
        "final_formation_error": summary["formation"]["final_error"],
        "peak_speed": peak_speed(summary),
        "mu3_needed": summary["entry_speed"]["mu3_bound"],
        "mu3_set": summary["entry_speed"]["mu3"],
        "stalls": len(summary["stalls"]),
        "wall_time": summary["wall_time"],
        "seed": summary["seed"],
        "status": summary["status"],
    }
    if "measured_until" in summary:
        out["measured_until"] = summary["measured_until"]
    return out


def show(value: Any) -> str:
    """A value as the scenario file would spell it: ``true``, ``none``, 6 significant digits."""
    if isinstance(value, bool):
        return "true" if value else "false"
    if value is None:
        return "none"
    if isinstance(value, float):
        return f"{value:.6g}"
    return str(value)


def failed_expectations(summary: Summary) -> list[Expectation]:
    """The entries of ``summary["expectations"]`` that failed, in order (none of a run that
    did not complete: its expectations are not judged)."""
    return [e for e in summary["expectations"] if e["passed"] is False]


def expectation_message(e: Expectation) -> str:
    """``expectation NAME failed: expected X, observed Y`` for one failed expectation;
    ``expectation NAME not judged: HOW (expected X, observed Y so far)`` for one of a run
    that did not complete."""
    if "not_judged" in e:
        return (f"expectation {e['name']} not judged: {e['not_judged']} (expected "
                f"{show(e['expected'])}, observed {show(e['observed'])} so far)")
    return (f"expectation {e['name']} failed: expected {show(e['expected'])}, "
            f"observed {show(e['observed'])}")


def result_word(e: Expectation) -> str:
    """An expectation's result in a table: ``pass``, ``FAIL`` or ``not judged: HOW``."""
    if "not_judged" in e:
        return f"not judged: {e['not_judged']}"
    return "pass" if e["passed"] else "FAIL"


def problems(summary: Summary) -> list[str]:
    """Why a run did not pass, one line each: how it ended (if it did not complete) and
    each expectation it did not judge, then every failed expectation, then every
    certificate that does not discriminate (with ``--controls``). Empty for a passing run."""
    lines = []
    if summary["status"] != "completed":
        lines.append(f"run {summary['status']}: {summary['reason']}")
    lines.extend(expectation_message(e) for e in summary["expectations"]
                 if e["passed"] is not True)
    lines.extend(certificate_problems(summary.get("certificates") or {}))
    return lines
