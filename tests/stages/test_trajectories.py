import json
import os
from pathlib import Path

import numpy as np
import pytest

from factory.errors import InputError
from factory.geometry.rest import rest_poses
from factory.geometry.shard import write_rest_poses
from factory.geometry.types import TriMesh
from factory.pipeline.context import Upstreams, UpstreamView
from factory.stages.grasps import GraspParams
from factory.stages.trajectories import TrajectoriesParams, TrajectoriesStage

os.environ.setdefault("MUJOCO_GL", "osmesa")
ARTIFACTS = Path(__file__).parents[1] / "artifacts" / "sim"


def _upstream(root: Path, copies: int = 0, pillar: bool = False, turned: bool = False) -> Upstreams:
    """One box shard with the golden LEAP grasp, validated, and a failed copy of it; with
    `copies`, that many validated copies of it instead. With `pillar`, the box is the top
    of a 15 cm pillar: the golden grasp holds it from above, which a table allows only
    with the pillar standing (on a table the bare 5 cm box leaves no room for the
    LEAP hand's fingers). With `turned`, copy k is turned k quarter turns about the
    pillar's axis: as good a grasp of the square pillar, from another side."""
    import trimesh

    with np.load(ARTIFACTS / "leap_box_grasp.npz") as z:
        golden = {k: z[k] for k in z.files}
    name = "box@0.043"
    obj = root / "objects" / name
    (obj / "pieces").mkdir(parents=True)
    size = float(golden["box_size"])
    box = trimesh.creation.box((size, size, 3 * size) if pillar else (size,) * 3)
    box.apply_translation((0, 0, -size if pillar else 0.0))
    box.export(obj / "pieces" / "000.obj")
    rests = rest_poses(TriMesh(box.vertices, box.faces), box.center_mass, min_probability=0.0)
    write_rest_poses(obj, rests, np.zeros(len(rests)), np.zeros(len(rests)))
    record = {"id": "box", "shard": name, "scale": 0.043, "rejected": False,
              "files": {"pieces": ["pieces/000.obj"]}}  # fmt: skip
    (obj / "object.json").write_text(json.dumps(record))
    (root / "grasps" / name).mkdir(parents=True)
    ngrasp = copies or 2
    poses = {k: np.repeat(golden[k], ngrasp, axis=0) for k in ("pregrasp", "grasp", "squeeze")}
    if turned:
        for pose in poses.values():
            _quarter_turns(pose)
    np.savez(root / "grasps" / name / "grasps.npz", **poses, joint_names=golden["joint_names"])
    (root / "validate" / name).mkdir(parents=True)
    np.savez(
        root / "validate" / name / "validation.npz",
        success=np.arange(ngrasp) < (copies or 1),
        contact_dist=np.zeros((ngrasp, 4)),
    )
    return Upstreams(
        [
            UpstreamView(id=i, uses=i, params=params, shards=[name], root=root)
            for i, params in (
                ("objects", None),
                ("grasps", GraspParams(hand="leap", n_seeds=ngrasp)),
                ("validate", None),
            )
        ]
    )


def _quarter_turns(poses: np.ndarray) -> None:
    """Turn hand pose k of `poses` (B, 7 + njnt) by k quarter turns about z, in place."""
    from factory.geometry.rotations import quat_from_axis_angle, quat_mul, quat_to_mat

    for k, pose in enumerate(poses):
        turn = quat_from_axis_angle(np.array([0.0, 0, 1]), k * np.pi / 2)
        pose[:3] = quat_to_mat(turn) @ pose[:3]
        pose[3:7] = quat_mul(turn, pose[3:7])


def test_validated_grasp_becomes_a_recorded_lift_episode(tmp_path, stage_context):
    from factory.dataset.artifacts import read_trajectory_shard

    upstream = _upstream(tmp_path)
    stage = TrajectoriesStage()
    params = TrajectoriesParams(
        scene="floating", cameras=("front",), image_size=(24, 32), keep_failed=True
    )
    plans = stage.plan(upstream, params)
    assert [p.name for p in plans] == ["box@0.043"]
    assert dict(plans[0].inputs) == {k: ("box@0.043",) for k in ("grasps", "validate", "objects")}
    ctx = stage_context("trajectories")
    stage.run(plans, upstream, params, ctx)
    out = ctx.out(plans[0])
    listing = json.loads((out / "episodes.json").read_text())
    assert listing["attempted"] == 1  # only the validated grasp
    (entry,) = listing["episodes"]
    assert entry["grasp_id"] == "box@0.043#0" and "box" in entry["task"]
    assert entry["fail_reason"] in ("none", "dropped", "slipped")
    assert entry["success"] == (entry["fail_reason"] == "none")
    with np.load(out / "episodes" / "0000.npz") as z:
        steps = {k: z[k] for k in z.files}
    nstep = len(steps["t"])
    assert steps["action"].shape == (nstep, 23) and steps["qpos"].shape == (nstep, 23)
    assert steps["qvel"].shape == (nstep, 22) and steps["wrist_pose"].shape == (nstep, 7)
    assert steps["tactile"].shape == (nstep, 4, 4, 4, 3)
    assert steps["rgb_front"].shape == (nstep, 24, 32, 3) and steps["rgb_front"].dtype == np.uint8
    wrist_lift = steps["wrist_pose"][-1, 2] - steps["wrist_pose"][steps["phase"] == 3][0, 2]
    assert wrist_lift == pytest.approx(0.1, abs=0.01)
    if entry["success"]:
        assert steps["tactile"][-1, ..., 0].sum() > 0.0  # the held object presses the pads
        lift = steps["object_pose"][-1, 2] - steps["object_pose"][0, 2]
        assert lift == pytest.approx(0.1, abs=0.03)
    (record,) = read_trajectory_shard(out)  # the export stage's reader accepts it
    assert record.grasp_id == "box@0.043#0" and record.success == entry["success"]


def test_retarget_mode_plans_one_shard_per_recording(tmp_path):
    (tmp_path / "rec").mkdir()
    for name in ("b", "a"):
        np.savez(tmp_path / "rec" / f"{name}.npz", keypoints=np.zeros((2, 21, 3)))
    upstream = Upstreams([], tmp_path)
    params = TrajectoriesParams(mode="retarget", hand="leap", recordings="rec/*.npz")
    plans = TrajectoriesStage().plan(upstream, params)
    assert [p.name for p in plans] == ["a", "b"]
    assert plans[0].files[0] == tmp_path / "rec" / "a.npz"  # then the hand pack's files
    with pytest.raises(InputError) as err:
        TrajectoriesStage().plan(
            upstream, TrajectoriesParams(mode="retarget", hand="leap", recordings="x/*.npz")
        )
    assert str(err.value) == (
        f"recordings: 'x/*.npz' matches no file in {tmp_path} (expected keypoint .npz files)"
    )


def test_params_errors():
    with pytest.raises(ValueError) as err:
        TrajectoriesParams(mode="retarget")
    assert str(err.value) == "recordings: missing (expected a glob of .npz files in retarget mode)"
    with pytest.raises(ValueError) as err:
        TrajectoriesParams(mode="retarget", recordings="r/*.npz")
    assert str(err.value) == "hand: missing (expected a hand pack name or path in retarget mode)"
    with pytest.raises(ValueError) as err:
        TrajectoriesParams(cameras=("front", "side", "top"))
    assert str(err.value) == (
        "cameras: got ['front', 'side', 'top'] (expected at most two of front, side, top, wrist)"
    )
    with pytest.raises(ValueError) as err:
        TrajectoriesParams(speed=(0.5, 0.2))
    assert str(err.value) == "speed: got [0.5, 0.2] (expected 0 <= min <= max)"
    with pytest.raises(ValueError) as err:
        TrajectoriesParams(episodes_per_grasp=0)
    assert str(err.value) == "episodes_per_grasp: got 0 (expected int >= 1)"


def test_retarget_mode_writes_joint_targets(tmp_path, stage_context):
    from factory.hands import load_hand
    from factory.teleop.keypoints import HumanHandParams, humanize, robot_keypoints

    pack = load_hand("leap")
    q = np.linspace(0.1, 0.5, 10)[:, None] * np.ones(len(pack.joint_names))
    kp, _ = humanize(
        robot_keypoints(pack.model, q)[None], HumanHandParams(), np.random.default_rng(0)
    )
    (tmp_path / "rec").mkdir()
    np.savez(tmp_path / "rec" / "take1.npz", keypoints=kp[0], t=np.arange(10) / 15.0)
    upstream = Upstreams([], tmp_path)
    params = TrajectoriesParams(mode="retarget", hand="leap", recordings="rec/*.npz")
    stage = TrajectoriesStage()
    plans = stage.plan(upstream, params)
    ctx = stage_context("trajectories")
    stage.run(plans, upstream, params, ctx)
    out = ctx.out(plans[0])
    with np.load(out / "episodes" / "0000.npz") as z:
        assert z["action"].shape == (10, 7 + len(pack.joint_names))
        np.testing.assert_allclose(z["t"], np.arange(10) / 15.0)
        assert [str(n) for n in z["joint_names"]] == list(pack.joint_names)
    listing = json.loads((out / "episodes.json").read_text())
    assert listing["episodes"][0]["source"] == "take1.npz"


LIFT_EPISODES = 12  # episodes of the golden grasp, each with its own operator draw
LIFT_SUCCESS = 0.9  # the bar: validated grasps yield a successful lift


@pytest.mark.parametrize("scene", ["floating", "tabletop"])
def test_golden_grasp_lifts_in_nine_episodes_of_ten(tmp_path, stage_context, scene):
    """With the stage's defaults (operator variability, tracking noise, DexPilot, physics),
    a validated grasp is lifted and held in at least 90 % of its episodes: floating, and
    from a table (the box on top of a pillar, which stands at a random place and yaw)."""
    upstream = _upstream(tmp_path, copies=LIFT_EPISODES, pillar=scene == "tabletop")
    params = TrajectoriesParams(scene=scene, cameras=())
    stage = TrajectoriesStage()
    plans = stage.plan(upstream, params)
    ctx = stage_context("trajectories")
    stage.run(plans, upstream, params, ctx)
    listing = json.loads((ctx.out(plans[0]) / "episodes.json").read_text())
    assert listing["attempted"] == LIFT_EPISODES
    assert listing["succeeded"] >= LIFT_SUCCESS * LIFT_EPISODES, listing["fail_reasons"]


def test_a_hand_other_than_the_grasps_is_refused(tmp_path):
    upstream = _upstream(tmp_path)
    with pytest.raises(InputError) as err:
        TrajectoriesStage().plan(upstream, TrajectoriesParams(hand="shadow"))
    assert str(err.value) == (
        "hand: got 'shadow' but the grasps are for 'leap' (expected 'leap', or leave hand out)"
    )


def _tabletop_run(root: Path, stage_context, copies: int = 1, turned: bool = False, **params):
    upstream = _upstream(root, copies=copies, pillar=True, turned=turned)
    params = TrajectoriesParams(
        **{"cameras": ("front", "wrist"), "image_size": (48, 48), "keep_failed": True, **params}
    )
    stage = TrajectoriesStage()
    plans = stage.plan(upstream, params)
    ctx = stage_context("trajectories", root=root / "store")
    stage.run(plans, upstream, params, ctx)
    return upstream, params, ctx.out(plans[0])


TOUCH_MARGIN = 0.005  # m


def _replay(out: Path, upstream, params, steps):
    """Per recorded step: the deepest hand-table contact (m, negative in the table),
    whether the hand touches the object, and which object pixels the front camera sees."""
    import mujoco

    from factory.hands import load_hand
    from factory.sim import SimObject
    from factory.sim.scene import with_contact_margin
    from factory.teleop.world import episode_scene

    folder = upstream.of_type("objects").dir("box@0.043")
    obj = SimObject(id="box", scale=0.043, pieces=(folder / "pieces" / "000.obj",))
    scene = episode_scene(load_hand("leap"), obj, params.physics(), params.record(),
                          params.lift_height, params.table())  # fmt: skip
    # The hand "touches" once within 5 mm of the object: a control step moves it by up to
    # 4 mm, and a touch within the step leaves no contact at the recorded instants.
    scene = with_contact_margin(scene, TOUCH_MARGIN)
    model, data = scene.model, mujoco.MjData(scene.model)
    table = model.geom("table").id
    renderer = mujoco.Renderer(model, *params.image_size)
    renderer.enable_segmentation_rendering()
    depth, touch, seen = [], [], []
    for qpos, pose in zip(steps["qpos"], steps["object_pose"], strict=True):
        data.qpos[scene.hand_qposadr] = qpos
        data.qpos[scene.object_qposadr : scene.object_qposadr + 7] = pose
        mujoco.mj_forward(model, data)
        pairs = [(c.geom1, c.geom2, c.dist) for c in data.contact[: data.ncon]]
        depth.append(min([d for g1, g2, d in pairs if table in (g1, g2)
                          and scene.geom_hand[g1 if g2 == table else g2]] or [1.0]))  # fmt: skip
        touch.append(any(scene.geom_hand[g1] and scene.geom_object[g2]
                         or scene.geom_hand[g2] and scene.geom_object[g1] for g1, g2, _ in pairs))  # fmt: skip
        renderer.update_scene(data, camera="front")
        ids = renderer.render()[..., 0]
        seen.append(scene.geom_object[ids[ids >= 0]].sum())
    renderer.close()
    return np.array(depth), np.array(touch), np.array(seen)


def test_tabletop_episode_rests_lifts_is_seen_and_repeats(tmp_path, stage_context):
    """The object rests on the table at a rest pose until the hand touches it, the hand
    stays out of the table, the cameras see hand, object and table at every step, the
    lift succeeds, and a rerun writes the same bytes."""
    upstream, params, out = _tabletop_run(tmp_path / "a", stage_context)
    listing = json.loads((out / "episodes.json").read_text())
    assert listing["infeasible"] == [] and listing["no_approach"] == []
    (entry,) = listing["episodes"]
    assert entry["success"], entry["fail_reason"]
    scene = entry["scene"]
    assert scene["kind"] == "tabletop" and scene["table"]["height"] == 0.0
    np.testing.assert_allclose(scene["rest_pose"]["quat"], [1, 0, 0, 0], atol=1e-6)  # standing
    start = np.array(scene["object_start_pose"])
    assert start[2] == pytest.approx(scene["rest_pose"]["height"])
    assert np.all(np.abs(start[:2]) <= params.workspace)
    assert "below" not in entry["task"]
    with np.load(out / "episodes" / "0000.npz") as z:
        steps = {k: z[k] for k in z.files}
    for cam in ("front", "wrist"):
        brightness = steps[f"rgb_{cam}"].mean(axis=(1, 2, 3))
        assert brightness.min() > 60, (cam, brightness.min())  # well above black (0..255)
    depth, touch, seen = _replay(out, upstream, params, steps)
    assert depth.min() > -0.001  # never deeper than 1 mm in the table
    assert seen.min() > 0  # the object is in the front frame at every step
    first_touch = int(np.argmax(touch))
    assert touch.any() and first_touch > 0
    moved = np.linalg.norm(steps["object_pose"][:first_touch, :3] - start[:3], axis=1)
    assert moved.max() < 0.001  # it rests until the hand touches it
    _, _, again = _tabletop_run(tmp_path / "b", stage_context)
    assert (again / "episodes.json").read_bytes() == (out / "episodes.json").read_bytes()
    assert (again / "episodes" / "0000.npz").read_bytes() == (
        out / "episodes" / "0000.npz"
    ).read_bytes()


def test_episodes_per_grasp_start_apart_and_repeat(tmp_path, stage_context):
    """Two episodes of one grasp: each its own table position, yaw and operator start;
    a rerun writes the same bytes."""
    _, _, out = _tabletop_run(tmp_path / "a", stage_context, cameras=(), episodes_per_grasp=2)
    listing = json.loads((out / "episodes.json").read_text())
    assert listing["attempted"] == 2
    first, second = listing["episodes"]
    assert first["grasp_id"] == second["grasp_id"] == "box@0.043#0"
    starts = [np.array(e["scene"]["object_start_pose"]) for e in (first, second)]
    assert np.linalg.norm(starts[0][:2] - starts[1][:2]) > 1e-3  # another table position
    assert abs(starts[0][3:] @ starts[1][3:]) < 1 - 1e-6  # another yaw
    pairs = zip((first, second), starts, strict=True)
    reach = [np.linalg.norm(np.array(e["init_qpos"][:3]) - s[:3]) for e, s in pairs]
    assert abs(reach[0] - reach[1]) > 1e-3  # another operator start distance
    _, _, again = _tabletop_run(tmp_path / "b", stage_context, cameras=(), episodes_per_grasp=2)
    for name in ("episodes.json", "episodes/0000.npz", "episodes/0001.npz"):
        assert (again / name).read_bytes() == (out / name).read_bytes(), name


def test_an_operator_starting_above_the_object_turns_the_hand_and_lifts(tmp_path, stage_context):
    """`start: above`: the open hand starts over the object as the closed-loop evaluation's
    hands do (palm 10-20 cm from its centre, any roll) and still reaches the grasp."""
    from factory.geometry.rotations import quat_to_mat
    from factory.hands import load_hand
    from factory.teleop.world import palm_frame

    _, _, out = _tabletop_run(
        tmp_path, stage_context, cameras=(), start="above", cone_deg=45.0, episodes_per_grasp=2
    )
    listing = json.loads((out / "episodes.json").read_text())
    palm, _, _ = palm_frame(load_hand("leap"))
    for entry in listing["episodes"]:
        assert entry["success"], entry["fail_reason"]
        with np.load(out / "episodes" / f"{entry['index']:04d}.npz") as z:
            root, box = z["qpos"][0, :7], z["object_pose"][0]
            assert not z["qpos"][0, 7:].any()  # the open hand (LEAP's zero pose is in range)
        palm_world = root[:3] + quat_to_mat(root[3:7]) @ palm
        # The pillar's centre of vertices is 2 box sizes below its top box's origin.
        assert palm_world[2] > box[2] and 0.05 < np.linalg.norm(palm_world - box[:3]) < 0.25


def test_nearest_grasp_choice_reaches_for_the_grasp_turned_least_from_the_start(
    tmp_path, stage_context
):
    """`grasp_choice: nearest`: of four grasps of the square pillar a quarter turn apart,
    each episode reaches for the one whose pre-grasp is turned least from its start, and
    different starts take different grasps."""
    from factory.geometry.rotations import quat_from_axis_angle, quat_mul

    _, _, out = _tabletop_run(
        tmp_path, stage_context, copies=4, turned=True, cameras=(), start="above",
        cone_deg=45.0, grasp_choice="nearest",
    )  # fmt: skip
    listing = json.loads((out / "episodes.json").read_text())
    assert listing["attempted"] == 4
    taken = set()
    for entry in listing["episodes"]:
        taken.add(entry["grasp_id"])
        start = np.array(entry["init_qpos"][3:7])
        with np.load(out / "episodes" / f"{entry['index']:04d}.npz") as z:
            pregrasp = z["action"][np.argmax(z["phase"] == 1), 3:7]  # the closing's first
        # the pillar stands: its axis is the world's z, and the other grasps' pre-grasps
        # are this one turned by quarter turns about it
        others = [
            quat_mul(quat_from_axis_angle(np.array([0.0, 0, 1]), k * np.pi / 2), pregrasp)
            for k in (1, 2, 3)
        ]
        assert abs(start @ pregrasp) >= max(abs(start @ q) for q in others) - 1e-6
    assert len(taken) > 1


def test_tabletop_counts_a_grasp_the_table_forbids(tmp_path, stage_context):
    """On the bare box the golden grasp (palm over its top) leaves the LEAP fingers no room
    above the table in any rest pose: it makes no episode and is counted."""
    upstream = _upstream(tmp_path, copies=1)
    params = TrajectoriesParams(cameras=())
    stage = TrajectoriesStage()
    plans = stage.plan(upstream, params)
    ctx = stage_context("trajectories")
    stage.run(plans, upstream, params, ctx)
    listing = json.loads((ctx.out(plans[0]) / "episodes.json").read_text())
    assert listing["attempted"] == 0 and listing["infeasible"] == ["box@0.043#0"]


def test_tabletop_needs_rest_poses(tmp_path, stage_context):
    upstream = _upstream(tmp_path, copies=1)
    path = tmp_path / "objects" / "box@0.043" / "rest_poses.json"
    path.unlink()
    stage = TrajectoriesStage()
    params = TrajectoriesParams(cameras=())
    with pytest.raises(InputError) as err:
        stage.run(stage.plan(upstream, params), upstream, params, stage_context("trajectories"))
    assert str(err.value) == (
        f"{path}: missing (expected the objects stage's rest poses; rebuild objects, "
        "or set trajectories scene: floating)"
    )


def test_an_object_with_no_rest_pose_makes_no_episode_and_counts_its_grasps(
    tmp_path, stage_context
):
    """A sphere has no rest pose on a table: its shard is written, every grasp infeasible."""
    upstream = _upstream(tmp_path, copies=1)
    folder = tmp_path / "objects" / "box@0.043"
    write_rest_poses(folder, [], np.zeros(0), np.zeros(0))
    params = TrajectoriesParams(cameras=())
    stage = TrajectoriesStage()
    plans = stage.plan(upstream, params)
    ctx = stage_context("trajectories")
    stage.run(plans, upstream, params, ctx)
    listing = json.loads((ctx.out(plans[0]) / "episodes.json").read_text())
    assert listing["attempted"] == 0 and listing["infeasible"] == ["box@0.043#0"]
