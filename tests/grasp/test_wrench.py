import numpy as np

from factory.grasp.wrench import build_layout, target_wrenches

from .conftest import grasp_matrices, random_contacts

LEAP_PRESSURE = [([0, 1, 2, 3], 1.0), ([0, 1], 0.4), ([3], 0.5)]


def test_layout_has_bodex_problem_size():
    layout = build_layout(4, 0.1, LEAP_PRESSURE)
    assert layout.nvar == 13  # 3m + 1
    assert layout.ncon == 9 * 4 + 1 + 3  # 8 facets + 1 bound per contact, k, pressure sets


def test_pyramid_contains_exactly_the_forces_inside_the_cone():
    layout = build_layout(1, 0.1, [])
    facets = layout.C[:8, :3]
    inside = np.array([1.0, 0.07, 0.0])  # |f_t| = 0.07 < mu f_n
    outside = np.array([1.0, 0.0, 0.11])
    assert np.all(facets @ inside <= 0.0)
    assert np.any(facets @ outside > 0.0)


def test_target_wrenches_are_six_unit_pure_forces():
    t = target_wrenches()
    np.testing.assert_allclose(np.linalg.norm(t, axis=1), 1.0)
    np.testing.assert_allclose(t[:, 3:], 0.0)
    np.testing.assert_allclose(t.sum(axis=0), 0.0)


def test_grasp_matrix_maps_forces_to_wrenches():
    rng = np.random.default_rng(0)
    pos, normal = random_contacts(rng, 3, 4)
    G = grasp_matrices(pos, normal).numpy()
    f = rng.normal(size=(3, 12))
    w = np.einsum("brc,bc->br", G, f)
    # force part: the columns of each contact are an orthonormal frame with the normal first
    for b in range(3):
        for i in range(4):
            frame = G[b, :3, 3 * i : 3 * i + 3]
            np.testing.assert_allclose(frame.T @ frame, np.eye(3), atol=1e-5)
            np.testing.assert_allclose(frame[:, 0], normal[b, i], atol=1e-6)
        F = (G[b, :3].reshape(3, 4, 3) * f[b].reshape(4, 3)[None]).sum(-1).T  # (m, 3)
        np.testing.assert_allclose(w[b, :3], F.sum(0), atol=1e-5)
        np.testing.assert_allclose(w[b, 3:], np.cross(pos[b], F).sum(0), atol=1e-5)
