import numpy as np

from factory.geometry.household import LICENSE, household_files, household_names, load_household


def test_fifty_objects_with_visual_meshes():
    names = household_names()
    assert len(names) == 50 and "mug" in names and "banana" in names
    assert [p.name for p in household_files("hammer")] == ["hammer_head.stl", "hammer_neck.stl"]
    assert LICENSE.startswith("Apache-2.0")


def test_multi_part_object_applies_mjcf_scale():
    mesh = load_household("lightbulb", 2_000_000)
    assert mesh.nface == 5574
    assert np.all(np.ptp(mesh.vertices, axis=0) < 0.2)  # metres
