"""Verify a loaded hand pack: FK against MuJoCo, sphere coverage, contact points, initial pose.

Each check returns a `CheckItem` (name, pass/fail, one-line detail); `check_hand` runs them all.
Contact points further than 2 mm from their link surface already fail `load_hand`; the check
reports the measured distances.
"""

from __future__ import annotations

import logging
from dataclasses import dataclass

import mujoco
import numpy as np

from factory.hands.kinematics import HandKinematics
from factory.hands.mjcf import hand_spec
from factory.hands.pack import CONTACT_TOLERANCE
from factory.hands.spheres import coverage
from factory.hands.surface import link_surfaces, surface_normals
from factory.hands.types import HandPack

logger = logging.getLogger(__name__)

FK_TOLERANCE = 1e-5
"""Largest allowed body-position difference (m) between Warp FK and `mujoco.mj_kinematics`."""

COVERAGE_TOLERANCE = 0.001
"""Largest allowed distance (m) of a collision-surface sample outside every sphere of its link."""

PENETRATION_TOLERANCE = 1e-4
"""Deepest allowed self-contact (m) at the initial pose."""


@dataclass(frozen=True)
class CheckItem:
    """One check's outcome.

    Attributes:
        name: short check name (`fk`, `spheres`, `contacts`, `init_pose`).
        ok: whether it passed.
        detail: one line with the measured numbers.
    """

    name: str
    ok: bool
    detail: str


def random_qpos(pack: HandPack, rng: np.random.Generator, count: int) -> np.ndarray:
    """Return (count, nq) poses: random root pose, joints uniform within their limits."""
    model = pack.model
    qpos = np.zeros((count, model.nq))
    qpos[:, :3] = rng.normal(scale=0.2, size=(count, 3))
    quat = rng.normal(size=(count, 4))
    qpos[:, 3:7] = quat / np.linalg.norm(quat, axis=1, keepdims=True)
    low, high = np.clip(model.jnt_range, -np.pi, np.pi).T
    qpos[:, 7:] = rng.uniform(low, high, size=(count, model.njnt))
    return qpos


def check_fk(pack: HandPack, rng: np.random.Generator, count: int = 64) -> CheckItem:
    """Compare Warp FK (cpu) with `mujoco.mj_kinematics` on random joint samples."""
    m = hand_spec(pack).compile()
    d = mujoco.MjData(m)
    qpos = random_qpos(pack, rng, count)
    xpos, _ = HandKinematics(pack.model, device="cpu").forward_numpy(qpos)
    error = 0.0
    for sample, q in enumerate(qpos):
        d.qpos[:] = q
        mujoco.mj_kinematics(m, d)
        error = max(error, float(np.abs(d.xpos[1:] - xpos[sample]).max()))
    ok = error <= FK_TOLERANCE
    detail = f"max body position error {error:.2e} m over {count} samples (limit {FK_TOLERANCE:g})"
    return CheckItem("fk", ok, detail)


def check_spheres(pack: HandPack, rng: np.random.Generator) -> CheckItem:
    """Check that each link's spheres cover its collision surface."""
    model = pack.model
    worst, worst_body = 0.0, ""
    for bodyid, surface in link_surfaces(model).items():
        mine = model.sphere_bodyid == bodyid
        gap = coverage(surface, model.sphere_pos[mine], model.sphere_radius[mine], rng)
        if gap > worst:
            worst, worst_body = gap, model.body_names[bodyid]
    ok = worst <= COVERAGE_TOLERANCE
    where = f" (at {worst_body})" if worst_body else ""
    detail = (
        f"{model.nsphere} spheres; largest uncovered surface gap {worst * 1e3:.2f} mm{where} "
        f"(limit {COVERAGE_TOLERANCE * 1e3:g} mm)"
    )
    return CheckItem("spheres", ok, detail)


def check_contacts(pack: HandPack) -> CheckItem:
    """Measure each contact point's distance from its link's collision surface."""
    model = pack.model
    surfaces = link_surfaces(model)
    worst = 0.0
    for bodyid, pos in zip(model.contact_bodyid, model.contact_pos, strict=True):
        dist, _ = surface_normals(surfaces[int(bodyid)], pos[None])
        worst = max(worst, float(dist[0]))
    ok = worst <= CONTACT_TOLERANCE
    detail = (
        f"{model.ncontact} contact points on {model.nfinger} fingers; farthest "
        f"{worst * 1e3:.2f} mm from its link surface (limit {CONTACT_TOLERANCE * 1e3:g} mm)"
    )
    return CheckItem("contacts", ok, detail)


def self_contacts(pack: HandPack, qpos: np.ndarray) -> list[tuple[str, str, float]]:
    """Return `(body1, body2, depth m)` for every penetrating MuJoCo contact of the hand at qpos."""
    m = hand_spec(pack).compile()
    d = mujoco.MjData(m)
    d.qpos[:] = qpos
    mujoco.mj_forward(m, d)
    out = []
    for i in range(d.ncon):
        contact = d.contact[i]
        if contact.dist < 0:
            body1 = m.body(m.geom_bodyid[contact.geom1]).name
            body2 = m.body(m.geom_bodyid[contact.geom2]).name
            out.append((body1, body2, -float(contact.dist)))
    return out


def check_init_pose(pack: HandPack) -> CheckItem:
    """Check that the initial pose is free of self-collision (MuJoCo contacts)."""
    contacts = self_contacts(pack, pack.model.init_qpos)
    deep = [c for c in contacts if c[2] > PENETRATION_TOLERANCE]
    if not deep:
        detail = f"no self-contact deeper than {PENETRATION_TOLERANCE * 1e3:g} mm at init_qpos"
        return CheckItem("init_pose", True, detail)
    body1, body2, depth = max(deep, key=lambda c: c[2])
    detail = (
        f"{len(deep)} self-contacts at init_qpos, deepest {depth * 1e3:.2f} mm between "
        f"{body1!r} and {body2!r} (limit {PENETRATION_TOLERANCE * 1e3:g} mm)"
    )
    return CheckItem("init_pose", False, detail)


def check_hand(pack: HandPack, seed: int = 0) -> list[CheckItem]:
    """Run every check on a loaded pack.

    Args:
        pack: the pack.
        seed: seed of the random joint samples and surface samples.

    Returns:
        One `CheckItem` per check, in the order fk, spheres, contacts, init_pose.
    """
    rng = np.random.default_rng(seed)
    return [
        check_fk(pack, rng),
        check_spheres(pack, rng),
        check_contacts(pack),
        check_init_pose(pack),
    ]
