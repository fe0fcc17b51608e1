import numpy as np
import qpsolvers
import scipy.sparse as sp

from factory.grasp.qp import BatchedQP
from factory.grasp.wrench import build_layout, target_wrenches

from .conftest import grasp_matrices, random_contacts

TOL = 1e-4
LEAP_PRESSURE = [([0, 1, 2, 3], 1.0), ([0, 1], 0.4), ([3], 0.5)]


def _clarabel(layout, G, t):
    A = np.hstack([G, -t[:, None]]).astype(np.float64)
    P = 2.0 * (A.T @ A + np.diag(layout.reg))
    C = layout.C.astype(np.float64)
    up = np.isfinite(layout.u)
    lo = np.isfinite(layout.l)
    Gin = np.vstack([C[up], -C[lo]])
    hin = np.concatenate([layout.u[up], -layout.l[lo]]).astype(np.float64)
    x = qpsolvers.solve_qp(
        sp.csc_matrix(P),
        np.zeros(len(P)),
        sp.csc_matrix(Gin),
        hin,
        solver="clarabel",
        tol_gap_abs=1e-10,
        tol_gap_rel=1e-10,
        tol_feas=1e-10,
    )
    return x, 0.5 * x @ P @ x


def test_batched_qp_matches_clarabel():
    rng = np.random.default_rng(1)
    B, m = 8, 4
    pos, normal = random_contacts(rng, B, m)
    layout = build_layout(m, 0.1, LEAP_PRESSURE)
    G = grasp_matrices(pos, normal)
    qp = BatchedQP(layout, B, "cpu")
    qp.solve(G, eps=1e-7, max_iter=20000)
    x = qp.x.numpy()
    Gh = G.numpy()
    t = target_wrenches()
    for b in range(B):
        for j in range(6):
            xr, vr = _clarabel(layout, Gh[b], t[j])
            xa = x[:, 6 * b + j].astype(np.float64)
            A = np.hstack([Gh[b], -t[j][:, None]])
            va = 0.5 * xa @ (2.0 * (A.T @ A + np.diag(layout.reg))) @ xa
            assert abs(va - vr) < TOL, (b, j, va, vr)
            Cx = layout.C @ xa
            assert np.all(Cx >= layout.l - TOL) and np.all(Cx <= layout.u + TOL)
            np.testing.assert_allclose(xa, xr, atol=1e-3)


def test_warm_start_converges_in_fewer_iterations():
    rng = np.random.default_rng(2)
    pos, normal = random_contacts(rng, 4, 4)
    layout = build_layout(4, 0.1, LEAP_PRESSURE)
    G = grasp_matrices(pos, normal)
    qp = BatchedQP(layout, 4, "cpu")
    qp.solve(G, eps=1e-4, max_iter=2000)
    cold = qp.iters.numpy().copy()
    qp.solve(G, eps=1e-4, max_iter=2000)
    assert np.all(qp.iters.numpy() <= cold) and qp.iters.numpy().sum() < cold.sum()
