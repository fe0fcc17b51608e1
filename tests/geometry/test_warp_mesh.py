import numpy as np
import trimesh
import warp as wp

from factory.geometry.types import TriMesh
from factory.geometry.warp_mesh import build_mesh, query_surface

TOLERANCE = 2e-3  # m: an icosphere of radius 0.05 deviates from the sphere by < 1 mm


def test_signed_distance_of_sphere_against_analytic():
    sphere = trimesh.creation.icosphere(subdivisions=4, radius=0.05)
    mesh = TriMesh(np.asarray(sphere.vertices), np.asarray(sphere.faces, np.int64))
    meshes = [
        build_mesh(mesh, "cpu"),
        build_mesh(TriMesh(mesh.vertices + [0.1, 0, 0], mesh.faces), "cpu"),
    ]
    ids = wp.array([m.id for m in meshes], dtype=wp.uint64, device="cpu")
    rng = np.random.default_rng(0)
    points = rng.uniform(-0.08, 0.08, size=(2, 64, 3))
    points[1] += [0.1, 0, 0]
    result = query_surface(
        ids, wp.array(points.astype(np.float32), dtype=wp.vec3, device="cpu"), 1.0
    )
    sdf = result.sdf.numpy()
    centres = np.array([[0, 0, 0], [0.1, 0, 0]])[:, None, :]
    expected = np.linalg.norm(points - centres, axis=2) - 0.05
    assert np.allclose(sdf, expected, atol=TOLERANCE)
    direction = (points - centres) / np.linalg.norm(points - centres, axis=2, keepdims=True)
    assert np.all((result.normal.numpy() * direction).sum(axis=2) > 0.9)
    closest = result.closest.numpy()
    assert np.allclose(np.linalg.norm(closest - centres, axis=2), 0.05, atol=TOLERANCE)
