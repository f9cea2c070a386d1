"""What ``rectform run`` writes besides the runs: JUnit XML and GitHub output.

The command tells a :class:`Session` what became of each scenario file as it goes
(:meth:`~Session.invalid`, :meth:`~Session.ran`, :meth:`~Session.crashed`,
:meth:`~Session.not_run`) and calls :meth:`~Session.finish` once at the end, whatever the
exit code, a crash included. The HTML report over the runs (``--report``) is the
command's to write (:mod:`sim.report` reads this layer's rows, not the reverse), from
:attr:`Session.videos`.
"""

from __future__ import annotations

import os
import traceback
from collections.abc import Iterable, Mapping
from pathlib import Path

from sim.ci import github
from sim.ci.case import Case
from sim.ci.junit import write_junit
from sim.core.summary import Summary
from sim.scenario import Scenario, ScenarioError


class Session:
    """The outcomes of one ``rectform run`` and the CI files made from them.

    Parameters
    ----------
    junit : path, optional
        JUnit XML file to write (``--junit``).
    env : mapping
        The environment (GitHub Actions variables).
    """

    def __init__(self, junit: str | Path | None = None,
                 env: Mapping[str, str] = os.environ) -> None:
        self.junit = Path(junit) if junit is not None else None
        self.env = env
        self.cases: list[Case] = []
        #: The MP4 each run drew, by the name of its output folder (or its scenario).
        self.videos: dict[str, Path] = {}

    def _annotate(self, lines: Iterable[str]) -> None:
        if github.annotating(self.env):
            for line in lines:
                print(line, flush=True)

    def invalid(self, file: Path, exc: ScenarioError) -> None:
        """``file`` is invalid input."""
        self.cases.append(Case(file, file.stem, error=str(exc)))
        self._annotate(github.invalid_annotations(exc, self.env))

    def not_run(self, loaded: Iterable[tuple[Path, Scenario]], why: str) -> None:
        """These (file, scenario) pairs were valid but not run (``why``)."""
        # The name a run would report (the file's stem unless the file sets one), so that
        # CI keeps one history per scenario whether it ran or not.
        self.cases.extend(Case(f, sc.name or f.stem, skipped=why) for f, sc in loaded)

    def crashed(self, file: Path, scenario: Scenario, exc: BaseException) -> None:
        """``file``'s run raised ``exc`` (a bug): an error case with its traceback."""
        text = "".join(traceback.format_exception(exc))
        self.cases.append(Case(file, scenario.name or file.stem, crash=text))

    def ran(self, file: Path, scenario: Scenario, summary: Summary, *,
            out: Path | None, video: Path | None, plot: Path | None) -> None:
        """``file`` ran: its summary and where the run's files were asked to go."""
        files: dict[str, Path] = {}
        if out is not None:
            files.update({"summary": out / "summary.json", "trajectory": out / "trajectory.npz"})
        if video is not None:
            files.update({"video": video, "poster": video.with_suffix(".poster.png")})
            self.videos[out.name if out is not None else summary["scenario"]] = video
        if plot is not None:
            files["plot"] = plot
        files = {k: p for k, p in files.items() if p.is_file()}
        self.cases.append(Case(file, str(summary["scenario"]), summary=summary, files=files))
        lines = {str(e["name"]): scenario.line("expect", str(e["name"]))
                 for e in summary["expectations"]}
        self._annotate(github.expectation_annotations(file, summary, lines, self.env))

    def finish(self) -> list[str]:
        """Write the JUnit file and the step summary; the problems met, if any (each output
        is tried even when another fails)."""
        problems = []
        if self.junit is not None:
            try:
                write_junit(self.junit, self.cases)
            except OSError as exc:
                problems.append(f"cannot write the JUnit file {self.junit}: {exc}")
        if self.cases:
            try:
                github.append_step_summary(
                    github.summary_markdown([c.row for c in self.cases]), self.env)
            except OSError as exc:
                problems.append(f"cannot append to GITHUB_STEP_SUMMARY: {exc}")
        return problems
