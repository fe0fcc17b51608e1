"""The `grasps.npz` artifact: arrays of a synthesis result, written byte-reproducibly.

Keys (DESIGN.md artifact table): `pregrasp`, `grasp`, `squeeze` (B, 7+n) qpos;
`joint_names` (n,); `energy_<term>` (B,) for `ENERGY_TERMS`; `contact_pos`,
`contact_normal` (B, m, 3); `qp_force` (B, 6, m, 3); `seed_index` (B,).
`np.savez` stamps every member with the current time; `write_npz` gives every member a
fixed date and sorts the keys, so equal results give equal files.
"""

from __future__ import annotations

import io
import zipfile
from pathlib import Path

import numpy as np

from factory.grasp.types import GraspResult

GRASPS_NPZ = "grasps.npz"
ENERGY_TERMS = ("fc", "qp", "dist", "pen", "spen")


def grasp_arrays(result: GraspResult, joint_names: tuple[str, ...]) -> dict[str, np.ndarray]:
    """Return the `grasps.npz` arrays of one shard's result."""
    arrays = {
        "pregrasp": result.pregrasp,
        "grasp": result.grasp,
        "squeeze": result.squeeze,
        "joint_names": np.array(joint_names),
        "contact_pos": result.contact_pos,
        "contact_normal": result.contact_normal,
        "qp_force": result.qp_force,
        "seed_index": result.seed_index,
    }
    return arrays | {f"energy_{term}": result.energy[term] for term in ENERGY_TERMS}


def empty_arrays(nq: int, ncontact: int, joint_names: tuple[str, ...]) -> dict[str, np.ndarray]:
    """Return the `grasps.npz` arrays of a shard with no grasps (a rejected object)."""
    empty = GraspResult(
        pregrasp=np.zeros((0, nq)),
        grasp=np.zeros((0, nq)),
        squeeze=np.zeros((0, nq)),
        energy={term: np.zeros(0) for term in ENERGY_TERMS},
        contact_pos=np.zeros((0, ncontact, 3)),
        contact_normal=np.zeros((0, ncontact, 3)),
        qp_force=np.zeros((0, 6, ncontact, 3)),
        seed_index=np.zeros(0, np.int64),
    )
    return grasp_arrays(empty, joint_names)


def write_npz(path: Path, arrays: dict[str, np.ndarray]) -> None:
    """Write an uncompressed `.npz` whose bytes depend only on the arrays."""
    with zipfile.ZipFile(path, "w", compression=zipfile.ZIP_STORED) as archive:
        for key, value in sorted(arrays.items()):
            buffer = io.BytesIO()
            np.lib.format.write_array(buffer, np.ascontiguousarray(value), allow_pickle=False)
            archive.writestr(
                zipfile.ZipInfo(f"{key}.npy", date_time=(1980, 1, 1, 0, 0, 0)), buffer.getvalue()
            )
