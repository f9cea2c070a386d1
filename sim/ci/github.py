"""GitHub Actions: ``::error`` annotations on the scenario file's line and the step summary.

Both are written only on GitHub Actions: annotations when ``GITHUB_ACTIONS`` is ``true``,
the Markdown table when ``GITHUB_STEP_SUMMARY`` names the runner's summary file (appended to,
as every step of a job does; the runner owns that file, so it is not replaced atomically).
Annotation paths are made relative to ``GITHUB_WORKSPACE`` (the checkout), as GitHub needs
them to point at a line of the diff.
"""

from __future__ import annotations

import os
import re
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import TYPE_CHECKING

from sim.ci.case import Row
from sim.ci.digest import COLUMNS, expectation_message, failed_expectations
from sim.core import table
from sim.core.summary import Summary

if TYPE_CHECKING:
    from sim.scenario import ScenarioError


def annotating(env: Mapping[str, str] = os.environ) -> bool:
    """Whether this process runs as a GitHub Actions step."""
    return env.get("GITHUB_ACTIONS") == "true"


def _escape(text: str, prop: bool = False) -> str:
    # GitHub's workflow-command encoding: data escapes %, CR, LF; properties also : and ,.
    text = text.replace("%", "%25").replace("\r", "%0D").replace("\n", "%0A")
    return text.replace(":", "%3A").replace(",", "%2C") if prop else text


def _repo_path(file: str, env: Mapping[str, str]) -> str:
    path = Path(file)
    root = env.get("GITHUB_WORKSPACE")
    if root:
        absolute = path.resolve()
        if absolute.is_relative_to(Path(root).resolve()):
            return absolute.relative_to(Path(root).resolve()).as_posix()
    return path.as_posix()


def error_command(message: str, file: str | None = None, line: int | None = None,
                  title: str | None = None, env: Mapping[str, str] = os.environ) -> str:
    """One ``::error file=F,line=L,title=T::message`` workflow command."""
    props = []
    if file is not None:
        props.append(f"file={_escape(_repo_path(file, env), prop=True)}")
        if line is not None:
            props.append(f"line={line}")
    if title:
        props.append(f"title={_escape(title, prop=True)}")
    return f"::error {','.join(props)}::{_escape(message)}" if props else (
        f"::error::{_escape(message)}")


def invalid_annotations(exc: ScenarioError, env: Mapping[str, str] = os.environ) -> list[str]:
    """One annotation per problem of an invalid scenario, on its file and YAML line."""
    out = []
    for issue in dict.fromkeys(exc.issues):
        msg = f"{issue.path}: {issue.message}" if issue.path else issue.message
        # A source that is no file ("<string>", "command line") gets a file-less annotation.
        file = issue.source if Path(issue.source).is_file() else None
        out.append(error_command(msg, file, issue.line, "invalid scenario", env))
    return out


def expectation_annotations(file: str | Path, summary: Summary,
                            lines: Mapping[str, int | None],
                            env: Mapping[str, str] = os.environ) -> list[str]:
    """One annotation per failed expectation (on its line of the ``expect:`` block), or one for
    a run that did not complete.

    ``lines`` maps an expectation's name to its YAML line (missing or None: the file).
    """
    name = summary["scenario"]
    out = []
    if summary["status"] != "completed":
        out.append(error_command(f"{name}: run {summary['status']}: {summary['reason']}",
                                 str(file), None, f"{name} {summary['status']}", env))
    for e in failed_expectations(summary):
        out.append(error_command(f"{name}: {expectation_message(e)}", str(file),
                                 lines.get(str(e["name"])), f"{name} failed", env))
    return out


def _inline(text: str) -> str:
    """``text`` as literal CommonMark inline text on one line: each character that could
    start emphasis, a link, code, HTML or a table cell's end is backslash-escaped."""
    text = re.sub(r"([\\`*_\[\]<>|#!~&])", r"\\\1", text.replace("\n", " "))
    # nor may it start a list of its own
    text = re.sub(r"^([-+=])", r"\\\1", text)
    return re.sub(r"^(\d+)([.)])", r"\1\\\2", text)


_MARK = {"passed": "✅ passed", "failed": "❌ failed", "invalid": "❌ invalid",
         "skipped": "⏭ not run"}


def summary_markdown(rows: Sequence[Row], title: str = "rectform") -> str:
    """The step summary (CommonMark with GitHub's tables): a heading, one table row per
    scenario, then for each failing one a paragraph naming it and a list of what it broke,
    each block apart from the next by a blank line (a line that follows a list item
    without one continues that item)."""
    passed = sum(1 for r in rows if r.kind == "passed")
    cells = [[r.cells[0], _MARK.get(r.kind, f"❌ {r.cells[1] or r.kind}"), *r.cells[2:]]
             for r in rows]
    lines = [f"### {title}: {passed} of {len(rows)} scenarios passed", "",
             table.markdown(COLUMNS, cells).rstrip("\n")]
    for r in rows:
        if r.kind not in ("passed", "skipped"):
            lines += ["", f"**{_inline(r.name)}** ({_inline(r.file)}):", ""]
            lines.extend(f"- {_inline(p)}" for p in r.problems)
    return "\n".join(lines) + "\n\n"


def append_step_summary(markdown: str, env: Mapping[str, str] = os.environ) -> bool:
    """Append ``markdown`` to ``$GITHUB_STEP_SUMMARY`` if set; whether it was written."""
    path = env.get("GITHUB_STEP_SUMMARY")
    if not path:
        return False
    with open(path, "a", encoding="utf-8") as f:
        f.write(markdown)
    return True
