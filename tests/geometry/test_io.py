from pathlib import Path

import numpy as np
import pytest
import trimesh

from factory.geometry.io import checked, format_obj, load_mesh, read_obj, write_obj
from factory.geometry.types import MeshRejected, TriMesh


@pytest.mark.parametrize("suffix", [".obj", ".stl", ".ply", ".glb"])
def test_load_each_format(tmp_path: Path, suffix: str):
    mesh = trimesh.creation.box(extents=(1.0, 2.0, 3.0))
    path = tmp_path / f"box{suffix}"
    mesh.export(path)
    loaded = load_mesh(path, 1000)
    assert loaded.nface == 12
    assert np.allclose(np.ptp(loaded.vertices, axis=0), [1.0, 2.0, 3.0])


def test_obj_round_trip_is_byte_stable(tmp_path: Path, box: TriMesh):
    write_obj(tmp_path / "a.obj", box)
    again = read_obj(tmp_path / "a.obj")
    write_obj(tmp_path / "b.obj", again)
    assert (tmp_path / "a.obj").read_bytes() == (tmp_path / "b.obj").read_bytes()
    assert np.allclose(again.vertices, box.vertices) and np.array_equal(again.faces, box.faces)


def test_negative_zero_prints_as_zero():
    mesh = TriMesh(np.array([[-0.0, 0.0, 1.0]] * 3), np.array([[0, 1, 2]]))
    assert format_obj(mesh).splitlines()[0] == "v 0 0 1"


def test_empty_file_is_rejected(tmp_path: Path):
    (tmp_path / "empty.obj").write_text("")
    with pytest.raises(MeshRejected, match=r"^empty mesh \(0 triangles\)$"):
        load_mesh(tmp_path / "empty.obj", 1000)


def test_obj_without_faces_is_rejected(tmp_path: Path):
    (tmp_path / "points.obj").write_text("v 0 0 0\nv 1 0 0\n")
    with pytest.raises(MeshRejected, match=r"^empty mesh \(0 triangles\)$"):
        load_mesh(tmp_path / "points.obj", 1000)


def test_nan_vertices_are_rejected(tmp_path: Path):
    (tmp_path / "nan.obj").write_text("v 0 0 0\nv 1 0 nan\nv 0 1 0\nv 0 0 1\nf 1 2 3\nf 1 3 4\n")
    with pytest.raises(MeshRejected, match=r"^vertices contain NaN or infinite values$"):
        load_mesh(tmp_path / "nan.obj", 1000)


def test_unsupported_format_is_rejected(tmp_path: Path):
    (tmp_path / "mesh.off").write_text("OFF\n")
    with pytest.raises(MeshRejected) as info:
        load_mesh(tmp_path / "mesh.off", 1000)
    assert str(info.value) == "unsupported mesh format '.off' (expected .obj, .stl, .ply, .glb)"


def test_corrupt_glb_is_rejected(tmp_path: Path):
    (tmp_path / "broken.glb").write_bytes(b"glTF\x02\x00\x00\x00garbage")
    with pytest.raises(MeshRejected, match=r"^cannot read broken\.glb: "):
        load_mesh(tmp_path / "broken.glb", 1000)


def test_too_many_faces_is_rejected():
    nface = 2_000_001
    mesh = TriMesh(np.zeros((3, 3)), np.zeros((nface, 3), dtype=np.int64))
    with pytest.raises(MeshRejected) as info:
        checked(mesh, 2_000_000)
    assert str(info.value) == (
        "too many triangles: 2000001 (expected at most 2000000, max_input_faces)"
    )
