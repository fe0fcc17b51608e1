"""Procedural objects: primitives, containers, compound shapes and random blobs.

Each generator takes a `np.random.Generator` and returns a closed 2-manifold plus the
parameters it drew (sizes in arbitrary units: the objects stage normalises every mesh).
`CATALOGUE` fixes how many objects of each kind the committed set holds and in which
order; `generate_set(seed)` rebuilds that set exactly (`scripts/generate_objects.py`).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np

from factory.geometry.repair import to_manifold, to_trimesh
from factory.geometry.types import TriMesh

_SEGMENTS = 48  # around the axis of round shapes
Generator = Callable[[np.random.Generator], tuple[TriMesh, dict[str, Any]]]


@dataclass(frozen=True)
class ProceduralObject:
    """One generated object.

    Attributes:
        id: `<kind>_<NNN>`, numbered per kind.
        kind: generator name.
        params: the drawn parameters (JSON-ready floats).
        mesh: the closed surface.

    """

    id: str
    kind: str
    params: dict[str, Any]
    mesh: TriMesh


def _from_trimesh(mesh) -> TriMesh:
    """Return a trimesh mesh as a canonical manifold3d-checked TriMesh."""
    return to_trimesh(to_manifold(TriMesh(np.asarray(mesh.vertices), np.asarray(mesh.faces))))


def _round(values: dict[str, float]) -> dict[str, float]:
    return {k: round(float(v), 4) for k, v in values.items()}


def box(rng: np.random.Generator) -> tuple[TriMesh, dict[str, Any]]:
    """Return a box with random aspect ratios."""
    import trimesh

    p = _round({"x": rng.uniform(0.4, 1.0), "y": rng.uniform(0.4, 1.0), "z": rng.uniform(0.3, 1.0)})
    return _from_trimesh(trimesh.creation.box(extents=(p["x"], p["y"], p["z"]))), p


def cylinder(rng: np.random.Generator) -> tuple[TriMesh, dict[str, Any]]:
    """Return a cylinder along z."""
    import trimesh

    p = _round({"radius": rng.uniform(0.15, 0.5), "height": rng.uniform(0.5, 1.0)})
    mesh = trimesh.creation.cylinder(radius=p["radius"], height=p["height"], sections=_SEGMENTS)
    return _from_trimesh(mesh), p


def sphere(rng: np.random.Generator) -> tuple[TriMesh, dict[str, Any]]:
    """Return an ellipsoid (a sphere stretched by up to 30 % per axis)."""
    import trimesh

    p = _round({f"a{axis}": rng.uniform(0.7, 1.0) for axis in "xyz"})
    mesh = trimesh.creation.icosphere(subdivisions=3)
    mesh.apply_scale((p["ax"], p["ay"], p["az"]))
    return _from_trimesh(mesh), p


def capsule(rng: np.random.Generator) -> tuple[TriMesh, dict[str, Any]]:
    """Return a capsule along z."""
    import trimesh

    p = _round({"radius": rng.uniform(0.1, 0.3), "height": rng.uniform(0.3, 1.0)})
    mesh = trimesh.creation.capsule(height=p["height"], radius=p["radius"], count=(24, 24))
    return _from_trimesh(mesh), p


def torus(rng: np.random.Generator) -> tuple[TriMesh, dict[str, Any]]:
    """Return a torus around z."""
    import trimesh

    p = _round({"major_radius": 1.0, "minor_radius": rng.uniform(0.15, 0.4)})
    mesh = trimesh.creation.torus(p["major_radius"], p["minor_radius"], 48, 20)
    return _from_trimesh(mesh), p


def cone(rng: np.random.Generator) -> tuple[TriMesh, dict[str, Any]]:
    """Return a cone, or a truncated cone when `top_radius` > 0."""
    import manifold3d

    p = _round(
        {
            "radius": rng.uniform(0.25, 0.5),
            "top_radius": rng.uniform(0.05, 0.2) if rng.uniform() < 0.5 else 0.0,
            "height": rng.uniform(0.5, 1.0),
        }
    )
    solid = manifold3d.Manifold.cylinder(
        p["height"], p["radius"], p["top_radius"], _SEGMENTS, center=True
    )
    return to_trimesh(solid), p


def mug(rng: np.random.Generator) -> tuple[TriMesh, dict[str, Any]]:
    """Return an open cup with a ring handle on its side."""
    import manifold3d

    p = _round(
        {
            "radius": rng.uniform(0.3, 0.45),
            "height": rng.uniform(0.7, 1.0),
            "wall": rng.uniform(0.04, 0.07),
            "handle_radius": rng.uniform(0.18, 0.26),
            "handle_thickness": rng.uniform(0.04, 0.07),
        }
    )
    cup = manifold3d.Manifold.cylinder(p["height"], p["radius"], -1.0, _SEGMENTS)
    cavity = manifold3d.Manifold.cylinder(
        p["height"], p["radius"] - p["wall"], -1.0, _SEGMENTS
    ).translate((0.0, 0.0, p["wall"]))
    ring = manifold3d.Manifold.revolve(
        manifold3d.CrossSection.circle(p["handle_thickness"], 16).translate(
            (p["handle_radius"], 0.0)
        ),
        32,
    )  # a torus around z
    handle = ring.rotate((90.0, 0.0, 0.0)).translate(
        (p["radius"], 0.0, p["height"] / 2.0)
    )  # ring in the xz plane, centred on the wall
    return to_trimesh((cup + handle) - cavity), p


def bottle(rng: np.random.Generator) -> tuple[TriMesh, dict[str, Any]]:
    """Return a closed bottle: body, shoulder, neck, as a solid of revolution."""
    import trimesh

    p = _round(
        {
            "radius": rng.uniform(0.2, 0.35),
            "body_height": rng.uniform(0.5, 0.75),
            "shoulder": rng.uniform(0.1, 0.2),
            "neck_radius": rng.uniform(0.06, 0.12),
            "neck_height": rng.uniform(0.15, 0.3),
        }
    )
    top = p["body_height"] + p["shoulder"] + p["neck_height"]
    profile = np.array(
        [
            (0.0, 0.0),
            (p["radius"], 0.0),
            (p["radius"], p["body_height"]),
            (p["neck_radius"], p["body_height"] + p["shoulder"]),
            (p["neck_radius"], top),
            (0.0, top),
        ]
    )
    return _from_trimesh(trimesh.creation.revolve(profile, sections=_SEGMENTS)), p


def _bars(bars: list[tuple[tuple[float, float, float], tuple[float, float, float]]]) -> TriMesh:
    """Return the union of axis-aligned boxes given as (size, centre)."""
    import manifold3d

    solids = [
        manifold3d.Manifold.cube(size, center=True).translate(centre) for size, centre in bars
    ]
    return to_trimesh(manifold3d.Manifold.batch_boolean(solids, manifold3d.OpType.Add))


def l_shape(rng: np.random.Generator) -> tuple[TriMesh, dict[str, Any]]:
    """Return an L: two bars of square section meeting at a right angle."""
    p = _round(
        {
            "long": rng.uniform(0.8, 1.0),
            "short": rng.uniform(0.4, 0.7),
            "thickness": rng.uniform(0.12, 0.25),
        }
    )
    t = p["thickness"]
    mesh = _bars(
        [
            ((p["long"], t, t), (p["long"] / 2.0, 0.0, 0.0)),
            ((t, p["short"], t), (t / 2.0, p["short"] / 2.0, 0.0)),
        ]
    )
    return mesh, p


def t_shape(rng: np.random.Generator) -> tuple[TriMesh, dict[str, Any]]:
    """Return a T: a cross bar on top of a stem."""
    p = _round(
        {
            "bar": rng.uniform(0.7, 1.0),
            "stem": rng.uniform(0.5, 0.9),
            "thickness": rng.uniform(0.12, 0.25),
        }
    )
    t = p["thickness"]
    mesh = _bars(
        [
            ((p["bar"], t, t), (0.0, p["stem"], 0.0)),
            ((t, p["stem"], t), (0.0, p["stem"] / 2.0, 0.0)),
        ]
    )
    return mesh, p


def _radial(radius: Callable[[np.ndarray], np.ndarray], subdivisions: int = 4) -> TriMesh:
    """Return the star-shaped surface r(d) d over the unit directions d of an icosphere."""
    import trimesh

    ico = trimesh.creation.icosphere(subdivisions=subdivisions)
    directions = np.asarray(ico.vertices)  # (nvert, 3), unit
    return TriMesh(directions * radius(directions)[:, None], np.asarray(ico.faces, np.int64))


def superquadric(rng: np.random.Generator) -> tuple[TriMesh, dict[str, Any]]:
    """Return a superellipsoid |x/a|^(2/e2) + |y/b|^(2/e2))^(e2/e1) + |z/c|^(2/e1) = 1."""
    p = _round(
        {
            "a": rng.uniform(0.5, 1.0),
            "b": rng.uniform(0.5, 1.0),
            "c": rng.uniform(0.5, 1.0),
            "e1": rng.uniform(0.3, 1.5),
            "e2": rng.uniform(0.3, 1.5),
        }
    )

    def radius(d: np.ndarray) -> np.ndarray:
        x, y, z = np.abs(d[:, 0]) / p["a"], np.abs(d[:, 1]) / p["b"], np.abs(d[:, 2]) / p["c"]
        inside = (x ** (2 / p["e2"]) + y ** (2 / p["e2"])) ** (p["e2"] / p["e1"])
        value = inside + z ** (2 / p["e1"])  # F(t d) = t^(2/e1) F(d), solve F = 1
        return value ** (-p["e1"] / 2.0)

    return to_trimesh(to_manifold(_radial(radius))), p


def convex_blob(rng: np.random.Generator) -> tuple[TriMesh, dict[str, Any]]:
    """Return the convex hull of random points in an ellipsoid."""
    import trimesh

    npoint = int(rng.integers(12, 40))
    axes = rng.uniform(0.5, 1.0, size=3)
    points = rng.normal(size=(npoint, 3))
    points = points / np.linalg.norm(points, axis=1, keepdims=True) * axes
    p = {"npoint": npoint, **_round({f"a{k}": a for k, a in zip("xyz", axes, strict=True)})}
    return _from_trimesh(trimesh.convex.convex_hull(points)), p


def blob(rng: np.random.Generator) -> tuple[TriMesh, dict[str, Any]]:
    """Return a non-convex star-shaped blob: a sphere with random bumps and dents."""
    nbump = int(rng.integers(3, 7))
    centres = rng.normal(size=(nbump, 3))
    centres /= np.linalg.norm(centres, axis=1, keepdims=True)
    heights = rng.uniform(-0.35, 0.5, size=nbump)
    sharpness = rng.uniform(3.0, 8.0, size=nbump)

    def radius(d: np.ndarray) -> np.ndarray:
        # r(d) = 1 + sum_k h_k exp(s_k (d . c_k - 1)): smooth bumps (h > 0) and dents (h < 0).
        return 1.0 + (heights * np.exp(sharpness * (d @ centres.T - 1.0))).sum(axis=1)

    p = {
        "centres": np.round(centres, 4).tolist(),
        "heights": np.round(heights, 4).tolist(),
        "sharpness": np.round(sharpness, 4).tolist(),
    }
    return to_trimesh(to_manifold(_radial(radius))), p


GENERATORS: dict[str, Generator] = {
    "box": box,
    "cylinder": cylinder,
    "sphere": sphere,
    "capsule": capsule,
    "torus": torus,
    "cone": cone,
    "mug": mug,
    "bottle": bottle,
    "l_shape": l_shape,
    "t_shape": t_shape,
    "superquadric": superquadric,
    "convex_blob": convex_blob,
    "blob": blob,
}

# How many of each kind the committed set holds, in set order (24 objects).
CATALOGUE: tuple[tuple[str, int], ...] = (
    ("box", 2),
    ("cylinder", 2),
    ("sphere", 1),
    ("capsule", 2),
    ("torus", 1),
    ("cone", 2),
    ("mug", 2),
    ("bottle", 2),
    ("l_shape", 2),
    ("t_shape", 1),
    ("superquadric", 3),
    ("convex_blob", 2),
    ("blob", 2),
)


def generate_set(seed: int) -> list[ProceduralObject]:
    """Return the procedural set of `CATALOGUE`; object i draws from `default_rng([seed, i])`."""
    objects = []
    for kind, count in CATALOGUE:
        for number in range(count):
            rng = np.random.default_rng([seed, len(objects)])
            mesh, params = GENERATORS[kind](rng)
            objects.append(ProceduralObject(f"{kind}_{number:03d}", kind, params, mesh))
    return objects


def describe_set() -> str:
    """Return a one-line summary of the catalogue (`box x2, cylinder x2, ...`)."""
    return ", ".join(f"{kind} x{count}" for kind, count in CATALOGUE) + (
        f" ({sum(c for _, c in CATALOGUE)} objects)"
    )
