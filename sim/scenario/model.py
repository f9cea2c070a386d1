""":class:`Scenario`: a validated scenario file, and the JSON Schema of those files."""

from __future__ import annotations

from typing import Any

from pydantic import BaseModel, ValidationError

from sim.scenario.builder import build
from sim.scenario.controller import ControllerSpec
from sim.scenario.document import ScenarioSpec
from sim.scenario.dynamics import DynamicsSpec
from sim.scenario.errors import ScenarioError, Where
from sim.scenario.gains import GainsSpec
from sim.scenario.randomize_spec import RandomizeSpec
from sim.scenario.settings import Video
from sim.scenario.setup import Setup
from sim.scenario.validation import issues

__all__ = ["Scenario", "json_schema"]


class Scenario(ScenarioSpec):
    """A scenario file (YAML). See the field descriptions, or ``rectform schema``."""

    def with_video(self, source: str = "command line", **changes: Any) -> Scenario:
        """This scenario with fields of its ``video:`` block replaced (``rectform run
        --fps/--size``), checked by the same model as the file's own block.

        Parameters
        ----------
        source : str
            Where the changes come from, for error messages.
        **changes
            ``Video`` fields: ``fps``, ``size``, ``camera``, ``trail``, ``quality``.

        Raises
        ------
        ScenarioError
            A value the ``video:`` block does not allow (named as ``video.<field>``).
        """
        return self._replaced("video", Video, {**self.video.model_dump(), **changes}, source)

    def with_controller(self, kind: str, target: str | None = None,
                        options: dict[str, Any] | None = None,
                        source: str = "command line") -> Scenario:
        """This scenario with its ``controller:`` block replaced (``rectform compare``),
        checked by the same model as the file's own block.

        Raises
        ------
        ScenarioError
            A block the model does not allow (named as ``controller.<field>``).
        """
        data = {"kind": kind, "target": target, "options": dict(options or {})}
        return self._replaced("controller", ControllerSpec, data, source)

    def with_gains(self, source: str = "command line", **changes: Any) -> Scenario:
        """This scenario with fields of its ``gains:`` block replaced (the negative controls
        of ``rectform run --controls``), checked by the same model as the file's own block.

        Raises
        ------
        ScenarioError
            A value the ``gains:`` block does not allow (named as ``gains.<field>``).
        """
        data = {**self.gains.model_dump(exclude_unset=True), **changes}
        return self._replaced("gains", GainsSpec, data, source)

    def with_dynamics(self, block: dict[str, Any], source: str = "command line") -> Scenario:
        """This scenario with its ``dynamics:`` block replaced by ``block`` (one block for
        the fleet: the contrast of ``rectform run --controls``).

        Raises
        ------
        ScenarioError
            A block the model does not allow (named as ``dynamics.<field>``).
        """
        return self._replaced("dynamics", DynamicsSpec, block, source)

    def with_randomize(self, block: dict[str, Any], source: str = "command line") -> Scenario:
        """This scenario with its ``randomize:`` block replaced by ``block``.

        Raises
        ------
        ScenarioError
            A block the model does not allow (named as ``randomize.<field>``).
        """
        return self._replaced("randomize", RandomizeSpec, block, source)

    def _replaced(self, block: str, model: type[BaseModel], data: dict[str, Any],
                  source: str) -> Scenario:
        """This scenario with its ``block`` replaced by ``data``, checked by ``model`` (the
        block's own), its errors named as ``<block>.<field>`` from ``source``."""
        try:
            spec = model.model_validate(data)
        except ValidationError as e:
            raise ScenarioError(issues(e, {block: data}, Where(source, {}), ScenarioSpec,
                                       prefix=(block,))) from None
        return self.model_copy(update={block: spec})

    def build(self, seed: int | None = None) -> Setup[Scenario]:
        """Resolve the scenario into a :class:`Setup` (see :func:`sim.scenario.build`)."""
        return build(self, seed)


def json_schema() -> dict[str, Any]:
    """The JSON Schema of scenario files (``rectform schema``), for editors."""
    schema = Scenario.model_json_schema()
    schema["$schema"] = "https://json-schema.org/draft/2020-12/schema"
    schema["title"] = "rectform scenario"
    return schema
