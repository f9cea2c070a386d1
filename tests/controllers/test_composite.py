"""The composite controller's distance bookkeeping (what metrics and the audit rely on)."""

from __future__ import annotations

import numpy as np

from controllers.composite import CompositeController, Rectangles
from controllers.geometry import signed_distance
from sim.pipeline.bench import GAINS, grid_controller


def test_diagnostics_report_every_close_pair_and_every_link_exactly():
    # A dense grid: some maintained links are also close pairs (computed once, shared),
    # others are far apart; every reported distance must equal signed_distance.
    ctrl, p, phi = grid_controller(64)
    obs = Rectangles(np.array([3.5 + 3.5j]), np.array([0.4]), np.array([1.0]),
                     np.array([0.5]))
    ctrl = CompositeController(ctrl.law, GAINS, ctrl.lengths, ctrl.widths, obs, ctrl.links,
                               report_radius=1.0)
    ctrl.reset(v_tilde0=np.full(64, 0.3 + 0j))
    L, W = ctrl.lengths, ctrl.widths
    rng = np.random.default_rng(2)
    for _ in range(20):
        p = p + 0.05 * (rng.standard_normal(64) + 1j * rng.standard_normal(64))
        _, diag = ctrl.step(p, phi, np.zeros(64, complex), 0.01)
        ii, jj = np.triu_indices(64, 1)
        sd, _ = signed_distance(p[ii], phi[ii], L[ii], W[ii], p[jj], phi[jj], L[jj], W[jj])
        close = set(zip(ii[sd < 1.0].tolist(), jj[sd < 1.0].tolist(), strict=True))
        assert close <= set(zip(diag.pair_i.tolist(), diag.pair_j.tolist(), strict=True))
        ref, _ = signed_distance(p[diag.pair_i], phi[diag.pair_i], L[diag.pair_i],
                                 W[diag.pair_i], p[diag.pair_j],
                                 phi[diag.pair_j], L[diag.pair_j], W[diag.pair_j])
        np.testing.assert_allclose(diag.pair_d, ref, atol=1e-12)
        li, lj = ctrl.links.T
        lref, _ = signed_distance(p[li], phi[li], L[li], W[li], p[lj], phi[lj], L[lj], W[lj])
        np.testing.assert_allclose(diag.link_d, lref, atol=1e-12)
        oref, _ = signed_distance(p[diag.obs_i], phi[diag.obs_i], L[diag.obs_i],
                                  W[diag.obs_i], obs.c[diag.obs_k], obs.phi[diag.obs_k],
                                  obs.l[diag.obs_k], obs.w[diag.obs_k])
        np.testing.assert_allclose(diag.obs_d, oref, atol=1e-12)
    shared = np.isin(ctrl.links[:, 0] * 64 + ctrl.links[:, 1], diag.pair_i * 64 + diag.pair_j)
    assert 0 < shared.sum() < len(shared)  # both paths of the link bookkeeping were taken
    assert len(diag.obs_i) > 0
