import numpy as np
import warp as wp

from factory.grasp.contact import coarse_energy, fine_energy, probe

from .meshes import sphere, warp_mesh

R = 0.04
TOL_DIST = 2e-4  # icosphere facets vs the analytic sphere, m
EPS = 1e-4


def _probe(mesh, pts):
    B, m = pts.shape[:2]
    ids = wp.array(np.full(B, mesh.id, np.uint64), dtype=wp.uint64)
    out = [
        wp.full((B, m), 10.0, dtype=float),
        wp.full((B, m), np.nan, dtype=wp.vec3),
        wp.full((B, m), np.nan, dtype=wp.vec3),
        wp.full((B, m), np.nan, dtype=wp.vec3),
        wp.full((B, m), np.nan, dtype=wp.mat33),
    ]
    probe(ids, wp.full(B, R, dtype=float), wp.array(pts, dtype=wp.vec3), 0.01, *out)
    return [a.numpy().astype(np.float64) for a in out]


def test_probe_matches_analytic_sphere():
    mesh = warp_mesh(sphere(R))
    rng = np.random.default_rng(0)
    v = rng.normal(size=(3, 5, 3))
    v /= np.linalg.norm(v, axis=-1, keepdims=True)
    r = rng.uniform(0.5 * R, 2.5 * R, size=(3, 5, 1))
    pts = (v * r).astype(np.float32)
    d, p, g, n, J = _probe(mesh, pts)
    np.testing.assert_allclose(d, r[..., 0] - R, atol=TOL_DIST)
    np.testing.assert_allclose(np.linalg.norm(p, axis=-1), R, atol=TOL_DIST)
    np.testing.assert_allclose(n, v, atol=0.02)
    np.testing.assert_allclose(g, v, atol=0.05)
    # smoothed normal of a sphere: dn/dx = (I - n n^T) / |x|
    expected = (np.eye(3) - v[..., :, None] * v[..., None, :]) / r[..., None]
    np.testing.assert_allclose(J, expected, atol=0.15 * np.abs(expected).max())


def _coarse(mesh, pts, alpha):
    d, p, g, n, J = _probe(mesh, pts)
    B, m = pts.shape[:2]
    e = wp.zeros(B, dtype=float)
    grad = wp.zeros((B, m), dtype=wp.vec3)
    coarse_energy(wp.array(d, dtype=float), wp.array(g, dtype=wp.vec3), alpha, 1.0, e, grad)
    return e.numpy().astype(np.float64), grad.numpy().astype(np.float64)


def test_coarse_energy_gradient_matches_finite_differences():
    mesh = warp_mesh(sphere(R))
    rng = np.random.default_rng(1)
    pts = (rng.normal(size=(2, 3, 3)) * 0.04).astype(np.float32)
    e, g = _coarse(mesh, pts, 0.01)
    np.testing.assert_allclose(
        e, ((np.linalg.norm(pts, axis=-1) - R - 0.01) ** 2).sum(1), rtol=0.02
    )
    fd = np.zeros_like(g)
    for i in range(3):
        for k in range(3):
            a, b = pts.copy(), pts.copy()
            a[:, i, k] += EPS
            b[:, i, k] -= EPS
            fd[:, i, k] = (_coarse(mesh, a, 0.01)[0] - _coarse(mesh, b, 0.01)[0]) / (2 * EPS)
    np.testing.assert_allclose(g, fd, atol=0.02 * np.abs(fd).max())


def test_fine_energy_gradient_matches_finite_differences():
    mesh = warp_mesh(sphere(R))
    rng = np.random.default_rng(2)
    pts = (rng.normal(size=(2, 3, 3)) * 0.04).astype(np.float32)
    target = rng.normal(size=(2, 3, 3)).astype(np.float32) * 0.04
    tnormal = rng.normal(size=(2, 3, 3)).astype(np.float32)

    def energy(x):
        d, p, g, n, J = _probe(mesh, x)
        e1, e2 = wp.zeros(2, dtype=float), wp.zeros(2, dtype=float)
        grad = wp.zeros((2, 3), dtype=wp.vec3)
        fine_energy(
            wp.array(x, dtype=wp.vec3),
            wp.array(d, dtype=float),
            wp.array(g, dtype=wp.vec3),
            wp.array(target, dtype=wp.vec3),
            wp.array(tnormal, dtype=wp.vec3),
            0.005,
            3.0,
            2.0,
            e1,
            e2,
            grad,
        )
        return 3.0 * e1.numpy() + 2.0 * e2.numpy(), grad.numpy().astype(np.float64)

    _, g = energy(pts)
    fd = np.zeros_like(g)
    for i in range(3):
        for k in range(3):
            a, b = pts.copy(), pts.copy()
            a[:, i, k] += EPS
            b[:, i, k] -= EPS
            fd[:, i, k] = (energy(a)[0].astype(np.float64) - energy(b)[0]) / (2 * EPS)
    np.testing.assert_allclose(g, fd, atol=0.02 * np.abs(fd).max())
