"""Contact geometry: object distance and smoothed normals at hand points, contact energies.

`probe` queries the object surface at every hand contact point: signed distance, closest
point, its gradient, and a normal smoothed over +-h probes along x, y and z, as BODex's
sphere query does (reference §6.2, probes of 0.01-0.02 m). The smoothed normal is
differentiable: its Jacobian is the exact derivative of the probe formula, built from the
probes' own distance gradients, so force-closure energies can move fingers around the
object and not only along it.

Coarse stage: E = w sum_i (d_i - alpha)^2 with d_i the signed distance of contact i.
Fine stages (§6.1, §6.2): the contact point is the point of the contact link's
collision geoms (sampled surface points) closest to the object, held fixed in the link
frame between refreshes, and
E = w_dist sum_i ||c_i - (p_i^c + alpha n_i^c)||^2 + w_regu sum_i (d_i - alpha)^2, pulling
it to the coarse stage's surface target p^c offset along that target's outward normal.
"""

from __future__ import annotations

import logging

import warp as wp

wp.set_module_options({"enable_backward": False})

logger = logging.getLogger(__name__)

_MAX_DIST = 10.0

FAR = 0.02
"""Bound on how far one optimiser step moves a hand point, m; bounds the surface searches."""


@wp.func
def surface_distance_within(mesh: wp.uint64, x: wp.vec3, max_dist: float):
    """Return (hit, signed distance, closest point, gradient) of x to a closed mesh.

    Only surface points within `max_dist` are searched (far cheaper BVH traversal); on a
    miss, the distance returned is `max_dist` (a lower bound) and the rest is zero.
    """
    q = wp.mesh_query_point_sign_normal(mesh, x, max_dist)
    if not q.result:
        return False, max_dist, x, wp.vec3(0.0)
    p = wp.mesh_eval_position(mesh, q.face, q.u, q.v)
    delta = x - p
    dist = wp.length(delta)
    grad = wp.mesh_eval_face_normal(mesh, q.face)
    if dist > 1.0e-7:
        grad = delta / dist * q.sign
    return True, dist * q.sign, p, grad


@wp.func
def surface_distance_near(mesh: wp.uint64, x: wp.vec3, max_dist: float):
    """Return (signed distance, closest point, gradient), searching within `max_dist` first.

    Exact whenever the surface is within `max_dist` (a point's last distance plus `FAR`);
    falls back to an unbounded search otherwise.
    """
    hit, d, p, g = surface_distance_within(mesh, x, max_dist)
    if not hit:
        d, p, g = surface_distance(mesh, x)
    return d, p, g


@wp.func
def surface_distance(mesh: wp.uint64, x: wp.vec3):
    """Return (signed distance, closest point, distance gradient) of x to a closed mesh."""
    hit, d, p, g = surface_distance_within(mesh, x, _MAX_DIST)
    return d, p, g


@wp.kernel
def _probe(
    # In:
    mesh_in: wp.array(dtype=wp.uint64),
    length_in: wp.array(dtype=float),
    point_in: wp.array2d(dtype=wp.vec3),
    h: float,
    smooth: int,
    # Out:
    dist_out: wp.array2d(dtype=float),
    closest_out: wp.array2d(dtype=wp.vec3),
    grad_out: wp.array2d(dtype=wp.vec3),
    normal_out: wp.array2d(dtype=wp.vec3),
    normal_jac_out: wp.array2d(dtype=wp.mat33),
):
    graspid, pointid = wp.tid()
    mesh = mesh_in[graspid]
    x = point_in[graspid, pointid]
    # dist_out holds the last distance of this point: the surface is within |last| + FAR
    d, p, g = surface_distance_near(mesh, x, wp.abs(dist_out[graspid, pointid]) + FAR)
    dist_out[graspid, pointid] = d
    closest_out[graspid, pointid] = p
    grad_out[graspid, pointid] = g
    # smoothed gradient s = sum_k e_k (d(x + h e_k) - d(x - h e_k)) / 2h and its exact ds/dx
    # every probe lies within |d| + h of the surface (triangle inequality): bound the search
    bound = wp.abs(d) + h + 1.0e-4
    s = wp.vec3(0.0)
    J = wp.mat33(0.0)
    for k in range(3):
        e = wp.vec3(0.0)
        e[k] = 1.0
        hp, dp, pp, gp = surface_distance_within(mesh, x + h * e, bound)
        hm, dm, pm, gm = surface_distance_within(mesh, x - h * e, bound)
        s[k] = (dp - dm) / (2.0 * h)
        row = (gp - gm) / (2.0 * h)
        for c in range(3):
            J[k, c] = row[c]
    ls = wp.length(s)
    n = g
    Jn = wp.mat33(0.0)
    if ls > 1.0e-6:
        n = s / ls
        Jn = (wp.identity(3, float) - wp.outer(n, n)) * J / ls
    normal_out[graspid, pointid] = n
    normal_jac_out[graspid, pointid] = Jn


def probe(
    mesh_ids: wp.array,
    length: wp.array,
    points: wp.array2d,
    h: float,
    dist: wp.array2d,
    closest: wp.array2d,
    grad: wp.array2d,
    normal: wp.array2d,
    normal_jac: wp.array2d,
    smooth: bool = True,
) -> None:
    """Query every grasp's object at its hand points.

    Args:
        mesh_ids: (B,) uint64 object mesh of each grasp.
        length: (B,) object size L (half the OBB diagonal), m: beyond 3 h from the surface
            the normal is the distance gradient and its Jacobian that of a ball of radius L.
        points: (B, m) vec3 world points, m.
        h: probe spacing of the smoothed normal, m.
        dist: (B, m) in/out: the points' last signed distance (bounds the search; fill
            with a large value when unknown), then their new one (negative inside), m.
        closest: (B, m) vec3 out, closest surface point, m.
        grad: (B, m) vec3 out, gradient of the signed distance (unit, outward).
        normal: (B, m) vec3 out, smoothed outward unit normal.
        normal_jac: (B, m) mat33 out, d normal / d point, 1/m.
        smooth: probe the smoothed normal and its Jacobian; when False (the fine stages,
            which need neither) the normal is the distance gradient and the Jacobian zero.

    """
    wp.launch(
        _probe,
        dim=points.shape,
        inputs=[mesh_ids, length, points, h, int(smooth)],
        outputs=[dist, closest, grad, normal, normal_jac],
        device=points.device,
    )


@wp.kernel
def _coarse_energy(
    # In:
    dist_in: wp.array2d(dtype=float),
    grad_in: wp.array2d(dtype=wp.vec3),
    alpha: float,
    weight: float,
    # Out:
    energy_out: wp.array(dtype=float),
    point_grad_out: wp.array2d(dtype=wp.vec3),
):
    graspid, contactid = wp.tid()
    r = dist_in[graspid, contactid] - alpha
    wp.atomic_add(energy_out, graspid, r * r)
    point_grad_out[graspid, contactid] = (
        point_grad_out[graspid, contactid] + (2.0 * weight * r) * grad_in[graspid, contactid]
    )


def coarse_energy(
    dist: wp.array2d,
    grad: wp.array2d,
    alpha: float,
    weight: float,
    energy: wp.array,
    point_grad: wp.array2d,
) -> None:
    """Add sum_i (d_i - alpha)^2 to `energy` and its weighted gradient to `point_grad`.

    Args:
        dist: (B, m) signed contact distances from `probe`, m.
        grad: (B, m) vec3 their gradients.
        alpha: target distance, m.
        weight: weight of the gradient (the energy itself is accumulated unweighted).
        energy: (B,) accumulated unweighted energy, m^2.
        point_grad: (B, m) vec3 accumulated d(weighted energy)/d point.

    """
    wp.launch(
        _coarse_energy,
        dim=dist.shape,
        inputs=[dist, grad, alpha, weight],
        outputs=[energy, point_grad],
        device=dist.device,
    )


@wp.kernel
def _fine_energy(
    # In:
    point_in: wp.array2d(dtype=wp.vec3),
    dist_in: wp.array2d(dtype=float),
    grad_in: wp.array2d(dtype=wp.vec3),
    target_in: wp.array2d(dtype=wp.vec3),
    target_normal_in: wp.array2d(dtype=wp.vec3),
    alpha: float,
    w_dist: float,
    w_regu: float,
    # Out:
    dist_energy_out: wp.array(dtype=float),
    regu_energy_out: wp.array(dtype=float),
    point_grad_out: wp.array2d(dtype=wp.vec3),
):
    graspid, contactid = wp.tid()
    goal = target_in[graspid, contactid] + alpha * target_normal_in[graspid, contactid]
    delta = point_in[graspid, contactid] - goal
    r = dist_in[graspid, contactid] - alpha
    wp.atomic_add(dist_energy_out, graspid, wp.dot(delta, delta))
    wp.atomic_add(regu_energy_out, graspid, r * r)
    point_grad_out[graspid, contactid] = (
        point_grad_out[graspid, contactid]
        + (2.0 * w_dist) * delta
        + (2.0 * w_regu * r) * grad_in[graspid, contactid]
    )


def fine_energy(
    points: wp.array2d,
    dist: wp.array2d,
    grad: wp.array2d,
    target: wp.array2d,
    target_normal: wp.array2d,
    alpha: float,
    w_dist: float,
    w_regu: float,
    dist_energy: wp.array,
    regu_energy: wp.array,
    point_grad: wp.array2d,
) -> None:
    """Add the fine-stage pull-to-target and signed-distance terms (unweighted) and gradients.

    Args:
        points: (B, m) vec3 fine contact points, m.
        dist: (B, m) their signed distances, m.
        grad: (B, m) vec3 distance gradients.
        target: (B, m) vec3 coarse-stage surface targets p^c, m.
        target_normal: (B, m) vec3 outward normals at the targets.
        alpha: target distance, m.
        w_dist: weight of ||c - (p^c + alpha n^c)||^2 in the gradient.
        w_regu: weight of (d - alpha)^2 in the gradient.
        dist_energy: (B,) accumulated sum ||c - goal||^2, m^2.
        regu_energy: (B,) accumulated sum (d - alpha)^2, m^2.
        point_grad: (B, m) vec3 accumulated weighted gradient.

    """
    wp.launch(
        _fine_energy,
        dim=points.shape,
        inputs=[points, dist, grad, target, target_normal, alpha, w_dist, w_regu],
        outputs=[dist_energy, regu_energy, point_grad],
        device=points.device,
    )


@wp.kernel
def _fine_points(
    # Model:
    contact_bodyid: wp.array(dtype=int),
    surface_adr: wp.array(dtype=int),
    surface_num: wp.array(dtype=int),
    surface_pos: wp.array(dtype=wp.vec3),
    refine_adr: wp.array(dtype=int),
    refine_num: wp.array(dtype=int),
    refine_pos: wp.array(dtype=wp.vec3),
    # In:
    mesh_in: wp.array(dtype=wp.uint64),
    xpos_in: wp.array2d(dtype=wp.vec3),
    xquat_in: wp.array2d(dtype=wp.quat),
    refine: bool,
    # Out:
    local_out: wp.array2d(dtype=wp.vec3),
):
    graspid, contactid = wp.tid()
    bodyid = contact_bodyid[contactid]
    pos = xpos_in[graspid, bodyid]
    quat = xquat_in[graspid, bodyid]
    best = float(_MAX_DIST)  # noqa: UP018 (dynamic Warp variable)
    local = local_out[graspid, contactid]
    nearest = int(-1)  # noqa: UP018 (dynamic Warp variable)
    for k in range(surface_num[contactid]):
        pointid = surface_adr[contactid] + k
        x = pos + wp.quat_rotate(quat, surface_pos[pointid])
        # only a point closer than the best so far can win: bound the search by it
        hit, d, p, g = surface_distance_within(mesh_in[graspid], x, wp.abs(best) + 1.0e-4)
        if hit and d < best:
            best = d
            local = surface_pos[pointid]
            nearest = pointid
    if refine and nearest >= 0:
        for k in range(refine_num[nearest]):
            y = refine_pos[refine_adr[nearest] + k]
            x = pos + wp.quat_rotate(quat, y)
            hit, d, p, g = surface_distance_within(mesh_in[graspid], x, wp.abs(best) + 1.0e-4)
            if hit and d < best:
                best = d
                local = y
    local_out[graspid, contactid] = local


def fine_points(
    contact_bodyid: wp.array,
    surface_adr: wp.array,
    surface_num: wp.array,
    surface_pos: wp.array,
    refine_adr: wp.array,
    refine_num: wp.array,
    refine_pos: wp.array,
    mesh_ids: wp.array,
    xpos: wp.array2d,
    xquat: wp.array2d,
    local: wp.array2d,
    refine: bool,
) -> None:
    """Refresh each contact's link-frame point: its link's point nearest the object.

    The nearest of the link's surface points first, then, with `refine`, the nearest of
    the dense points around it.

    Args:
        contact_bodyid: (m,) link of each contact.
        surface_adr: (m,) first point of that link in the surface point list.
        surface_num: (m,) its number of points (0 keeps the current point).
        surface_pos: (nsurf,) vec3 points on the links' collision geoms, link frame, m.
        refine_adr: (nsurf,) first dense point around each surface point in `refine_pos`.
        refine_num: (nsurf,) number of dense points around it.
        refine_pos: (nrefine,) vec3 dense link points, link frame, m.
        mesh_ids: (B,) object meshes.
        xpos: (B, nbody) vec3 body positions from FK.
        xquat: (B, nbody) quat (xyzw) body orientations from FK.
        local: (B, m) vec3 in/out link-frame contact points, m.
        refine: search the dense points too.

    """
    wp.launch(
        _fine_points,
        dim=local.shape,
        inputs=[
            contact_bodyid,
            surface_adr,
            surface_num,
            surface_pos,
            refine_adr,
            refine_num,
            refine_pos,
            mesh_ids,
            xpos,
            xquat,
            refine,
        ],
        outputs=[local],
        device=local.device,
    )
