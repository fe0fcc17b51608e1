import dataclasses

import numpy as np
import pytest

from factory.teleop.hand import operator_frame, retarget_hand, task_vectors
from factory.teleop.types import VectorKind


def test_leap_has_dexpilots_ten_vectors(leap):
    assert leap.fingers == ("thumb", "index", "middle", "ring")
    kinds = list(leap.vec_kind)
    assert kinds.count(VectorKind.S1) == 3 and kinds.count(VectorKind.S2) == 3
    assert kinds.count(VectorKind.PALM) == 4
    thumb = 1 + leap.fingers.index("thumb")
    s1 = leap.vec_kind == VectorKind.S1
    assert np.all(leap.vec_task[s1] == thumb) and np.all(leap.vec_origin[s1] != thumb)
    assert np.all(leap.vec_origin[leap.vec_kind == VectorKind.PALM] == 0)


def test_five_fingers_give_fifteen_vectors():
    origin, task, kind = task_vectors(("thumb", "index", "middle", "ring", "pinky"))
    assert len(kind) == 15
    assert np.bincount(kind).tolist() == [5, 4, 6]


def test_operator_frame_is_a_right_handed_rotation(leap):
    rot = leap.operator_rot
    np.testing.assert_allclose(rot.T @ rot, np.eye(3), atol=1e-9)
    assert np.linalg.det(rot) == pytest.approx(1.0)
    kp = np.random.default_rng(0).normal(size=(4, 21, 3))
    rots = operator_frame(kp)
    np.testing.assert_allclose(np.linalg.det(rots), 1.0, atol=1e-9)


def test_missing_keypoints_are_rejected(leap_pack):
    valid = np.array(leap_pack.model.keypoint_valid).copy()
    valid[[9, 13]] = False
    model = dataclasses.replace(leap_pack.model, keypoint_valid=valid)
    with pytest.raises(ValueError) as err:
        retarget_hand(model)
    assert str(err.value) == (
        "keypoints [9, 13] missing (expected the wrist, the thumb tip and bases 5, 9, 13)"
    )
