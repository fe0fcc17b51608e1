import numpy as np
import pytest

from factory.sim.statistics import (
    energy_auc,
    fvr,
    grasp_features,
    object_success_rate,
    roc_auc,
    roc_curve,
    ssr,
)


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


def test_fvr_is_cumulative_pca_variance_of_the_features():
    rng = np.random.default_rng(1)
    x = rng.normal(size=(50, 8)) * np.arange(1, 9)
    eig = np.sort(np.linalg.eigvalsh(np.cov(x.T)))[::-1]
    # identity root rotations: the features are x with three zero axis-angle columns
    qpos = np.concatenate([x[:, :3], np.tile([1.0, 0, 0, 0], (50, 1)), x[:, 3:]], axis=1)
    np.testing.assert_allclose(fvr(qpos), np.cumsum(eig)[:5] / eig.sum(), rtol=1e-10)
    assert np.isnan(fvr(qpos[:1])).all()


def test_roc_curve_runs_from_origin_to_one():
    fpr, tpr = roc_curve(np.array([0.9, 0.8, 0.3, 0.1]), np.array([True, False, True, False]))
    np.testing.assert_allclose(fpr, [0, 0, 0.5, 0.5, 1])
    np.testing.assert_allclose(tpr, [0, 0.5, 0.5, 1, 1])


def test_grasp_features_axis_angle():
    half = np.pi / 4  # 90 degrees about z
    qpos = np.array([[0.1, 0.2, 0.3, np.cos(half), 0, 0, np.sin(half), 0.5]])
    np.testing.assert_allclose(grasp_features(qpos), [[0.1, 0.2, 0.3, 0, 0, np.pi / 2, 0.5]])
