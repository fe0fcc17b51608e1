"""Centre and normalise a mesh as MeshProcess `mesh_normalize` does, and scale it.

Unit scale: the bounding box of the referenced vertices is centred on the origin and its
half-diagonal is 1. An object at scale s is the unit-scale mesh times s, so s is the
half-diagonal of its bounding box in metres (scale 0.06 -> 12 cm bounding-box diagonal).
"""

from __future__ import annotations

import numpy as np

from factory.geometry.types import MeshRejected, TriMesh

_MIN_HALF_DIAGONAL = 1e-9  # input units; smaller boxes are single points in float64


def bounds(mesh: TriMesh) -> tuple[np.ndarray, np.ndarray]:
    """Return the (3,) lower and upper corners of the box around the referenced vertices."""
    used = mesh.vertices[np.unique(mesh.faces)]
    return used.min(axis=0), used.max(axis=0)


def normalize(mesh: TriMesh) -> tuple[TriMesh, np.ndarray, float]:
    """Centre `mesh` on its bounding-box centre and divide by the box's half-diagonal.

    Returns:
        (unit mesh, (3,) centre in input units, half-diagonal in input units).

    Raises:
        MeshRejected: the box is a point (all vertices coincide).

    """
    lower, upper = bounds(mesh)
    center = (lower + upper) / 2.0
    half_diagonal = float(np.linalg.norm(upper - lower) / 2.0)
    if not half_diagonal > _MIN_HALF_DIAGONAL:
        raise MeshRejected("zero volume: all vertices coincide")
    return TriMesh((mesh.vertices - center) / half_diagonal, mesh.faces), center, half_diagonal


def scaled(mesh: TriMesh, scale: float) -> TriMesh:
    """Return `mesh` with every coordinate multiplied by `scale`."""
    return TriMesh(mesh.vertices * scale, mesh.faces)
