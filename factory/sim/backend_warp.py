"""MuJoCo Warp backend: every grasp x direction of an object as one batch of worlds.

The approach (pre-grasp -> grasp -> squeeze) does not depend on the direction, so it
runs once per grasp in `ngrasp` worlds; its final state (qpos, qvel, actuator state,
controls, mocap and the solver warm start) is then copied into `6 x ngrasp` worlds, which
is the state each of the peer's per-direction resets would have reached, and the six
holds run side by side (world `6 g + k` is grasp g, direction k). After each hold block
the object poses come back to the host for the displacement test; the batch stops as
soon as every world has failed. On CUDA each block of steps is a captured graph.

Contact and constraint buffers are sized from the scene: the contacts C MuJoCo finds at
the grasp and squeeze poses (the deepest configurations of the schedule) with headroom,
and four constraint rows per contact (elliptic cone, condim 4) plus the weld, joint
friction and limit rows. An overflow is reported with the sizes to raise.
"""

from __future__ import annotations

import logging

import numpy as np

from factory.sim.backend_mujoco import empty_result, record_direction
from factory.sim.protocol import displacement
from factory.sim.scene import initial_qpos
from factory.sim.types import DIRECTIONS, NDIR, HoldResult, Protocol, Scene, Schedule

logger = logging.getLogger(__name__)

_CONTACT_HEADROOM = 2.0
_MIN_NCONMAX = 16


def buffer_sizes(scene: Scene, schedule: Schedule, squeeze_qpos: np.ndarray) -> tuple[int, int]:
    """Return (nconmax, njmax) per world for this object's grasps.

    Args:
        scene: the simulation scene.
        schedule: the grasps' schedule (its initial state gives the object pose).
        squeeze_qpos: (ngrasp, nq_hand) squeeze hand poses (the deepest targets).

    Returns:
        Contacts per world (pooled across worlds by MJWarp) and constraint rows per world.

    """
    import mujoco

    m = scene.model
    d = mujoco.MjData(m)
    qpos = initial_qpos(scene, squeeze_qpos, schedule.object_pose0)
    most = 0
    for row in qpos:
        d.qpos[:] = row
        mujoco.mj_kinematics(m, d)
        mujoco.mj_collision(m, d)
        most = max(most, d.ncon)
    nconmax = max(_MIN_NCONMAX, int(np.ceil(_CONTACT_HEADROOM * most)))
    rows_per_contact = int(m.geom_condim.max())
    njmax = (
        rows_per_contact * nconmax
        + 6 * m.neq
        + int(np.count_nonzero(m.dof_frictionloss))
        + int(np.count_nonzero(m.jnt_limited))
    )
    return nconmax, njmax


class _Stepper:
    """Advance a Data by `n` steps; on CUDA through a captured graph per `n`."""

    def __init__(self, m, d, device: str):
        import warp as wp

        self.m, self.d = m, d
        self.cuda = wp.get_device(device).is_cuda
        self.graphs: dict[int, object] = {}

    def __call__(self, n: int) -> None:
        import mujoco_warp as mjw
        import warp as wp

        if not self.cuda:
            for _ in range(n):
                mjw.step(self.m, self.d)
            return
        if n not in self.graphs:
            with wp.ScopedCapture() as capture:
                for _ in range(n):
                    mjw.step(self.m, self.d)
            self.graphs[n] = capture.graph
        wp.capture_launch(self.graphs[n])


def _check_overflow(d, naconmax: int, njmax: int, what: str) -> None:
    nacon = int(d.nacon.numpy()[0])
    nefc = int(d.nefc.numpy().max())
    if nacon > naconmax or nefc > njmax:
        logger.warning(
            "%s: mujoco_warp buffers overflowed (contacts %d > %d or constraint rows %d > %d); "
            "results may differ from MuJoCo C",
            what,
            nacon,
            naconmax,
            nefc,
            njmax,
        )


def simulate(
    scene: Scene,
    schedule: Schedule,
    squeeze_qpos: np.ndarray,
    protocol: Protocol,
    device: str = "cpu",
) -> HoldResult:
    """Run the six-direction test of one object's grasps as batched MJWarp worlds.

    Args:
        scene: the compiled simulation scene.
        schedule: the grasps' drive targets.
        squeeze_qpos: (ngrasp, nq_hand) squeeze poses (buffer sizing).
        protocol: the preset.
        device: Warp device (`cpu`, `cuda`, `cuda:N`).

    Returns:
        Per grasp and direction: held, fail reason, displacement where it stopped.

    """
    import mujoco_warp as mjw
    import warp as wp

    mjm = scene.model
    ngrasp = schedule.qpos0.shape[0]
    res = empty_result(ngrasp)
    if ngrasp == 0:
        return HoldResult(**res)
    nconmax, njmax = buffer_sizes(scene, schedule, squeeze_qpos)
    nworld = NDIR * ngrasp
    obj = slice(scene.object_qposadr, scene.object_qposadr + 7)
    with wp.ScopedDevice(device):
        m = mjw.put_model(mjm)
        # Approach: one world per grasp.
        da = mjw.make_data(mjm, nworld=ngrasp, nconmax=nconmax, njmax=njmax)
        da.qpos.assign(schedule.qpos0)
        da.ctrl.assign(schedule.ctrl0)
        step = _Stepper(m, da, device)
        for k in range(schedule.ctrl.shape[1]):
            da.mocap_pos.assign(schedule.mocap_pos[:, k][:, None, :])
            da.mocap_quat.assign(schedule.mocap_quat[:, k][:, None, :])
            da.ctrl.assign(schedule.ctrl[:, k])
            step(protocol.approach_substeps)
        _check_overflow(da, ngrasp * nconmax, njmax, "approach")
        # Hold: six worlds per grasp, each starting from the approach's final state.
        dh = mjw.make_data(mjm, nworld=nworld, nconmax=nconmax, njmax=njmax)
        for name in (
            "qpos",
            "qvel",
            "act",
            "ctrl",
            "mocap_pos",
            "mocap_quat",
            "qacc_warmstart",
            "time",
        ):
            src = getattr(da, name).numpy()
            getattr(dh, name).assign(np.repeat(src, NDIR, axis=0))
        xfrc = np.zeros((nworld, mjm.nbody, 6))
        xfrc[:, scene.object_bodyid, :3] = np.tile(protocol.force * DIRECTIONS, (ngrasp, 1))
        dh.xfrc_applied.assign(xfrc)
        step = _Stepper(m, dh, device)
        dpos = np.full((nworld, protocol.hold_blocks), np.nan)
        dang = np.full((nworld, protocol.hold_blocks), np.nan)
        alive = np.ones(nworld, dtype=bool)
        failed = np.zeros(nworld, dtype=bool)
        later = np.tile(np.arange(NDIR), ngrasp)  # (nworld,) direction index of each world
        for block in range(protocol.hold_blocks):
            step(protocol.hold_substeps)
            pose = dh.qpos.numpy()[:, obj]
            p, a = displacement(schedule.object_pose0, pose, protocol.angle_check)
            dpos[alive, block], dang[alive, block] = p[alive], a[alive]
            failed |= alive & ~((p < protocol.max_displacement) & (a < protocol.max_angle_deg))
            alive &= ~failed
            if protocol.early_stop:
                # The peer runs directions in order and stops at the first failure: a world
                # is still needed only while no earlier direction of its grasp has failed.
                first = np.where(
                    failed.reshape(ngrasp, NDIR).any(axis=1),
                    failed.reshape(ngrasp, NDIR).argmax(axis=1),
                    NDIR,
                )
                alive &= later < np.repeat(first, NDIR)
            if not alive.any():
                break
        _check_overflow(dh, nworld * nconmax, njmax, "hold")
    rows = np.arange(ngrasp)
    dpos = dpos.reshape(ngrasp, NDIR, -1)
    dang = dang.reshape(ngrasp, NDIR, -1)
    for direction in range(NDIR):
        record_direction(res, rows, direction, dpos[:, direction], dang[:, direction], protocol)
    if protocol.early_stop:
        _mask_after_first_failure(res)
    return HoldResult(**res)


def _mask_after_first_failure(res: dict[str, np.ndarray]) -> None:
    """Report directions after a grasp's first failure as not run, as the C backend does."""
    held = res["success_dir"]
    ran = np.concatenate(
        [np.ones((held.shape[0], 1), bool), np.cumprod(held, axis=1)[:, :-1].astype(bool)], axis=1
    )
    res["success_dir"] &= ran
    res["delta_pos"][~ran] = np.nan
    res["delta_angle_deg"][~ran] = np.nan


def simulate_many(
    jobs: list[tuple[Scene, Schedule, np.ndarray]], protocol: Protocol, device: str = "cpu"
) -> list[HoldResult]:
    """Run `simulate` for each (scene, schedule, squeeze poses) job, one batch per object."""
    return [
        simulate(scene, schedule, squeeze, protocol, device=device)
        for scene, schedule, squeeze in jobs
    ]
