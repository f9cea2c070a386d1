"""The failure causes of summary.json's ``failures`` (:mod:`sim.record.causes`) in plain
words, each with a one-line explanation: what the report shows instead of their keys."""

from __future__ import annotations

from collections.abc import Mapping

#: cause key -> (plain words, one-line explanation).
CAUSES: dict[str, tuple[str, str]] = {
    "avoidance_off": (
        "no avoidance term",
        "the controller ran without a term that keeps agents (or an agent and an obstacle) "
        "apart, so nothing pushed them away before they touched."),
    "maintenance_off": (
        "no link-keeping term",
        "the controller ran without a term that holds a link below R_m, so nothing pulled "
        "the pair back before the link broke."),
    "qp_infeasible": (
        "safety filter had no solution",
        "the CBF filter's constraints could not all hold at once, and it relaxed them."),
    "barrier_row_met": (
        "filter's row held",
        "the CBF filter's row for the pair held at the control sample before, yet the "
        "boxes touched: the row's model of the step (headings held fixed, the distance "
        "straightened at the closest corners and edges) missed what happened."),
    "no_barrier_row": (
        "pair outside the filter",
        "the pair was farther apart than the CBF filter's sensing radius at the control "
        "sample before, so it had no row, and touched within one step."),
    "velocity_untracked": (
        "ORCA's velocity out of reach",
        "the ORCA controller's safe velocity needed more acceleration than one step could "
        "give, so the agent was still moving toward the other box when they touched."),
    "barrier_cancelled": (
        "avoidance pushes cancelled out",
        "pushes from neighbours on opposite sides summed to almost nothing (or pointed the "
        "wrong way), so the agent was not pushed away from the box it then touched."),
    "entry_speed_above_mu3": (
        "came in too fast for mu3",
        "the pair entered R_a closing faster than the avoidance gain mu3 can stop "
        "(mu3 < v^2 / (4 (R_a - r_a))); a larger mu3 or a slower approach is needed."),
    "entry_speed_above_cbf": (
        "came in too fast for the CBF filter",
        "the pair entered the filter's sensing radius closing faster than its barrier "
        "allows, already outside its safe set."),
    "vertex_switch": (
        "boxes turned corner to edge",
        "the nearest corners or edges of the two boxes changed between control samples, "
        "so the push acted along a direction that no longer mattered."),
    "none found": (
        "no cause found",
        "none of the causes above held at the control sample before the event."),
}


def plain(cause: str) -> str:
    """The plain words of ``cause`` (its key when it has none)."""
    return CAUSES.get(cause, (cause, ""))[0]


def counted(by_cause: Mapping[str, int]) -> str:
    """``by_cause`` (events per cause) in plain words, most frequent first."""
    ranked = sorted(by_cause.items(), key=lambda kv: (-kv[1], kv[0]))
    return ", ".join(f"{plain(c)} ({k})" for c, k in ranked)
