"""Make grasps by closing the hand on an object (benchmark and test fixtures).

A simple physical grasp generator: place the palm facing the object, then drive every
joint from an open to a closed posture with the object held in place, freezing each
finger at its first contact. The grasp is the posture at contact, the pre-grasp the open
posture at the same root pose, and the squeeze the grasp pushed further toward closed.
It is not a grasp synthesiser (that is `factory.grasp`); it gives real, contact-making
grasps of any hand and object for benchmarks and golden tests.
"""

from __future__ import annotations

import numpy as np

from factory.sim.scene import initial_qpos
from factory.sim.types import GraspSet, Scene, SimHand

_CONTACT_DIST = 0.0005


def close_hand(
    scene: Scene,
    hand: SimHand,
    root_pose: np.ndarray,
    open_joints: np.ndarray,
    closed_joints: np.ndarray,
    *,
    nstep: int = 300,
    squeeze: float = 0.1,
) -> GraspSet:
    """Close the hand at each root pose until each finger touches the object.

    Args:
        scene: the simulation scene of the object (object at the origin).
        hand: the hand.
        root_pose: (ngrasp, 7) hand root poses, xyz + quat wxyz, object frame.
        open_joints: (njoint,) open posture (the pre-grasp).
        closed_joints: (njoint,) fully closed posture the joints are driven toward.
        nstep: simulation steps of the closing ramp.
        squeeze: fraction of (closed - open) added to the grasp for the squeeze target.

    Returns:
        The grasps (pre-grasp, grasp at contact, squeeze), in the hand's joint order.

    """
    import mujoco

    m = scene.model
    d = mujoco.MjData(m)
    njoint = len(hand.joint_names)
    ngrasp = root_pose.shape[0]
    joint_finger = np.full(njoint, -1)
    dof = [m.jnt_dofadr[m.joint("hand/" + j).id] for j in hand.joint_names]
    for k, adr in enumerate(dof):
        geoms = np.flatnonzero(m.geom_bodyid == m.dof_bodyid[adr])
        fingers = scene.geom_finger[geoms]
        joint_finger[k] = fingers.max(initial=-1)
    obj = slice(scene.object_qposadr, scene.object_qposadr + 7)
    grasp = np.zeros((ngrasp, 7 + njoint))
    pre = np.concatenate([root_pose, np.tile(open_joints, (ngrasp, 1))], axis=1)
    qpos0 = initial_qpos(scene, pre, np.array([0, 0, 0, 1.0, 0, 0, 0]))
    for i in range(ngrasp):
        mujoco.mj_resetData(m, d)
        d.qpos[:] = qpos0[i]
        d.mocap_pos[0], d.mocap_quat[0] = root_pose[i, :3], root_pose[i, 3:7]
        target = open_joints.copy()
        frozen = np.zeros(len(scene.finger_names), dtype=bool)
        for k in range(nstep):
            ramp = open_joints + (closed_joints - open_joints) * min(1.0, 2.0 * k / nstep)
            moving = ~frozen[joint_finger] | (joint_finger < 0)
            target[moving] = ramp[moving]
            d.ctrl[:] = scene.ctrl_from_joints @ target
            mujoco.mj_step(m, d)
            d.qpos[obj] = qpos0[i, obj]
            d.qvel[-6:] = 0.0
            for c in range(d.ncon):
                g1, g2 = d.contact.geom[c]
                if d.contact.dist[c] > _CONTACT_DIST:
                    continue
                for a, b in ((g1, g2), (g2, g1)):
                    if scene.geom_object[b] and scene.geom_finger[a] >= 0:
                        if not frozen[scene.geom_finger[a]]:
                            frozen[scene.geom_finger[a]] = True
                            joints = joint_finger == scene.geom_finger[a]
                            target[joints] = d.qpos[scene.hand_qposadr[7:]][joints]
        grasp[i, :7] = root_pose[i]
        grasp[i, 7:] = d.qpos[scene.hand_qposadr[7:]]
    sq = grasp.copy()
    sq[:, 7:] += squeeze * (closed_joints - open_joints)
    return GraspSet(pregrasp=pre, grasp=grasp, squeeze=sq, joint_names=hand.joint_names)
