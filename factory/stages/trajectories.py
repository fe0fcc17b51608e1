"""Stage `trajectories`: teleop-style episodes, or retargeted human recordings.

`mode: synthesize` (default) makes one shard per grasps shard `<object_id>@<scale>`,
reading that shard of the grasps, validate and objects stages: every validated grasp
becomes an operator-style episode (wrist motion, DexPilot-retargeted fingers, MuJoCo
rollout with tactile and camera recordings, lift verdict). With `scene: tabletop`
(default) the object rests on a table under gravity from the first step, at one of its
rest poses (the objects shard's `rest_poses.json`) that the grasp is feasible in, with a
random yaw and workspace position; grasps feasible in no rest pose make no episode.
`scene: floating` floats the object until the lift, as the validation benchmark does. `mode: retarget` makes one
shard per recording file matched by `recordings` (21-point human keypoint `.npz`) and
retargets it to the hand, without physics.

Files per shard (DESIGN.md artifact table): `episodes/NNNN.npz` with per step `t` (T,),
`action` (T, 7 + njnt) wrist target then joint targets, `qpos` (T, 7 + njnt),
`qvel` (T, 6 + njnt), `wrist_pose` (T, 7), `object_pose` (T, 7), `object_box` (T, 6)
(the object's bounding box in its frame: centre, half-extents), `tactile`
(T, nfinger, H, W, 3), `rgb_<cam>` (T, h, w, 3) uint8 (`depth_<cam>` (T, h, w) m),
`phase` (T,) operator phase, `joint_names`; and `episodes.json` with `episodes` (per
written episode `index`, `grasp_id`, `task`, `success`, `fail_reason`, `length_s`,
`finger_names`, `init_qpos`, the scene state a replay starts from, and `scene`: `kind`
(`tabletop`, `floating`), `object_start_pose` [x, y, z, qw, qx, qy, qz] and on a table
`table` {`height`, `size`, `center`} and `rest_pose` {`index`, `quat`, `height`,
`probability`}), `dropped` (failed episodes not written: grasp id and fail reason),
`attempted`, `succeeded` and `fail_reasons` counts, and `infeasible` and `no_approach`
(grasp ids the table allows no rest pose for, and one per episode that found no clear
approach). With `episodes_per_grasp` > 1 a grasp makes that many episodes in a row, each
from its own start and operator draws. Retarget shards hold `t`, `action`, `keypoints`, `joint_names`.
"""

from __future__ import annotations

import json
from dataclasses import dataclass, field, fields
from typing import Any, Literal

import numpy as np

from factory.errors import InputError
from factory.hands.source import pack_files
from factory.pipeline.stage import RunContext, ShardPlan, Stage, Upstream, register

EPISODES_DIR = "episodes"
EPISODES_JSON = "episodes.json"


@dataclass(frozen=True, kw_only=True)
class TrajectoriesParams:
    """Parameters of the trajectories stage.

    Attributes:
        hand: hand pack name or YAML path; in `synthesize` mode it defaults to the grasps
            stage's hand (and must equal it), in `retarget` mode it is required.
        mode: `synthesize` (episodes from validated grasps) or `retarget` (human
            recordings to the hand).
        recordings: `retarget` mode: glob of keypoint `.npz` files, relative to the
            pipeline folder.
        scene: `tabletop` (the object rests on a table under gravity, the arm carries the
            hand) or `floating` (the object floats until the lift).
        table_height: world z of the table's top face, m.
        workspace: (x, y) half-extents of the area the object starts in, around the
            table centre, m.
        lift_tolerance: `tabletop`: success needs the object's lowest point at least
            `lift_height` minus this above the table at the end of the hold, m.
        protocol: physics preset of the rollout (`factory`, `dexgraspbench`).
        overrides: protocol constant -> value.
        timestep: physics step of the rollout, s (applied over the preset's; an
            `overrides.timestep` wins). The benchmark's 4 ms suits its static hold, but a
            hand that an operator moves rings up at 4 ms: the LEAP fingers' 3 g distal
            links under kp 5 gain energy every step once the arm's motion or the finger
            targets' jitter excite them, until they fling the object away. 2 ms is stable.
        max_episodes: at most this many episodes per shard (0: one per validated grasp);
            on a table, from the first validated grasps that the table allows.
        episodes_per_grasp: episodes made per validated grasp, each from its own seeded
            start (rest pose, table position and yaw) and operator (approach, speed,
            tremor, tracked hand noise): more episodes from fewer synthesised grasps.
            `max_episodes` counts episodes.
        grasp_choice: which validated grasp an episode reaches for. `each`: every grasp
            in turn (`episodes_per_grasp` each), whatever the start. `nearest` (needs
            `start: above`): the shard's `episodes_per_grasp` x (validated grasps)
            episodes each draw their start first, then reach for the grasp feasible in
            that rest pose whose pre-grasp is turned least from the hand: which grasp is
            taken is a function of where the hand starts, as it is for a person, so a
            policy learning from the episodes meets one grasp per start instead of the
            average of all of them.
        keep_failed: also write episodes whose lift failed (with their label).
        control_hz: control and recording rate, Hz.
        start: where the operator starts (`factory.teleop.operator.OperatorParams`):
            `approach` (back along the grasp's approach axis, oriented like the
            pre-grasp) or `above` (on a table: the palm `distance` from the object's
            centre, facing it from within `cone_deg` of straight down at any roll, the
            fingers at the open hand's joints, as the closed-loop evaluation starts; the
            operator turns the hand on the way).
        distance: (min, max) operator start distance from the pre-grasp (`above`: from
            the object's centre), m.
        cone_deg: half-angle of the start cone around the approach axis (`above`:
            around straight down), deg.
        orientation_deg: std of the operator's start orientation about the pre-grasp's,
            deg (the hand turns to the pre-grasp during the transport).
        speed: (min, max) mean approach speed, m/s.
        tremor: wrist tremor std, m.
        overshoot_prob: probability of an overshoot and correction.
        lift_height: lift, m.
        hold_s: hold after the lift, s.
        keypoint_noise: per-frame noise std of the synthetic human keypoints, m (half of
            it again as a per-operator keypoint bias), a well-filtered tracker. With the
            object floating until the lift and kp 5 fingers, joint-target jitter is felt
            as fingertip force (0.01 rad is about 1 N at a fingertip, ten times the
            object's weight): `lpf_alpha` and `delta` keep it to about 3 mrad a step.
        lpf_alpha: DexPilot low-pass coefficient (1 = no filter).
        gamma: DexPilot regulariser towards the open hand (the paper's 2.5e-3). Off by
            default: warm-started from the pre-grasp, the solution is on the grasp's own
            branch of the fingers' redundancy, and pulling it open slides it along that
            redundancy (0.2-0.5 rad from the grasp's joints) and off the squeeze.
        delta: DexPilot temporal regulariser towards the previous solution
            (dex-retargeting's `norm_delta`, 4e-3 there; the cost is in centimetres):
            it holds the redundant joints still against tracking noise.
        project_dist: DexPilot pinch projection threshold, m (0 = off). Half the
            paper-library 3 cm by default: a synthesised operator closes on an object, and
            at human scale a 5 cm object's opposing fingertips are only 3 cm apart, which
            the 3 cm threshold would pinch through (retargeting.md §3.6, §5).
        escape_dist: DexPilot pinch release distance, m.
        cameras: cameras to record, at most two: fixed `front`, `side`, `top` (aimed at
            the workspace) and `wrist` (on the palm).
        image_size: (height, width) of the images.
        depth: also record depth.
        tactile_grid: (H, W) taxels per fingertip.
    """

    hand: str | None = None
    mode: Literal["synthesize", "retarget"] = "synthesize"
    recordings: str | None = None
    scene: Literal["tabletop", "floating"] = "tabletop"
    table_height: float = 0.0
    workspace: tuple[float, float] = (0.08, 0.08)
    lift_tolerance: float = 0.02
    protocol: str = "factory"
    overrides: dict[str, Any] = field(default_factory=dict)
    timestep: float = 0.002
    max_episodes: int = 0
    episodes_per_grasp: int = 1
    grasp_choice: Literal["each", "nearest"] = "each"
    keep_failed: bool = False
    control_hz: float = 30.0
    start: Literal["approach", "above"] = "approach"
    distance: tuple[float, float] = (0.10, 0.20)
    cone_deg: float = 30.0
    orientation_deg: float = 10.0
    speed: tuple[float, float] = (0.15, 0.35)
    tremor: float = 0.0005
    overshoot_prob: float = 0.2
    lift_height: float = 0.1
    hold_s: float = 1.0
    keypoint_noise: float = 0.0003
    lpf_alpha: float = 0.15
    gamma: float = 0.0
    delta: float = 2.0
    project_dist: float = 0.015
    escape_dist: float = 0.025
    cameras: tuple[str, ...] = ("front", "wrist")
    image_size: tuple[int, int] = (128, 128)
    depth: bool = False
    tactile_grid: tuple[int, int] = (4, 4)

    def __post_init__(self):
        if self.mode == "retarget" and not self.recordings:
            raise ValueError("recordings: missing (expected a glob of .npz files in retarget mode)")
        if self.mode == "retarget" and not self.hand:
            raise ValueError("hand: missing (expected a hand pack name or path in retarget mode)")
        if self.max_episodes < 0:
            raise ValueError(f"max_episodes: got {self.max_episodes!r} (expected int >= 0)")
        if self.episodes_per_grasp < 1:
            raise ValueError(
                f"episodes_per_grasp: got {self.episodes_per_grasp!r} (expected int >= 1)"
            )
        if self.timestep <= 0.0:
            raise ValueError(f"timestep: got {self.timestep!r} (expected > 0)")
        if min(self.workspace) < 0.0:
            raise ValueError(f"workspace: got {list(self.workspace)!r} (expected (x, y) >= 0, m)")
        if not 0.0 <= self.lift_tolerance < self.lift_height:
            raise ValueError(
                f"lift_tolerance: got {self.lift_tolerance!r} (expected 0 <= it < lift_height)"
            )
        if self.start == "above" and self.scene != "tabletop":
            raise ValueError("start: 'above' needs scene: tabletop (the hand starts over a table)")
        if self.grasp_choice not in ("each", "nearest"):
            raise ValueError(
                f"grasp_choice: got {self.grasp_choice!r} (expected 'each' or 'nearest')"
            )
        if self.grasp_choice == "nearest" and self.start != "above":
            raise ValueError("grasp_choice: 'nearest' needs start: 'above' (the start comes first)")
        self.operator()
        self.dexpilot()
        self.record()

    def operator(self):
        """Return the operator motion model these params describe."""
        from factory.teleop.operator import OperatorParams

        return _same_named(OperatorParams, self)

    def physics(self):
        """Return the rollout's physics preset (`factory.sim.Protocol`)."""
        from factory.sim import get_preset

        return get_preset(self.protocol, {"timestep": self.timestep, **self.overrides})

    def dexpilot(self):
        """Return the DexPilot constants these params describe."""
        from factory.teleop.types import DexPilotParams

        return _same_named(DexPilotParams, self)

    def table(self):
        """Return the table of a `tabletop` scene (`factory.sim.types.Table`), else None."""
        from factory.sim.types import Table

        return Table(height=self.table_height) if self.scene == "tabletop" else None

    def human(self):
        """Return the synthetic tracked-hand model these params describe."""
        from factory.teleop.keypoints import HumanHandParams

        return HumanHandParams(noise_std=self.keypoint_noise, bias_std=self.keypoint_noise / 2)

    def record(self):
        """Return what the rollout records."""
        from factory.teleop.types import RecordParams

        return _same_named(RecordParams, self)


def _same_named(cls, params):
    """Build the dataclass `cls` from the params' fields of the same name (the rest default)."""
    names = [f.name for f in fields(cls)]
    return cls(**{n: getattr(params, n) for n in names if hasattr(params, n)})


@register("trajectories")
class TrajectoriesStage(Stage):
    """Synthesise teleop-style episodes from validated grasps (or retarget recordings)."""

    version = "3"
    Params = TrajectoriesParams
    code = ("factory.teleop", "factory.sim", "factory.hands", "factory.geometry")
    batch = 8

    def plan(self, upstream: Upstream, params: TrajectoriesParams) -> list[ShardPlan]:
        """Return one shard per grasps shard, or one per recording file."""
        if params.mode == "retarget":
            base = upstream.pipeline_dir
            files = sorted(base.glob(params.recordings))
            if not files:
                raise InputError(
                    f"recordings: {params.recordings!r} matches no file in {base} "
                    "(expected keypoint .npz files)"
                )
            pack = pack_files(params.hand)
            return [ShardPlan(name=f.stem, files=(f, *pack), meta={"file": f.name}) for f in files]
        grasps = upstream.of_type("grasps")
        validate = upstream.of_type("validate")
        objects = upstream.of_type("objects")
        files = pack_files(_hand(upstream, params))
        return [
            ShardPlan(
                name=name,
                inputs={grasps.id: (name,), validate.id: (name,), objects.id: (name,)},
                files=files,
                items=params.max_episodes or grasps.params.n_seeds * params.episodes_per_grasp,
            )
            for name in grasps.shards
        ]

    def run(
        self,
        shards: list[ShardPlan],
        upstream: Upstream,
        params: TrajectoriesParams,
        ctx: RunContext,
    ) -> None:
        """Write each shard's episodes."""
        from factory.hands import load_hand

        pack = load_hand(params.hand if params.mode == "retarget" else _hand(upstream, params))
        if params.mode == "retarget":
            _run_retarget(shards, pack, params, ctx)
            return
        for shard in shards:
            _run_synthesize(shard, pack, upstream, params, ctx)


def _hand(upstream: Upstream, params: TrajectoriesParams) -> str:
    """Return the hand of the grasps the episodes replay (one source of truth)."""
    hand = upstream.of_type("grasps").params.hand
    if params.hand is not None and params.hand != hand:
        raise InputError(
            f"hand: got {params.hand!r} but the grasps are for "
            f"{hand!r} (expected {hand!r}, or leave hand out)"
        )
    return hand


def _run_retarget(shards, pack, params: TrajectoriesParams, ctx: RunContext) -> None:
    from factory.teleop.recording import load_recording, retarget_recordings

    loaded = [load_recording(shard.files[0]) for shard in shards]
    actions = retarget_recordings(pack, [k for _, k in loaded], params.dexpilot(), ctx.device)
    for shard, (t, keypoints), action in zip(shards, loaded, actions, strict=True):
        out = ctx.out(shard)
        (out / EPISODES_DIR).mkdir()
        np.savez(
            out / EPISODES_DIR / "0000.npz",
            t=t,
            action=action,
            keypoints=keypoints,
            joint_names=np.array(pack.joint_names),
        )
        record = {"episodes": [{"index": 0, "grasp_id": "", "source": shard.meta["file"],
                                "task": "", "success": True, "fail_reason": "",
                                "length_s": float(t[-1] - t[0])}]}  # fmt: skip
        (out / EPISODES_JSON).write_text(json.dumps(record, indent=1, sort_keys=True) + "\n")
        ctx.progress.advance(1)


def _run_synthesize(shard, pack, upstream, params: TrajectoriesParams, ctx: RunContext) -> None:
    from factory.geometry.shard import read_record
    from factory.sim import SimObject
    from factory.teleop.synthesize import Synthesized, synthesize

    out = ctx.out(shard)
    (out / EPISODES_DIR).mkdir()
    folder = upstream.of_type("objects").dir(shard.name)
    record = read_record(folder)
    with np.load(upstream.of_type("grasps").dir(shard.name) / "grasps.npz") as z:
        pregrasp, grasp, squeeze = z["pregrasp"], z["grasp"], z["squeeze"]
    with np.load(upstream.of_type("validate").dir(shard.name) / "validation.npz") as z:
        success, contact_dist = z["success"].astype(bool), z["contact_dist"]
    chosen = np.flatnonzero(success)
    if params.max_episodes and params.scene == "floating":
        chosen = chosen[: -(-params.max_episodes // params.episodes_per_grasp)]
    if record.get("rejected", False):
        chosen = chosen[:0]  # a rejected object has no grasps, and no mesh to read
    result = Synthesized([], [], [])
    rests = None
    if len(chosen) and params.scene == "tabletop":
        rests = _rests(folder)
        if not rests:  # nothing rests on a table (a sphere rolls away): no episode can start
            ctx.logger.warning("trajectories: %s has no rest pose on a table", shard.name)
            result = Synthesized([], list(range(len(chosen))), [])
    if len(chosen) and not result.infeasible:
        obj = SimObject(
            id=record["id"],
            scale=float(record["scale"]),
            pieces=tuple(folder / p for p in record["files"]["pieces"]),
        )
        result = synthesize(
            pack,
            obj,
            params.physics(),
            pregrasp[chosen],
            grasp[chosen],
            squeeze[chosen],
            contact_dist[chosen] < 0.005,
            params.operator(),
            params.human(),
            params.dexpilot(),
            params.record(),
            ctx.rng(shard),
            ctx.device,
            tabletop=_tabletop(obj, rests, params),
            limit=params.max_episodes,
            per_grasp=params.episodes_per_grasp,
            choice=params.grasp_choice,
        )
    episodes = result.episodes
    entries = []
    finger_names = [f.name for f in pack.spec.fingers]
    grasp_ids = [f"{shard.name}#{int(i)}" for i in chosen]
    for episode in episodes:
        if not (episode.success or params.keep_failed):
            continue
        r = episode.recording
        index = len(entries)
        np.savez_compressed(
            out / EPISODES_DIR / f"{index:04d}.npz",
            t=r.t,
            action=r.action,
            qpos=r.qpos,
            qvel=r.qvel,
            wrist_pose=r.wrist_pose,
            object_pose=r.object_pose,
            object_box=r.object_box,
            tactile=r.tactile,
            phase=episode.phase,
            joint_names=np.array(pack.joint_names),
            **r.images,
        )
        entries.append(
            {
                "index": index,
                "grasp_id": grasp_ids[episode.grasp_index],
                "task": episode.task,
                "success": episode.success,
                "fail_reason": episode.fail_reason,
                "length_s": float(r.t[-1]),
                "finger_names": finger_names,
                "init_qpos": [float(v) for v in r.init_qpos],
                "scene": _scene_record(episode, params, rests),
            }
        )
    summary = {
        "episodes": entries,
        "dropped": [
            {"grasp_id": grasp_ids[e.grasp_index], "fail_reason": e.fail_reason}
            for e in episodes
            if not (e.success or params.keep_failed)
        ],
        "attempted": len(episodes),
        "succeeded": sum(e.success for e in episodes),
        "fail_reasons": _count(e.fail_reason for e in episodes if not e.success),
        "infeasible": [grasp_ids[i] for i in result.infeasible],
        "no_approach": [grasp_ids[i] for i in result.no_approach],
    }
    (out / EPISODES_JSON).write_text(json.dumps(summary, indent=1, sort_keys=True) + "\n")
    ctx.progress.advance(max(len(chosen) * params.episodes_per_grasp, 1))


def _rests(folder):
    """Return an objects shard's rest poses (none for an object that cannot rest).

    Raises:
        InputError: the shard has no `rest_poses.json` (objects made before rest poses).
    """
    from factory.geometry.shard import REST_POSES_JSON, read_rest_poses

    path = folder / REST_POSES_JSON
    if not path.is_file():
        raise InputError(
            f"{path}: missing (expected the objects stage's rest poses; rebuild objects, "
            "or set trajectories scene: floating)"
        )
    return read_rest_poses(folder)


def _tabletop(obj, rests, params: TrajectoriesParams):
    """Return the episode table of a `tabletop` scene (None when floating)."""
    import trimesh

    from factory.teleop.synthesize import Tabletop

    if params.scene == "floating":
        return None
    vertices = np.concatenate(
        [np.asarray(trimesh.load(p, force="mesh", process=False).vertices) for p in obj.pieces]
    )
    return Tabletop(
        table=params.table(),
        rests=rests,
        workspace=tuple(params.workspace),
        vertices=vertices,
        lift_tolerance=params.lift_tolerance,
    )


def _scene_record(episode, params: TrajectoriesParams, rests) -> dict[str, Any]:
    """Return an episode's scene metadata: kind, object start pose, table and rest pose."""
    record: dict[str, Any] = {
        "kind": params.scene,
        "object_start_pose": [float(v) for v in episode.object_start],
    }
    placement = episode.placement
    if placement is None:
        return record
    table = params.table()
    rest = rests[placement.rest_index]
    return record | {
        "table": {"height": table.height, "size": list(table.size), "center": list(table.center)},
        "rest_pose": {
            "index": placement.rest_index,
            "quat": [float(v) for v in rest.quat],
            "height": float(rest.height),
            "probability": float(rest.probability),
        },
    }


def _count(values) -> dict[str, int]:
    counts: dict[str, int] = {}
    for v in values:
        counts[v] = counts.get(v, 0) + 1
    return counts
