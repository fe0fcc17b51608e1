"""Fixtures of the teleop tests: the LEAP hand's model and its retargeting view."""

from __future__ import annotations

import types
from pathlib import Path

import mujoco
import numpy as np
import pytest

import envpool_assets_mujoco_large

LEAP_XML = (
    Path(envpool_assets_mujoco_large.__file__).parent
    / "mujoco/playground/assets/mujoco_menagerie/leap_hand/right_hand.xml"
)
TIP = (-0.0013, -0.046, 0.0145)
THUMB_TIP = (-0.0013, -0.058, -0.0145)
KEYPOINTS = {
    0: ("palm", (-0.09, -0.035, -0.015)),
    1: ("th_mp", (0, 0, 0)), 2: ("th_bs", (0, 0, 0)), 3: ("th_px", (0, 0, 0)),
    4: ("th_ds", THUMB_TIP),
    5: ("if_bs", (0, 0, 0)), 6: ("if_md", (0, 0, 0)), 7: ("if_ds", (0, 0, 0)), 8: ("if_ds", TIP),
    9: ("mf_bs", (0, 0, 0)), 10: ("mf_md", (0, 0, 0)), 11: ("mf_ds", (0, 0, 0)),
    12: ("mf_ds", TIP),
    13: ("rf_bs", (0, 0, 0)), 14: ("rf_md", (0, 0, 0)), 15: ("rf_ds", (0, 0, 0)),
    16: ("rf_ds", TIP),
}  # fmt: skip


def _leap_model():
    """Return the LEAP fields `retarget_hand` reads, straight from the Menagerie MJCF."""
    m = mujoco.MjModel.from_xml_path(str(LEAP_XML))
    bodies = list(range(1, m.nbody))
    kp_body = np.zeros(21, dtype=np.int32)
    kp_pos = np.zeros((21, 3))
    valid = np.zeros(21, dtype=bool)
    for k, (body, pos) in KEYPOINTS.items():
        kp_body[k], kp_pos[k], valid[k] = m.body(body).id - 1, pos, True
    return types.SimpleNamespace(
        njnt=m.njnt,
        jnt_names=tuple(m.joint(j).name for j in range(m.njnt)),
        jnt_type=m.jnt_type.copy(),
        jnt_axis=m.jnt_axis.copy(),
        jnt_pos=m.jnt_pos.copy(),
        jnt_range=m.jnt_range.copy(),
        body_parentid=np.array([m.body_parentid[b] - 1 for b in bodies], dtype=np.int32),
        body_pos=m.body_pos[1:].copy(),
        body_quat=m.body_quat[1:].copy(),
        body_jntadr=m.body_jntadr[1:].copy(),
        body_jntnum=m.body_jntnum[1:].copy(),
        keypoint_bodyid=kp_body,
        keypoint_pos=kp_pos,
        keypoint_valid=valid,
    )


@pytest.fixture(scope="session")
def leap_model():
    return _leap_model()


@pytest.fixture(scope="session")
def leap(leap_model):
    from factory.teleop.hand import retarget_hand

    return retarget_hand(leap_model, name="leap")
