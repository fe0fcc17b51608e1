import json

import trimesh

from factory.geometry.io import format_obj
from factory.geometry.procedural import CATALOGUE, GENERATORS, generate_set
from factory.geometry.repair import to_manifold
from factory.geometry.sources import PROCEDURAL_DIR


def test_every_kind_is_a_closed_manifold_and_the_set_is_committed():
    objects = generate_set(0)
    assert [o.kind for o in objects][:2] == ["box", "box"]
    assert {o.kind for o in objects} == set(GENERATORS) == {k for k, _ in CATALOGUE}
    manifest = json.loads((PROCEDURAL_DIR / "manifest.json").read_text())
    for obj, entry in zip(objects, manifest["objects"], strict=True):
        solid = to_manifold(obj.mesh)
        assert solid.status().name == "NoError" and solid.volume() > 0, obj.id
        assert trimesh.Trimesh(obj.mesh.vertices, obj.mesh.faces).is_watertight, obj.id
        assert (PROCEDURAL_DIR / entry["file"]).read_text() == format_obj(obj.mesh), obj.id


def test_mug_is_not_convex():
    mug = next(o for o in generate_set(0) if o.kind == "mug")
    solid = to_manifold(mug.mesh)
    assert solid.volume() < 0.8 * solid.hull().volume()
