""":class:`Scenario`: a validated scenario file, and the JSON Schema of those files."""

from __future__ import annotations

from typing import Any

from pydantic import ValidationError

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
        data = {**self.video.model_dump(), **changes}
        try:
            video = Video.model_validate(data)
        except ValidationError as e:
            raise ScenarioError(issues(e, {"video": data}, Where(source, {}), ScenarioSpec,
                                       prefix=("video",))) from None
        return self.model_copy(update={"video": video})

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
        try:
            spec = ControllerSpec.model_validate(data)
        except ValidationError as e:
            raise ScenarioError(issues(e, {"controller": data}, Where(source, {}),
                                       ScenarioSpec, prefix=("controller",))) from None
        return self.model_copy(update={"controller": spec})

    def with_gains(self, source: str = "command line", **changes: Any) -> Scenario:
        """This scenario with fields of its ``gains:`` block replaced (the negative controls
        of ``rectform run --controls``), checked by the same model as the file's own block.

        Raises
        ------
        ScenarioError
            A value the ``gains:`` block does not allow (named as ``gains.<field>``).
        """
        data = {**self.gains.model_dump(exclude_unset=True), **changes}
        try:
            gains = GainsSpec.model_validate(data)
        except ValidationError as e:
            raise ScenarioError(issues(e, {"gains": data}, Where(source, {}), ScenarioSpec,
                                       prefix=("gains",))) from None
        return self.model_copy(update={"gains": gains})

    def with_dynamics(self, block: dict[str, Any], source: str = "command line") -> Scenario:
        """This scenario with its ``dynamics:`` block replaced by ``block`` (one block for
        the fleet: the contrast of ``rectform run --controls``).

        Raises
        ------
        ScenarioError
            A block the model does not allow (named as ``dynamics.<field>``).
        """
        try:
            spec = DynamicsSpec.model_validate(block)
        except ValidationError as e:
            raise ScenarioError(issues(e, {"dynamics": block}, Where(source, {}),
                                       ScenarioSpec, prefix=("dynamics",))) from None
        return self.model_copy(update={"dynamics": spec})

    def with_randomize(self, block: dict[str, Any], source: str = "command line") -> Scenario:
        """This scenario with its ``randomize:`` block replaced by ``block``.

        Raises
        ------
        ScenarioError
            A block the model does not allow (named as ``randomize.<field>``).
        """
        try:
            spec = RandomizeSpec.model_validate(block)
        except ValidationError as e:
            raise ScenarioError(issues(e, {"randomize": block}, Where(source, {}),
                                       ScenarioSpec, prefix=("randomize",))) from None
        return self.model_copy(update={"randomize": spec})

    def build(self, seed: int | None = None) -> Setup[Scenario]:
        """Resolve the scenario into a :class:`Setup` (see :func:`sim.scenario.build`)."""
        return build(self, seed)


def json_schema() -> dict[str, Any]:
    """The JSON Schema of scenario files (``rectform schema``), for editors."""
    schema = Scenario.model_json_schema()
    schema["$schema"] = "https://json-schema.org/draft/2020-12/schema"
    schema["title"] = "rectform scenario"
    return schema
