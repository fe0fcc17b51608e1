import numpy as np
import warp as wp

from factory.grasp.penetration import collision_pairs, object_penetration, self_penetration

from .meshes import box, warp_mesh

EPS = 1e-5


def _object(mesh, centres, radius, eta):
    B, ns = centres.shape[:2]
    e, depth = wp.zeros(B, dtype=float), wp.full(B, -1.0, dtype=float)
    grad = wp.zeros((B, ns), dtype=wp.vec3)
    last = wp.full((B, ns), -1.0, dtype=float)
    object_penetration(
        wp.array(radius, dtype=float),
        wp.array(np.full(B, mesh.id, np.uint64), dtype=wp.uint64),
        wp.full(B, wp.vec3(-0.05), dtype=wp.vec3),
        wp.full(B, wp.vec3(0.05), dtype=wp.vec3),
        wp.array(centres, dtype=wp.vec3),
        eta,
        1.0,
        last,
        wp.zeros((B, ns), dtype=wp.vec3),
        e,
        depth,
        grad,
    )
    return e.numpy().astype(np.float64), depth.numpy(), grad.numpy().astype(np.float64)


def test_object_penetration_depth_and_gradient():
    mesh = warp_mesh(box((0.1, 0.1, 0.1)))
    # sphere 1 cm into the +x face, sphere well outside
    centres = np.array([[[0.05 + 0.01 - 0.02, 0.0, 0.0], [0.2, 0.0, 0.0]]], np.float32)
    radius = np.array([0.01, 0.01], np.float32)
    e, depth, g = _object(mesh, centres, radius, 0.002)
    np.testing.assert_allclose(depth, [0.02], atol=1e-5)
    np.testing.assert_allclose(e, [0.02 + 0.002 - 0.001], atol=1e-5)
    np.testing.assert_allclose(g[0, 0], [-1.0, 0.0, 0.0], atol=1e-5)  # pushes out along +x
    np.testing.assert_allclose(g[0, 1], 0.0)
    fd = (
        _object(mesh, centres + [[[EPS, 0, 0], [0, 0, 0]]], radius, 0.002)[0]
        - _object(mesh, centres - [[[EPS, 0, 0], [0, 0, 0]]], radius, 0.002)[0]
    ) / (2 * EPS)
    np.testing.assert_allclose(fd, g[0, 0, 0], atol=1e-3)


def test_self_penetration_gradient_matches_finite_differences():
    rng = np.random.default_rng(0)
    centres = (rng.normal(size=(2, 4, 3)) * 0.01).astype(np.float32)
    radius = np.full(4, 0.01, np.float32)
    pairs = wp.array(np.array([[0, 1], [1, 2], [0, 3]], np.int32), dtype=wp.vec2i)

    def energy(c):
        e, depth = wp.zeros(2, dtype=float), wp.full(2, -1.0, dtype=float)
        grad = wp.zeros((2, 4), dtype=wp.vec3)
        self_penetration(
            pairs,
            wp.array(radius, dtype=float),
            wp.array(c, dtype=wp.vec3),
            0.002,
            1.0,
            e,
            depth,
            grad,
        )
        return e.numpy().astype(np.float64), grad.numpy().astype(np.float64)

    _, g = energy(centres)
    fd = np.zeros_like(g)
    for i in range(4):
        for k in range(3):
            a, b = centres.copy(), centres.copy()
            a[:, i, k] += 1e-4
            b[:, i, k] -= 1e-4
            fd[:, i, k] = (energy(a)[0] - energy(b)[0]) / 2e-4
    np.testing.assert_allclose(g, fd, atol=0.02 * max(np.abs(fd).max(), 1e-6))


def test_collision_pairs_skip_same_adjacent_and_touching_at_rest():
    body = np.array([0, 1, 1, 2, 3])
    parent = np.array([-1, 0, 1, 0])
    rest = np.array([[0, 0, 0], [0.1, 0, 0], [0.2, 0, 0], [0.0, 0.1, 0], [0.0, 0.1005, 0]], float)
    radius = np.full(5, 0.001)
    pairs = {tuple(p) for p in collision_pairs(body, parent, rest, radius)}
    assert (1, 2) not in pairs  # same body
    assert (0, 1) not in pairs and (2, 3) not in pairs  # parent/child
    assert (3, 4) not in pairs  # overlapping at rest
    assert (0, 3) in pairs and (2, 4) in pairs
