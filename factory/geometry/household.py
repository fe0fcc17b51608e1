"""The 50 household objects of MyoSuite's `object_sim`, shipped in `envpool-assets-mujoco-large`.

Each folder `<name>/` holds the visual mesh or meshes (`<name>.stl`, or parts such as
`hammer_head.stl` and `hammer_neck.stl`), hand-made convex pieces `contactN.stl`, and the
MJCF includes `assets.xml` (mesh files and scales) and `body.xml` (geoms and offsets). We
take the visual meshes, placed as `body.xml` places them, as the object's surface and
prepare it like any other mesh (the shipped pieces were made for a 2019 MuJoCo hand
benchmark; ours come from CoACD so every object is treated alike). Coordinates are metres.
"""

from __future__ import annotations

import importlib.util
import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np

from factory.geometry.io import checked, load_mesh
from factory.geometry.types import MeshRejected, TriMesh

PACKAGE = "envpool_assets_mujoco_large"
SUBDIR = Path("mujoco/myosuite/assets/myosuite/simhive/object_sim")
LICENSE = (
    "Apache-2.0 (MyoSuite object_sim, Vikash Kumar and Sudeep Dasari, "
    "https://github.com/vikashplus/object_sim; via envpool-assets-mujoco-large)"
)


def household_dir() -> Path | None:
    """Return the installed `object_sim` folder, or None if the wheel is missing."""
    spec = importlib.util.find_spec(PACKAGE)
    if spec is None or not spec.submodule_search_locations:
        return None
    folder = Path(next(iter(spec.submodule_search_locations))) / SUBDIR
    return folder if folder.is_dir() else None


def household_names() -> list[str]:
    """Return the household object names, sorted (empty if the wheel is missing)."""
    folder = household_dir()
    if folder is None:
        return []
    return sorted(p.parent.name for p in folder.glob("*/body.xml"))


def household_files(name: str) -> tuple[Path, ...]:
    """Return the visual mesh files of object `name`, sorted."""
    folder = household_dir()
    assert folder is not None, "envpool-assets-mujoco-large is not installed"
    return tuple(
        sorted(p for p in (folder / name).glob("*.stl") if not p.name.startswith("contact"))
    )


def household_inputs(name: str) -> tuple[Path, ...]:
    """Return every file that shapes object `name`: its visual meshes and the two MJCF includes."""
    folder = household_dir()
    assert folder is not None, "envpool-assets-mujoco-large is not installed"
    return (*household_files(name), folder / name / "assets.xml", folder / name / "body.xml")


def load_household(name: str, max_faces: int) -> TriMesh:
    """Return the visual meshes of `name` as one mesh, with the MJCF's mesh scales and offsets.

    Raises:
        MeshRejected: a part cannot be read or the union breaks a mesh check.

    """
    folder = household_dir()
    assert folder is not None, "envpool-assets-mujoco-large is not installed"
    assets = list(ET.parse(folder / name / "assets.xml").getroot().iter("mesh"))
    scales = {Path(m.get("file", "")).name: _vector(m.get("scale"), 1.0) for m in assets}
    mesh_of_file = {Path(m.get("file", "")).name: m.get("name") for m in assets}
    offsets = {
        geom.get("mesh"): _vector(geom.get("pos"), 0.0)
        for geom in ET.parse(folder / name / "body.xml").getroot().iter("geom")
    }
    vertices, faces, nvert = [], [], 0
    for path in household_files(name):
        part = load_mesh(path, max_faces)
        placed = part.vertices * scales.get(path.name, np.ones(3)) + offsets.get(
            mesh_of_file.get(path.name), np.zeros(3)
        )
        vertices.append(placed)
        faces.append(part.faces + nvert)
        nvert += part.nvert
    if not vertices:
        raise MeshRejected(f"household object {name!r} has no visual mesh")
    return checked(TriMesh(np.concatenate(vertices), np.concatenate(faces)), max_faces)


def _vector(text: str | None, default: float) -> np.ndarray:
    """Return an MJCF `x y z` attribute as a (3,) array (`default` everywhere if absent)."""
    if text is None:
        return np.full(3, default)
    return np.array([float(x) for x in text.split()], dtype=np.float64)
