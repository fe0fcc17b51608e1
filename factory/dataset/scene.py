"""The hand and object as MuJoCo sees them: link poses, link meshes and contacts per step.

`HandScene` takes the floating hand (`factory.hands.hand_spec`: the root body on a
freejoint at the world origin, so `qpos[:7]` is the root body's pose) and adds a
floating object mesh. Per step it runs MuJoCo forward
kinematics from the recorded `qpos` to get every hand link's world pose (what `/tf`
publishes) and collision detection against the object to get contact points (what the
contact markers show). `link_meshes` turns each link's visual geoms into binary STL in the
link frame, decimated by vertex clustering so that one copy per episode stays small.
"""

from __future__ import annotations

import logging

import numpy as np

from factory.dataset.topics import OBJECT_FRAME
from factory.dataset.types import LinkMesh

logger = logging.getLogger(__name__)

CONTACT_MARGIN = 0.002  # m: hand-object pairs closer than this are shown as contacts
MESH_CELL = 0.002  # m: vertex-clustering cell for the exported link meshes


class HandScene:
    """A floating hand plus a free object, for forward kinematics and contacts.

    Attributes:
        link_names: hand body names in model order (`nlink`), the frames `/tf` publishes.
        joint_names: hand joint names in model order (`n`), the order of `qpos[7:]`.

    """

    def __init__(
        self,
        hand_spec,
        object_vertices: np.ndarray | None = None,
        object_faces: np.ndarray | None = None,
    ):
        """Compile the scene.

        Args:
            hand_spec: the floating hand as `factory.hands.hand_spec` builds it (an
                `mujoco.MjSpec` whose qpos is `[root xyz, root quat wxyz, joints]`); it is
                copied, not changed.
            object_vertices: (nvert, 3) object surface in the object frame, m.
            object_faces: (nface, 3) triangle indices into `object_vertices`.

        """
        import mujoco

        spec = hand_spec.copy()
        self._has_object = object_vertices is not None
        if self._has_object:
            body = spec.worldbody.add_body(name=OBJECT_FRAME)
            body.add_freejoint()
            spec.add_mesh(
                name="dexfactory_object_mesh",
                uservert=np.asarray(object_vertices, np.float64).ravel().tolist(),
                userface=np.asarray(object_faces, np.int32).ravel().tolist(),
            )
            body.add_geom(
                type=mujoco.mjtGeom.mjGEOM_MESH,
                meshname="dexfactory_object_mesh",
                margin=CONTACT_MARGIN,
            )
        self._mj = mujoco
        self.model = spec.compile()
        self.data = mujoco.MjData(self.model)
        m = self.model
        names = [m.body(i).name for i in range(m.nbody)]
        object_id = names.index(OBJECT_FRAME) if self._has_object else -1
        self._link_ids = np.array([i for i in range(1, m.nbody) if i != object_id])
        self.link_names = [names[i] for i in self._link_ids]
        free = mujoco.mjtJoint.mjJNT_FREE
        jnt = [j for j in range(m.njnt) if m.jnt_type[j] != free]
        self.joint_names = [m.joint(j).name for j in jnt]
        self._jnt_qposadr = m.jnt_qposadr[jnt]
        self._object_qposadr = (
            int(m.jnt_qposadr[m.body_jntadr[object_id]]) if self._has_object else -1
        )
        self._object_geom = (
            int(np.flatnonzero(m.geom_bodyid == object_id)[0]) if self._has_object else -1
        )
        logger.debug("hand scene: %d links, %d joints", len(self.link_names), len(jnt))

    def joint_order(self, joint_names: list[str]) -> np.ndarray:
        """Return, for each recorded joint name, its index in the model's joints.

        Raises:
            ValueError: a recorded joint is not in the hand model.

        """
        missing = [n for n in joint_names if n not in self.joint_names]
        if missing:
            raise ValueError(
                f"joints {missing} are not in the hand model (expected names from "
                f"{', '.join(self.joint_names[:4])}, ...)"
            )
        return np.array([self.joint_names.index(n) for n in joint_names])

    def link_poses(
        self, qpos: np.ndarray, joint_names: list[str], object_pose: np.ndarray | None = None
    ) -> tuple[np.ndarray, np.ndarray, list[np.ndarray]]:
        """Run forward kinematics per step.

        Args:
            qpos: (T, 7 + n) recorded hand poses (root xyz, root quat wxyz, joints).
            joint_names: (n,) names of `qpos[:, 7:]`.
            object_pose: (T, 7) object xyz + quat wxyz, for contacts; None skips them.

        Returns:
            xpos (T, nlink, 3) m, xquat (T, nlink, 4) wxyz, and per step an (ncontact, 3)
            array of hand-object contact points in the world frame, m.

        """
        mj, m, d = self._mj, self.model, self.data
        adr = self._jnt_qposadr[self.joint_order(joint_names)]
        nstep = len(qpos)
        xpos = np.empty((nstep, len(self._link_ids), 3))  # (T, nlink, 3)
        xquat = np.empty((nstep, len(self._link_ids), 4))  # (T, nlink, 4)
        contacts: list[np.ndarray] = []
        with_contacts = object_pose is not None and self._has_object
        for s in range(nstep):
            d.qpos[:] = m.qpos0
            d.qpos[:7] = qpos[s, :7]
            d.qpos[adr] = qpos[s, 7:]
            if with_contacts:
                d.qpos[self._object_qposadr : self._object_qposadr + 7] = object_pose[s]
            mj.mj_kinematics(m, d)
            xpos[s] = d.xpos[self._link_ids]
            xquat[s] = d.xquat[self._link_ids]
            if with_contacts:
                mj.mj_collision(m, d)
                con = d.contact[: d.ncon]
                touching = (con.geom1 == self._object_geom) | (con.geom2 == self._object_geom)
                contacts.append(np.array(con.pos[touching], dtype=np.float64).reshape(-1, 3))
        return xpos, xquat, contacts

    def link_meshes(self, cell: float = MESH_CELL) -> list[LinkMesh]:
        """Return each link's visual geometry as binary STL in the link frame.

        Visual geoms are those that collide with nothing (`contype == conaffinity == 0`);
        a link without any falls back to its collision geoms.

        Args:
            cell: vertex-clustering cell size, m (0 keeps the meshes as they are).

        """
        m = self.model
        meshes = []
        for linkid, name in zip(self._link_ids, self.link_names, strict=True):
            geoms = np.flatnonzero(m.geom_bodyid == linkid)
            visual = [g for g in geoms if m.geom_contype[g] == 0 and m.geom_conaffinity[g] == 0]
            for g in visual or list(geoms):
                mesh = self._geom_mesh(int(g))
                if mesh is None:
                    continue
                vertices, faces = _cluster(*mesh, cell) if cell > 0 else mesh
                rgba = m.mat_rgba[m.geom_matid[g]] if m.geom_matid[g] >= 0 else m.geom_rgba[g]
                meshes.append(
                    LinkMesh(
                        link=name,
                        stl=stl_bytes(vertices, faces),
                        rgba=tuple(float(c) for c in rgba),
                    )
                )
        return meshes

    def _geom_mesh(self, g: int) -> tuple[np.ndarray, np.ndarray] | None:
        import trimesh

        mj, m = self._mj, self.model
        kind = m.geom_type[g]
        size = m.geom_size[g]
        if kind == mj.mjtGeom.mjGEOM_MESH:
            meshid = m.geom_dataid[g]
            va, vn = m.mesh_vertadr[meshid], m.mesh_vertnum[meshid]
            fa, fn = m.mesh_faceadr[meshid], m.mesh_facenum[meshid]
            vertices = np.array(m.mesh_vert[va : va + vn], np.float64)
            faces = np.array(m.mesh_face[fa : fa + fn], np.int64)
        elif kind == mj.mjtGeom.mjGEOM_BOX:
            prim = trimesh.creation.box(extents=2 * size)
            vertices, faces = prim.vertices, prim.faces
        elif kind == mj.mjtGeom.mjGEOM_SPHERE:
            prim = trimesh.creation.icosphere(subdivisions=2, radius=size[0])
            vertices, faces = prim.vertices, prim.faces
        elif kind == mj.mjtGeom.mjGEOM_CAPSULE:
            prim = trimesh.creation.capsule(height=2 * size[1], radius=size[0])
            vertices, faces = prim.vertices, prim.faces
        elif kind == mj.mjtGeom.mjGEOM_CYLINDER:
            prim = trimesh.creation.cylinder(radius=size[0], height=2 * size[1])
            vertices, faces = prim.vertices, prim.faces
        else:
            return None
        rot = np.empty(9)
        mj.mju_quat2Mat(rot, m.geom_quat[g])
        return vertices @ rot.reshape(3, 3).T + m.geom_pos[g], faces


def _cluster(vertices: np.ndarray, faces: np.ndarray, cell: float):
    """Decimate a triangle mesh by merging the vertices that share a grid cell.

    Args:
        vertices: (nvert, 3) m.
        faces: (nface, 3) vertex indices.
        cell: grid cell size, m.

    Returns:
        (nvert', 3) cell-mean vertices and (nface', 3) faces with degenerate ones removed.

    """
    keys = np.floor(vertices / cell).astype(np.int64)
    _, cluster, counts = np.unique(keys, axis=0, return_inverse=True, return_counts=True)
    cluster = cluster.ravel()
    merged = np.zeros((len(counts), 3))
    np.add.at(merged, cluster, vertices)
    merged /= counts[:, None]
    f = cluster[faces]
    keep = (f[:, 0] != f[:, 1]) & (f[:, 1] != f[:, 2]) & (f[:, 0] != f[:, 2])
    return merged, _unique_faces(f[keep])


def _unique_faces(faces: np.ndarray) -> np.ndarray:
    """Drop faces that repeat the same three vertices, keeping each one's winding."""
    _, first = np.unique(np.sort(faces, axis=1), axis=0, return_index=True)
    return faces[np.sort(first)]


def stl_bytes(vertices: np.ndarray, faces: np.ndarray) -> bytes:
    """Encode a triangle mesh as binary STL (80-byte header, count, 50 bytes per face)."""
    tri = vertices[faces].astype(np.float32)  # (nface, 3, 3)
    normal = np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0])
    length = np.linalg.norm(normal, axis=1, keepdims=True)
    normal = np.where(length > 0, normal / np.maximum(length, 1e-30), 0).astype(np.float32)
    record = np.zeros(len(faces), dtype=[("n", "<f4", 3), ("v", "<f4", (3, 3)), ("a", "<u2")])
    record["n"] = normal
    record["v"] = tri
    header = b"dexfactory link mesh".ljust(80, b" ")
    return header + np.uint32(len(faces)).tobytes() + record.tobytes()
