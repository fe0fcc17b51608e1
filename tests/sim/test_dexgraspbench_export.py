import json

import numpy as np
import pytest
import trimesh

from factory.sim import GraspSet
from factory.sim.dexgraspbench_export import to_export_qpos, write_grasps, write_object_folder


def test_export_qpos_reorders_joints_and_moves_root():
    q = np.array([[0.1, 0.2, 0.3, 1.0, 0, 0, 0, 10.0, 20.0]])
    out = to_export_qpos(
        q, ("a", "b"), ("b", "a"), (np.array([0.0, 0.0, 0.5]), np.array([0.0, 1.0, 0, 0]))
    )
    assert np.allclose(out[0, :3], [0.1, 0.2, 0.8]) and np.allclose(out[0, 3:7], [0, 1, 0, 0])
    assert out[0, 7:].tolist() == [20.0, 10.0]


def test_export_layout_and_dicts(tmp_path):
    """The files are written for the peer's evaluator; the test unpickles one only because
    it wrote it itself a line above (the factory never reads them back)."""
    scale = 0.08
    box = trimesh.creation.box((scale, scale, scale))
    folder = write_object_folder(
        tmp_path,
        "cube",
        scale,
        [(box.vertices, box.faces)],
        (box.vertices, box.faces),
        float(box.volume),
    )
    piece = trimesh.load(folder / "urdf/meshes/convex_piece_000.obj", force="mesh")
    assert np.allclose(piece.extents, 1.0)  # unit scale: the peer multiplies by obj_scale
    info = json.loads((folder / "info/simplified.json").read_text())
    assert info["mass"] / (info["density"] * info["scale"] ** 3) * scale**3 == pytest.approx(
        box.volume
    )
    q = np.zeros((2, 9))
    q[:, 3] = 1.0
    grasps = GraspSet(pregrasp=q, grasp=q + 0.1, squeeze=q + 0.2, joint_names=("a", "b"))
    files = write_grasps(
        tmp_path, folder, "cube", scale, grasps, (), (np.zeros(3), np.array([1.0, 0, 0, 0]))
    )
    assert [f.relative_to(tmp_path).as_posix() for f in files] == [
        "graspdata/cube/scale080_pose000/0.npy",
        "graspdata/cube/scale080_pose000/1.npy",
    ]
    record = np.load(files[1], allow_pickle=True).item()  # our own file, see the docstring
    assert set(record) == {
        "obj_path",
        "obj_scale",
        "obj_pose",
        "pregrasp_qpos",
        "grasp_qpos",
        "squeeze_qpos",
    }
    assert record["obj_path"] == str(folder.resolve()) and record["obj_scale"] == scale
    assert np.allclose(record["grasp_qpos"], q[1] + 0.1)
