"""The MJCF model of one prepared object: a free body with one collision geom per piece.

The file is a complete `<mujoco>` model, so it loads on its own (`mujoco.MjModel.from_xml_path`)
and attaches into a scene with `mujoco.MjSpec.attach` under a prefix. Names are fixed:
body `object`, free joint `object_root`, geoms and meshes `object_piece_NNN` (collision,
group 3) and `object_surface` (visual only, group 2, no contacts, no mass). Mesh paths are
relative to the file, which sits in the shard directory.
"""

from __future__ import annotations

from collections.abc import Sequence

BODY = "object"
JOINT = "object_root"
SURFACE = "object_surface"
PIECE_PREFIX = "object_piece_"


def object_mjcf(model: str, surface_file: str, piece_files: Sequence[str], density: float) -> str:
    """Return the MJCF text of an object.

    Args:
        model: model name (the shard name, `mug@0.080`).
        surface_file: the watertight surface OBJ, relative to the MJCF file.
        piece_files: convex piece OBJs, relative to the MJCF file, in piece order.
        density: kg/m^3 for every piece, chosen so the pieces weigh the object's mass.

    """
    meshes = [f'    <mesh name="{SURFACE}" file="{surface_file}"/>']
    geoms = [
        f'      <geom name="{SURFACE}" type="mesh" mesh="{SURFACE}" contype="0" '
        'conaffinity="0" group="2" density="0" rgba="0.8 0.6 0.4 1"/>'
    ]
    for pieceid, path in enumerate(piece_files):
        name = f"{PIECE_PREFIX}{pieceid:03d}"
        meshes.append(f'    <mesh name="{name}" file="{path}"/>')
        geoms.append(
            f'      <geom name="{name}" type="mesh" mesh="{name}" density="{density:.9g}" '
            'group="3" rgba="0.4 0.5 0.6 1"/>'
        )
    lines = [
        f'<mujoco model="{model}">',
        '  <compiler angle="radian"/>',
        "  <asset>",
        *meshes,
        "  </asset>",
        "  <worldbody>",
        f'    <body name="{BODY}">',
        f'      <freejoint name="{JOINT}"/>',
        *geoms,
        "    </body>",
        "  </worldbody>",
        "</mujoco>",
    ]
    return "\n".join(lines) + "\n"
