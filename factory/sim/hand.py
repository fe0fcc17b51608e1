"""Read what the simulation needs from a hand pack (`factory.hands.HandPack`)."""

from __future__ import annotations

from factory.sim.types import Finger, SimHand


def sim_hand(pack) -> SimHand:
    """Return the simulation view of a loaded hand pack.

    Args:
        pack: a `factory.hands.HandPack` (`load_hand("leap")`).

    Returns:
        The hand: MJCF, root body, joints in MJCF order, fingers, thumb, per-preset kp; the
        scene is assembled from the pack's floating-hand spec (locked joints and removed
        geoms applied, per-preset actuator gains).

    """
    spec = pack.spec
    return SimHand(
        name=spec.name,
        mjcf_path=pack.mjcf_path,
        root_body=spec.root_body,
        joint_names=tuple(pack.joint_names),
        fingers=tuple(
            Finger(name=f.name, bodies=tuple(f.bodies), tip_body=f.tip_body) for f in spec.fingers
        ),
        thumb=spec.thumb,
        kp={name: float(g["kp"]) for name, g in spec.actuator_gains.items() if "kp" in g},
        pack=pack,
    )
