"""Fixtures of the teleop tests: the LEAP hand pack and its retargeting view."""

from __future__ import annotations

import pytest


@pytest.fixture(scope="session")
def leap_pack():
    from factory.hands import load_hand

    return load_hand("leap")


@pytest.fixture(scope="session")
def leap(leap_pack):
    from factory.teleop.hand import retarget_hand

    return retarget_hand(leap_pack.model, name="leap")


@pytest.fixture(scope="session")
def box_poses(leap_pack):
    return _box_grasp_poses(leap_pack)


def _box_grasp_poses(pack):
    """Pre-grasp, grasp and squeeze of the LEAP hand around a 4 cm cube at the origin.

    Root orientation identity, palm 3.5 cm from the cube centre along the approach axis,
    fingers and thumb flexed from the pack's initial pose: a hand-made grasp for physics
    tests (the grasp stage makes the real ones).
    """
    import numpy as np

    m = pack.model
    joint = {n: i for i, n in enumerate(pack.joint_names)}

    def pose(flex, thumb):
        q = np.zeros(7 + len(pack.joint_names))
        q[:3] = -(m.palm_pos + m.palm_approach * 0.035)
        q[3] = 1.0
        for f in ("if", "mf", "rf"):
            q[7 + joint[f + "_mcp"]] = flex
            q[7 + joint[f + "_pip"]] = flex
            q[7 + joint[f + "_dip"]] = 0.5 * flex
        q[7 + joint["th_cmc"]] = 1.2
        q[7 + joint["th_mcp"]] = thumb
        q[7 + joint["th_ipl"]] = thumb
        return q

    return pose(0.2, 0.2), pose(0.9, 0.6), pose(1.1, 0.8)


@pytest.fixture(scope="session")
def box_object(tmp_path_factory):
    import trimesh

    from factory.sim import SimObject

    folder = tmp_path_factory.mktemp("box")
    path = folder / "000.obj"
    path.write_text(trimesh.exchange.obj.export_obj(trimesh.creation.box((0.04, 0.04, 0.04))))
    return SimObject(id="test_box", scale=0.04, pieces=(path,))
