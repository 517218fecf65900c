"""Mesh checks at the FE's edge: inverted elements and missing groups are refused."""
import numpy as np
import pytest

from solvers.fe.mesh import as_femesh
from solvers.fe.solver import FESolver
from tests.fe_meshes import SimpleTetMesh, bar_mesh


@pytest.fixture(scope="module")
def bar():
    return bar_mesh(0.02, 0.004, 0.004, 0.004)


def test_inverted_element_is_refused(bar):
    T = bar.tets.copy()
    T[3, [1, 2]] = T[3, [2, 1]]              # swap two vertices: negative volume
    T[3, 4:] = T[3, [4, 5, 6, 7, 8, 9]][[2, 1, 0, 3, 5, 4]]  # keep midsides on their edges
    bad = SimpleTetMesh(bar.points_m, T, bar.face_groups)
    with pytest.raises(ValueError, match="inverted"):
        FESolver(bad)


def test_missing_groups_are_refused(bar):
    with pytest.raises(ValueError, match="missing face group.*tip"):
        as_femesh(SimpleTetMesh(bar.points_m, bar.tets, {"root": bar.face_groups["root"]}))
    with pytest.raises(ValueError, match="gap_root_side"):
        FESolver(bar, contact=True)
    with pytest.raises(ValueError, match="empty"):
        as_femesh(SimpleTetMesh(bar.points_m, bar.tets, {"root": bar.face_groups["root"], "tip": np.array([], int)}))


def test_groups_as_faces_or_nodes_give_the_same_sets(bar):
    a = as_femesh(bar)
    faces = {k: v for k, v in a.faces.items()}
    b = as_femesh(SimpleTetMesh(bar.points_m, bar.tets, faces))
    for k in ("root", "tip"):
        assert np.array_equal(a.nodes[k], b.nodes[k])
        assert np.allclose(bar.points_m[a.nodes[k], 1], 0.0 if k == "root" else 0.02)
