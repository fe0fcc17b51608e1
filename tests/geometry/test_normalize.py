import numpy as np
import pytest

from factory.geometry.normalize import bounds, normalize, scaled
from factory.geometry.types import MeshRejected, TriMesh


def test_unit_half_diagonal_around_box_centre(box: TriMesh):
    shifted = TriMesh(box.vertices * 3.0 + [5.0, -2.0, 1.0], box.faces)
    unit, centre, half = normalize(shifted)
    lower, upper = bounds(unit)
    assert np.allclose((lower + upper) / 2, 0.0)
    assert np.isclose(np.linalg.norm(upper - lower) / 2, 1.0)
    assert np.allclose(centre, [5.0, -2.0, 1.0])
    assert np.isclose(half, 3.0 * np.linalg.norm([2.0, 1.0, 0.5]) / 2)


def test_scale_is_the_half_diagonal_in_metres(box: TriMesh):
    unit, _, _ = normalize(box)
    lower, upper = bounds(scaled(unit, 0.06))
    assert np.isclose(np.linalg.norm(upper - lower), 0.12)


def test_single_point_is_rejected():
    mesh = TriMesh(np.ones((3, 3)), np.array([[0, 1, 2]]))
    with pytest.raises(MeshRejected, match=r"^zero volume: all vertices coincide$"):
        normalize(mesh)
