"""Read the DexGraspBench conformance fixture and validate its grasps under our preset.

The fixture (`tests/artifacts/conformance/dexgraspbench/`, README there) holds the peer
evaluator's inputs and verdicts per grasp. Its inputs are mapped back to our qpos through
the inverse of the export mapping (the pack's `export`), its objects are scaled as the peer
scales them, their convex pieces in the order the peer reads them, and the grasps are
validated object by object.
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path

import numpy as np

FIXTURE = Path(__file__).parents[1] / "artifacts" / "conformance" / "dexgraspbench"


@dataclass(frozen=True)
class Comparison:
    """Ours and the peer's outcome per grasp, in fixture order.

    Attributes:
        hand: hand name.
        ids: (n,) `<object>#<grasp index>`.
        peer_success, ours_success: (n,) verdicts.
        peer_delta_pos, ours_delta_pos: (n,) object translation of the block where the
            peer stopped (the last block of +z for a success), m.
        peer_delta_angle, ours_delta_angle: (n,) its rotation, degrees.
        ours_fail_reason: (n,) our `FailReason` codes.
    """

    hand: str
    ids: np.ndarray
    peer_success: np.ndarray
    ours_success: np.ndarray
    peer_delta_pos: np.ndarray
    ours_delta_pos: np.ndarray
    peer_delta_angle: np.ndarray
    ours_delta_angle: np.ndarray
    ours_fail_reason: np.ndarray

    @property
    def agreement(self) -> float:
        """Fraction of grasps with the same verdict."""
        return float(np.mean(self.peer_success == self.ours_success))


def _write_scaled(src: Path, dst: Path, scale: float) -> None:
    lines = []
    for line in src.read_text().splitlines():
        if line.startswith("v "):
            x, y, z = (float(v) * scale for v in line.split()[1:4])
            line = f"v {x!r} {y!r} {z!r}"
        lines.append(line)
    dst.write_text("\n".join(lines) + "\n")


def peer_piece_files(name: str) -> list[Path]:
    """Return a fixture object's convex pieces in the order the peer's scene added them.

    The peer's `_add_object` walks `os.listdir` of `urdf/meshes` unsorted, so its file
    system decided the order of the object's geoms, hence of its contacts, which the
    noslip solver (two Gauss-Seidel sweeps) visits in turn: with the pieces sorted instead,
    Shadow banana #1 holds at 13.7 degrees where the peer reads 16.3 and fails it. The
    fixture's `piece_order.json` records that order (the one that reproduces every peer
    displacement to 4 um), so no file system here decides it.
    """
    order = json.loads((FIXTURE / "piece_order.json").read_text())[name]
    return [FIXTURE / "objects" / name / "urdf" / "meshes" / f for f in order]


def scaled_object(name: str, scale: float, work: Path):
    """Return a fixture object scaled as the peer scales it, its pieces written under `work`.

    The pieces keep the peer's order (`peer_piece_files`).
    """
    from factory.sim import SimObject

    folder = work / f"{name}@{scale:.3f}"
    folder.mkdir(parents=True, exist_ok=True)
    pieces = []
    for src in peer_piece_files(name):
        dst = folder / src.name
        if not dst.exists():
            _write_scaled(src, dst, scale)
        pieces.append(dst)
    return SimObject(id=name, scale=scale, pieces=tuple(pieces))


def compare(
    hand_name: str,
    work: Path,
    per_object: int | None = None,
    objects: tuple[str, ...] | None = None,
    preset: str = "dexgraspbench",
    nthread: int | None = None,
) -> Comparison:
    """Validate the fixture's grasps of one hand under a preset and pair the verdicts.

    Args:
        hand_name: `leap`, `shadow` or `allegro`.
        work: a folder for the scaled object pieces.
        per_object: keep only the first this many grasps of each object (all: None).
        objects: keep only these objects (all: None).
        preset: our validation preset.
        nthread: CPU threads of the rollout (default: all cores).

    Returns:
        The grasp-by-grasp comparison.

    """
    from factory.hands import load_hand
    from factory.sim import GraspSet, get_preset, sim_hand, validate
    from factory.sim.dexgraspbench_export import from_export_qpos

    pack = load_hand(hand_name)
    hand = sim_hand(pack)
    offset = (
        np.array(pack.spec.export.root_offset.pos),
        np.array(pack.spec.export.root_offset.quat),
    )
    order = tuple(pack.spec.export.joint_order) or hand.joint_names
    records = json.loads((FIXTURE / f"{hand_name}.json").read_text())["grasps"]
    groups: dict[tuple[str, float], list[dict]] = {}
    for rec in records:
        groups.setdefault((rec["object"], float(rec["scale"])), []).append(rec)
    jobs, kept = [], []
    for (name, scale), recs in groups.items():
        if objects is not None and name not in objects:
            continue
        recs = recs[:per_object] if per_object else recs
        poses = {
            key: from_export_qpos(
                np.array([r[f"{key}_qpos"] for r in recs]), hand.joint_names, order, offset
            )
            for key in ("pregrasp", "grasp", "squeeze")
        }
        grasps = GraspSet(**poses, joint_names=hand.joint_names)
        jobs.append((scaled_object(name, scale, work), grasps))
        kept.extend(recs)
    results = validate(hand, jobs, get_preset(preset), nthread=nthread)
    success = np.concatenate([v.success for v in results])
    dpos = np.concatenate([_stop_value(v.delta_pos) for v in results])
    dang = np.concatenate([_stop_value(v.delta_angle_deg) for v in results])
    return Comparison(
        hand=hand_name,
        ids=np.array([f"{r['object']}#{r['grasp_index']}" for r in kept]),
        peer_success=np.array([bool(r["peer_succ_flag"]) for r in kept]),
        ours_success=success,
        peer_delta_pos=np.array([r["peer_delta_pos"] for r in kept], float),
        ours_delta_pos=dpos,
        peer_delta_angle=np.array([r["peer_delta_angle"] for r in kept], float),
        ours_delta_angle=dang,
        ours_fail_reason=np.concatenate([v.fail_reason for v in results]),
    )


def _stop_value(per_dir: np.ndarray) -> np.ndarray:
    """(n, 6) per-direction values -> the value of the last direction run (where the peer stopped)."""
    ran = np.isfinite(per_dir)
    last = np.where(ran.any(axis=1), ran.shape[1] - 1 - np.argmax(ran[:, ::-1], axis=1), 0)
    return per_dir[np.arange(len(per_dir)), last]
