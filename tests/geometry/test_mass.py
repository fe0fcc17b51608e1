import numpy as np

from factory.geometry.mass import mass_properties, oriented_box, surface_volume
from factory.geometry.types import TriMesh


def test_two_boxes_match_analytic_inertia(box: TriMesh):
    # Two 2 x 1 x 0.5 boxes side by side along x make one 4 x 1 x 0.5 box.
    left = TriMesh(box.vertices - [1.0, 0, 0], box.faces)
    right = TriMesh(box.vertices + [1.0, 0, 0], box.faces)
    props = mass_properties([left, right], 2.0)
    a, b, c = 4.0, 1.0, 0.5
    expected = 2.0 / 12 * np.diag([b * b + c * c, a * a + c * c, a * a + b * b])
    assert np.isclose(props.volume, 2.0)
    assert np.isclose(props.density, 1.0)
    assert np.allclose(props.com, 0.0)
    assert np.allclose(props.inertia, expected)


def test_oriented_box_of_rotated_box(box: TriMesh):
    angle = 0.3
    rot = np.array(
        [[np.cos(angle), -np.sin(angle), 0], [np.sin(angle), np.cos(angle), 0], [0, 0, 1.0]]
    )
    turned = TriMesh(box.vertices @ rot.T, box.faces)
    obb = oriented_box(turned)
    assert np.allclose(sorted(obb.extents), [0.5, 1.0, 2.0])
    assert np.isclose(surface_volume(turned), 1.0)
