"""Object meshes for the grasp tests, built from trimesh primitives (no files)."""

import numpy as np
import trimesh
import warp as wp


def warp_mesh(mesh: trimesh.Trimesh, device: str = "cpu") -> wp.Mesh:
    return wp.Mesh(
        points=wp.array(np.asarray(mesh.vertices, np.float32), dtype=wp.vec3, device=device),
        indices=wp.array(np.asarray(mesh.faces, np.int32).reshape(-1), dtype=int, device=device),
    )


def sphere(radius: float = 0.04) -> trimesh.Trimesh:
    return trimesh.creation.icosphere(subdivisions=4, radius=radius)


def box(extents=(0.05, 0.06, 0.08)) -> trimesh.Trimesh:
    return trimesh.creation.box(extents=extents)
