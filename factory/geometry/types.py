"""Types of the geometry package: meshes, object sources, mass properties, rejections.

Every array is float64 in metres (or unit-scale, dimensionless, where a docstring says so)
and int64 for indices; frames are the object frame, origin at the bounding-box centre.
"""

from __future__ import annotations

import enum
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np


class SourceKind(enum.StrEnum):
    """Where an object's mesh comes from."""

    FILE = "file"
    PROCEDURAL = "procedural"
    HOUSEHOLD = "household"


@dataclass(frozen=True)
class TriMesh:
    """A triangle mesh.

    Attributes:
        vertices: (nvert, 3) float64 vertex positions.
        faces: (nface, 3) int64 vertex indices, counter-clockwise seen from outside.

    """

    vertices: np.ndarray
    faces: np.ndarray

    @property
    def nvert(self) -> int:
        """Number of vertices."""
        return int(self.vertices.shape[0])

    @property
    def nface(self) -> int:
        """Number of triangles."""
        return int(self.faces.shape[0])


@dataclass(frozen=True)
class ObjectSource:
    """One object a pipeline asks for, resolved without reading its mesh.

    Attributes:
        id: object id, the part of the shard name before `@` (`mug`, `box_000`).
        kind: file, procedural or household.
        files: files the object is built from (a household object's visual meshes and
            its `assets.xml` and `body.xml`); their content enters the shard key.
        license: licence of the mesh, as stated by its source.
        description: what the user wrote that selected it (`household:[mug]`, a path).

    """

    id: str
    kind: SourceKind
    files: tuple[Path, ...]
    license: str
    description: str


@dataclass(frozen=True)
class CoacdOptions:
    """CoACD settings (see `coacd.run_coacd`); defaults are MeshProcess's except where noted.

    Attributes:
        threshold: concavity threshold of a piece; smaller gives more, tighter pieces
            (CoACD's default 0.05, which MeshProcess keeps).
        max_convex_hull: cap on the number of pieces after merging (-1: no cap).
        resolution: sampling resolution of the concavity metric.
        mcts_iterations: Monte-Carlo tree search iterations per cut.
        mcts_nodes: children per tree-search node.
        mcts_max_depth: tree-search depth.
        seed: CoACD's random seed; fixed so reruns give the same pieces.

    """

    threshold: float = 0.05
    max_convex_hull: int = -1
    resolution: int = 2000
    mcts_iterations: int = 150
    mcts_nodes: int = 20
    mcts_max_depth: int = 3
    seed: int = 0


@dataclass(frozen=True)
class PreparedObject:
    """An object after repair, simplification and decomposition, at unit scale.

    Unit scale means centred on the bounding-box centre with bounding-box half-diagonal 1
    (MeshProcess `mesh_normalize`); scale s multiplies every coordinate by s metres.

    Attributes:
        surface: watertight surface, unit scale.
        pieces: convex pieces (CoACD), unit scale, in a fixed order.
        collision: boundary of the pieces' union (what the simulator collides with).
        repair: how the surface was made watertight: `none`, `cleaned` or `remeshed`.
        source_nface: triangles of the input mesh before any processing.

    """

    surface: TriMesh
    pieces: tuple[TriMesh, ...]
    collision: TriMesh
    repair: str
    source_nface: int


@dataclass(frozen=True)
class MassProperties:
    """Rigid-body properties of a solid of uniform density.

    Attributes:
        mass: total mass, kg.
        density: kg/m^3 giving `mass` over `volume`.
        volume: m^3.
        com: (3,) centre of mass in the object frame, m.
        inertia: (3, 3) inertia tensor about `com`, object-frame axes, kg m^2.

    """

    mass: float
    density: float
    volume: float
    com: np.ndarray
    inertia: np.ndarray


@dataclass(frozen=True)
class OrientedBox:
    """Minimum-volume oriented bounding box.

    Attributes:
        center: (3,) box centre in the object frame, m.
        extents: (3,) full edge lengths along the box axes, m.
        rotation: (3, 3) columns are the box axes in the object frame.

    """

    center: np.ndarray
    extents: np.ndarray
    rotation: np.ndarray = field(default_factory=lambda: np.eye(3))


class MeshRejected(Exception):
    """A mesh that cannot become a simulation-ready object; the message is the reason."""
