import numpy as np
import trimesh

from factory.geometry.decompose import decompose
from factory.geometry.normalize import normalize
from factory.geometry.procedural import l_shape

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
