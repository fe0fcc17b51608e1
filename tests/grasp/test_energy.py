import numpy as np
import pytest
import warp as wp

from factory.grasp.contact import probe
from factory.grasp.energy import ForceClosure
from factory.grasp.types import Energy, SynthesisOptions

from .meshes import box, sphere, warp_mesh

LEAP_PRESSURE = [([0, 1, 2, 3], 1.0), ([0, 1], 0.4), ([3], 0.5)]
EPS = 1e-4
RTOL = 0.05


def _contacts(rng, B, m, radius):
    v = rng.normal(size=(B, m, 3))
    v /= np.linalg.norm(v, axis=-1, keepdims=True)
    return (v * radius * rng.uniform(1.05, 1.3, size=(B, m, 1))).astype(np.float32)


class _Setup:
    def __init__(self, mesh, family, B, m):
        self.mesh = warp_mesh(mesh)
        self.B, self.m = B, m
        self.ids = wp.array(np.full(B, self.mesh.id, np.uint64), dtype=wp.uint64)
        self.centre = wp.zeros(B, dtype=wp.vec3)
        self.length = wp.full(B, 0.05, dtype=float)
        self.fc = ForceClosure(SynthesisOptions(energy=family), B, m, LEAP_PRESSURE, "cpu")
        shape = (B, m)
        self.d = wp.zeros(shape, dtype=float)
        self.p = wp.zeros(shape, dtype=wp.vec3)
        self.g = wp.zeros(shape, dtype=wp.vec3)
        self.n = wp.zeros(shape, dtype=wp.vec3)
        self.J = wp.zeros(shape, dtype=wp.mat33)
        self.grad = wp.zeros(shape, dtype=wp.vec3)

    def energy(self, c, solve=False):
        pts = wp.array(c, dtype=wp.vec3)
        probe(self.ids, self.length, pts, 0.01, self.d, self.p, self.g, self.n, self.J)
        if solve:
            self.fc.solve(pts, self.d, self.n, self.centre, self.length)
        self.grad.zero_()
        self.fc.evaluate(
            pts, self.d, self.g, self.n, self.J, self.centre, self.length, 1.0, self.grad
        )
        return self.fc.energy.numpy().astype(np.float64), self.grad.numpy().astype(np.float64)


@pytest.mark.parametrize("family", [Energy.BODEX, Energy.DFC, Energy.TDG])
@pytest.mark.parametrize("shape", ["sphere", "box"])
def test_force_closure_gradient_matches_finite_differences(family, shape):
    mesh = sphere(0.04) if shape == "sphere" else box()
    rng = np.random.default_rng(3)
    s = _Setup(mesh, family, 2, 4)
    c = _contacts(rng, 2, 4, 0.045)
    e0, g = s.energy(c, solve=True)
    assert np.all(np.isfinite(e0))
    fd = np.zeros_like(g)
    for i in range(4):
        for k in range(3):
            cp, cm = c.copy(), c.copy()
            cp[:, i, k] += EPS
            cm[:, i, k] -= EPS
            fd[:, i, k] = (s.energy(cp)[0] - s.energy(cm)[0]) / (2 * EPS)
    scale = np.abs(fd).max()
    assert scale > 0
    np.testing.assert_allclose(g, fd, atol=RTOL * scale)
