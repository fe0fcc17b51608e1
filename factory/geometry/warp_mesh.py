"""Warp-ready object surfaces: `wp.Mesh` of a TriMesh, batched SDF queries.

The grasp optimiser holds one `wp.Mesh` per object shard and asks, for B batches of n
points with batch b against mesh `mesh_id[b]`, the signed distance (negative inside),
the closest surface point and the outward unit gradient of the distance.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import warp as wp

from factory.geometry.types import TriMesh

wp.set_module_options({"enable_backward": False})


@dataclass
class SurfaceQuery:
    """Result of `query_surface` (arrays on the query's device).

    Attributes:
        sdf: (B, n) float32 signed distance, m, negative inside.
        closest: (B, n) vec3 closest surface point, m.
        normal: (B, n) vec3 unit gradient of the signed distance (outward at the surface).

    """

    sdf: wp.array
    closest: wp.array
    normal: wp.array


def build_mesh(mesh: TriMesh, device: str) -> wp.Mesh:
    """Return a `wp.Mesh` (BVH built) of a watertight mesh on `device`."""
    return wp.Mesh(
        points=wp.array(mesh.vertices.astype(np.float32), dtype=wp.vec3, device=device),
        indices=wp.array(mesh.faces.astype(np.int32).ravel(), dtype=wp.int32, device=device),
    )


@wp.kernel
def _query_surface(
    # In:
    mesh_in: wp.array(dtype=wp.uint64),
    points_in: wp.array2d(dtype=wp.vec3),
    max_dist_in: float,
    # Out:
    sdf_out: wp.array2d(dtype=float),
    closest_out: wp.array2d(dtype=wp.vec3),
    normal_out: wp.array2d(dtype=wp.vec3),
):
    batchid, pointid = wp.tid()
    p = points_in[batchid, pointid]
    query = wp.mesh_query_point_sign_normal(mesh_in[batchid], p, max_dist_in)
    if not query.result:
        sdf_out[batchid, pointid] = max_dist_in
        closest_out[batchid, pointid] = p
        normal_out[batchid, pointid] = wp.vec3(0.0)
        return
    closest = wp.mesh_eval_position(mesh_in[batchid], query.face, query.u, query.v)
    offset = p - closest
    dist = wp.length(offset)
    sdf_out[batchid, pointid] = query.sign * dist
    closest_out[batchid, pointid] = closest
    if dist > 1.0e-9:
        normal_out[batchid, pointid] = query.sign * offset / dist
    else:  # on the surface: the face normal is the gradient
        normal_out[batchid, pointid] = wp.mesh_eval_face_normal(mesh_in[batchid], query.face)


def query_surface(
    meshes: wp.array, points: wp.array, max_dist: float, out: SurfaceQuery | None = None
) -> SurfaceQuery:
    """Return signed distance, closest point and gradient for a batch of point sets.

    Args:
        meshes: (B,) uint64 `wp.Mesh.id`s, one per batch row.
        points: (B, n) vec3 query points in each mesh's frame, m.
        max_dist: search radius, m; points farther away get sdf = max_dist, zero normal.
        out: preallocated result on the same device (allocated if None).

    """
    nbatch, npoint = points.shape
    if meshes.shape[0] != nbatch:
        raise ValueError(f"meshes has {meshes.shape[0]} rows, points has {nbatch} (expected equal)")
    device = points.device
    if out is None:
        out = SurfaceQuery(
            sdf=wp.empty((nbatch, npoint), dtype=float, device=device),
            closest=wp.empty((nbatch, npoint), dtype=wp.vec3, device=device),
            normal=wp.empty((nbatch, npoint), dtype=wp.vec3, device=device),
        )
    wp.launch(
        _query_surface,
        dim=(nbatch, npoint),
        inputs=[meshes, points, max_dist],
        outputs=[out.sdf, out.closest, out.normal],
        device=device,
    )
    return out
