from pathlib import Path

import mujoco
import numpy as np

from factory.geometry.io import write_obj
from factory.geometry.mass import mass_properties
from factory.geometry.mjcf import object_mjcf
from factory.geometry.types import TriMesh


def test_model_loads_with_target_mass(tmp_path: Path, box: TriMesh):
    pieces = [
        TriMesh(box.vertices * 0.02 + [0.02, 0, 0], box.faces),
        TriMesh(box.vertices * 0.02 - [0.02, 0, 0.005], box.faces),
    ]
    (tmp_path / "pieces").mkdir()
    names = []
    for i, piece in enumerate(pieces):
        names.append(f"pieces/{i:03d}.obj")
        write_obj(tmp_path / names[-1], piece)
    write_obj(tmp_path / "surface.obj", TriMesh(box.vertices * 0.04, box.faces))
    props = mass_properties(pieces, 0.1)
    (tmp_path / "object.xml").write_text(
        object_mjcf("box@0.040", "surface.obj", names, props.density)
    )
    model = mujoco.MjModel.from_xml_path(str(tmp_path / "object.xml"))
    body = model.body("object").id
    assert np.isclose(model.body_mass[body], 0.1, rtol=1e-6)
    assert np.allclose(model.body_ipos[body], props.com, atol=1e-9)
    assert model.njnt == 1 and model.jnt_type[0] == mujoco.mjtJoint.mjJNT_FREE
    surface = model.geom("object_surface")
    assert surface.contype[0] == 0 and surface.conaffinity[0] == 0
    assert model.geom("object_piece_001").group[0] == 3
