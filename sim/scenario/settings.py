"""How a run is carried out and judged: timing, the clearance audit, expectations, video."""

from __future__ import annotations

from typing import Annotated, Literal

from annotated_types import Ge, Le
from pydantic import Field, Strict, model_validator

from sim.scenario.errors import fail
from sim.scenario.fields import Bool, Model, NonNeg, Pos

__all__ = ["CHECKS", "Audit", "Expect", "Timing", "Video"]

#: The entries of ``expect:`` that are checks (the others tune them).
CHECKS = ("collision_free", "connectivity_maintained", "formation_error_below",
          "settle_time_below", "contacts_at_least", "links_lost_at_least", "no_stall")


class Timing(Model):
    """Time axis of a run."""

    duration: Pos = Field(description="Simulated time (s).")
    dt: Pos = Field(0.01, description="Control step (s); the control is held over the substeps.")
    substeps: Annotated[int, Strict(), Ge(1), Le(10_000)] = Field(
        10, description="Physics substeps per control step."
    )
    sample_hz: Pos = Field(30.0, description="Sampling rate of the recorded trajectory (Hz).")

    @model_validator(mode="after")
    def _dt(self) -> Timing:
        if self.dt > self.duration:
            raise fail(("dt",), self.dt, f"dt <= duration ({self.duration!r})")
        return self


class Audit(Model):
    """Independent clearance audit."""

    clearance_radius: Pos | None = Field(
        None, description="pymunk measures the clearance of every pair closer than this "
        "(default R_a); the audit's cost grows with the number of such pairs."
    )


class Expect(Model):
    """What a run must show; each given entry is checked and reported."""

    collision_free: Bool | None = Field(None, description="No contact at all (pymunk's audit).")
    connectivity_maintained: Bool | None = Field(
        None, description="No maintained link ever reaches R_m."
    )
    formation_error_below: Pos | None = Field(
        None, description="Final formation error (docs/paper.md §5) below this."
    )
    settle_time_below: Pos | None = Field(
        None, description="The formation error settles below settle_tolerance before this (s)."
    )
    settle_tolerance: Pos = Field(0.05, description="Formation error that counts as settled.")
    contacts_at_least: Annotated[int, Strict(), Ge(1)] | None = Field(
        None, description="At least this many contacts (negative controls; 0 would hold "
        "by construction)."
    )
    links_lost_at_least: Annotated[int, Strict(), Ge(1)] | None = Field(
        None, description="At least this many links lost (negative controls; 0 would hold "
        "by construction)."
    )
    no_stall: Bool | None = Field(
        None, description="No stall (true), or at least one (false, negative controls): a "
        "stretch where the formation stops converging while a pair is held at a barrier "
        "(see stall_window)."
    )
    stall_window: Pos = Field(
        5.0, description="Window of the stall detector (s): a stall is a pair held at a "
        "barrier while the formation error's low, at the pace it fell from one window to "
        "the next, would not reach settle_tolerance within a few more windows "
        "(docs/diagnostics.md)."
    )

    @property
    def checks(self) -> tuple[str, ...]:
        """The checks given (:data:`CHECKS` that are not None)."""
        return tuple(name for name in CHECKS if getattr(self, name) is not None)


# The renderer draws its panels in at least 64 x 48 pixels; H.264 wants multiples of 16.
VideoWidth = Annotated[int, Strict(), Ge(64), Le(7680), Field(multiple_of=16)]
VideoHeight = Annotated[int, Strict(), Ge(48), Le(7680), Field(multiple_of=16)]


class Video(Model):
    """Rendering of the run."""

    fps: Annotated[int, Strict(), Ge(1), Le(240)] = Field(30, description="Frames per second.")
    size: tuple[VideoWidth, VideoHeight] = Field(
        (1280, 720),
        description="[width, height] in pixels, each a multiple of 16, at least 64 x 48.",
    )
    camera: Literal["auto", "fit", "follow"] = Field(
        "auto", description="auto, fit (everything in view) or follow (the formation)."
    )
    trail: NonNeg = Field(3.0, description="Length of the drawn trails (s).")
    quality: Annotated[int, Strict(), Ge(1), Le(10)] = Field(
        6, description="H.264 quality 1..10 (imageio; CRF = (1 - q/10) 51); higher is larger.")
