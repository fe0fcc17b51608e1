"""Grasp-level export: validated grasps with their metrics, compact and exact enough."""

from __future__ import annotations

import numpy as np
import pytest

from factory.dataset.grasp_export import GraspShard, collect
from factory.errors import InputError
from factory.npzio import write_npz


def _shards(run_dir):
    return [
        GraspShard(
            s, run_dir / "grasps" / s / "grasps.npz", run_dir / "validate" / s / "validation.npz"
        )
        for s in ("ball@0.060", "block@0.080")
    ]


def test_only_validated_grasps_with_aligned_metrics(run_dir):
    out = collect(_shards(run_dir))
    with (
        np.load(run_dir / "grasps" / "ball@0.060" / "grasps.npz") as g,
        np.load(run_dir / "validate" / "ball@0.060" / "validation.npz") as v,
    ):
        ok = np.flatnonzero(v["success"])
        n = len(ok)
        assert list(out["grasp_id"][:n]) == [f"ball@0.060#{i}" for i in ok]
        np.testing.assert_allclose(out["grasp"][:n], g["grasp"][ok], rtol=1e-6, atol=1e-7)
        np.testing.assert_allclose(out["penetration"][:n], v["penetration"][ok], rtol=1e-6)
        np.testing.assert_allclose(out["energy_fc"][:n], g["energy_fc"][ok], rtol=1e-6)
        np.testing.assert_array_equal(out["contact_count"][:n], v["contact_count"][ok])
    assert out["success"].all()
    assert set(out["object_id"]) == {"ball", "block"}
    assert out["grasp"].dtype == np.float32 and out["joint_names"][0] == "if_mcp"


def test_include_failed_keeps_every_grasp(run_dir):
    out = collect(_shards(run_dir), include_failed=True)
    assert len(out["grasp_id"]) == 12 and not out["success"].all()


def test_written_file_loads_without_pickle_and_is_reproducible(run_dir, tmp_path):
    arrays = collect(_shards(run_dir))
    write_npz(tmp_path / "a.npz", arrays, compress=True)
    write_npz(tmp_path / "b.npz", arrays, compress=True)
    assert (tmp_path / "a.npz").read_bytes() == (tmp_path / "b.npz").read_bytes()
    with np.load(tmp_path / "a.npz", allow_pickle=False) as npz:
        assert sorted(npz.files) == sorted(arrays)
        np.testing.assert_array_equal(npz["grasp_id"], arrays["grasp_id"])


def test_mismatched_validation_is_an_error(run_dir, tmp_path):
    path = tmp_path / "validation.npz"
    np.savez(path, success=np.ones(3, bool))
    shard = GraspShard("ball@0.060", run_dir / "grasps" / "ball@0.060" / "grasps.npz", path)
    with pytest.raises(InputError) as err:
        collect([shard])
    assert str(err.value) == f"{path}: success has 3 entries (expected 6, one per grasp)"
