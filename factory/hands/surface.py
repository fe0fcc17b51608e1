"""Link collision surfaces as triangle meshes in the link frame, and point queries on them.

Primitive geoms are tessellated finely enough (sub-0.2 mm chord error for finger-sized geoms)
that distances measured on the triangles stand for distances to the true surface.
"""

from __future__ import annotations

import logging
from dataclasses import dataclass

import mujoco
import numpy as np
import trimesh

from factory.hands.types import HandModel

logger = logging.getLogger(__name__)

_SEGMENTS = 48  # tessellation of round primitives (chord error r (1 - cos(pi/48)) ~ 0.2 % r)


@dataclass(frozen=True)
class LinkSurface:
    """The union of one link's collision geoms as triangles in the link frame.

    Attributes:
        vertices: (nvert, 3) m.
        faces: (nface, 3) int vertex indices.
    """

    vertices: np.ndarray
    faces: np.ndarray

    @property
    def triangles(self) -> np.ndarray:
        """(nface, 3, 3) triangle corners, m."""
        return self.vertices[self.faces]


def _quat_matrix(quat: np.ndarray) -> np.ndarray:
    mat = np.empty(9)
    mujoco.mju_quat2Mat(mat, np.asarray(quat, dtype=np.float64))
    return mat.reshape(3, 3)


def _primitive(geom_type: int, size: np.ndarray) -> trimesh.Trimesh:
    if geom_type == mujoco.mjtGeom.mjGEOM_BOX:
        return trimesh.creation.box(extents=2.0 * size)
    if geom_type == mujoco.mjtGeom.mjGEOM_SPHERE:
        return trimesh.creation.icosphere(subdivisions=4, radius=size[0])
    if geom_type == mujoco.mjtGeom.mjGEOM_CAPSULE:
        return trimesh.creation.capsule(height=2.0 * size[1], radius=size[0], count=[_SEGMENTS] * 2)
    if geom_type == mujoco.mjtGeom.mjGEOM_CYLINDER:
        return trimesh.creation.cylinder(radius=size[0], height=2.0 * size[1], sections=_SEGMENTS)
    if geom_type == mujoco.mjtGeom.mjGEOM_ELLIPSOID:
        sphere = trimesh.creation.icosphere(subdivisions=4, radius=1.0)
        sphere.vertices *= size
        return sphere
    raise ValueError(f"geom type {mujoco.mjtGeom(geom_type).name} is not a solid primitive")


def geom_mesh(model: HandModel, geomid: int) -> trimesh.Trimesh:
    """Return collision geom `geomid` as a triangle mesh in its body's frame."""
    meshid = int(model.geom_meshid[geomid])
    if meshid >= 0:
        mesh = trimesh.Trimesh(model.mesh_vert[meshid], model.mesh_face[meshid], process=False)
    else:
        mesh = _primitive(int(model.geom_type[geomid]), model.geom_size[geomid])
    rot = _quat_matrix(model.geom_quat[geomid])
    vertices = mesh.vertices @ rot.T + model.geom_pos[geomid]
    return trimesh.Trimesh(vertices, mesh.faces, process=False)


def link_surfaces(model: HandModel) -> dict[int, LinkSurface]:
    """Return body id -> collision surface for every body that has collision geoms."""
    parts: dict[int, list[trimesh.Trimesh]] = {}
    for geomid in range(model.ngeom):
        parts.setdefault(int(model.geom_bodyid[geomid]), []).append(geom_mesh(model, geomid))
    surfaces = {}
    for bodyid, meshes in parts.items():
        merged = trimesh.util.concatenate(meshes)
        surfaces[bodyid] = LinkSurface(np.asarray(merged.vertices), np.asarray(merged.faces))
    return surfaces


def closest_points(
    triangles: np.ndarray, points: np.ndarray, chunk: int = 4096
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Find each point's closest point on a triangle soup (exact, brute force).

    Args:
        triangles: (nface, 3, 3) corners.
        points: (n, 3) query points.
        chunk: faces per block (bounds memory at n x chunk).

    Returns:
        `(distance, closest, faceid)`: (n,) m, (n, 3), (n,) index of the closest face.
    """
    points = np.asarray(points, dtype=np.float64)
    best = np.full(len(points), np.inf)
    closest = np.zeros_like(points)
    faceid = np.zeros(len(points), dtype=np.int64)
    for start in range(0, len(triangles), chunk):
        tri = triangles[start : start + chunk]
        candidates = trimesh.triangles.closest_point(
            np.repeat(tri, len(points), axis=0), np.tile(points, (len(tri), 1))
        ).reshape(len(tri), len(points), 3)
        dist = np.linalg.norm(candidates - points[None], axis=2)  # (chunk, n)
        local = np.argmin(dist, axis=0)
        value = dist[local, np.arange(len(points))]
        better = value < best
        best[better] = value[better]
        closest[better] = candidates[local[better], np.flatnonzero(better)]
        faceid[better] = start + local[better]
    return best, closest, faceid


def surface_normals(surface: LinkSurface, points: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Return `(distance (n,), outward normal (n, 3))` of points near a link surface.

    The normal is the face normal of the closest triangle, which for a point on the surface is
    the outward surface normal.
    """
    tri = surface.triangles
    dist, _, faceid = closest_points(tri, points)
    face = tri[faceid]
    normal = np.cross(face[:, 1] - face[:, 0], face[:, 2] - face[:, 0])
    normal /= np.linalg.norm(normal, axis=1, keepdims=True)
    return dist, normal


def _face_areas(tri: np.ndarray) -> np.ndarray:
    return 0.5 * np.linalg.norm(np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0]), axis=1)


def surface_area(surface: LinkSurface) -> float:
    """Return the total triangle area of a link surface, m^2."""
    return float(_face_areas(surface.triangles).sum())


def sample_surface(surface: LinkSurface, count: int, rng: np.random.Generator) -> np.ndarray:
    """Return (count, 3) points sampled uniformly by area on a link surface."""
    tri = surface.triangles
    area = _face_areas(tri)
    face = rng.choice(len(tri), size=count, p=area / area.sum())
    u, v = rng.random(count), rng.random(count)
    flip = u + v > 1.0
    u[flip], v[flip] = 1.0 - u[flip], 1.0 - v[flip]
    t = tri[face]
    return t[:, 0] + u[:, None] * (t[:, 1] - t[:, 0]) + v[:, None] * (t[:, 2] - t[:, 0])
