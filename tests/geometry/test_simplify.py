import numpy as np
import trimesh

from factory.geometry.repair import to_manifold
from factory.geometry.simplify import simplify
from factory.geometry.types import TriMesh


def test_simplify_meets_budget_and_keeps_shape():
    fine = trimesh.creation.icosphere(subdivisions=5)  # 20480 triangles
    mesh = TriMesh(np.asarray(fine.vertices), np.asarray(fine.faces, np.int64))
    simple = simplify(mesh, 1000, 32)
    solid = to_manifold(simple)
    assert simple.nface <= 1000
    assert solid.status().name == "NoError"
    assert abs(solid.volume() - fine.volume) < 0.02 * fine.volume
    again = simplify(mesh, 1000, 32)
    assert np.array_equal(simple.vertices, again.vertices)


def test_small_mesh_is_unchanged(box: TriMesh):
    assert simplify(box, 100, 32) is box
