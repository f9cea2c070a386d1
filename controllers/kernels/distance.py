"""The signed rectangle distance of one pair of boxes, compiled (docs/paper.md §2).

The scalar form of :func:`controllers.geometry.signed_distance_indexed` (the reference):
the same operations in the same order, so the same bits. Boxes are rows
``x, y, cos, sin, l, w`` of a :func:`controllers.geometry.box_table`, named by index.
"""

from __future__ import annotations

import math

import numpy as np
from numba.extending import register_jitable

from controllers.kernels.arith import cabs, cdiv_real, cmul

__all__ = ["centre_line_gap", "signed_distance_rows"]


@register_jitable
def _after(boxes: np.ndarray, a: int, b: int) -> bool:
    """Box row ``a`` sorts after row ``b`` (lexicographically on x, y, cos, sin, l, w)."""
    for k in range(6):
        if boxes[a, k] != boxes[b, k]:
            return boxes[a, k] > boxes[b, k]
    return False


@register_jitable
def _gap(vx: float, vy: float, hx: float, hy: float) -> tuple[float, float, float]:
    """``vertex - clamp(vertex, box)`` and its square length."""
    cx = min(max(vx, -hx), hx)
    cy = min(max(vy, -hy), hy)
    gx, gy = vx - cx, vy - cy
    return gx, gy, gx * gx + gy * gy


@register_jitable
def _closest(cx: float, cy: float, mx: float, my: float, px: float, py: float, hx: float,
             hy: float) -> tuple[float, float, float]:
    """The first smallest gap of the four vertices ``centre +- corner_m``, ``+- corner_p``:
    the reference's two-round tournament (strict <: ties go to the earlier CCW vertex)."""
    g0x, g0y, d0 = _gap(cx + mx, cy + my, hx, hy)
    g1x, g1y, d1 = _gap(cx - mx, cy - my, hx, hy)
    g2x, g2y, d2 = _gap(cx + px, cy + py, hx, hy)
    g3x, g3y, d3 = _gap(cx - px, cy - py, hx, hy)
    if d2 < d0:
        g0x, g0y, d0 = g2x, g2y, d2
    if d3 < d1:
        g1x, g1y, d1 = g3x, g3y, d3
    if d1 < d0:
        return g1x, g1y, d1
    return g0x, g0y, d0


@register_jitable
def _block(boxes: np.ndarray, a: int, b: int) -> tuple[float, float, float, bool]:
    """sd, n and whether a tie made the order of rows a and b matter (``_signed_block``)."""
    xa, ya, ca, sa = boxes[a, 0], boxes[a, 1], boxes[a, 2], boxes[a, 3]
    la, wa = boxes[a, 4], boxes[a, 5]
    xb, yb, cb, sb = boxes[b, 0], boxes[b, 1], boxes[b, 2], boxes[b, 3]
    lb, wb = boxes[b, 4], boxes[b, 5]
    # Relative frames (_frames): c_a - c_b in each box's frame, b's axes seen from a.
    dx, dy = xa - xb, ya - yb
    tax, tbx = ca * dx + sa * dy, cb * dx + sb * dy
    tay, tby = ca * dy - sa * dx, cb * dy - sb * dx
    rc, rs = ca * cb + sa * sb, ca * sb - sa * cb
    arc, ars = abs(rc), abs(rs)
    hla, hlb, hwa, hwb = 0.5 * la, 0.5 * lb, 0.5 * wa, 0.5 * wb
    # Half axes of the box owning each vertex group, in the other box's frame.
    ux0x, ux0y, uy0x, uy0y = rc * hlb, rs * hlb, rs * -hwb, rc * hwb
    ux1x, ux1y, uy1x, uy1y = rc * hla, rs * -hla, rs * hwa, rc * hwa
    # SAT push-out on e_a, i e_a, e_b, i e_b.
    o_xa = (hla + (arc * hlb + ars * hwb)) - abs(tax)
    o_ya = (hwa + (ars * hlb + arc * hwb)) - abs(tay)
    o_xb = (hlb + (arc * hla + ars * hwa)) - abs(tbx)
    o_yb = (hwb + (ars * hla + arc * hwa)) - abs(tby)
    o_min = min(min(o_xa, o_ya), min(o_xb, o_yb))
    # Closest points: group 0 = b's vertices against a, group 1 = a's against b.
    g0x, g0y, d0 = _closest(tax * -1.0, tay * -1.0, ux0x - uy0x, ux0y - uy0y, ux0x + uy0x,
                            ux0y + uy0y, hla, hwa)
    g1x, g1y, d1 = _closest(tbx * 1.0, tby * 1.0, ux1x - uy1x, ux1y - uy1y, ux1x + uy1x,
                            ux1y + uy1y, hlb, hwb)
    group1 = d1 < d0
    if d0 == d1:
        group1 = _after(boxes, a, b)  # the canonical order's choice (see _signed_block)
    if group1:
        wx, wy = cb * g1x - sb * g1y, sb * g1x + cb * g1y
    else:
        wx, wy = sa * g0y - ca * g0x, -(sa * g0x + ca * g0y)
    dist = math.sqrt(min(d0, d1))
    disjoint = o_min < 0
    if disjoint and dist > 0:
        inv = 1.0 / dist
        return dist, wx * inv, wy * inv, False
    # SAT axis (_sat_axis): the first of e_a, i e_a, e_b, i e_b attaining o_min.
    if o_xa == o_min:
        t, ax, ay = tax, ca, sa
    elif o_ya == o_min:
        t, ax, ay = tay, -sa, ca
    elif o_xb == o_min:
        t, ax, ay = tbx, cb, sb
    else:
        t, ax, ay = tby, -sb, cb
    if t < 0:
        ax, ay = -ax, -ay
    hits = (int(o_xa == o_min) + int(o_ya == o_min)) + (int(o_xb == o_min) + int(o_yb == o_min))
    sd = dist if disjoint else 0.0 - o_min
    return sd, ax, ay, hits > 1 or t == 0


@register_jitable
def signed_distance_rows(boxes: np.ndarray, a: int, b: int) -> tuple[float, float, float]:
    """``sd`` and ``n = d sd / d c_a`` (as nx, ny) of rows ``a`` and ``b`` of ``boxes``.

    A tie between SAT axes is settled in canonical order, as the reference does.
    """
    sd, nx, ny, tie = _block(boxes, a, b)
    if tie and _after(boxes, a, b):
        _, kx, ky, _ = _block(boxes, b, a)
        return sd, -kx, -ky
    return sd, nx, ny


@register_jitable
def centre_line_gap(boxes: np.ndarray, a: int, b: int) -> float:
    """:func:`controllers.neighbours.centre_line_gap` of rows ``a`` and ``b`` of ``boxes``."""
    dr, di = boxes[b, 0] - boxes[a, 0], boxes[b, 1] - boxes[a, 1]
    r = cabs(dr, di)
    if not r > 0:
        return -math.inf
    ur, ui = cdiv_real(dr, di, r)
    uar, uai = cmul(ur, ui, boxes[a, 2], -boxes[a, 3])
    ubr, ubi = cmul(ur, ui, boxes[b, 2], -boxes[b, 3])
    shadow = (((boxes[a, 4] * abs(uar) + boxes[a, 5] * abs(uai)) + boxes[b, 4] * abs(ubr))
              + boxes[b, 5] * abs(ubi))
    return r - 0.5 * shadow
