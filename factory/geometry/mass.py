"""Mass, centre of mass, inertia and oriented box of an object made of convex pieces.

The pieces are what MuJoCo simulates, so mass properties come from them: a uniform
density chosen so the pieces weigh `mass` in total (DexGraspBench fixes the object mass
the same way, `density = m / volume(s)`, `grasp_benchmark.md` 3.3). CoACD pieces overlap
slightly; like MuJoCo, we sum them without removing the overlap.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from factory.geometry.types import MassProperties, OrientedBox, TriMesh


def mass_properties(pieces: Sequence[TriMesh], mass: float) -> MassProperties:
    """Return the properties of `pieces` at uniform density totalling `mass`.

    Args:
        pieces: closed convex pieces in the object frame, m.
        mass: total mass, kg.

    """
    import trimesh

    volumes, centres, inertias = [], [], []
    for piece in pieces:
        solid = trimesh.Trimesh(piece.vertices, piece.faces, process=False)
        volumes.append(float(solid.volume))
        centres.append(np.asarray(solid.center_mass, dtype=np.float64))
        inertias.append(np.asarray(solid.moment_inertia, dtype=np.float64))  # unit density
    volume = float(sum(volumes))
    density = mass / volume
    com = sum(v * c for v, c in zip(volumes, centres, strict=True)) / volume
    inertia = np.zeros((3, 3))
    for v, c, moment in zip(volumes, centres, inertias, strict=True):
        offset = c - com  # parallel-axis theorem: I + m (|d|^2 E - d d^T), m = v at density 1
        inertia += moment + v * (offset @ offset * np.eye(3) - np.outer(offset, offset))
    return MassProperties(
        mass=mass, density=density, volume=volume, com=com, inertia=inertia * density
    )


def oriented_box(mesh: TriMesh) -> OrientedBox:
    """Return the minimum-volume oriented bounding box of `mesh` (trimesh's `oriented_bounds`)."""
    import trimesh

    to_box, extents = trimesh.bounds.oriented_bounds(mesh.vertices[np.unique(mesh.faces)])
    from_box = np.linalg.inv(to_box)
    return OrientedBox(
        center=from_box[:3, 3].copy(),
        extents=np.asarray(extents, dtype=np.float64),
        rotation=from_box[:3, :3].copy(),
    )


def surface_volume(mesh: TriMesh) -> float:
    """Return the volume enclosed by a watertight mesh, m^3."""
    corners = mesh.vertices[mesh.faces]  # (nface, 3, 3)
    # Divergence theorem: sum of signed tetrahedra from the origin.
    return float(
        np.einsum("ij,ij->i", corners[:, 0], np.cross(corners[:, 1], corners[:, 2])).sum() / 6.0
    )
