"""When a certificate discriminates, and the lines that say so (plain dicts in, text out)."""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

__all__ = ["BREAKS", "CERTIFICATES", "PERTURBATION", "RUNS", "TURNING_CONTACT", "describe",
           "lines", "problems", "value"]

#: Perturbed starts per certificate, and how many of them a control must break.
RUNS, BREAKS = 5, 4
#: The ``randomize:`` block of the perturbed starts: N(0, 5 cm) per axis on each position
#: and N(0, 0.05 rad) on each heading, both clipped at two sigma.
PERTURBATION: dict[str, Any] = {
    "position": {"dist": "normal", "sigma": 0.05, "clip": [-0.1, 0.1]},
    "heading": {"dist": "normal", "sigma": 0.05, "clip": [-0.1, 0.1]},
}
#: The expectations that are certificates (claimed when true).
CERTIFICATES = ("collision_free", "connectivity_maintained")
#: The certificate of a differential-drive scenario that expects a contact
#: (``contacts_at_least``): the contact is the turning's, so the same boxes as double
#: integrators (the same speed limit) must not collide.
TURNING_CONTACT = "turning_contact"


def problems(certificates: Mapping[str, Any]) -> list[str]:
    """One line per certificate that does not discriminate, saying why."""
    out = []
    for name, c in certificates.items():
        if c["discriminates"]:
            continue
        why = []
        held, runs = c["scenario"]["held"], c["scenario"]["runs"]
        if held < runs:
            why.append(f"the scenario itself kept it in only {held} of {runs} perturbed starts")
        if not c["controls"]:
            why.append("no control: this controller has no term to switch off")
        for k in c["controls"]:
            if not k["discriminates"]:
                why.append(f"with {k['control']} it still held in {k['runs'] - k['broke']} of "
                           f"{k['runs']} (a control must break it in {BREAKS})")
        out.append(f"certificate {name} does not discriminate: " + "; ".join(why))
    return out


def value(certificate: Mapping[str, Any]) -> str:
    """One certificate in a line: the verdict, then what the scenario and each control did."""
    word = "discriminates" if certificate["discriminates"] else "does not discriminate"
    held = certificate["scenario"]
    parts = [f"scenario kept it {held['held']}/{held['runs']}"]
    parts += [f"{k['control']} broke it {k['broke']}/{k['runs']}"
              for k in certificate["controls"]]
    if not certificate["controls"]:
        parts.append("no control")
    return f"{word} ({'; '.join(parts)})"


def lines(scenario: str, certificates: Mapping[str, Any]) -> list[str]:
    """The terminal's lines: one per certificate."""
    return [f"{scenario}: certificate {name} {value(c)}" for name, c in certificates.items()]


def describe(perturbation: Mapping[str, Any]) -> str:
    """The perturbed starts in one sentence."""
    block = perturbation["randomize"]
    pos, head = block["position"], block["heading"]
    return (f"{perturbation['runs']} perturbed starts (positions N(0, {pos['sigma']:g} m) per "
            f"axis, headings N(0, {head['sigma']:g} rad), clipped at {pos['clip'][1]:g} m and "
            f"{head['clip'][1]:g} rad; seeds {', '.join(map(str, perturbation['seeds']))}); "
            f"a control must break the certificate in {perturbation['breaks']} of them")
