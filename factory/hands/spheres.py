"""Fit a few collision spheres per link that cover the link's collision surface.

A medial-axis fit. Per link: sample the collision surface uniformly by area (fixed seed),
find each sample's medial ball with the shrinking-ball rule (the largest ball tangent to the
surface at the sample, on its inner side, that holds no other sample), then pick balls
greedily, each grown by a margin `delta`, until they cover every sample. `delta` starts at
0.5 mm and grows by half until at most `MAX_SPHERES` balls suffice, so spheres stick out of
the link by about `delta` only (inscribed balls plus the margin), rather than by the link's
half-thickness as surface-centred spheres would. Radii finally grow by half the sample
spacing so the surface between samples is covered too. Deterministic, and cached in the user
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
from factory.hands.surface import LinkSurface, sample_surface, sample_surface_normals, surface_area

logger = logging.getLogger(__name__)

FIT_VERSION = "3"
NSAMPLE = 2000
"""Surface samples per link used for fitting."""
NCANDIDATE = 500
"""Medial balls considered per link (every `NSAMPLE / NCANDIDATE`-th sample's)."""
MAX_SPHERES = 10
"""Most spheres per link."""
_DELTA0 = 5e-4  # m, first margin tried
_GROWTH = 1.5
_CHUNK = 256


def medial_balls(points: np.ndarray, normals: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Return each sample's shrinking-ball medial ball: `(centres (n, 3), radii (n,))`, m.

    The ball tangent at `p` with centre `p - r n` (n the outward normal) holds sample `q` when
    `r > |p - q|^2 / (2 (q - p) . -n)`; the medial radius is the smallest such bound, capped at
    the link's half extent.
    """
    inward = -normals
    radii = np.empty(len(points))
    for start in range(0, len(points), _CHUNK):
        p, m = points[start : start + _CHUNK], inward[start : start + _CHUNK]
        diff = points[None] - p[:, None]  # (c, n, 3) q - p
        along = np.einsum("cnk,ck->cn", diff, m)
        square = np.einsum("cnk,cnk->cn", diff, diff)
        bound = np.full_like(along, np.inf)
        ahead = along > 1e-12
        bound[ahead] = square[ahead] / (2.0 * along[ahead])
        radii[start : start + _CHUNK] = bound.min(axis=1)
    radii = np.minimum(radii, 0.5 * float(np.ptp(points, axis=0).max()))
    return points + inward * radii[:, None], radii


def _greedy_cover(excess: np.ndarray, delta: float) -> list[int] | None:
    """Pick candidate balls (rows) covering every sample (column) within `delta`, or None."""
    cover = (excess <= delta).astype(np.float32)
    uncovered = np.ones(excess.shape[1], dtype=np.float32)
    chosen: list[int] = []
    while uncovered.any():
        if len(chosen) == MAX_SPHERES:
            return None
        gain = cover @ uncovered
        best = int(np.argmax(gain))
        if gain[best] == 0:
            return None
        chosen.append(best)
        uncovered[cover[best] > 0] = 0.0
    return chosen


def fit_link(points: np.ndarray, normals: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Cover surface samples of one link with at most `MAX_SPHERES` near-inscribed spheres.

    Args:
        points: (n, 3) surface samples in the link frame, m.
        normals: (n, 3) outward unit normals at the samples.

    Returns:
        `(centres (k, 3), radii (k,))`, m; every sample lies inside some sphere.
    """
    centres, radii = medial_balls(points, normals)
    stride = max(1, len(points) // NCANDIDATE)
    centres, radii = centres[::stride], radii[::stride]
    dist = np.linalg.norm(centres[:, None] - points[None], axis=2)  # (ncandidate, n)
    excess = dist - radii[:, None]
    delta = _DELTA0
    chosen = _greedy_cover(excess, delta)
    while chosen is None:
        delta *= _GROWTH
        chosen = _greedy_cover(excess, delta)
    owner = np.argmin(excess[chosen], axis=0)  # each sample goes to the ball it fits best
    fitted = np.array([dist[c][owner == i].max(initial=0.0) for i, c in enumerate(chosen)])
    keep = fitted > 0
    return centres[chosen][keep], fitted[keep]


def _key(surface: LinkSurface) -> str:
    params = f"{FIT_VERSION}:{NSAMPLE}:{NCANDIDATE}:{MAX_SPHERES}:{_DELTA0}:{_GROWTH}"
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
    points, normals = sample_surface_normals(surface, NSAMPLE, np.random.default_rng(0))
    centres, radii = fit_link(points, normals)
    radii = radii + 0.5 * np.sqrt(surface_area(surface) / NSAMPLE)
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
