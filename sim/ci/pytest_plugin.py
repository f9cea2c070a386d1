"""pytest plugin: every scenario file with an ``expect:`` block is a test.

Installed with rectform (entry point ``pytest11``), so ``pytest scenarios/`` collects each
``*.yaml`` / ``*.yml`` file that has a top-level ``expect:`` key as one test item per scenario
(and per seed with ``--rectform-seeds``), runs it with :func:`sim.run` and fails with the
expectations it broke, expected against observed. An invalid scenario file is a collection
error naming the file, the line and the field.

Options
-------
``--rectform-seeds SEEDS``
    ``0,1,2``: one item per listed seed; ``N``: N items with the seeds a sweep of N runs
    uses (:func:`sim.sweep.run_seed`), so ``rectform sweep FILE --runs N`` and this run the
    same draws. A single listed seed is written ``5,``.
``--rectform-video DIR``
    Write each run's MP4, poster and plots to ``DIR/<scenario>.mp4`` (``<scenario>-seedS``
    per seed); no video by default.
``--rectform-out DIR``
    Write each run's ``summary.json`` and ``trajectory.npz`` to ``DIR/<scenario>/``
    (``rectform report DIR --video-dir VIDEO_DIR`` then makes the HTML page).
``--rectform-records DIR``
    Compare each run at the scenario's own seed with its record ``DIR/<scenario>.json``
    (written by ``rectform run --video-dir DIR``): the same trajectory bit for bit under the
    same versions and CPU target, else the figures within their tolerances
    (:mod:`sim.ci.media`); a missing or different record fails the scenario, so
    committed media cannot go stale unnoticed.
``--rectform-full-runs``
    Also run the scenarios whose file has the comment line
    ``# rectform: no-full-run-in-ci`` (collected and built, then skipped by default).

On GitHub Actions the plugin also prints ``::error`` annotations on the scenario files
(invalid input, failed expectations) and appends a summary table to ``$GITHUB_STEP_SUMMARY``.
It works with ``-k``, ``-x``, ``--junitxml`` and pytest-xdist. Disable it with
``-p no:rectform``. Only the standard library and pytest are imported until a scenario file is
found, so other test suites pay nothing for it.
"""

from __future__ import annotations

import dataclasses
import os
import re
import warnings
from collections.abc import Generator, Iterator
from pathlib import Path
from typing import TYPE_CHECKING, Any

import pytest

from sim.core.summary import Summary

if TYPE_CHECKING:
    from sim.scenario import Scenario

# A top-level ``expect:`` key (block style) marks a file as a scenario with expectations.
_EXPECT = re.compile(r"^expect[ \t]*:", re.MULTILINE)
_SUFFIXES = (".yaml", ".yml")
# A comment line ``# rectform: no-full-run-in-ci`` marks a scenario whose full run is too
# long for CI: collected, built, and skipped unless --rectform-full-runs.
_NO_FULL_RUN = re.compile(r"^#[ \t]*rectform:[ \t]*no-full-run-in-ci[ \t]*$", re.MULTILINE)
_SEEDS = pytest.StashKey[list[int] | int | None]()


def pytest_addoption(parser: pytest.Parser) -> None:
    group = parser.getgroup("rectform", "rectform scenario files")
    group.addoption("--rectform-seeds", metavar="SEEDS", default=None,
                    help="run each scenario per seed: a list '0,1,2' (one seed: '5,') or a "
                         "count N (the seeds of a sweep of N runs)")
    group.addoption("--rectform-video", metavar="DIR", default=None,
                    help="write each run's MP4, poster and plots to DIR (default: no video)")
    group.addoption("--rectform-out", metavar="DIR", default=None,
                    help="write each run's summary.json and trajectory.npz to DIR/<scenario>/")
    group.addoption("--rectform-records", metavar="DIR", default=None,
                    help="fail a scenario whose run differs from its committed record "
                         "DIR/<scenario>.json (the media there are stale)")
    group.addoption("--rectform-full-runs", action="store_true", default=False,
                    help="also run the scenarios marked '# rectform: no-full-run-in-ci' "
                         "(skipped by default)")


def parse_seeds(text: str | None) -> list[int] | int | None:
    """``--rectform-seeds``: None, a list of seeds (``"0,1,2"``, ``"5,"``) or a count
    (``"3"``).

    Raises
    ------
    pytest.UsageError
        Not a comma-separated list of integers >= 0, nor a count >= 1.
    """
    if text is None:
        return None
    allowed = ("allowed: seeds separated by commas (0,1,2; one seed: 5,) or a count N >= 1 "
               "(the seeds of a sweep of N runs)")
    parts = [p.strip() for p in text.split(",")]
    if "," not in text:
        if not parts[0].isdigit() or int(parts[0]) < 1:
            raise pytest.UsageError(f"--rectform-seeds: got {text!r}; {allowed}")
        return int(parts[0])
    seeds = [p for p in parts if p]
    if not seeds or not all(p.isdigit() for p in seeds):
        raise pytest.UsageError(f"--rectform-seeds: got {text!r}; {allowed}")
    return list(dict.fromkeys(int(p) for p in seeds))


def pytest_configure(config: pytest.Config) -> None:
    config.stash[_SEEDS] = parse_seeds(config.getoption("rectform_seeds"))
    if not hasattr(config, "workerinput"):  # the pytest-xdist controller, or no xdist
        config.pluginmanager.register(_Gatherer(), "rectform-gatherer")


def _has_expect(path: Path) -> bool:
    try:
        return _EXPECT.search(path.read_text(encoding="utf-8")) is not None
    except (OSError, UnicodeDecodeError):
        return False


def full_run_in_ci(path: Path) -> bool:
    """False for a scenario file marked ``# rectform: no-full-run-in-ci`` (test suites that
    run every shipped scenario in full skip it too)."""
    return not _NO_FULL_RUN.search(Path(path).read_text(encoding="utf-8", errors="replace"))


def pytest_collect_file(file_path: Path, parent: pytest.Collector) -> pytest.Collector | None:
    if file_path.suffix in _SUFFIXES and _has_expect(file_path):
        return ScenarioFile.from_parent(parent, path=file_path)
    return None


class ScenarioFile(pytest.File):
    """A scenario file: one :class:`ScenarioItem` per seed."""

    #: The ``::error`` annotations of an invalid file (set when its collection fails).
    annotations: tuple[str, ...] = ()

    def collect(self) -> Iterator[pytest.Item]:
        from sim.ci import github
        from sim.scenario import ScenarioError, ScenarioWarning, load

        try:
            scenario = load(self.path)
            with warnings.catch_warnings():  # they are shown when the run builds it again
                warnings.simplefilter("ignore", ScenarioWarning)
                name = scenario.build().name
        except ScenarioError as exc:
            self.annotations = tuple(github.invalid_annotations(exc))
            raise self.CollectError(f"invalid scenario file:\n{exc}") from None
        spec = self.config.stash[_SEEDS]
        items: list[ScenarioItem] = []
        if spec is None:
            items.append(ScenarioItem.from_parent(self, name=name, scenario=scenario,
                                                  seed=None, key=name))
        else:
            if isinstance(spec, int):
                from sim.sweep import run_seed
                spec = [run_seed(scenario.seed, k) for k in range(spec)]
            items += [ScenarioItem.from_parent(self, name=f"{name}[seed={seed}]",
                                               scenario=scenario, seed=seed,
                                               key=f"{name}-seed{seed}") for seed in spec]
        if not full_run_in_ci(self.path) and not self.config.getoption("rectform_full_runs"):
            for item in items:
                item.skip_reason = ("marked '# rectform: no-full-run-in-ci' (its full run is "
                                    "long); built at collection; run it with "
                                    "--rectform-full-runs")
        yield from items


class ScenarioFailed(Exception):
    """A scenario ran and broke an expectation (or did not complete)."""


class ScenarioItem(pytest.Item):
    """One run of a scenario (at one seed)."""

    def __init__(self, *, scenario: Scenario, seed: int | None, key: str,
                 **kwargs: Any) -> None:
        super().__init__(**kwargs)
        self.scenario = scenario
        self.seed = seed
        self.key = key
        self.summary: Summary | None = None
        self.files: dict[str, Path] = {}
        #: Set for a scenario whose full run CI skips (``# rectform: no-full-run-in-ci``).
        self.skip_reason: str | None = None

    def _paths(self) -> tuple[Path | None, Path | None]:
        video_dir = self.config.getoption("rectform_video")
        out_dir = self.config.getoption("rectform_out")
        return (Path(video_dir) / f"{self.key}.mp4" if video_dir else None,
                Path(out_dir) / self.key if out_dir else None)

    def runtest(self) -> None:
        from sim.ci.digest import problems
        from sim.pipeline.runner import run
        from sim.sweep import replay_command

        if self.skip_reason is not None:
            pytest.skip(self.skip_reason)
        video, out = self._paths()
        plot = video.with_suffix(".png") if video is not None else None
        result = run(self.scenario, seed=self.seed, out=out, video=video, plot=plot)
        self.summary = result.summary
        for label, p in (("summary", out / "summary.json" if out else None),
                         ("video", video), ("plot", plot)):
            if p is not None and p.is_file():
                self.files[label] = p
        lines = problems(result.summary) + self._stale(result.summary)
        if lines:
            rel = os.path.relpath(self.path)
            shown = self.path if rel.startswith("..") else Path(rel)
            lines += [f"scenario {result.summary['scenario']} in {shown}",
                      f"replay: {replay_command(shown, result.summary['seed'])}"]
            raise ScenarioFailed("\n".join(lines))

    def _stale(self, summary: Summary) -> list[str]:
        """Why the committed record of this run no longer describes it (``--rectform-records``)."""
        folder = self.config.getoption("rectform_records")
        if folder is None or self.seed is not None:
            return []
        from sim.ci.media import differences, read_record

        path = Path(folder) / f"{summary['scenario']}.json"
        record = read_record(path)
        if record is None:
            return [f"no record {path}: make videos writes it (and the media it describes)"]
        return [f"{path} is stale ({d}); make videos draws it again"
                for d in differences(summary, record)]

    def repr_failure(self, excinfo: pytest.ExceptionInfo[BaseException],
                     style: Any = None) -> str | Any:
        from sim.scenario import ScenarioError

        if isinstance(excinfo.value, ScenarioFailed | ScenarioError):
            return str(excinfo.value)
        return super().repr_failure(excinfo, style=style)

    def reportinfo(self) -> tuple[os.PathLike[str] | str, int | None, str]:
        return self.path, None, f"scenario {self.name}"

    def outcome(self) -> dict[str, Any]:
        """What the controller needs of this run (JSON, so pytest-xdist can carry it)."""
        from sim.ci import github
        from sim.ci.case import Case

        assert self.summary is not None
        case = Case(self.path, str(self.summary["scenario"]), summary=self.summary,
                    files=self.files)
        lines = {str(e["name"]): self.scenario.line("expect", str(e["name"]))
                 for e in self.summary["expectations"]}
        return {"row": dataclasses.asdict(case.row),
                "annotations": github.expectation_annotations(self.path, self.summary, lines)}


@pytest.hookimpl(wrapper=True)
def pytest_runtest_makereport(item: pytest.Item, call: pytest.CallInfo[None]
                              ) -> Generator[None, pytest.TestReport, pytest.TestReport]:
    report = yield
    if isinstance(item, ScenarioItem) and call.when == "call" and item.summary is not None:
        report.rectform = item.outcome()  # type: ignore[attr-defined]
    return report


@pytest.hookimpl(wrapper=True)
def pytest_make_collect_report(collector: pytest.Collector
                               ) -> Generator[None, pytest.CollectReport, pytest.CollectReport]:
    report = yield
    if isinstance(collector, ScenarioFile) and collector.annotations:
        from sim.ci.case import Case
        row = Case(collector.path, collector.path.stem, error=str(report.longrepr)).row
        report.rectform = {"row": dataclasses.asdict(row),  # type: ignore[attr-defined]
                           "annotations": list(collector.annotations)}
    return report


class _Gatherer:
    """On the controller: the rows and annotations of every scenario, for GitHub Actions."""

    def __init__(self) -> None:
        self.outcomes: dict[str, dict[str, Any]] = {}

    def _keep(self, report: pytest.CollectReport | pytest.TestReport) -> None:
        outcome = getattr(report, "rectform", None)
        if outcome is not None:
            self.outcomes[report.nodeid] = outcome

    def pytest_runtest_logreport(self, report: pytest.TestReport) -> None:
        self._keep(report)

    def pytest_collectreport(self, report: pytest.CollectReport) -> None:
        self._keep(report)

    def pytest_terminal_summary(self, terminalreporter: Any) -> None:
        if not self.outcomes:
            return
        from sim.ci import github

        if github.annotating():
            for outcome in self.outcomes.values():
                for line in outcome["annotations"]:
                    terminalreporter.write_line(line)

    def pytest_sessionfinish(self, session: pytest.Session) -> None:
        if not self.outcomes or not os.environ.get("GITHUB_STEP_SUMMARY"):
            return
        from sim.ci import github
        from sim.ci.case import Row

        rows = [Row(**o["row"]) for o in self.outcomes.values()]
        github.append_step_summary(github.summary_markdown(rows, "rectform scenarios"))
