"""Link surfaces and exact point-to-triangle queries against analytic box distances."""

import numpy as np
import trimesh

from factory.hands.surface import LinkSurface, closest_points, surface_area, surface_normals


def box_surface() -> LinkSurface:
    mesh = trimesh.creation.box(extents=[0.02, 0.04, 0.06])
    return LinkSurface(np.asarray(mesh.vertices), np.asarray(mesh.faces))


def test_closest_points_match_box_distances():
    surface = box_surface()
    points = np.array([[0.0, 0.0, 0.05], [0.015, 0.0, 0.0], [0.0, 0.0, 0.0], [0.02, 0.03, 0.04]])
    dist, closest, _ = closest_points(surface.triangles, points, chunk=5)
    expected = [0.02, 0.005, 0.01, np.linalg.norm([0.01, 0.01, 0.01])]
    np.testing.assert_allclose(dist, expected, atol=1e-12)
    np.testing.assert_allclose(closest[0], [0.0, 0.0, 0.03], atol=1e-12)


def test_surface_normals_point_outward():
    dist, normal = surface_normals(box_surface(), np.array([[0.0, 0.0, 0.03], [-0.01, 0.0, 0.0]]))
    np.testing.assert_allclose(dist, 0.0, atol=1e-12)
    np.testing.assert_allclose(normal, [[0, 0, 1], [-1, 0, 0]], atol=1e-12)


def test_surface_area():
    assert np.isclose(surface_area(box_surface()), 2 * (0.02 * 0.04 + 0.02 * 0.06 + 0.04 * 0.06))
