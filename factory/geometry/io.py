"""Read meshes (OBJ, STL, PLY, GLB) into `TriMesh`, and write OBJ files byte-stably.

Reading never raises anything but `MeshRejected` for a bad file, so the objects stage can
record the reason and go on with the next object.
"""

from __future__ import annotations

import logging
from pathlib import Path

import numpy as np

from factory.geometry.types import MeshRejected, TriMesh

logger = logging.getLogger(__name__)

FORMATS = (".obj", ".stl", ".ply", ".glb")


def load_mesh(path: Path, max_faces: int) -> TriMesh:
    """Load a mesh file as one triangle mesh (scenes are flattened with their transforms).

    Args:
        path: an .obj, .stl, .ply or .glb file.
        max_faces: reject meshes with more triangles than this.

    Returns:
        The mesh as read: vertices unmerged, nothing repaired.

    Raises:
        MeshRejected: unsupported format, unreadable file, no triangles, too many
            triangles, or non-finite vertices.

    """
    import trimesh

    suffix = path.suffix.lower()
    if suffix not in FORMATS:
        raise MeshRejected(
            f"unsupported mesh format {path.suffix!r} (expected {', '.join(FORMATS)})"
        )
    if not path.is_file():
        raise MeshRejected(f"cannot read {path.name}: no such file")
    if path.stat().st_size == 0:
        raise MeshRejected("empty mesh (0 triangles)")
    try:
        loaded = trimesh.load(path, force="mesh", process=False)
    except Exception as exc:  # trimesh raises many types for corrupt files
        raise MeshRejected(f"cannot read {path.name}: {type(exc).__name__}: {exc}") from None
    faces = np.asarray(getattr(loaded, "faces", np.zeros((0, 3))), dtype=np.int64)
    vertices = np.asarray(getattr(loaded, "vertices", np.zeros((0, 3))), dtype=np.float64)
    logger.debug("read %s: %d vertices, %d triangles", path, len(vertices), len(faces))
    return checked(TriMesh(vertices.reshape(-1, 3), faces.reshape(-1, 3)), max_faces)


def checked(mesh: TriMesh, max_faces: int) -> TriMesh:
    """Return `mesh` if it has 1..max_faces triangles and finite vertices.

    Raises:
        MeshRejected: naming the first check that failed.

    """
    if mesh.nface == 0:
        raise MeshRejected("empty mesh (0 triangles)")
    if mesh.nface > max_faces:
        raise MeshRejected(
            f"too many triangles: {mesh.nface} (expected at most {max_faces}, max_input_faces)"
        )
    if not np.isfinite(mesh.vertices).all():
        raise MeshRejected("vertices contain NaN or infinite values")
    return mesh


def format_obj(mesh: TriMesh) -> str:
    """Return OBJ text with 9 significant digits per coordinate, identical on every run."""
    vertices = mesh.vertices + 0.0  # turns -0.0 into 0.0 so zero prints one way
    lines = [f"v {x:.9g} {y:.9g} {z:.9g}" for x, y, z in vertices.tolist()]
    lines += [f"f {a + 1} {b + 1} {c + 1}" for a, b, c in mesh.faces.tolist()]
    return "\n".join(lines) + "\n"


def write_obj(path: Path, mesh: TriMesh) -> None:
    """Write `mesh` as an OBJ file (vertices and triangles only)."""
    path.write_text(format_obj(mesh))


def read_obj(path: Path) -> TriMesh:
    """Read an OBJ file of vertices and triangles, as `write_obj` writes them."""
    vertices: list[list[float]] = []
    faces: list[list[int]] = []
    for line in path.read_text().splitlines():
        if line.startswith("v "):
            vertices.append([float(x) for x in line.split()[1:4]])
        elif line.startswith("f "):
            faces.append([int(x.split("/")[0]) - 1 for x in line.split()[1:4]])
    return TriMesh(
        np.asarray(vertices, dtype=np.float64).reshape(-1, 3),
        np.asarray(faces, dtype=np.int64).reshape(-1, 3),
    )
