"""Reading scenario files: :func:`load` (a file) and :func:`loads` (YAML text)."""

from __future__ import annotations

from pathlib import Path

from pydantic import ValidationError

from sim.scenario.document import ScenarioSpec
from sim.scenario.errors import ScenarioError, Where, fmt
from sim.scenario.model import Scenario
from sim.scenario.parsing import parse, read_text
from sim.scenario.validation import issues

__all__ = ["load", "loads"]


def load(path: str | Path) -> Scenario:
    """Read and validate a scenario file.

    Parameters
    ----------
    path : str or pathlib.Path
        The YAML file.

    Returns
    -------
    Scenario
        The validated model (call :meth:`Scenario.build` for the semantic checks).

    Raises
    ------
    ScenarioError
        Unreadable or refused file (see :mod:`sim.scenario.parsing`), YAML syntax error,
        or schema violation (all of them, one per line).
    """
    path = Path(path)
    return _validate(read_text(path), str(path), path)


def loads(text: str, source: str = "<string>") -> Scenario:
    """Validate a scenario given as YAML text.

    Parameters
    ----------
    text : str
        The YAML document.
    source : str
        Label used in error messages (and, unless it starts with ``<``, the default name).

    Returns
    -------
    Scenario
        The validated model.

    Raises
    ------
    ScenarioError
        Refused text (see :mod:`sim.scenario.parsing`), YAML syntax error or schema
        violation.
    """
    return _validate(text, source, None)


def _validate(text: str, source: str, path: Path | None) -> Scenario:
    data, lines = parse(text, source)
    where = Where(source, lines)
    if not isinstance(data, dict):
        raise where.error((), f"got {fmt(data)}; allowed: a mapping with the keys "
                          f"{', '.join(Scenario.model_fields)}", "schema")
    try:
        scenario = Scenario.model_validate(data)
    except ValidationError as e:
        raise ScenarioError(issues(e, data, where, ScenarioSpec)) from None
    scenario.located(source, path, lines)
    return scenario
