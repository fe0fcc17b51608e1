"""Turn a source mesh into a unit-scale `PreparedObject`: the scale-independent work.

load -> normalise (MeshProcess `mesh_normalize`) -> repair to a watertight manifold ->
simplify to the triangle budget -> normalise again (repair and simplification move the
box slightly, and the scale must stay the half-diagonal exactly) -> CoACD pieces -> the
boundary of their union.
"""

from __future__ import annotations

import logging
from dataclasses import dataclass

from factory.geometry.decompose import collision_surface, decompose
from factory.geometry.household import load_household
from factory.geometry.io import load_mesh
from factory.geometry.normalize import normalize
from factory.geometry.repair import repair
from factory.geometry.simplify import simplify
from factory.geometry.types import (
    CoacdOptions,
    ObjectSource,
    PreparedObject,
    SourceKind,
    TriMesh,
)

logger = logging.getLogger(__name__)


@dataclass(frozen=True)
class PrepareOptions:
    """Settings of `prepare`.

    Attributes:
        max_input_faces: reject sources with more triangles.
        max_faces: simplify surfaces with more triangles to this many.
        repair_resolution: voxels across the bounding-box diagonal for a repair remesh.
        max_parts: reject repairs that fall apart into more solids than this.
        coacd: convex decomposition settings.

    """

    max_input_faces: int = 2_000_000
    max_faces: int = 4000
    repair_resolution: int = 64
    max_parts: int = 8
    coacd: CoacdOptions = CoacdOptions()


def read_source(source: ObjectSource, max_input_faces: int) -> TriMesh:
    """Return the raw mesh of a source (household objects: all visual parts, placed).

    Raises:
        MeshRejected: the file cannot be read or breaks a basic mesh check.

    """
    if source.kind is SourceKind.HOUSEHOLD:
        return load_household(source.id, max_input_faces)
    return load_mesh(source.files[0], max_input_faces)


def prepare(mesh: TriMesh, options: PrepareOptions) -> PreparedObject:
    """Return the unit-scale surface and convex pieces of a raw mesh.

    Raises:
        MeshRejected: zero volume, unrepairable, or no convex piece.

    """
    unit, _, _ = normalize(mesh)
    watertight, method = repair(unit, options.repair_resolution, options.max_parts)
    simple = simplify(watertight, options.max_faces, options.repair_resolution)
    surface, _, _ = normalize(simple)
    pieces = decompose(surface, options.coacd)
    logger.debug("prepared: %s repair, %d triangles, %d pieces", method, surface.nface, len(pieces))
    return PreparedObject(
        surface=surface,
        pieces=pieces,
        collision=collision_surface(pieces),
        repair=method,
        source_nface=mesh.nface,
    )
