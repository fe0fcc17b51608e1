import numpy as np
import pytest
import trimesh

from factory.geometry.decompose import collision_surface, decompose
from factory.geometry.normalize import normalize
from factory.geometry.procedural import l_shape
from factory.geometry.types import MeshRejected, TriMesh

from .conftest import FAST_COACD


def test_l_shape_splits_into_convex_pieces_repeatably():
    mesh, _ = l_shape(np.random.default_rng(0))
    unit, _, _ = normalize(mesh)
    pieces = decompose(unit, FAST_COACD)
    assert len(pieces) >= 2
    for piece in pieces:
        solid = trimesh.Trimesh(piece.vertices, piece.faces)
        assert solid.is_watertight and solid.is_convex
    total = sum(trimesh.Trimesh(p.vertices, p.faces).volume for p in pieces)
    exact = trimesh.Trimesh(unit.vertices, unit.faces).volume
    assert abs(total - exact) < 0.1 * exact
    again = decompose(unit, FAST_COACD)
    assert len(again) == len(pieces)
    assert all(np.array_equal(a.vertices, b.vertices) for a, b in zip(pieces, again, strict=True))


def test_convex_mesh_is_its_own_hull(box):
    pieces = decompose(box, FAST_COACD)
    assert len(pieces) == 1
    assert np.isclose(trimesh.Trimesh(pieces[0].vertices, pieces[0].faces).volume, 1.0)


def test_collision_surface_is_the_union_of_overlapping_pieces():
    # Two unit cubes overlapping by half: the union is 1.5 long, 1.5 in volume, one solid.
    cube = trimesh.creation.box(extents=(1.0, 1.0, 1.0))
    pieces = tuple(
        TriMesh(np.asarray(cube.vertices) + offset, np.asarray(cube.faces, np.int64))
        for offset in ([0.0, 0.0, 0.0], [0.5, 0.0, 0.0])
    )
    surface = collision_surface(pieces)
    union = trimesh.Trimesh(surface.vertices, surface.faces)
    assert union.is_watertight and union.body_count == 1
    assert np.isclose(union.volume, 1.5, rtol=1e-6)
    assert np.allclose(union.bounds, [[-0.5, -0.5, -0.5], [1.0, 0.5, 0.5]], atol=1e-6)


def test_collision_surface_rejects_an_open_piece():
    cube = trimesh.creation.box(extents=(1.0, 1.0, 1.0))
    closed = TriMesh(np.asarray(cube.vertices), np.asarray(cube.faces, np.int64))
    opened = TriMesh(closed.vertices + 0.5, closed.faces[1:])  # one triangle missing
    with pytest.raises(MeshRejected, match="piece 1 is not a closed manifold"):
        collision_surface((closed, opened))
