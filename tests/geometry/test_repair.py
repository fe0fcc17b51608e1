import numpy as np
import pytest
import trimesh

from factory.geometry.normalize import normalize
from factory.geometry.repair import repair, to_manifold
from factory.geometry.types import MeshRejected, TriMesh


def _closed(mesh: TriMesh) -> bool:
    return trimesh.Trimesh(mesh.vertices, mesh.faces, process=False).is_watertight


def test_closed_mesh_is_kept(box: TriMesh):
    unit, _, _ = normalize(box)
    fixed, method = repair(unit, 32, 8)
    assert method == "none" and fixed.nface == 12


def test_inside_out_mesh_is_reoriented(box: TriMesh):
    unit, _, _ = normalize(box)
    flipped = TriMesh(unit.vertices, unit.faces[:, ::-1].copy())
    fixed, method = repair(flipped, 32, 16)
    assert method == "cleaned"
    assert to_manifold(fixed).volume() > 0


def test_open_mesh_is_remeshed_watertight(sphere: TriMesh):
    unit, _, _ = normalize(sphere)
    holed = TriMesh(unit.vertices, unit.faces[5:])  # five triangles missing
    fixed, method = repair(holed, 32, 16)
    assert method == "remeshed" and _closed(fixed)
    exact = 4 / 3 * np.pi / 3**1.5  # unit scale: radius 1 / sqrt(3)
    assert abs(to_manifold(fixed).volume() - exact) < 0.2 * exact


def test_flat_mesh_is_rejected():
    square = TriMesh(
        np.array([[0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0.0]]), np.array([[0, 1, 2], [0, 2, 3]])
    )
    unit, _, _ = normalize(square)
    with pytest.raises(MeshRejected) as info:
        repair(unit, 32, 8)
    assert str(info.value) == (
        "zero volume: the mesh is flat (thickness 0 of the bounding-box half-diagonal)"
    )


def test_triangle_soup_is_rejected():
    rng = np.random.default_rng(0)
    centres = rng.uniform(-1, 1, size=(200, 3))
    vertices = (centres[:, None, :] + rng.normal(scale=0.01, size=(200, 3, 3))).reshape(-1, 3)
    soup = TriMesh(vertices, np.arange(600).reshape(200, 3))
    unit, _, _ = normalize(soup)
    with pytest.raises(
        MeshRejected,
        match=r"^not a watertight manifold after repair: "
        r"remeshing (gave \d+ separate parts \(expected at most 8\)|"
        r"at resolution 32 found no enclosed solid)$",
    ):
        repair(unit, 32, 8)
