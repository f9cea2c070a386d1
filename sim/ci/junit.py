"""JUnit XML of a ``rectform run``: what GitLab, Jenkins and GitHub test reporters read.

The file follows the common JUnit schema (the Jenkins xunit plugin's ``junit-10.xsd``, which
GitLab also reads). That schema allows ``properties`` on a ``testsuite`` only, so each
scenario is its own ``testsuite`` holding the run's key numbers and one ``testcase``:

- ``testcase``: ``classname`` is the scenario's folder, ``name`` the scenario's name;
- ``failure``: at most one per testcase, so that every reader counts one failed test per
  failed scenario (a reader counts ``failure`` elements, not testcases). It lists every
  broken promise: each failed expectation (expected and observed) and, with ``--controls``,
  each certificate that does not discriminate; its ``type`` names their kinds
  (``expectation``, ``certificate`` or both) and its message counts them. The property
  ``certificate.NAME`` of each certificate reads ``discriminates`` or ``does not
  discriminate`` with the counts;
- ``error``: type ``invalid`` for an invalid scenario file, type ``crash`` for a run that
  raised (the exception, its traceback as text), or the status of a run that did not
  complete (``diverged``, ``interrupted``) with its reason;
- ``skipped``: a file that was not run (another file was invalid, Ctrl-C);
- ``system-out``: the scenario file and the paths of the files the run wrote (summary,
  trajectory, MP4, poster, plot).
"""

from __future__ import annotations

import xml.etree.ElementTree as ET
from collections.abc import Sequence
from datetime import UTC, datetime
from pathlib import Path

from sim.certificates.verdict import problems as certificate_problems
from sim.certificates.verdict import value as certificate_value
from sim.ci.case import Case
from sim.ci.digest import failed_expectations, key_metrics, show
from sim.core.io import atomic_path
from sim.core.summary import Summary
from sim.core.xmltext import seconds, xml_text


def _testcase(case: Case) -> tuple[ET.Element, dict[str, int]]:
    s = case.summary
    counts = {"failures": 0, "errors": 0, "skipped": 0}
    tc = ET.Element("testcase", classname=xml_text(case.classname), name=xml_text(case.name),
                    time=seconds(s["wall_time"] if s is not None else 0.0))
    if case.error is not None:
        first = case.error.splitlines()[0] if case.error else "invalid scenario"
        ET.SubElement(tc, "error", type="invalid",
                      message=xml_text(first)).text = xml_text(case.error)
        counts["errors"] += 1
    elif case.crash is not None:
        last = case.crash.strip().splitlines()[-1] if case.crash.strip() else "crash"
        ET.SubElement(tc, "error", type="crash", message=xml_text(f"the run crashed: {last}")
                      ).text = xml_text(case.crash)
        counts["errors"] += 1
    elif s is None:
        ET.SubElement(tc, "skipped", message=xml_text(f"not run: {case.skipped}"))
        counts["skipped"] += 1
    elif s["status"] != "completed":
        reason = f"run {s['status']}: {s['reason']}"
        ET.SubElement(tc, "error", type=str(s["status"]), message=xml_text(reason)).text = (
            xml_text("\n".join(case.problems)))
        counts["errors"] += 1
    else:
        failure = _failure(s)
        if failure is not None:
            tc.append(failure)
            counts["failures"] += 1
    out = [f"scenario: {case.file}"] + [f"{label}: {p}" for label, p in case.files.items()]
    ET.SubElement(tc, "system-out").text = xml_text("\n".join(out))
    return tc, counts


def _failure(s: Summary) -> ET.Element | None:
    """The one ``failure`` of a completed run that broke promises (None when it kept all)."""
    broken = [(f"{e['name']}: expected {show(e['expected'])}, observed {show(e['observed'])}",
               f"expectation {e['name']}\nexpected: {show(e['expected'])}\n"
               f"observed: {show(e['observed'])}") for e in failed_expectations(s)]
    kinds = ["expectation"] * bool(broken)
    certs = certificate_problems(s.get("certificates") or {})
    broken += [(line, line) for line in certs]
    kinds += ["certificate"] * bool(certs)
    if not broken:
        return None
    head = broken[0][0] if len(broken) == 1 else (
        f"{len(broken)} promises broken: " + "; ".join(msg for msg, _ in broken))
    failure = ET.Element("failure", type=" ".join(kinds), message=xml_text(head))
    failure.text = xml_text("\n\n".join(text for _, text in broken))
    return failure


def document(cases: Sequence[Case], name: str = "rectform") -> ET.Element:
    """The ``testsuites`` element of ``cases`` (one ``testsuite`` per case)."""
    root = ET.Element("testsuites", name=name)
    totals = {"tests": 0, "failures": 0, "errors": 0}
    wall = 0.0
    stamp = datetime.now(UTC).replace(microsecond=0).isoformat()
    for case in cases:
        tc, counts = _testcase(case)
        t = float(tc.get("time", "0"))
        suite = ET.SubElement(
            root, "testsuite", name=xml_text(f"{case.classname}.{case.name}"), tests="1",
            failures=str(counts["failures"]), errors=str(counts["errors"]),
            skipped=str(counts["skipped"]), time=seconds(t), timestamp=stamp,
            file=xml_text(str(case.file)))
        if case.summary is not None:
            props = ET.SubElement(suite, "properties")
            for key, value in key_metrics(case.summary).items():
                ET.SubElement(props, "property", name=key, value=xml_text(show(value)))
            for name, c in (case.summary.get("certificates") or {}).items():
                ET.SubElement(props, "property", name=f"certificate.{name}",
                              value=xml_text(certificate_value(c)))
        suite.append(tc)
        totals["tests"] += 1
        totals["failures"] += counts["failures"]
        totals["errors"] += counts["errors"]
        wall += t
    root.set("tests", str(totals["tests"]))
    root.set("failures", str(totals["failures"]))
    root.set("errors", str(totals["errors"]))
    root.set("time", seconds(wall))
    return root


def write_junit(path: str | Path, cases: Sequence[Case], name: str = "rectform") -> None:
    """Write the JUnit XML of ``cases`` to ``path`` (atomically)."""
    tree = ET.ElementTree(document(cases, name))
    ET.indent(tree)
    with atomic_path(path) as tmp:
        tree.write(tmp, encoding="utf-8", xml_declaration=True)
