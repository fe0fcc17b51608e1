"""The floating-hand spec: locked joints folded into body transforms, vendor files untouched."""

import mujoco
import numpy as np
import pytest

from factory.errors import InputError
from factory.hands import load_hand
from factory.hands.mjcf import floating_spec


def test_locked_joint_value_is_folded_into_the_body(pinch_dir):
    text = (pinch_dir / "pinch.yaml").read_text()
    text = text.replace("init_qpos: {left_j1: 0.2, right_j1: 0.2}", "init_qpos: {right_j1: 0.2}")
    text += "locked_joints: {left_j1: 0.3, left_j2: 0.5}\n"
    (pinch_dir / "pinch.yaml").write_text(text)
    pack = load_hand(pinch_dir / "pinch.yaml")
    assert pack.joint_names == ("left_slide", "right_j1", "right_j2")

    free = floating_spec(pinch_dir / "pinch.xml", "base", {}, []).compile()
    locked = floating_spec(pinch_dir / "pinch.xml", "base", pack.spec.locked_joints, []).compile()
    d_free, d_locked = mujoco.MjData(free), mujoco.MjData(locked)
    rng = np.random.default_rng(0)
    for _ in range(5):
        slide, right_j1, right_j2 = rng.uniform(0.0, 0.01), *rng.uniform(0.0, 1.0, size=2)
        d_free.qpos[:] = [0.1, 0.2, 0.3, 1, 0, 0, 0, 0.3, 0.5, slide, right_j1, right_j2]
        d_locked.qpos[:] = [0.1, 0.2, 0.3, 1, 0, 0, 0, slide, right_j1, right_j2]
        mujoco.mj_kinematics(free, d_free)
        mujoco.mj_kinematics(locked, d_locked)
        np.testing.assert_allclose(d_locked.xpos, d_free.xpos, atol=1e-12)
        np.testing.assert_allclose(d_locked.xquat, d_free.xquat, atol=1e-12)


def test_locked_joint_after_a_free_one_on_the_same_body_is_refused(pinch_dir, monkeypatch):
    monkeypatch.chdir(pinch_dir)
    path = pinch_dir / "pinch.yaml"
    path.write_text(path.read_text() + "locked_joints: {left_slide: 0.004}\n")
    with pytest.raises(InputError) as info:
        load_hand(path)
    assert str(info.value) == (
        "pinch.yaml:30:17: locked_joints.left_slide: joint 'left_slide' follows the free joint "
        "'left_j2' on body 'left_distal' (expected a value of 0, or lock 'left_j2' too)"
    )


def test_vendor_file_is_not_modified(leap):
    before = leap.mjcf_path.read_bytes()
    floating_spec(leap.mjcf_path, "palm", {"if_rot": 0.1}, ["palm"]).compile()
    assert leap.mjcf_path.read_bytes() == before


def test_root_freejoint_makes_qpos_the_pack_layout(allegro):
    # the vendor Allegro has its own freejoint on the palm: the pack's replaces it
    m = floating_spec(allegro.mjcf_path, "palm", {}, []).compile()
    assert m.nq == allegro.model.nq == 23
    assert m.jnt_type[0] == mujoco.mjtJoint.mjJNT_FREE and m.body_jntadr[1] == 0
    assert tuple(m.joint(j).name for j in range(1, m.njnt)) == allegro.joint_names
