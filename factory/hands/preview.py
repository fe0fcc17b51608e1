"""Render a hand pack with MuJoCo offscreen, for `factory hands check`.

The image shows the hand at its initial pose, its collision spheres (translucent blue), contact points (red), keypoints (green) and the palm frame (approach axis
yellow, thumb axis magenta), seen from the palm side and from the thumb side.

Offscreen rendering needs `MUJOCO_GL=osmesa` (or `egl`) set before `mujoco` is first imported.
"""

from __future__ import annotations

import logging
import math
import os
from pathlib import Path

import mujoco
import numpy as np

from factory.errors import FactoryError
from factory.hands.mjcf import hand_spec
from factory.hands.types import HandPack

logger = logging.getLogger(__name__)

_SPHERE_RGBA = (0.2, 0.45, 1.0, 0.12)
_CONTACT_RGBA = (1.0, 0.1, 0.1, 1.0)
_KEYPOINT_RGBA = (0.1, 0.9, 0.2, 1.0)
_APPROACH_RGBA = (1.0, 0.85, 0.1, 1.0)
_THUMB_RGBA = (0.9, 0.2, 0.9, 1.0)
_MARKER_RADIUS = 0.003


def _add_geom(scene: mujoco.MjvScene, geom_type: int, size, pos, mat, rgba) -> None:
    if scene.ngeom >= scene.maxgeom:
        return
    mujoco.mjv_initGeom(
        scene.geoms[scene.ngeom],
        geom_type,
        np.asarray(size, dtype=np.float64),
        np.asarray(pos, dtype=np.float64),
        np.asarray(mat, dtype=np.float64).flatten(),
        np.asarray(rgba, dtype=np.float32),
    )
    scene.ngeom += 1


def _add_arrow(scene: mujoco.MjvScene, start: np.ndarray, end: np.ndarray, rgba) -> None:
    if scene.ngeom >= scene.maxgeom:
        return
    geom = scene.geoms[scene.ngeom]
    mujoco.mjv_initGeom(
        geom,
        mujoco.mjtGeom.mjGEOM_ARROW,
        np.zeros(3),
        np.zeros(3),
        np.eye(3).flatten(),
        np.asarray(rgba, dtype=np.float32),
    )
    mujoco.mjv_connector(geom, mujoco.mjtGeom.mjGEOM_ARROW, 0.002, start, end)
    scene.ngeom += 1


def _world(d: mujoco.MjData, bodyid: int, local: np.ndarray) -> np.ndarray:
    return d.xpos[bodyid + 1] + d.xmat[bodyid + 1].reshape(3, 3) @ local


def _overlay(scene: mujoco.MjvScene, pack: HandPack, d: mujoco.MjData) -> None:
    model = pack.model
    for bodyid, pos, radius in zip(
        model.sphere_bodyid, model.sphere_pos, model.sphere_radius, strict=True
    ):
        centre = _world(d, int(bodyid), pos)
        _add_geom(
            scene, mujoco.mjtGeom.mjGEOM_SPHERE, [radius, 0, 0], centre, np.eye(3), _SPHERE_RGBA
        )
    for bodyid, pos in zip(model.contact_bodyid, model.contact_pos, strict=True):
        _add_geom(
            scene,
            mujoco.mjtGeom.mjGEOM_SPHERE,
            [_MARKER_RADIUS, 0, 0],
            _world(d, int(bodyid), pos),
            np.eye(3),
            _CONTACT_RGBA,
        )
    for index in np.flatnonzero(model.keypoint_valid):
        point = _world(d, int(model.keypoint_bodyid[index]), model.keypoint_pos[index])
        _add_geom(
            scene,
            mujoco.mjtGeom.mjGEOM_SPHERE,
            [0.6 * _MARKER_RADIUS, 0, 0],
            point,
            np.eye(3),
            _KEYPOINT_RGBA,
        )
    palm = _world(d, model.palm_bodyid, model.palm_pos)
    rot = d.xmat[model.palm_bodyid + 1].reshape(3, 3)
    _add_arrow(scene, palm, palm + 0.05 * rot @ model.palm_approach, _APPROACH_RGBA)
    _add_arrow(scene, palm, palm + 0.04 * rot @ model.palm_thumb, _THUMB_RGBA)


def _camera(lookat: np.ndarray, towards: np.ndarray, distance: float) -> mujoco.MjvCamera:
    """Return a free camera at `lookat + distance * towards` looking at `lookat`."""
    camera = mujoco.MjvCamera()
    camera.type = mujoco.mjtCamera.mjCAMERA_FREE
    camera.lookat[:] = lookat
    camera.distance = distance
    forward = -towards / np.linalg.norm(towards)
    camera.azimuth = math.degrees(math.atan2(forward[1], forward[0]))
    camera.elevation = math.degrees(math.asin(np.clip(forward[2], -0.97, 0.97)))
    return camera


def render_preview(pack: HandPack, width: int = 640, height: int = 480) -> np.ndarray:
    """Render the palm-side and thumb-side views of a pack side by side.

    Args:
        pack: the pack.
        width: width of each view, pixels.
        height: height, pixels.

    Returns:
        (height, 2 width, 3) uint8 RGB image.

    Raises:
        FactoryError: no offscreen OpenGL context (MUJOCO_GL unset or its library missing).
    """
    m = hand_spec(pack).compile()
    m.vis.global_.offwidth = max(m.vis.global_.offwidth, width)
    m.vis.global_.offheight = max(m.vis.global_.offheight, height)
    m.vis.headlight.ambient[:] = 0.6
    m.vis.headlight.diffuse[:] = 0.8
    d = mujoco.MjData(m)
    d.qpos[:] = pack.model.init_qpos
    mujoco.mj_forward(m, d)
    model = pack.model
    lookat = d.xpos[1:].mean(axis=0)
    extent = float(np.linalg.norm(d.xpos[1:] - lookat, axis=1).max()) + 0.05
    rot = d.xmat[model.palm_bodyid + 1].reshape(3, 3)
    approach, thumb = rot @ model.palm_approach, rot @ model.palm_thumb
    option = mujoco.MjvOption()
    option.geomgroup[:] = 1  # show visual and collision groups
    views = []
    try:
        renderer = mujoco.Renderer(m, height, width)
    except mujoco.FatalError as exc:
        backend = os.environ.get("MUJOCO_GL", "")
        raise FactoryError(
            f"offscreen rendering failed with MUJOCO_GL={backend!r} ({str(exc).splitlines()[0]}); "
            "set MUJOCO_GL=osmesa or egl before the process imports mujoco"
        ) from exc
    try:
        for towards in (approach + 0.35 * thumb, thumb + 0.35 * approach):
            renderer.update_scene(d, _camera(lookat, towards, 2.2 * extent), option)
            _overlay(renderer.scene, pack, d)
            views.append(renderer.render())
    finally:
        renderer.close()
    return np.concatenate(views, axis=1)


def write_preview(pack: HandPack, path: Path) -> Path:
    """Render the preview and write it as a PNG; return the path."""
    from matplotlib import image

    path.parent.mkdir(parents=True, exist_ok=True)
    image.imsave(path, render_preview(pack))
    logger.debug("wrote preview of %s to %s", pack.name, path)
    return path
