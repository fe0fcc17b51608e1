import numpy as np
import pytest

from factory.sim import build_scene, contact_metrics, get_preset
from factory.sim.metrics import contact_gate
from factory.sim.scene import with_contact_margin


def test_contact_metrics_of_good_grasp(leap, box, good_grasp):
    p = get_preset("factory")
    scene = build_scene(leap, box, p, margin=p.contact_margin, self_collision=True)
    m = contact_metrics(scene, good_grasp, p, np.array([0, 0, 0, 1.0, 0, 0, 0]))
    assert m.contact_dist.shape == (1, 4)
    assert np.all(m.contact_dist <= p.contact_margin)
    assert 0 <= m.penetration[0] < 0.005 and m.self_penetration[0] >= 0
    assert m.pregrasp_penetration[0] == 0.0
    assert m.contact_count[0] >= 2
    assert m.contact_consistency[0] == pytest.approx(m.contact_dist.max() - m.contact_dist.min())
    assert contact_gate(m, scene, p).tolist() == [True]
    # A finger's distance is the minimum over its links, so never above its tip's.
    assert np.all(m.contact_dist <= m.tip_dist + 1e-12)
    # The peer sets the margin at run time on its compiled model, as `with_contact_margin`
    # (what `validate` uses) does; compiling with the margin agrees to a fraction of a mm.
    copy = with_contact_margin(build_scene(leap, box, p), p.contact_margin)
    again = contact_metrics(copy, good_grasp, p, np.array([0, 0, 0, 1.0, 0, 0, 0]))
    np.testing.assert_allclose(again.contact_dist, m.contact_dist, atol=5e-4)
    np.testing.assert_allclose(again.penetration, m.penetration, atol=5e-4)
