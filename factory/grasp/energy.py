"""Force-closure energy of the coarse stage, one object for the three families.

`ForceClosure.evaluate` takes the contact points and the smoothed object normals from
`contact.probe`, (re-)solves the lower-level QPs when asked (`bodex`, `tdg`), evaluates
the family's energy under a `wp.Tape`, and chains the normal's adjoint through the
probe Jacobian, so the returned point gradient is dE/dc of the whole chain
c -> (p(c) = c - d(c) n(c), n(c)) -> E: the energy sees the surface point below each
hand contact, so it moves contacts along the surface and leaves the distance to the
distance energy.
"""

from __future__ import annotations

import logging
from collections.abc import Sequence

import warp as wp

from factory.grasp.bodex import qp_energy
from factory.grasp.dfc import dfc_energy
from factory.grasp.qp import BatchedQP
from factory.grasp.tdg import tdg_layout
from factory.grasp.types import Energy, SynthesisOptions
from factory.grasp.wrench import build_layout, grasp_matrix, target_wrenches

wp.set_module_options({"enable_backward": False})

logger = logging.getLogger(__name__)


@wp.kernel
def _prepare(
    # In:
    point_in: wp.array2d(dtype=wp.vec3),
    dist_in: wp.array2d(dtype=float),
    normal_in: wp.array2d(dtype=wp.vec3),
    # Out:
    pos_out: wp.array2d(dtype=wp.vec3),
    normal_out: wp.array2d(dtype=wp.vec3),
):
    graspid, contactid = wp.tid()
    n = normal_in[graspid, contactid]
    # surface point below the hand point: p = c - d n (the closest point when n = grad d)
    pos_out[graspid, contactid] = point_in[graspid, contactid] - dist_in[graspid, contactid] * n
    normal_out[graspid, contactid] = -n


@wp.kernel
def _chain(
    # In:
    pos_adj_in: wp.array2d(dtype=wp.vec3),
    normal_adj_in: wp.array2d(dtype=wp.vec3),
    dist_in: wp.array2d(dtype=float),
    grad_in: wp.array2d(dtype=wp.vec3),
    normal_in: wp.array2d(dtype=wp.vec3),
    normal_jac_in: wp.array2d(dtype=wp.mat33),
    weight: float,
    # Out:
    point_grad_out: wp.array2d(dtype=wp.vec3),
):
    graspid, contactid = wp.tid()
    # p = c - d(c) n(c), n_in = -n(c):
    # dE/dc = dE/dp - grad d (n . dE/dp) - d J_n^T dE/dp - J_n^T dE/dn_in
    ap = pos_adj_in[graspid, contactid]
    n = normal_in[graspid, contactid]
    JT = wp.transpose(normal_jac_in[graspid, contactid])
    g = (
        ap
        - wp.dot(n, ap) * grad_in[graspid, contactid]
        - dist_in[graspid, contactid] * (JT * ap)
        - JT * normal_adj_in[graspid, contactid]
    )
    point_grad_out[graspid, contactid] = point_grad_out[graspid, contactid] + weight * g


def qp_layout(
    options: SynthesisOptions, ncontact: int, pressure: Sequence[tuple[Sequence[int], float]]
):
    """Return the QP layout of an energy family (`bodex`: pyramid + pressure; `tdg`: frictionless).

    Args:
        options: synthesis options (mu, bounds, k_lower, regulariser).
        ncontact: number of contacts m.
        pressure: the hand's pressure sets as (contact indices, lower bound).

    Returns:
        The `QPLayout`.

    """
    if options.energy == Energy.TDG:
        return tdg_layout(ncontact, f_max=options.f_max, k_lower=options.k_lower)
    return build_layout(
        ncontact,
        options.mu,
        pressure,
        f_min=options.f_min,
        f_max=options.f_max,
        k_lower=options.k_lower,
        reg=options.qp_reg,
    )


class ForceClosure:
    """Evaluator of one force-closure family over a batch of B grasps with m contacts.

    Attributes:
        family: the energy family.
        qp: the batched QP (None for `dfc`).
        G: (B, 6, 3m) grasp matrices of the last QP solve.
        pos: (B, m) vec3 contact points of the last `load`, m.
        normal_in: (B, m) vec3 inward normals of the last `load`.
        energy: (B,) unweighted energy of the last `evaluate`.

    """

    def __init__(
        self,
        options: SynthesisOptions,
        ngrasp: int,
        ncontact: int,
        pressure: Sequence[tuple[Sequence[int], float]],
        device: str,
    ):
        self.family = options.energy
        self.options = options
        self.device = device
        shape = (ngrasp, ncontact)
        self.qp = None
        if self.family != Energy.DFC:
            self.qp = BatchedQP(qp_layout(options, ncontact, pressure), ngrasp, device)
        self.G = wp.zeros((ngrasp, 6, 3 * ncontact), dtype=float, device=device)
        self._target = wp.array(target_wrenches(), dtype=float, device=device)
        self.pos = wp.zeros(shape, dtype=wp.vec3, device=device, requires_grad=True)
        self.normal_in = wp.zeros(shape, dtype=wp.vec3, device=device, requires_grad=True)
        self.energy = wp.zeros(ngrasp, dtype=float, device=device, requires_grad=True)
        self._ones = wp.ones(ngrasp, dtype=float, device=device)
        self._tape = wp.Tape()

    def load(self, points: wp.array2d, dist: wp.array2d, normal: wp.array2d) -> None:
        """Put the surface points c - d n below the hand points in `pos`, -normal in `normal_in`.

        Args:
            points: (B, m) vec3 hand contact points, m.
            dist: (B, m) their signed distances, m.
            normal: (B, m) vec3 outward object normals.

        """
        wp.launch(
            _prepare,
            dim=points.shape,
            inputs=[points, dist, normal],
            outputs=[self.pos, self.normal_in],
            device=self.device,
        )

    def solve(
        self,
        points: wp.array2d,
        dist: wp.array2d,
        normal: wp.array2d,
        centre: wp.array,
        length: wp.array,
    ) -> None:
        """Re-solve the QPs (warm-started) at these contacts; no-op for `dfc`.

        Args:
            points: (B, m) vec3 hand contact points, m.
            dist: (B, m) their signed distances, m.
            normal: (B, m) vec3 outward object normals there.
            centre: (B,) vec3 object gravity centres, m.
            length: (B,) torque normalisation, m.

        """
        if self.qp is None:
            return
        self.load(points, dist, normal)
        grasp_matrix(self.pos, self.normal_in, centre, length, self.G)
        self.qp.solve(self.G, eps=self.options.qp_eps, max_iter=self.options.qp_max_iter)

    def evaluate(
        self,
        points: wp.array2d,
        dist: wp.array2d,
        grad: wp.array2d,
        normal: wp.array2d,
        normal_jac: wp.array2d,
        centre: wp.array,
        length: wp.array,
        weight: float,
        point_grad: wp.array2d,
    ) -> None:
        """Evaluate the energy with the current QP forces and add weight * dE/dc to `point_grad`.

        Args:
            points: (B, m) vec3 hand contact points, m.
            dist: (B, m) their signed distances (`contact.probe`), m.
            grad: (B, m) vec3 the distances' gradients.
            normal: (B, m) vec3 smoothed outward object normals.
            normal_jac: (B, m) mat33 d normal / d point.
            centre: (B,) vec3 object gravity centres, m.
            length: (B,) torque normalisation, m.
            weight: weight of the energy in the total.
            point_grad: (B, m) vec3 accumulated gradient.

        """
        self.load(points, dist, normal)
        self.energy.zero_()
        tape = self._tape
        with tape:
            if self.qp is None:
                dfc_energy(self.pos, self.normal_in, centre, length, self.energy)
            else:
                qp_energy(
                    self.pos, self.normal_in, centre, length, self.qp.x, self._target, self.energy
                )
        tape.backward(grads={self.energy: self._ones})
        wp.launch(
            _chain,
            dim=points.shape,
            inputs=[self.pos.grad, self.normal_in.grad, dist, grad, normal, normal_jac, weight],
            outputs=[point_grad],
            device=self.device,
        )
        tape.zero()
        tape.reset()
