import numpy as np
import pytest

from factory.sim import (
    build_scene,
    contact_metrics,
    energy_auc,
    fvr,
    get_preset,
    object_success_rate,
    roc_auc,
    ssr,
)
from factory.sim.metrics import contact_gate
from factory.sim.scene import with_contact_margin


def test_roc_auc_against_pairwise_definition():
    rng = np.random.default_rng(0)
    score = rng.integers(0, 5, 40).astype(float)  # many ties
    label = rng.random(40) < 0.4
    pos, neg = score[label], score[~label]
    pairwise = np.mean([(p > n) + 0.5 * (p == n) for p in pos for n in neg])
    assert roc_auc(score, label) == pytest.approx(pairwise)
    assert np.isnan(roc_auc(score, np.ones(40, bool)))


def test_energy_auc_rewards_low_energy_for_success():
    success = np.array([True, True, False, False])
    auc = energy_auc(
        {"fc": np.array([0.1, 0.2, 0.3, 0.4]), "pen": np.array([0.4, 0.3, 0.2, 0.1])}, success
    )
    assert auc == {"fc": 1.0, "pen": 0.0}


def test_ssr_and_object_success_rate():
    assert ssr(np.array([True, False, False, True])) == 0.5
    assert object_success_rate(
        [np.array([False, True]), np.array([False]), np.array([], bool)]
    ) == pytest.approx(1 / 3)


def test_fvr_one_direction_is_one_isotropic_is_low():
    rng = np.random.default_rng(1)
    n = 200
    line = np.zeros((n, 7 + 4))
    line[:, 3] = 1.0
    line[:, 0] = rng.normal(size=n)  # all variance along root x
    assert fvr(line)[0] == pytest.approx(1.0)
    iso = np.zeros((n, 7 + 4))
    iso[:, 3] = 1.0
    iso[:, :3] = rng.normal(size=(n, 3))
    iso[:, 7:] = rng.normal(size=(n, 4))
    ratios = fvr(iso)
    assert ratios[0] < 0.3 and np.all(np.diff(ratios) > 0) and ratios[-1] <= 1.0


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
