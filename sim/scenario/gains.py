"""The law's gains (docs/paper.md §3, §4) and the initial state of its observers."""

from __future__ import annotations

from pydantic import Field

from sim.scenario.fields import Bool, Model, NonNeg, PerAgentVec, Pos, auto

__all__ = ["GainsSpec", "InitialSpec"]


class GainsSpec(Model):
    """Gains of the law (docs/paper.md §3, §4). Distances are signed rectangle distances."""

    alpha: auto("1.5x the stability bound") = Field(  # type: ignore[valid-type]
        "auto", description="p~ damping; must exceed the stability bound (docs/paper.md §3); "
        "'auto' = "
        "1.5x the bound."
    )
    mu1: auto("0.9 pi / (2 (R_a^2 - r_a^2))") = Field(  # type: ignore[valid-type]
        "auto", description="Avoidance barrier constant, 0 < mu1 < pi / (2 (R_a^2 - r_a^2)); "
        "'auto' = 0.9x that bound."
    )
    mu2: auto("0.999 pi / (2 (R_m^2 - r_m^2))") = Field(  # type: ignore[valid-type]
        "auto", description="Maintenance barrier constant, 0 < mu2 < pi / (2 (R_m^2 - r_m^2)); "
        "'auto' = 0.999x that bound."
    )
    mu3: NonNeg = Field(
        description="Avoidance push; collision-free needs mu3 > v_n^2 / (4 (R_a - r_a)) for the "
        "closing speeds v_n (docs/paper.md §4)."
    )
    mu4: NonNeg = Field(description="Maintenance pull.")
    r_a: Pos = Field(description="Avoidance: collision distance (barrier pole), r_a < R_a.")
    R_a: Pos = Field(description="Avoidance: activation distance, R_a < r_m.")
    r_m: Pos = Field(description="Maintenance: activation distance, r_m < R_m.")
    R_m: Pos = Field(description="Maintenance: distance at which a link is lost.")
    eps: NonNeg = Field(0.0, description="Boundary layer of sgn (0 = the paper's sgn).")
    delta: Pos = Field(
        1e-3, description="Barriers are evaluated at least delta away from their poles; "
        "delta < R_a - r_a and delta < R_m - r_m."
    )
    avoidance: Bool = Field(True, description="Collision avoidance term on (eq. 5).")
    maintenance: Bool = Field(True, description="Communication maintenance term on (eq. 7).")
    obstacle_avoidance: Bool = Field(
        True, description="The agent-obstacle terms of the avoidance (eq. 5) on; false keeps "
        "only the agent-agent terms (the control that shows what the obstacle terms do)."
    )
    leader_kp: Pos = Field(4.0, description="Leader tracking: position gain.")
    leader_kd: Pos = Field(4.0, description="Leader tracking: velocity gain.")


class InitialSpec(Model):
    """Initial state of the formation law's observers (leaders: p~ = 0, v~ = reference v)."""

    v_tilde: PerAgentVec = Field(
        (0.0, 0.0), description="v~(0): [x, y] for every agent, or one [x, y] per agent; sets "
        "the drift of the formation."
    )
    p_tilde: PerAgentVec = Field(
        (0.0, 0.0), description="p~(0): [x, y] for every agent, or one [x, y] per agent."
    )
