"""Teleop-style episodes of one object: operator wrist, retargeted fingers, physical rollout.

For each validated grasp: an operator track towards it (`operator`), the finger intent
seen as a tracked human hand (`keypoints`), DexPilot joint targets for all the object's
episodes in one batched solve (`dexpilot`), then the MuJoCo rollout (`rollout`) and a
lift verdict, with a language instruction (`tasks`).
"""

from __future__ import annotations

import logging
from dataclasses import dataclass

import numpy as np

from factory.teleop.dexpilot import DexPilot
from factory.teleop.hand import retarget_hand
from factory.teleop.keypoints import (
    HumanHandParams,
    calibrate,
    human_points,
    humanize,
    robot_keypoints,
)
from factory.teleop.operator import OperatorParams, Phase, operator_track
from factory.teleop.rollout import Recording, lift_outcome, rollout, tactile_patches
from factory.teleop.tabletop import (
    Placement,
    draw_placements,
    hand_above,
    lowest_point,
    object_centre,
    open_joints,
    to_world,
)
from factory.teleop.tasks import grasp_type, instruction
from factory.teleop.tree import forward_tree, model_tree
from factory.teleop.types import DexPilotParams, RecordParams
from factory.teleop.world import episode_scene, palm_frame

logger = logging.getLogger(__name__)


@dataclass(frozen=True)
class Episode:
    """One synthesised episode.

    Attributes:
        grasp_index: index of the grasp in its shard.
        recording: what the rollout recorded.
        task: the instruction.
        fail_reason: `none`, `dropped`, `slipped` or `diverged`.
        phase: (T,) operator `Phase` per step.
        object_start: (7,) the object's start pose, world.
        placement: where the object started on the table; None for a floating scene.
    """

    grasp_index: int
    recording: Recording
    task: str
    fail_reason: str
    phase: np.ndarray
    object_start: np.ndarray
    placement: Placement | None = None

    @property
    def success(self) -> bool:
        """The object was lifted and held."""
        return self.fail_reason == "none"


def palm_approach(model, qpos: np.ndarray) -> np.ndarray:
    """Return the palm's approach direction (3,) in the world for a hand pose (7 + njnt,)."""
    palm = np.asarray(model.palm_pos, dtype=np.float64)
    points = forward_tree(
        **model_tree(model, root_quat=qpos[3:7]),
        point_body=np.array([model.palm_bodyid, model.palm_bodyid]),
        point_offset=np.stack([palm, palm + np.asarray(model.palm_approach)]),
        q=qpos[None, 7:],
    )[0]
    direction = points[1] - points[0]
    return direction / np.linalg.norm(direction)


@dataclass(frozen=True)
class Tabletop:
    """The table an episode's object rests on, and where on it.

    Attributes:
        table: the table (`factory.sim.types.Table`).
        rests: the object's rest poses (`factory.geometry.rest.RestPose`), most probable first.
        workspace: (x, y) half-extents of the start area around the table centre, m.
        vertices: (N, 3) object collision vertices, object frame, m (its lowest point).
        lift_tolerance: success needs the object's lowest point at least `lift_height`
            minus this above the table at the end of the hold, m.
    """

    table: object
    rests: tuple
    workspace: tuple[float, float]
    vertices: np.ndarray
    lift_tolerance: float = 0.02


@dataclass(frozen=True)
class Synthesized:
    """One object's episodes and the grasps that made none.

    Attributes:
        episodes: the episodes, in grasp order.
        infeasible: grasp indices with no rest pose the table allows.
        no_approach: grasp indices whose operator found no approach clear of the table,
            one per episode that found none.
    """

    episodes: list[Episode]
    infeasible: list[int]
    no_approach: list[int]


def synthesize(
    pack,
    obj,
    protocol,
    pregrasp: np.ndarray,
    grasp: np.ndarray,
    squeeze: np.ndarray,
    touching: np.ndarray,
    operator: OperatorParams,
    human: HumanHandParams,
    dexpilot: DexPilotParams,
    record: RecordParams,
    rng: np.random.Generator,
    device: str = "cpu",
    tabletop: Tabletop | None = None,
    limit: int = 0,
    per_grasp: int = 1,
    choice: str = "each",
) -> Synthesized:
    """Synthesise `per_grasp` episodes per grasp of one object.

    Args:
        pack: the hand pack (`factory.hands.HandPack`).
        obj: the object (`factory.sim.SimObject`), at the world origin.
        protocol: the physics preset (`factory.sim.Protocol`). Floating: the object's
            weight is applied from the lift whatever it says; tabletop: gravity is on.
        pregrasp: (B, 7 + njnt) pre-grasp poses, object frame.
        grasp: (B, 7 + njnt) grasp poses.
        squeeze: (B, 7 + njnt) squeeze targets.
        touching: (B, nfinger) bool, which fingers touch the object at the grasp.
        operator: the operator's motion model.
        human: the tracked human hand model.
        dexpilot: retargeting constants.
        record: what to record.
        rng: random generator (episodes are drawn in order from it).
        device: Warp device of the retargeting solve.
        tabletop: the table the object rests on; None floats it at the origin.
        limit: at most this many episodes, from the first grasps the table allows (0: all).
        per_grasp: episodes per grasp, each from its own draws of the start (rest pose,
            table position and yaw on a table) and of the operator (approach, speed,
            tremor, tracked hand): more episodes from the same validated grasps. A grasp's
            episodes follow each other.
        choice: which grasp an episode reaches for. `each`: every grasp in turn,
            whatever the start. `nearest` (a table, `start: above`): the object's
            `per_grasp` x B episodes each draw their start first (a rest pose some grasp
            is feasible in, the hand above the object), then reach for the grasp,
            feasible in that rest pose, whose pre-grasp orientation is nearest the
            hand's: the operator turns the least, so which grasp is taken depends on
            where the hand is, as it would for a person.

    Returns:
        The episodes and the grasps skipped on the table.
    """
    from factory.sim.scene import initial_qpos

    if choice not in ("each", "nearest"):
        raise ValueError(f"choice: got {choice!r} (expected 'each' or 'nearest')")
    if choice == "nearest" and (tabletop is None or operator.start != "above"):
        raise ValueError("choice: 'nearest' needs a table and start: 'above'")
    if len(grasp) == 0:
        return Synthesized([], [], [])
    model = pack.model
    hand = retarget_hand(model, name=pack.name)
    source = np.repeat(np.arange(len(grasp)), per_grasp)  # episode -> its grasp (`each`)
    feasible = None  # (B, npose): feasibility depends on the grasp only, once per grasp
    if tabletop is not None:
        feasible = rest_feasibility(pack, pregrasp, grasp, squeeze, tabletop)
    starts = [np.asarray(obj.pose, dtype=np.float64)] * len(source)
    placements: list[Placement | None] = [None] * len(source)
    keep = np.arange(len(source))
    if tabletop is not None:
        # `nearest` picks the grasp after the start: any rest pose some grasp suits
        usable = feasible[source]
        if choice == "nearest":
            usable = np.broadcast_to(feasible.any(0), usable.shape)
        placements = draw_placements(
            tabletop.rests, usable, tabletop.table, tabletop.workspace, rng
        )
        keep = np.array([i for i, p in enumerate(placements) if p is not None], dtype=int)
        starts = [p.pose if p is not None else None for p in placements]
    infeasible = sorted({int(source[i]) for i, p in enumerate(placements) if p is None})
    if limit:
        keep = keep[:limit]
    approach, tracks, no_approach = {}, {}, []
    for i in keep:
        if choice == "each":
            candidates = source[i : i + 1]
        else:
            candidates = np.flatnonzero(feasible[:, placements[i].rest_index])
        poses = _in_world(placements[i], tabletop, (pregrasp, grasp, squeeze), candidates)
        k, direction, track = _operator(pack, poses, operator, rng, tabletop, starts[i])
        source[i] = candidates[k]
        if track is None:
            no_approach.append(int(source[i]))
            continue
        tracks[int(i)] = track
        approach[i] = direction
    if not tracks:
        return Synthesized([], infeasible, no_approach)
    order = sorted(tracks)
    # One batched DexPilot solve over every episode, shorter ones padded with their last
    # frame (the padding is solved and dropped).
    nframe = max(len(tracks[i].t) for i in order)
    finger = np.stack(
        [np.pad(tracks[i].finger_q, ((0, nframe - len(tracks[i].t)), (0, 0)), mode="edge")
         for i in order]
    )  # fmt: skip
    keypoints, relative = humanize(robot_keypoints(model, finger), human, rng)
    # The keypoints are in the hand root's frame, whose pose the tracker reports and the
    # robot's wrist follows: the operator frame is that wrist's.
    points = calibrate(human_points(keypoints, hand, hand.operator_rot), relative)
    solver = DexPilot(hand, len(order), dexpilot, device=device)
    # The robot hand starts in the operator's opening posture, and the solve starts from
    # its joints as a rig starts from the robot's current ones: from the open hand, the
    # fingertip-only cost lands on other branches of the fingers' redundancy.
    solver.reset(finger[:, 0])
    targets = solver.retarget(points)
    lo, hi = hand.jnt_range.T
    joint_targets = np.clip(targets.qpos, lo, hi)

    table = None if tabletop is None else tabletop.table
    scene = episode_scene(pack, obj, protocol, record, operator.lift_height, table)
    patches = tactile_patches(scene, pack)
    names = tuple(f.name for f in pack.spec.fingers)
    episodes = []
    for row, i in enumerate(order):
        track = tracks[i]
        n = len(track.t)
        action = np.concatenate([track.wrist_pos, track.wrist_quat, joint_targets[row, :n]], axis=1)
        hand0 = action[:1]
        if operator.start == "above":  # the open hand waiting over the table, as eval starts
            hand0 = np.concatenate([action[:1, :7], open_joints(model)[None]], axis=1)
        qpos0 = initial_qpos(scene, hand0, starts[i])[0]
        lift_from = int(np.argmax(track.phase == Phase.LIFT))
        recording = rollout(
            scene,
            qpos0,
            action,
            gravity_from=lift_from if tabletop is None else None,
            control_dt=1.0 / operator.control_hz,
            patches=patches,
            tactile_grid=record.tactile_grid,
            cameras=record.cameras,
            image_size=record.image_size,
            depth=record.depth,
        )
        lowest = None
        if tabletop is not None:
            lowest = lowest_point(tabletop.vertices, recording.object_pose) - table.height
        outcome = lift_outcome(
            recording.object_pose,
            recording.wrist_pose,
            lift_from,
            operator.lift_height,
            clearance=lowest,
            tolerance=0.02 if tabletop is None else tabletop.lift_tolerance,
        )
        kind = grasp_type(names, touching[source[i]], pack.spec.thumb)
        episodes.append(
            Episode(
                grasp_index=int(source[i]),
                recording=recording,
                task=instruction(obj.id, approach[i], kind, rng, tabletop is not None),
                fail_reason=outcome,
                phase=track.phase,
                object_start=np.asarray(starts[i], dtype=np.float64),
                placement=placements[i],
            )
        )
        logger.debug("episode %s#%d: %d steps, %s", obj.id, i, n, outcome)
    return Synthesized(episodes, infeasible, no_approach)


APPROACH_TRIES = 8  # operator starts drawn before a grasp counts as having no clear approach


def rest_feasibility(pack, pregrasp, grasp, squeeze, tabletop: Tabletop) -> np.ndarray:
    """Return (B, npose) bool: the grasp (object frame) clears the table in the rest pose.

    The hand at the operator's start, pre-grasp, grasp and squeeze must keep its
    clearance from the table (`factory.grasp.tabletop`); any yaw of the object is
    equivalent on a plane.
    """
    from factory.grasp.tabletop import table_clearance

    return np.stack(
        [
            table_clearance(pack.model, pregrasp, grasp, squeeze, rest, 0.0).feasible
            for rest in tabletop.rests
        ],
        axis=1,
    )


def _in_world(placement, tabletop, grasp_poses, candidates) -> list[list[np.ndarray]]:
    """Return per candidate grasp its world [pre-grasp, grasp, squeeze] (7 + njnt,) each.

    Args:
        placement: the object's placement, None for a floating object (poses unchanged).
        tabletop: the table (`Tabletop`), None when floating.
        grasp_poses: (pre-grasp, grasp, squeeze), each (B, 7 + njnt), object frame.
        candidates: (K,) grasp indices.
    """
    poses = [g[candidates] for g in grasp_poses]
    if placement is not None:
        rest = tabletop.rests[placement.rest_index]
        poses = [to_world(placement, rest, p) for p in poses]
    return [[p[k] for p in poses] for k in range(len(candidates))]


def nearest_orientation(quat: np.ndarray, candidates: np.ndarray) -> int:
    """Return the index of the candidate rotation (K, 4) nearest `quat` (4,), wxyz."""
    return int(np.argmax(np.abs(candidates @ quat)))  # the smallest rotation angle between


def _operator(pack, poses, operator, rng, tabletop, object_pose):
    """Draw an operator track onto one of the candidate grasps `poses`.

    Args:
        pack: the hand pack.
        poses: per candidate its world [pre-grasp, grasp, squeeze].
        operator: the operator's motion model.
        rng: random generator.
        tabletop: the table (`Tabletop`), None when floating.
        object_pose: (7,) the object's start pose, world.

    Returns:
        (candidate index, its world approach direction (3,), its track); the track is None
        when the reach found no clear approach. Floating, or `start: approach`, the operator reaches for the
        first candidate. On a table the operator starts only where the whole reach keeps
        the hand clear of it (the same sphere check as the grasps', on every step of the
        reach with its wider fingers): a start is drawn again until the reach clears, at
        most `APPROACH_TRIES` times. With `start: above` the start is drawn above the
        object at `object_pose` (`hand_above`), as the closed-loop evaluation's are, and
        the operator reaches for the candidate whose pre-grasp is turned least from it.
    """
    if tabletop is None:
        approach = palm_approach(pack.model, poses[0][0])
        return 0, approach, operator_track(*poses[0], approach, operator, rng)
    from factory.geometry.rest import RestPose
    from factory.grasp.tabletop import table_clearance

    # Poses already in the table frame: an identity rest pose at the table plane.
    flat = RestPose(quat=np.array([1.0, 0, 0, 0]), height=0.0, probability=1.0)
    if operator.start == "above":
        palm, palm_axis, _ = palm_frame(pack)
        centre = object_centre(object_pose, tabletop.vertices)
        orientations = np.stack([p[0][3:7] for p in poses])
    k = 0
    approach = {}  # candidate -> its approach direction, for the candidates reached for
    for _ in range(APPROACH_TRIES):
        start = None
        if operator.start == "above":
            start = hand_above(
                palm, palm_axis, centre, tabletop.table.height, operator.distance,
                operator.cone_deg, rng,
            )  # fmt: skip
            if start is None:
                continue
            k = nearest_orientation(start[1], orientations)
        if k not in approach:
            approach[k] = palm_approach(pack.model, poses[k][0])
        track = operator_track(*poses[k], approach[k], operator, rng, start=start)
        reach = track.phase == Phase.APPROACH
        path = np.concatenate(
            [track.wrist_pos[reach], track.wrist_quat[reach], track.finger_q[reach]], axis=1
        )
        path[:, 2] -= tabletop.table.height
        if table_clearance(pack.model, path, path, path, flat, 0.0, distance=0.0).feasible.all():
            return k, approach[k], track
    return k, approach.get(k), None
