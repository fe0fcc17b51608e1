import time

import numpy as np

from factory.grasp.io import ENERGY_TERMS, empty_arrays
from factory.npzio import write_npz


def test_npz_bytes_depend_only_on_the_arrays(tmp_path):
    arrays = {"grasp": np.arange(6.0).reshape(2, 3), "joint_names": np.array(["a", "b"])}
    write_npz(tmp_path / "a.npz", arrays)
    time.sleep(2.1)  # zip timestamps have a 2 s resolution
    write_npz(tmp_path / "b.npz", dict(reversed(arrays.items())))
    assert (tmp_path / "a.npz").read_bytes() == (tmp_path / "b.npz").read_bytes()
    with np.load(tmp_path / "a.npz", allow_pickle=False) as z:
        np.testing.assert_array_equal(z["grasp"], arrays["grasp"])
        assert z["joint_names"].tolist() == ["a", "b"]


def test_empty_arrays_keep_the_artifact_shapes():
    a = empty_arrays(23, 4, tuple(f"j{k}" for k in range(16)))
    assert a["grasp"].shape == (0, 23) and a["qp_force"].shape == (0, 6, 4, 3)
    assert {f"energy_{t}" for t in ENERGY_TERMS} <= set(a)
    assert len(a["joint_names"]) == 16
