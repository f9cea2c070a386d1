"""One scenario file's outcome in a CI run: ran (with its summary), invalid or not run."""

from __future__ import annotations

import os
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path

from sim.ci.digest import COLUMNS, problems, table_row, verdict
from sim.core.summary import Summary


@dataclass(frozen=True)
class Row:
    """One line of a CI summary: plain strings, so it can cross process boundaries as JSON.

    Attributes
    ----------
    name, file, kind : str
        The scenario, its file and :attr:`Case.kind`.
    cells : list of str
        The cells under :data:`~sim.ci.digest.COLUMNS` (empty but the name when it did not run).
    problems : list of str
        :attr:`Case.problems`.
    """

    name: str
    file: str
    kind: str
    cells: list[str]
    problems: list[str]


@dataclass(frozen=True)
class Case:
    """What became of one scenario file.

    Attributes
    ----------
    file : pathlib.Path
        The scenario file.
    name : str
        The scenario's name (the file's stem when it could not be loaded).
    summary : dict, optional
        The run's summary (as in ``summary.json``) when it ran.
    error : str, optional
        Why the file is invalid input (a :class:`~sim.scenario.ScenarioError`'s text).
    skipped : str, optional
        Why it was not run (another file was invalid, the run was interrupted).
    crash : str, optional
        The traceback of an exception the run raised (a bug: the run has no summary).
    files : dict
        Files the run produced, by label (``"summary"``, ``"video"``, ``"poster"``, ...).
    """

    file: Path
    name: str
    summary: Summary | None = None
    error: str | None = None
    skipped: str | None = None
    crash: str | None = None
    files: Mapping[str, Path] = field(default_factory=dict)

    @property
    def kind(self) -> str:
        """``"passed"``, ``"failed"``, ``"diverged"``, ``"interrupted"``, ``"invalid"``,
        ``"crashed"`` or ``"skipped"``."""
        if self.error is not None:
            return "invalid"
        if self.crash is not None:
            return "crashed"
        if self.summary is None:
            return "skipped"
        return verdict(self.summary)

    @property
    def problems(self) -> list[str]:
        """Why the case did not pass, one line each (empty when it passed)."""
        if self.error is not None:
            return self.error.splitlines()
        if self.crash is not None:
            return [f"the run crashed: {self.crash.splitlines()[-1]}"]
        if self.summary is None:
            return [f"not run: {self.skipped}"]
        return problems(self.summary)

    @property
    def row(self) -> Row:
        """This case as a summary line."""
        cells = (table_row(self.summary) if self.summary is not None
                 else [self.name, *[""] * (len(COLUMNS) - 1)])
        return Row(self.name, str(self.file), self.kind, cells,
                   [] if self.kind == "passed" else self.problems)

    @property
    def classname(self) -> str:
        """The scenario's folder, dotted (``scenarios.sub``), relative to the working folder
        when it is inside it, else the folder's own name."""
        folder = self.file.resolve().parent
        cwd = Path.cwd().resolve()
        if folder == cwd:
            return cwd.name or "."
        if folder.is_relative_to(cwd):
            return folder.relative_to(cwd).as_posix().replace("/", ".")
        return folder.name or os.sep
