"""Grasp-level export: every validated grasp with its metrics, in one compact `.npz`.

Reads each shard's `grasps.npz` and `validation.npz` (DESIGN.md layout) and keeps the
grasps whose validation succeeded (or all of them, with `include_failed`). Poses are
stored as float32 (about 0.1 µm and 1e-7 rad of resolution at hand scale), metrics as
float32, ids as fixed-width unicode; nothing needs pickle to load.

Keys (G grasps, n joints, nfinger fingers):
    grasp_id (G,) str `<shard>#<index>`; object_id (G,) str; scale (G,) m;
    pregrasp, grasp, squeeze (G, 7 + n) m and rad; joint_names (n,) str;
    energy_<term> (G,); success (G,) bool; penetration, self_penetration (G,) m;
    contact_dist (G, nfinger) m; contact_count (G,) int; fail_reason (G,) int code.
"""

from __future__ import annotations

import logging
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from factory.errors import InputError

logger = logging.getLogger(__name__)

POSE_KEYS = ("pregrasp", "grasp", "squeeze")
METRIC_KEYS = (
    "success",
    "penetration",
    "self_penetration",
    "contact_dist",
    "contact_count",
    "fail_reason",
)


@dataclass(frozen=True)
class GraspShard:
    """Where one object shard's grasps and validation results are.

    Attributes:
        name: shard name `<object>@<scale>`.
        grasps: path of `grasps.npz`.
        validation: path of `validation.npz`.

    """

    name: str
    grasps: Path
    validation: Path


def _load(path: Path) -> dict[str, np.ndarray]:
    try:
        with np.load(path, allow_pickle=False) as npz:
            return {k: npz[k] for k in npz.files}
    except (OSError, ValueError) as exc:
        raise InputError(f"{path}: cannot read ({exc})") from None


def collect(shards: list[GraspShard], include_failed: bool = False) -> dict[str, np.ndarray]:
    """Gather the grasps of every shard into one set of arrays (see the module docstring).

    Raises:
        InputError: a file is unreadable, lacks a key, or shards disagree on joints.

    """
    parts: dict[str, list[np.ndarray]] = {}
    joint_names: np.ndarray | None = None
    for shard in shards:
        grasps, validation = _load(shard.grasps), _load(shard.validation)
        for path, record, keys in (
            (shard.grasps, grasps, (*POSE_KEYS, "joint_names")),
            (shard.validation, validation, ("success",)),
        ):
            missing = [k for k in keys if k not in record]
            if missing:
                raise InputError(f"{path}: missing keys {missing}")
        if joint_names is None:
            joint_names = grasps["joint_names"].astype(str)
        elif list(grasps["joint_names"]) != list(joint_names):
            raise InputError(f"{shard.grasps}: joint_names differ from the first shard's")
        count = len(grasps["grasp"])
        if len(validation["success"]) != count:
            raise InputError(
                f"{shard.validation}: success has {len(validation['success'])} entries "
                f"(expected {count}, one per grasp)"
            )
        keep = np.ones(count, bool) if include_failed else validation["success"].astype(bool)
        index = np.flatnonzero(keep)
        object_id, _, scale = shard.name.rpartition("@")
        columns = {
            "grasp_id": np.array([f"{shard.name}#{i}" for i in index], dtype=str),
            "object_id": np.full(len(index), object_id),
            "scale": np.full(len(index), float(scale), np.float32),
        }
        for key in POSE_KEYS:
            columns[key] = grasps[key][index].astype(np.float32)
        for key in sorted(k for k in grasps if k.startswith("energy_")):
            columns[key] = grasps[key][index].astype(np.float32)
        for key in METRIC_KEYS:
            if key in validation:
                value = validation[key][index]
                columns[key] = value.astype(np.float32) if value.dtype.kind == "f" else value
        for key, value in columns.items():
            parts.setdefault(key, []).append(value)
    out = {key: np.concatenate(values) for key, values in parts.items()}
    if joint_names is not None:
        out["joint_names"] = joint_names
    logger.debug(
        "grasp export: %d grasps from %d shards", len(out.get("grasp_id", ())), len(shards)
    )
    return out
