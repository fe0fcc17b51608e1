"""`check_hand`: every check passes on a shipped pack and fails where a pack is wrong."""

import numpy as np

from factory.hands import load_hand
from factory.hands.check import check_hand, check_init_pose, check_spheres, self_contacts
from factory.hands.model import with_spheres


def test_leap_passes_every_check(leap):
    items = check_hand(leap)
    assert [item.name for item in items] == ["fk", "spheres", "contacts", "init_pose"]
    assert all(item.ok for item in items), items


def test_self_colliding_init_pose_fails(pinch_dir):
    path = pinch_dir / "pinch.yaml"
    path.write_text(
        path.read_text().replace("{left_j1: 0.2, right_j1: 0.2}", "{left_j1: -0.5, right_j1: -0.5}")
    )
    pack = load_hand(path)
    assert self_contacts(pack, pack.model.init_qpos)
    item = check_init_pose(pack)
    assert not item.ok
    assert item.detail == (
        "4 self-contacts at init_qpos, deepest 14.35 mm between 'left_proximal' and "
        "'right_proximal' (limit 0.1 mm)"
    )


def test_too_small_spheres_fail_coverage(pinch_dir):
    pack = load_hand(pinch_dir / "pinch.yaml")
    model = pack.model
    shrunk = with_spheres(model, model.sphere_bodyid, model.sphere_pos, 0.5 * model.sphere_radius)
    item = check_spheres(type(pack)(**{**pack.__dict__, "model": shrunk}), np.random.default_rng(0))
    assert not item.ok and "largest uncovered surface gap" in item.detail
