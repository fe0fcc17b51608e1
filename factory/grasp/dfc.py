"""DFC energy (DexGraspNet's E_fc): equal unit forces along every contact normal.

E = ||sum_i n_i||^2 + ||sum_i p_i x n_i||^2 with p_i = (c_i - centre) / L (reference §14).
It assumes every contact pushes equally hard, which is why it fails where the thumb must
push harder than the other fingers; it is here as a baseline. Differentiated by `wp.Tape`.
"""

from __future__ import annotations

import functools
import logging

import warp as wp

logger = logging.getLogger(__name__)


@functools.cache
def _dfc_kernel(ncontact: int) -> wp.Kernel:
    """Return the DFC kernel unrolled for `ncontact` contacts."""

    @wp.kernel(module="unique")
    def _dfc(
        # In:
        pos_in: wp.array2d(dtype=wp.vec3),
        normal_in: wp.array2d(dtype=wp.vec3),
        centre_in: wp.array(dtype=wp.vec3),
        length_in: wp.array(dtype=float),
        # Out:
        energy_out: wp.array(dtype=float),
    ):
        graspid = wp.tid()
        rf = wp.vec3(0.0)
        rt = wp.vec3(0.0)
        for i in range(wp.static(ncontact)):
            n = normal_in[graspid, i]
            p = (pos_in[graspid, i] - centre_in[graspid]) / length_in[graspid]
            rf = rf + n
            rt = rt + wp.cross(p, n)
        wp.atomic_add(energy_out, graspid, wp.dot(rf, rf) + wp.dot(rt, rt))

    return _dfc


def dfc_energy(
    pos: wp.array2d,
    normal: wp.array2d,
    centre: wp.array,
    length: wp.array,
    energy: wp.array,
) -> None:
    """Accumulate the DFC energy of B grasps (differentiable in `pos` and `normal`).

    Args:
        pos: (B, m) vec3 contact positions, m.
        normal: (B, m) vec3 inward unit normals.
        centre: (B,) vec3 object gravity centres, m.
        length: (B,) torque normalisation, m.
        energy: (B,) accumulated energy (zero it first).

    """
    wp.launch(
        _dfc_kernel(pos.shape[1]),
        dim=pos.shape[0],
        inputs=[pos, normal, centre, length],
        outputs=[energy],
        device=pos.device,
    )
