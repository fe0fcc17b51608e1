"""Collision-sphere fitting: covers the surface, few spheres, deterministic, cached."""

import numpy as np
import trimesh

from factory.hands import assets
from factory.hands.spheres import coverage, fit_link, fit_spheres
from factory.hands.surface import LinkSurface, sample_surface


def capsule_surface(radius=0.009, length=0.04) -> LinkSurface:
    mesh = trimesh.creation.capsule(height=length, radius=radius, count=[32, 32])
    return LinkSurface(np.asarray(mesh.vertices), np.asarray(mesh.faces))


def test_fit_link_covers_its_samples_with_few_spheres():
    points = sample_surface(capsule_surface(), 2000, np.random.default_rng(0))
    centres, radii = fit_link(points)
    assert 2 <= len(radii) <= 6
    gap = np.linalg.norm(points[:, None] - centres[None], axis=2) - radii[None]
    assert gap.min(axis=1).max() <= 1e-12
    assert radii.max() < 0.016  # a chain along the capsule, not one big sphere


def test_fit_spheres_is_deterministic_cached_and_covers(tmp_path, monkeypatch):
    monkeypatch.setenv("DEXFACTORY_CACHE", str(tmp_path))
    surface = capsule_surface()
    first = fit_spheres({3: surface}, [3, 4])
    cached = list((tmp_path / "spheres").glob("*.npz"))
    assert len(cached) == 1
    second = fit_spheres({3: surface}, [3, 4])
    for a, b in zip(first, second, strict=True):
        np.testing.assert_array_equal(a, b)
    bodyid, centre, radius = first
    assert set(bodyid.tolist()) == {3}  # body 4 has no surface
    assert coverage(surface, centre, radius, np.random.default_rng(5)) <= 1e-3
    assert assets.cache_dir() == tmp_path


def test_coverage_reports_an_uncovered_gap():
    surface = capsule_surface()
    centre = np.zeros((1, 3))
    gap = coverage(surface, centre, np.array([0.01]), np.random.default_rng(0))
    assert 0.015 < gap < 0.02  # the capsule ends reach 0.029 m from the centre


def test_corrupted_cache_entry_is_refitted(tmp_path, monkeypatch):
    monkeypatch.setenv("DEXFACTORY_CACHE", str(tmp_path))
    surface = capsule_surface()
    first = fit_spheres({0: surface}, [0])
    (entry,) = (tmp_path / "spheres").glob("*.npz")
    entry.write_bytes(b"not an npz")
    again = fit_spheres({0: surface}, [0])
    np.testing.assert_array_equal(first[2], again[2])
    with np.load(entry, allow_pickle=False) as data:
        np.testing.assert_array_equal(data["radii"], again[2])
