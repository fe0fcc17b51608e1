"""Batched ADMM solver of the BODex lower-level QP, one thread per (grasp, target wrench).

Each problem is min_x 1/2 x^T P x  s.t.  l <= C x <= u with P = 2 (A^T A + diag(reg)),
A = [G, -t_j] (6 x nvar), the pose-independent rows C of `wrench.build_layout`. The
iteration is OSQP's ADMM (as ReLU-QP, reference §8.4): factor P + sigma I + rho C^T C
once per rho (a small in-thread Cholesky), then x, z, y updates with over-relaxation;
every `check_every` iterations (10; ReLU-QP uses 25) the residuals are checked (per thread, so converged
problems stop without any host sync) and rho is adapted. Iterates persist between calls
(warm start), which is what makes the re-solve every few optimiser steps cheap.
"""

from __future__ import annotations

import logging

import numpy as np
import warp as wp

from factory.grasp.types import QPLayout
from factory.grasp.wrench import NWRENCH, target_wrenches

wp.set_module_options({"enable_backward": False})

logger = logging.getLogger(__name__)

_INF = 1.0e20


@wp.func
def _cholesky(K: wp.array3d(dtype=float), pid: int, n: int):
    # in-place lower Cholesky of K[:, :, pid] (n x n, symmetric positive definite)
    for j in range(n):
        s = K[j, j, pid]
        for k in range(j):
            s -= K[j, k, pid] * K[j, k, pid]
        djj = wp.sqrt(wp.max(s, 1.0e-12))
        K[j, j, pid] = djj
        for i in range(j + 1, n):
            t = K[i, j, pid]
            for k in range(j):
                t -= K[i, k, pid] * K[j, k, pid]
            K[i, j, pid] = t / djj


@wp.func
def _chol_solve(K: wp.array3d(dtype=float), pid: int, n: int, b: wp.array2d(dtype=float)):
    # solve L L^T v = b in place (b[:, pid])
    for i in range(n):
        s = b[i, pid]
        for k in range(i):
            s -= K[i, k, pid] * b[k, pid]
        b[i, pid] = s / K[i, i, pid]
    for ii in range(n):
        i = n - 1 - ii
        s = b[i, pid]
        for k in range(i + 1, n):
            s -= K[k, i, pid] * b[k, pid]
        b[i, pid] = s / K[i, i, pid]


@wp.func
def _factor(
    P: wp.array3d(dtype=float),
    CtC: wp.array2d(dtype=float),
    sigma: float,
    rho: float,
    K: wp.array3d(dtype=float),
    pid: int,
    n: int,
):
    for i in range(n):
        for j in range(i + 1):
            v = P[i, j, pid] + rho * CtC[i, j]
            if i == j:
                v += sigma
            K[i, j, pid] = v
    _cholesky(K, pid, n)


@wp.kernel
def _admm(
    # In:
    G_in: wp.array3d(dtype=float),
    target_in: wp.array2d(dtype=float),
    row_adr_in: wp.array(dtype=int),
    row_col_in: wp.array(dtype=int),
    row_val_in: wp.array(dtype=float),
    col_adr_in: wp.array(dtype=int),
    col_row_in: wp.array(dtype=int),
    col_val_in: wp.array(dtype=float),
    CtC_in: wp.array2d(dtype=float),
    lower_in: wp.array(dtype=float),
    upper_in: wp.array(dtype=float),
    reg_in: wp.array(dtype=float),
    sigma: float,
    alpha: float,
    eps: float,
    max_iter: int,
    check_every: int,
    # Out:
    x_out: wp.array2d(dtype=float),
    z_out: wp.array2d(dtype=float),
    y_out: wp.array2d(dtype=float),
    rho_out: wp.array(dtype=float),
    P_out: wp.array3d(dtype=float),
    K_out: wp.array3d(dtype=float),
    xt_out: wp.array2d(dtype=float),
    zt_out: wp.array2d(dtype=float),
    value_out: wp.array(dtype=float),
    iters_out: wp.array(dtype=int),
):
    pid = wp.tid()
    graspid = pid // 6
    wrenchid = pid - graspid * 6
    nvar = col_adr_in.shape[0] - 1
    ncon = row_adr_in.shape[0] - 1
    nf = nvar - 1

    # P = 2 (A^T A + diag(reg)), A = [G, -t]
    for i in range(nvar):
        for j in range(i + 1):
            s = float(0.0)  # noqa: UP018 (dynamic Warp variable)
            for r in range(6):
                ai = -target_in[wrenchid, r]
                if i < nf:
                    ai = G_in[graspid, r, i]
                aj = -target_in[wrenchid, r]
                if j < nf:
                    aj = G_in[graspid, r, j]
                s += ai * aj
            if i == j:
                s += reg_in[i]
            P_out[i, j, pid] = 2.0 * s
            P_out[j, i, pid] = 2.0 * s

    rho = rho_out[pid]
    _factor(P_out, CtC_in, sigma, rho, K_out, pid, nvar)

    it = int(0)  # noqa: UP018 (dynamic Warp variable)
    done = int(0)  # noqa: UP018 (dynamic Warp variable)
    while it < max_iter and done == 0:
        # x~ = (P + sigma I + rho C^T C)^-1 (sigma x + C^T (rho z - y))
        for i in range(nvar):
            s = sigma * x_out[i, pid]
            for k in range(col_adr_in[i], col_adr_in[i + 1]):
                r = col_row_in[k]
                s += col_val_in[k] * (rho * z_out[r, pid] - y_out[r, pid])
            xt_out[i, pid] = s
        _chol_solve(K_out, pid, nvar, xt_out)
        for r in range(ncon):
            s = float(0.0)  # noqa: UP018 (dynamic Warp variable)
            for k in range(row_adr_in[r], row_adr_in[r + 1]):
                s += row_val_in[k] * xt_out[row_col_in[k], pid]
            zt_out[r, pid] = s
        for i in range(nvar):
            x_out[i, pid] = alpha * xt_out[i, pid] + (1.0 - alpha) * x_out[i, pid]
        for r in range(ncon):
            zr = alpha * zt_out[r, pid] + (1.0 - alpha) * z_out[r, pid]
            zn = wp.clamp(zr + y_out[r, pid] / rho, lower_in[r], upper_in[r])
            y_out[r, pid] = y_out[r, pid] + rho * (zr - zn)
            z_out[r, pid] = zn
        it += 1

        if it % check_every == 0 or it == max_iter:
            # residuals: r_p = ||C x - z||, r_d = ||P x + C^T y|| (inf norms)
            r_p = float(0.0)  # noqa: UP018 (dynamic Warp variable)
            n_cx = float(0.0)  # noqa: UP018 (dynamic Warp variable)
            n_z = float(0.0)  # noqa: UP018 (dynamic Warp variable)
            for r in range(ncon):
                s = float(0.0)  # noqa: UP018 (dynamic Warp variable)
                for k in range(row_adr_in[r], row_adr_in[r + 1]):
                    s += row_val_in[k] * x_out[row_col_in[k], pid]
                r_p = wp.max(r_p, wp.abs(s - z_out[r, pid]))
                n_cx = wp.max(n_cx, wp.abs(s))
                n_z = wp.max(n_z, wp.abs(z_out[r, pid]))
            r_d = float(0.0)  # noqa: UP018 (dynamic Warp variable)
            n_px = float(0.0)  # noqa: UP018 (dynamic Warp variable)
            n_cy = float(0.0)  # noqa: UP018 (dynamic Warp variable)
            for i in range(nvar):
                px = float(0.0)  # noqa: UP018 (dynamic Warp variable)
                for j in range(nvar):
                    px += P_out[i, j, pid] * x_out[j, pid]
                cy = float(0.0)  # noqa: UP018 (dynamic Warp variable)
                for k in range(col_adr_in[i], col_adr_in[i + 1]):
                    cy += col_val_in[k] * y_out[col_row_in[k], pid]
                r_d = wp.max(r_d, wp.abs(px + cy))
                n_px = wp.max(n_px, wp.abs(px))
                n_cy = wp.max(n_cy, wp.abs(cy))
            if r_p <= eps * (1.0 + wp.max(n_cx, n_z)) and r_d <= eps * (1.0 + wp.max(n_px, n_cy)):
                done = 1
            else:
                # adapt rho (OSQP rule, bounded to [1e-3, 1e3]), refactor on a 5x change
                sp = r_p / (wp.max(n_cx, n_z) + 1.0e-10)
                sd = r_d / (wp.max(n_px, n_cy) + 1.0e-10)
                rho_new = wp.clamp(rho * wp.sqrt(sp / (sd + 1.0e-10)), 1.0e-3, 1.0e3)
                if rho_new > 5.0 * rho or rho_new < 0.2 * rho:
                    rho = rho_new
                    _factor(P_out, CtC_in, sigma, rho, K_out, pid, nvar)

    rho_out[pid] = rho
    iters_out[pid] = it
    # value = ||A x||^2 (the energy f^T Q f without the solve's regulariser)
    v = float(0.0)  # noqa: UP018 (dynamic Warp variable)
    for r in range(6):
        s = -target_in[wrenchid, r] * x_out[nf, pid]
        for i in range(nf):
            s += G_in[graspid, r, i] * x_out[i, pid]
        v += s * s
    value_out[pid] = v


class BatchedQP:
    """Device state of B x 6 lower-level QPs and their warm-started ADMM iterates.

    Attributes:
        layout: the constraint rows shared by all problems.
        x: (nvar, B*6) primal iterate [f_1 .. f_m, k]; column 6b + j is grasp b, wrench j.
        value: (B*6,) objective ||A x||^2 of the last solve.
        iters: (B*6,) ADMM iterations the last solve used.

    """

    def __init__(
        self,
        layout: QPLayout,
        ngrasp: int,
        device: str,
        *,
        rho0: float = 0.1,
        sigma: float = 1e-6,
        alpha: float = 1.6,
        check_every: int = 10,
    ):
        self.layout = layout
        self.ngrasp = ngrasp
        self.device = device
        self.sigma = sigma
        self.alpha = alpha
        self.check_every = check_every
        self.rho0 = rho0
        nprob, nvar, ncon = ngrasp * NWRENCH, layout.nvar, layout.ncon
        C = layout.C.astype(np.float64)
        # C in compressed rows (for C x) and compressed columns (for C^T y)
        rows, cols = np.nonzero(layout.C)
        self._row_adr = wp.array(
            np.searchsorted(rows, np.arange(ncon + 1)), dtype=int, device=device
        )
        self._row_col = wp.array(cols, dtype=int, device=device)
        self._row_val = wp.array(layout.C[rows, cols], dtype=float, device=device)
        cols_t, rows_t = np.nonzero(layout.C.T)
        self._col_adr = wp.array(
            np.searchsorted(cols_t, np.arange(nvar + 1)), dtype=int, device=device
        )
        self._col_row = wp.array(rows_t, dtype=int, device=device)
        self._col_val = wp.array(layout.C[rows_t, cols_t], dtype=float, device=device)
        self._CtC = wp.array((C.T @ C).astype(np.float32), dtype=float, device=device)
        self._lower = wp.array(np.maximum(layout.l, -_INF), dtype=float, device=device)
        self._upper = wp.array(np.minimum(layout.u, _INF), dtype=float, device=device)
        self._reg = wp.array(layout.reg, dtype=float, device=device)
        self._target = wp.array(target_wrenches(), dtype=float, device=device)
        # problem index last: neighbouring GPU threads touch neighbouring words
        self.x = wp.zeros((nvar, nprob), dtype=float, device=device)
        self._z = wp.zeros((ncon, nprob), dtype=float, device=device)
        self._y = wp.zeros((ncon, nprob), dtype=float, device=device)
        self._rho = wp.full(nprob, rho0, dtype=float, device=device)
        self._P = wp.zeros((nvar, nvar, nprob), dtype=float, device=device)
        self._K = wp.zeros((nvar, nvar, nprob), dtype=float, device=device)
        self._xt = wp.zeros((nvar, nprob), dtype=float, device=device)
        self._zt = wp.zeros((ncon, nprob), dtype=float, device=device)
        self.value = wp.zeros(nprob, dtype=float, device=device)
        self.iters = wp.zeros(nprob, dtype=int, device=device)

    def reset(self) -> None:
        """Forget the warm start (zero iterates, rho back to rho0)."""
        self.x.zero_()
        self._z.zero_()
        self._y.zero_()
        self._rho.fill_(self.rho0)

    def solve(self, G: wp.array3d, *, eps: float = 1e-3, max_iter: int = 200) -> None:
        """Solve all B x 6 problems for the grasp matrices G, warm-started from the last solve.

        Args:
            G: (B, 6, 3m) grasp matrices (`wrench.grasp_matrix`).
            eps: absolute and relative residual tolerance.
            max_iter: ADMM iteration cap per problem.

        """
        wp.launch(
            _admm,
            dim=self.ngrasp * NWRENCH,
            inputs=[
                G,
                self._target,
                self._row_adr,
                self._row_col,
                self._row_val,
                self._col_adr,
                self._col_row,
                self._col_val,
                self._CtC,
                self._lower,
                self._upper,
                self._reg,
                self.sigma,
                self.alpha,
                eps,
                max_iter,
                self.check_every,
            ],
            outputs=[
                self.x,
                self._z,
                self._y,
                self._rho,
                self._P,
                self._K,
                self._xt,
                self._zt,
                self.value,
                self.iters,
            ],
            device=self.device,
        )
