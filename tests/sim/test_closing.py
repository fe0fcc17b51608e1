import numpy as np

from factory.sim import build_scene, contact_metrics, get_preset
from factory.sim.closing import close_hand
from factory.sim.scene import with_contact_margin


def test_closing_stops_each_finger_at_contact(leap, box, golden):
    p = get_preset("factory")
    scene = build_scene(leap, box, p)
    root = np.concatenate([-golden.BOX_CENTRE_IN_PALM, [1.0, 0, 0, 0]])[None]
    grasps = close_hand(scene, leap, root, golden.OPEN, golden.CLOSED)
    assert np.allclose(grasps.pregrasp[0, 7:], golden.OPEN)
    assert np.allclose(
        grasps.squeeze[0, 7:], grasps.grasp[0, 7:] + 0.1 * (golden.CLOSED - golden.OPEN)
    )
    m = contact_metrics(
        with_contact_margin(scene, p.contact_margin), grasps, p, np.array([0, 0, 0, 1.0, 0, 0, 0])
    )
    touching = m.contact_dist[0] < p.gate_distance
    assert touching.sum() >= 3  # frozen at first contact, not left in the air
    assert m.penetration[0] < 0.005  # and not driven deep into the box
