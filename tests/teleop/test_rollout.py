import dataclasses
import os

import numpy as np
import pytest

os.environ.setdefault("MUJOCO_GL", "osmesa")


@pytest.fixture(scope="module")
def box_scene(leap_pack, box_object):
    from factory.sim import build_scene, get_preset, sim_hand

    protocol = dataclasses.replace(get_preset("factory"), gravity=True)
    return build_scene(sim_hand(leap_pack), box_object, protocol)


def _closing_action(box_poses, nstep=24):
    """Wrist still at the pre-grasp, fingers closing from pre-grasp to squeeze."""
    pre, _, squeeze = box_poses
    s = np.linspace(0.0, 1.0, nstep)[:, None]
    joints = pre[7:] * (1 - s) + squeeze[7:] * s
    return np.concatenate([np.repeat(pre[None, :7], nstep, 0), joints], axis=1), pre


def _run(scene, leap_pack, action, pre, cameras=()):
    from factory.sim.scene import initial_qpos
    from factory.teleop.rollout import rollout, tactile_patches

    qpos0 = initial_qpos(scene, pre[None], np.array([0, 0, 0, 1.0, 0, 0, 0]))[0]
    return rollout(scene, qpos0, action, gravity_from=len(action) // 2, control_dt=1 / 30,
                   patches=tactile_patches(scene, leap_pack), tactile_grid=(4, 4),
                   cameras=cameras, image_size=(32, 40), depth=bool(cameras))  # fmt: skip


def test_recorded_episode_replays_to_the_same_object_trajectory(box_scene, leap_pack, box_poses):
    from factory.teleop.rollout import CAMERAS

    action, pre = _closing_action(box_poses)
    first = _run(box_scene, leap_pack, action, pre, cameras=(CAMERAS["front"],))
    # Replay only from what an episode stores: its actions and start state.
    from factory.teleop.rollout import rollout, tactile_patches

    again = rollout(box_scene, first.init_qpos, first.action, gravity_from=len(action) // 2,
                    control_dt=1 / 30, patches=tactile_patches(box_scene, leap_pack),
                    tactile_grid=(4, 4))  # fmt: skip
    np.testing.assert_array_equal(again.object_pose, first.object_pose)
    np.testing.assert_array_equal(again.qpos, first.qpos)
    assert first.images["rgb_front"].shape == (24, 32, 40, 3)
    assert first.images["rgb_front"].dtype == np.uint8 and first.images["rgb_front"].max() > 0
    assert first.images["depth_front"].shape == (24, 32, 40)


def test_tactile_sees_the_fingertip_contacts(box_scene, leap_pack, box_poses):
    action, pre = _closing_action(box_poses)
    rec = _run(box_scene, leap_pack, action, pre)
    assert rec.tactile.shape == (24, 4, 4, 4, 3)
    normal = rec.tactile[..., 0]
    assert np.all(normal >= 0.0)
    assert normal[0].sum() == 0.0  # open hand: no contact yet
    assert normal[-1].sum() > 0.1  # closed on the cube: the pads press, N
    np.testing.assert_allclose(np.diff(rec.t), 1 / 30)
    assert rec.qpos.shape == (24, 23) and rec.qvel.shape == (24, 22)


def test_lift_outcome_labels():
    from factory.teleop.rollout import lift_outcome

    t = np.linspace(0, 1, 11)
    wrist = np.zeros((11, 7))
    wrist[:, 3] = 1.0
    wrist[:, 2] = 0.1 * t
    held = wrist.copy()
    held[:, 0] += 0.02
    assert lift_outcome(held, wrist, 0, 0.1) == "none"
    dropped = held.copy()
    dropped[:, 2] = 0.0
    assert lift_outcome(dropped, wrist, 0, 0.1) == "dropped"
    slipped = held.copy()
    slipped[-1, 0] += 0.05
    assert lift_outcome(slipped, wrist, 0, 0.1) == "slipped"
    broken = held.copy()
    broken[5, 1] = np.nan
    assert lift_outcome(broken, wrist, 0, 0.1) == "diverged"
