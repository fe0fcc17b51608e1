"""Fit a few collision spheres per link that cover the link's collision surface.

Per link: sample the collision surface uniformly by area (fixed seed, about one sample per
square millimetre), then run k-means with farthest-point initialisation for k = 1, 2, ...
until every sphere (centre = cluster mean, radius = the covering distance of its cluster's
samples) is no larger than a target radius set by the link's cross-section: `1.1 x` half the
diagonal of its thinnest PCA extent `e3` and `min(e2, 1.2 e3)`. Long links get a chain of
spheres, flat ones (a palm) a grid, compact ones a single sphere. Radii grow by half the
sample spacing so that the surface between samples is covered too. Covering spheres stick
out of flat faces (by up to about half the link's thickness); `factory hands show --spheres`
prints them as a `collision_spheres:` block to edit. Deterministic, and cached in the user
cache keyed by a hash of the link's surface triangles and the fitting parameters.
"""

from __future__ import annotations

import hashlib
import logging
import os
import tempfile
import zipfile
from pathlib import Path

import numpy as np

from factory.hands.assets import cache_dir
from factory.hands.surface import LinkSurface, sample_surface, surface_area

logger = logging.getLogger(__name__)

FIT_VERSION = "2"
MIN_SAMPLES = 2000
MAX_SAMPLES = 20000
_SAMPLE_AREA = 1e-6  # m^2 of surface per sample
MAX_SPHERES = 16
_ITERATIONS = 25
_SLACK = 1.1
_FLAT = 1.2


def _kmeans(points: np.ndarray, k: int) -> tuple[np.ndarray, np.ndarray]:
    """Return (k, 3) centres and (n,) labels; farthest-point init from the centroid."""
    first = np.argmin(np.linalg.norm(points - points.mean(axis=0), axis=1))
    chosen = [first]
    dist = np.linalg.norm(points - points[first], axis=1)
    for _ in range(1, k):
        chosen.append(int(np.argmax(dist)))
        dist = np.minimum(dist, np.linalg.norm(points - points[chosen[-1]], axis=1))
    centres = points[chosen].copy()
    labels = np.zeros(len(points), dtype=np.int64)
    for _ in range(_ITERATIONS):
        labels = np.argmin(np.linalg.norm(points[:, None] - centres[None], axis=2), axis=1)
        for c in range(k):
            members = points[labels == c]
            if len(members):
                centres[c] = members.mean(axis=0)
    return centres, labels


def fit_link(points: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Cover surface samples of one link with few spheres.

    Args:
        points: (n, 3) surface samples in the link frame, m.

    Returns:
        `(centres (k, 3), radii (k,))`, m; every sample lies inside some sphere.
    """
    centred = points - points.mean(axis=0)
    axes = np.linalg.svd(centred, full_matrices=False)[2]
    extent = np.ptp(centred @ axes.T, axis=0)  # (3,) full lengths along the principal axes
    target = _SLACK * 0.5 * float(np.hypot(extent[2], min(extent[1], _FLAT * extent[2])))
    for k in range(1, MAX_SPHERES + 1):
        centres, labels = _kmeans(points, k)
        radii = np.array(
            [
                np.linalg.norm(points[labels == c] - centres[c], axis=1).max(initial=0.0)
                for c in range(k)
            ]
        )
        keep = radii > 0
        centres, radii = centres[keep], radii[keep]
        if radii.max() <= target:
            break
    return centres, radii


def _key(surface: LinkSurface) -> str:
    params = (
        f"{FIT_VERSION}:{MIN_SAMPLES}:{MAX_SAMPLES}:{_SAMPLE_AREA}:{MAX_SPHERES}:{_SLACK}:{_FLAT}"
    )
    digest = hashlib.sha256(params.encode())
    digest.update(np.ascontiguousarray(surface.vertices, dtype=np.float64).tobytes())
    digest.update(np.ascontiguousarray(surface.faces, dtype=np.int64).tobytes())
    return digest.hexdigest()


def _cached_fit(surface: LinkSurface, folder: Path) -> tuple[np.ndarray, np.ndarray]:
    path = folder / f"{_key(surface)}.npz"
    try:
        with np.load(path, allow_pickle=False) as data:
            return data["centres"], data["radii"]
    except (OSError, KeyError, ValueError, EOFError, zipfile.BadZipFile):
        logger.debug("no usable cached spheres at %s; fitting", path)
    area = surface_area(surface)
    count = int(np.clip(area / _SAMPLE_AREA, MIN_SAMPLES, MAX_SAMPLES))
    points = sample_surface(surface, count, np.random.default_rng(0))
    centres, radii = fit_link(points)
    radii = radii + 0.5 * np.sqrt(area / count)
    folder.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=folder, suffix=".npz")
    with os.fdopen(fd, "wb") as handle:
        np.savez(handle, centres=centres, radii=radii)
    os.replace(tmp, path)
    return centres, radii


def fit_spheres(
    surfaces: dict[int, LinkSurface], bodies: list[int]
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Fit (or load from the cache) collision spheres for the given links.

    Args:
        surfaces: body id -> collision surface in the link frame.
        bodies: body ids to fit; those without a surface get no spheres.

    Returns:
        `(bodyid (n,), centre (n, 3), radius (n,))`, m, in body-id order.
    """
    folder = cache_dir() / "spheres"
    ids, centres, radii = [], [], []
    for bodyid in sorted(bodies):
        if bodyid not in surfaces:
            continue
        c, r = _cached_fit(surfaces[bodyid], folder)
        ids += [bodyid] * len(r)
        centres.append(c)
        radii.append(r)
    if not ids:
        return np.zeros(0, dtype=np.int32), np.zeros((0, 3)), np.zeros(0)
    return np.array(ids, dtype=np.int32), np.concatenate(centres), np.concatenate(radii)


def coverage(
    surface: LinkSurface,
    centres: np.ndarray,
    radii: np.ndarray,
    rng: np.random.Generator,
    count: int = 4000,
) -> float:
    """Return the largest distance (m) by which fresh surface samples lie outside all spheres.

    Zero means the spheres cover every sample; `check` compares this with a tolerance.
    """
    if len(radii) == 0:
        return float("inf")
    points = sample_surface(surface, count, rng)
    gap = np.linalg.norm(points[:, None] - centres[None], axis=2) - radii[None]
    return float(max(gap.min(axis=1).max(), 0.0))
