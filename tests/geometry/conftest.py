import numpy as np
import pytest
import trimesh

from factory.geometry.types import CoacdOptions, TriMesh

# CoACD settings that finish in well under a second on small meshes.
FAST_COACD = CoacdOptions(
    resolution=300, mcts_iterations=10, mcts_nodes=5, mcts_max_depth=2, max_convex_hull=6
)


def as_trimesh(mesh) -> TriMesh:
    return TriMesh(np.asarray(mesh.vertices, np.float64), np.asarray(mesh.faces, np.int64))


@pytest.fixture
def box() -> TriMesh:
    return as_trimesh(trimesh.creation.box(extents=(2.0, 1.0, 0.5)))


@pytest.fixture
def sphere() -> TriMesh:
    return as_trimesh(trimesh.creation.icosphere(subdivisions=3, radius=1.0))
