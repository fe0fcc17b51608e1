"""TDG energy: the lower-level QP with frictionless contacts (reference §14).

Forces act only along the normals (mu = 0 turns the 8 pyramid facets into f_2 = f_3 = 0)
and only the total normal force is bounded below (gamma = 1), with no per-finger pressure
sets: the frictionless force-closure residual that rejects grasps friction would hold.
The energy itself is `bodex.qp_energy` on this layout's solution.
"""

from __future__ import annotations

from factory.grasp.types import QPLayout
from factory.grasp.wrench import build_layout


def tdg_layout(ncontact: int, *, f_max: float = 1.0, k_lower: float = 0.2) -> QPLayout:
    """Return the frictionless QP layout of `ncontact` contacts (total normal force >= 1).

    Args:
        ncontact: number of contacts m.
        f_max: upper bound of each normal force.
        k_lower: lower bound of the wrench scale k.

    Returns:
        The layout for `qp.BatchedQP`.

    """
    return build_layout(
        ncontact, 0.0, [(tuple(range(ncontact)), 1.0)], f_min=0.0, f_max=f_max, k_lower=k_lower
    )
