"""Physical rollout of a teleop episode in MuJoCo, recorded like a real rig.

The hand root follows a mocap body through the scene's weld (the wrist target), finger
position actuators track the retargeted joint targets, physics runs at the preset's
timestep between control steps, and both targets are interpolated over those steps as a
robot's servo loop interpolates its setpoints: stepped 30 Hz targets would jerk the
0.75 kg hand on its soft weld every control step and set it and its fingers swinging
by a centimetre, into the object. Each control step records, as a real rig does, what
the sensors read when its action is chosen, then executes the action: hand joint state,
wrist and object poses, a tactile taxel grid per fingertip (normal and shear force from
the contacts on the fingertip's patch) and RGB (optionally depth) from the scene's
cameras rendered offscreen, then the action. Step k's observation is thus the state
before step k's action (step 0's the start state), the pairing a policy meets in closed
loop. `EpisodeSim` is that loop's one observation (`observe`) and one control step
(`step`); `rollout` drives it with recorded actions, a policy drives the same two in
closed loop.

On a table the world's gravity acts on the object from the first step and the arm
carries the hand (MuJoCo's `gravcomp` on its bodies, `carry_hand`): the 0.75 kg hand on
its soft weld would otherwise sag by millimetres, and shake out of its grasp at the lift.
A floating object (the benchmark's scene) has no weight while the hand approaches and
closes; it acts from the lift on, as a force at its centre of mass, so a lift only
succeeds if the grasp carries the object.
"""

from __future__ import annotations

import logging
from dataclasses import dataclass

import mujoco
import numpy as np

from factory.geometry.rotations import quat_to_mat
from factory.sim.scene import HAND_PREFIX
from factory.sim.types import Scene

logger = logging.getLogger(__name__)

GRAVITY = np.array([0.0, 0.0, -9.81])


@dataclass(frozen=True)
class TactilePatch:
    """A fingertip taxel grid in the scene.

    Attributes:
        bodyid: scene body carrying the patch.
        pos: (3,) patch centre in the body frame, m.
        rot: (3, 3) patch axes in the body frame (columns x, y, z; z the outward normal).
        grid: (H, W) taxels, rows along the patch's x, columns along its y.
        size: (height, width) of the patch along x and y, m.
    """

    bodyid: int
    pos: np.ndarray
    rot: np.ndarray
    grid: tuple[int, int]
    size: tuple[float, float]


@dataclass(frozen=True)
class Recording:
    """What one rollout recorded, per control step.

    Attributes:
        t: (T,) time of each step's observation, s (the first 0).
        action: (T, 7 + njnt) wrist target pose (xyz, quat wxyz) then joint targets,
            chosen on the step's observation.
        qpos: (T, 7 + njnt) hand pose (root, joints).
        qvel: (T, 6 + njnt) hand velocity (root linear, angular, joints).
        wrist_pose: (T, 7) hand root pose, world.
        object_pose: (T, 7) object pose, world.
        object_box: (T, 6) the object's bounding box in its own frame: centre, then
            half-extents along its axes, m (what an object tracker reports with the pose).
        tactile: (T, nfinger, H, W, 3) per taxel normal, shear x, shear y force, N.
        images: camera key (`rgb_front`, `depth_front`) -> (T, h, w, 3) uint8 or (T, h, w)
            float32 m.
        init_qpos: (nq,) scene qpos the rollout started from (replaying needs it).
    """

    t: np.ndarray
    action: np.ndarray
    qpos: np.ndarray
    qvel: np.ndarray
    wrist_pose: np.ndarray
    object_pose: np.ndarray
    object_box: np.ndarray
    tactile: np.ndarray
    images: dict[str, np.ndarray]
    init_qpos: np.ndarray


def tactile_patches(scene: Scene, pack) -> list[TactilePatch]:
    """Return the pack's fingertip patches in the scene's finger order.

    Raises:
        ValueError: a patch of the pack names a finger the scene does not have.
    """
    patches = []
    by_finger = {p.finger: p for p in pack.spec.tactile_patches}
    for name in scene.finger_names:
        if name not in by_finger:
            continue
        spec = by_finger[name]
        rot = np.zeros(9)
        mujoco.mju_quat2Mat(rot, np.asarray(spec.frame.quat, dtype=np.float64))
        patches.append(
            TactilePatch(
                bodyid=scene.model.body(HAND_PREFIX + spec.body).id,
                pos=np.asarray(spec.frame.pos, dtype=np.float64),
                rot=rot.reshape(3, 3),
                grid=tuple(spec.grid),
                size=tuple(spec.size),
            )
        )
    return patches


def read_tactile(
    model: mujoco.MjModel, data: mujoco.MjData, patches: list[TactilePatch], grid: tuple[int, int]
) -> np.ndarray:
    """Return the taxel forces of every patch from the current contacts.

    Every contact on a patch's body counts, at the taxel nearest its point (contacts off
    the pad land on the grid's border, as on a skin wrapping the fingertip), split
    bilinearly over the four nearest taxels: its normal force (pressing into the skin)
    and its tangential force along the patch axes (shear).

    Args:
        model: the scene model.
        data: the scene data after a step.
        patches: the fingertip patches.
        grid: (H, W) taxel grid of the output (each patch is resampled to it).

    Returns:
        (npatch, H, W, 3) normal, shear x, shear y force per taxel, N.
    """
    nrow, ncol = grid
    out = np.zeros((len(patches), nrow, ncol, 3))
    if data.ncon == 0:
        return out
    body_patch = {p.bodyid: i for i, p in enumerate(patches)}
    force = np.zeros(6)
    for c in range(data.ncon):
        contact = data.contact[c]
        for geom, sign in ((contact.geom1, -1.0), (contact.geom2, 1.0)):
            patchid = body_patch.get(int(model.geom_bodyid[geom]))
            if patchid is None:
                continue
            patch = patches[patchid]
            mujoco.mj_contactForce(model, data, c, force)
            frame = contact.frame.reshape(3, 3)  # rows: normal (geom1 -> geom2), tangents
            shear = sign * (frame[1:].T @ force[1:3])  # tangential force on this body, world
            body_rot = data.xmat[patch.bodyid].reshape(3, 3)
            world_rot = body_rot @ patch.rot
            local = world_rot.T @ (contact.pos - data.xpos[patch.bodyid] - body_rot @ patch.pos)
            u = np.clip((local[0] / patch.size[0] + 0.5) * nrow - 0.5, 0.0, nrow - 1.0)
            v = np.clip((local[1] / patch.size[1] + 0.5) * ncol - 0.5, 0.0, ncol - 1.0)
            in_patch = world_rot.T @ shear
            _splat(out[patchid], u, v, np.array([abs(force[0]), in_patch[0], in_patch[1]]))
    return out


def _splat(grid: np.ndarray, u: float, v: float, value: np.ndarray) -> None:
    """Add `value` to `grid` (H, W, 3) at fractional cell (u, v) inside it, bilinearly."""
    nrow, ncol = grid.shape[:2]
    u0, v0 = min(int(u), nrow - 1), min(int(v), ncol - 1)
    du, dv = u - u0, v - v0
    for i, wu in ((u0, 1 - du), (min(u0 + 1, nrow - 1), du)):
        for j, wv in ((v0, 1 - dv), (min(v0 + 1, ncol - 1), dv)):
            grid[i, j] += wu * wv * value


class EpisodeSim:
    """A live episode scene stepped at the control rate: what a rollout and a policy drive.

    `observe` returns what the rig's sensors read now; `step` executes one control step's
    action (the wrist target pose then the joint targets), interpolated from the previous
    one over the physics steps of the control period. A control step observes, then acts.
    A recorded episode and a closed-loop policy call the same two in that order, so both
    see the same scene, rate, sensors and observation-action pairing.

    In a `gravity` scene (tabletop) the world's gravity acts from the start on the object
    and the hand's bodies carry MuJoCo's `gravcomp` (the arm holds the hand's weight, see
    `carry_hand`). Otherwise (floating) gravity is off while the sim runs, and the object's
    weight acts only once `apply_weight` is called.

    Attributes:
        scene: the scene.
        data: its live `mujoco.MjData`.
        control_dt: control period, s.
    """

    def __init__(
        self,
        scene: Scene,
        init_qpos: np.ndarray,
        control_dt: float,
        patches: list[TactilePatch],
        tactile_grid: tuple[int, int],
        cameras: tuple[str, ...] = (),
        image_size: tuple[int, int] = (128, 128),
        depth: bool = False,
        gravity: bool = False,
    ):
        """Start the scene at `init_qpos`, the wrist target on the hand root, at rest.

        Args:
            scene: the compiled scene (`factory.sim.build_scene`), with its cameras if
                any are rendered (`factory.teleop.look.dress`).
            init_qpos: (nq,) initial scene qpos.
            control_dt: control period, s.
            patches: fingertip tactile patches (`tactile_patches`).
            tactile_grid: (H, W) taxels per patch.
            cameras: names of the scene cameras to render; none renders nothing.
            image_size: (height, width) of the images (at most the scene's offscreen
                buffer, which `dress` sizes).
            depth: also render depth maps.
            gravity: the world's gravity acts (a tabletop scene); else it is off and the
                object's weight waits for `apply_weight`.
        """
        model = scene.model
        self.scene = scene
        self.control_dt = control_dt
        self.data = mujoco.MjData(model)
        self.data.qpos[:] = init_qpos
        self._nsub = max(int(round(control_dt / model.opt.timestep)), 1)
        self._mocapid = model.body_mocapid[model.body("mocap").id]
        root = scene.hand_qposadr[:7]
        self._rootid = int(model.jnt_bodyid[_root_joint(model, scene)])
        self._dofs = _hand_dofs(model, scene)
        self._patches = patches
        self._grid = tactile_grid
        self._cameras = cameras
        self._depth = depth
        self._saved_gravity = model.opt.gravity.copy()
        if not gravity:
            model.opt.gravity[:] = 0.0
        self.data.mocap_pos[self._mocapid] = init_qpos[root[:3]]
        self.data.mocap_quat[self._mocapid] = init_qpos[root[3:7]]
        self._previous = np.asarray(init_qpos, dtype=np.float64)[root]
        self._previous_joints: np.ndarray | None = None
        self._ramp = np.arange(1, self._nsub + 1) / self._nsub  # fraction of the way
        mujoco.mj_forward(model, self.data)
        self._box = object_box(scene)
        self._renderer = None
        if cameras:
            self._renderer = mujoco.Renderer(model, *image_size)
            self._renderer.scene.flags[mujoco.mjtRndFlag.mjRND_REFLECTION] = 0
            self._option = _scene_option()

    def apply_weight(self) -> None:
        """Let the object's weight act from now on (a floating scene's lift)."""
        weight = self.scene.model.body_subtreemass[self.scene.object_bodyid] * GRAVITY
        self.data.xfrc_applied[self.scene.object_bodyid, :3] = weight

    def step(self, action: np.ndarray) -> None:
        """Execute one control step.

        Args:
            action: (7 + njnt,) wrist target (xyz, quat wxyz, world) then joint targets;
                the first step's joint targets start from themselves.
        """
        model, data = self.scene.model, self.data
        previous = np.concatenate(
            [self._previous, action[7:] if self._previous_joints is None else self._previous_joints]
        )
        for pos, quat, joints in _interpolate(previous, action, self._ramp):
            data.mocap_pos[self._mocapid] = pos
            data.mocap_quat[self._mocapid] = quat
            data.ctrl[:] = self.scene.ctrl_from_joints @ joints
            mujoco.mj_step(model, data)
        self._previous = np.asarray(action[:7], dtype=np.float64).copy()
        self._previous_joints = np.asarray(action[7:], dtype=np.float64).copy()

    def observe(self) -> dict[str, np.ndarray]:
        """Return what the rig's sensors read now.

        Returns:
            `qpos` (7 + njnt,) hand root pose and joints, `qvel` (6 + njnt,), `wrist_pose`
            (7,) hand root pose, world, `object_pose` (7,), `object_box` (6,) (see
            `object_box`), `tactile` (npatch, H, W, 3) N,
            per camera `rgb_<name>` (h, w, 3) uint8 and with depth `depth_<name>` (h, w) m.
        """
        scene, data = self.scene, self.data
        obs = {
            "qpos": data.qpos[scene.hand_qposadr].copy(),
            "qvel": data.qvel[self._dofs].copy(),
            "wrist_pose": np.concatenate([data.xpos[self._rootid], data.xquat[self._rootid]]),
            "object_pose": self.object_pose(),
            "object_box": self._box.copy(),
            "tactile": read_tactile(scene.model, data, self._patches, self._grid),
        }
        for name in self._cameras:
            self._renderer.update_scene(data, camera=name, scene_option=self._option)
            obs[f"rgb_{name}"] = self._renderer.render().copy()
            if self._depth:
                self._renderer.enable_depth_rendering()
                obs[f"depth_{name}"] = self._renderer.render().copy()
                self._renderer.disable_depth_rendering()
        return obs

    def object_pose(self) -> np.ndarray:
        """Return the object's pose (7,) now (xyz, quat wxyz, world)."""
        adr = self.scene.object_qposadr
        return self.data.qpos[adr : adr + 7].copy()

    def close(self) -> None:
        """Give back the renderer and the model's gravity."""
        self.scene.model.opt.gravity[:] = self._saved_gravity
        if self._renderer is not None:
            self._renderer.close()
            self._renderer = None

    def __enter__(self) -> EpisodeSim:
        return self

    def __exit__(self, *exc) -> None:
        self.close()


def object_box(scene: Scene) -> np.ndarray:
    """Return the object's bounding box (6,) in its body frame: centre, half-extents, m.

    The box around the corners of its collision geoms' own boxes (MuJoCo's `geom_aabb`),
    placed in the body frame: a tracker's box around the object, a few millimetres loose
    on curved pieces.
    """
    model = scene.model
    geoms = np.flatnonzero(model.geom_bodyid == scene.object_bodyid)
    signs = np.array(np.meshgrid([-1, 1], [-1, 1], [-1, 1], indexing="ij")).reshape(3, 8).T
    aabb = model.geom_aabb[geoms]  # (G, 6): centre, half-size, geom frame
    corners = aabb[:, None, :3] + signs[None] * aabb[:, None, 3:]  # (G, 8, 3)
    rot = quat_to_mat(model.geom_quat[geoms])  # (G, 3, 3)
    points = np.einsum("gij,gkj->gki", rot, corners) + model.geom_pos[geoms, None]
    lo, hi = points.reshape(-1, 3).min(0), points.reshape(-1, 3).max(0)
    return np.concatenate([(lo + hi) / 2, (hi - lo) / 2])


def carry_hand(spec, hand_prefix: str = HAND_PREFIX) -> None:
    """Let the arm carry the hand: full gravity compensation on every hand body.

    A `build_scene` `decorate` hook for scenes whose gravity is on: the 0.75 kg hand on
    its soft mocap weld would otherwise sag by millimetres, and jolt at the lift.
    """
    for body in spec.bodies:
        if body.name.startswith(hand_prefix):
            body.gravcomp = 1.0


def rollout(
    scene: Scene,
    init_qpos: np.ndarray,
    action: np.ndarray,
    gravity_from: int | None,
    control_dt: float,
    patches: list[TactilePatch],
    tactile_grid: tuple[int, int],
    cameras: tuple[str, ...] = (),
    image_size: tuple[int, int] = (128, 128),
    depth: bool = False,
) -> Recording:
    """Execute an episode's actions and record it: per control step, observe, then act.

    Args:
        scene: the compiled hand-object scene (`factory.sim.build_scene`).
        init_qpos: (nq,) initial scene qpos (hand at the first wrist target).
        action: (T, 7 + njnt) per control step the wrist target pose then joint targets.
        gravity_from: floating scene: first control step the object's weight acts on it;
            None: a tabletop scene, the world's gravity acts from the start.
        control_dt: control period, s.
        patches: fingertip tactile patches.
        tactile_grid: (H, W) taxels per patch.
        cameras: names of the scene cameras to render; none renders nothing.
        image_size: (height, width) of the images.
        depth: also render depth maps.

    Returns:
        The recording: step k's observation is the state step k's action was chosen in.
    """
    steps = []
    with EpisodeSim(
        scene, init_qpos, control_dt, patches, tactile_grid, cameras, image_size, depth,
        gravity=gravity_from is None,
    ) as sim:  # fmt: skip
        for k, a in enumerate(action):
            if k == gravity_from:
                sim.apply_weight()
            steps.append(sim.observe())
            sim.step(a)
    stacked = {key: np.stack([s[key] for s in steps]) for key in steps[0]}
    return Recording(
        t=control_dt * np.arange(len(action)),
        action=action.copy(),
        qpos=stacked.pop("qpos"),
        qvel=stacked.pop("qvel"),
        wrist_pose=stacked.pop("wrist_pose"),
        object_pose=stacked.pop("object_pose"),
        object_box=stacked.pop("object_box"),
        tactile=stacked.pop("tactile"),
        images=stacked,
        init_qpos=np.asarray(init_qpos, dtype=np.float64).copy(),
    )


def _interpolate(a: np.ndarray, b: np.ndarray, ramp: np.ndarray):
    """Yield (pos, quat, joints) from action `a` towards `b` (7 + njnt,) at fractions `ramp`.

    Positions and joints linearly, the orientation by normalised linear interpolation in
    the hemisphere of `a` (the steps are a control period apart, a few degrees at most).
    """
    qa = a[3:7]
    qb = b[3:7] if qa @ b[3:7] >= 0.0 else -b[3:7]
    for s in ramp:
        quat = qa + s * (qb - qa)
        yield a[:3] + s * (b[:3] - a[:3]), quat / np.linalg.norm(quat), a[7:] + s * (b[7:] - a[7:])


def _scene_option() -> mujoco.MjvOption:
    """Draw collision geometry only (visual meshes are group 1), as a cheap low-res camera."""
    option = mujoco.MjvOption()
    option.geomgroup[1] = 0
    return option


def _root_joint(model: mujoco.MjModel, scene: Scene) -> int:
    """Return the hand root's free joint (the one at the first hand qpos column)."""
    return int(np.flatnonzero(model.jnt_qposadr == scene.hand_qposadr[0])[0])


def _hand_dofs(model: mujoco.MjModel, scene: Scene) -> np.ndarray:
    """Return the dof indices of the hand root (6) and joints, in qpos column order."""
    root = model.jnt_dofadr[_root_joint(model, scene)]
    joints = [
        model.jnt_dofadr[j]
        for j in range(model.njnt)
        if model.jnt_qposadr[j] in set(scene.hand_qposadr[7:].tolist())
    ]
    order = np.argsort([model.jnt_qposadr[model.dof_jntid[d]] for d in joints])
    return np.concatenate([np.arange(root, root + 6), np.asarray(joints)[order]]).astype(int)


def lift_outcome(
    object_pose: np.ndarray,
    wrist_pose: np.ndarray,
    lift_from: int,
    lift_height: float,
    max_slip: float = 0.02,
    clearance: np.ndarray | None = None,
    tolerance: float = 0.02,
) -> str:
    """Judge a lift: `none` (success), `diverged`, `dropped` or `slipped`.

    Floating (no `clearance`): success needs the object to rise by at least 80 % of
    `lift_height` between the start of the lift and the end of the hold, and to end within
    `max_slip` of where it sat in the hand's root frame when the lift began. On a table
    (`clearance`): the object's lowest point must end at least `lift_height - tolerance`
    above the table, and stay within `max_slip` in the hand at every step from the lift on.

    Args:
        object_pose: (T, 7) object poses.
        wrist_pose: (T, 7) hand root poses.
        lift_from: first control step of the lift.
        lift_height: the commanded lift, m.
        max_slip: allowed object motion relative to the hand, m.
        clearance: (T,) height of the object's lowest point above the table, m; None for
            a floating scene.
        tolerance: how far short of `lift_height` the lowest point may end, m.

    Returns:
        The fail reason, `none` for a success.
    """
    if not np.all(np.isfinite(object_pose)):
        return "diverged"
    if clearance is None:
        if object_pose[-1, 2] - object_pose[lift_from, 2] < 0.8 * lift_height:
            return "dropped"
        steps = [len(object_pose) - 1]
    else:
        if clearance[-1] < lift_height - tolerance:
            return "dropped"
        steps = range(lift_from, len(object_pose))

    def in_hand(k):
        rot = np.zeros(9)
        mujoco.mju_quat2Mat(rot, wrist_pose[k, 3:])
        return rot.reshape(3, 3).T @ (object_pose[k, :3] - wrist_pose[k, :3])

    held = in_hand(lift_from)
    if max(np.linalg.norm(in_hand(k) - held) for k in steps) > max_slip:
        return "slipped"
    return "none"
