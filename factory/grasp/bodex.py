"""BODex grasp energy: the lower-level QP residual with the solved forces held fixed.

E = sum_j ||G(x) f_j* - k_j* t_j||^2 (reference §4.2, §8.3) with f_j*, k_j* from
`qp.BatchedQP`. Holding the solution fixed gives the envelope (Danskin) gradient of the
QP's optimal value, which equals the KKT gradient because the constraints do not depend
on the pose (§4.6). The kernel is differentiated by `wp.Tape` in both the contact
positions and the inward normals (the contact frame follows the normal).
"""

from __future__ import annotations

import functools
import logging

import warp as wp

from factory.grasp.wrench import NWRENCH, contact_frame

logger = logging.getLogger(__name__)


@functools.cache
def _qp_energy_kernel(ncontact: int) -> wp.Kernel:
    """Return the QP-residual kernel unrolled for `ncontact` contacts."""

    @wp.kernel(module="unique")
    def _qp_energy(
        # In:
        pos_in: wp.array2d(dtype=wp.vec3),
        normal_in: wp.array2d(dtype=wp.vec3),
        centre_in: wp.array(dtype=wp.vec3),
        length_in: wp.array(dtype=float),
        force_in: wp.array2d(dtype=float),
        target_in: wp.array2d(dtype=float),
        # Out:
        energy_out: wp.array(dtype=float),
    ):
        graspid, wrenchid = wp.tid()
        pid = graspid * 6 + wrenchid
        k = force_in[3 * wp.static(ncontact), pid]
        rf = -k * wp.vec3(target_in[wrenchid, 0], target_in[wrenchid, 1], target_in[wrenchid, 2])
        rt = -k * wp.vec3(target_in[wrenchid, 3], target_in[wrenchid, 4], target_in[wrenchid, 5])
        for i in range(wp.static(ncontact)):
            n = normal_in[graspid, i]
            d, e = contact_frame(n)
            F = (
                force_in[3 * i, pid] * n
                + force_in[3 * i + 1, pid] * d
                + force_in[3 * i + 2, pid] * e
            )
            p = (pos_in[graspid, i] - centre_in[graspid]) / length_in[graspid]
            rf = rf + F
            rt = rt + wp.cross(p, F)
        wp.atomic_add(energy_out, graspid, wp.dot(rf, rf) + wp.dot(rt, rt))

    return _qp_energy


def qp_energy(
    pos: wp.array2d,
    normal: wp.array2d,
    centre: wp.array,
    length: wp.array,
    force: wp.array2d,
    target: wp.array2d,
    energy: wp.array,
) -> None:
    """Accumulate the QP residual energy of B grasps (differentiable in `pos` and `normal`).

    Args:
        pos: (B, m) vec3 contact positions, m.
        normal: (B, m) vec3 inward unit normals.
        centre: (B,) vec3 object gravity centres, m.
        length: (B,) torque normalisation, m.
        force: (3m + 1, B*6) fixed QP solutions [f_1 .. f_m, k] (`BatchedQP.x`).
        target: (6, 6) unit target wrenches.
        energy: (B,) accumulated energy (zero it first).

    """
    wp.launch(
        _qp_energy_kernel(pos.shape[1]),
        dim=(pos.shape[0], NWRENCH),
        inputs=[pos, normal, centre, length, force, target],
        outputs=[energy],
        device=pos.device,
    )
