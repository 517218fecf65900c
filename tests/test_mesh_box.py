"""TetMesh and mesh_box: exact volumes and areas, skfem node order, refusals."""
import numpy as np
import pytest

from geometry.mesh import TET10_EDGES, TetMesh, mesh_box


@pytest.mark.parametrize("order", [1, 2])
def test_box_volume_faces_and_quality(order):
    lx, ly, lz = 0.01, 0.05, 0.004
    m = mesh_box(lx, ly, lz, order=order, size_m=0.002)
    assert m.order == order and m.tets.shape[1] == (4 if order == 1 else 10)
    assert m.volume_m3() == pytest.approx(lx * ly * lz, rel=1e-9)
    for g, y, ny in (("root", 0.0, -1.0), ("tip", ly, 1.0)):
        assert m.face_area_m2(g) == pytest.approx(lx * lz, rel=1e-9)
        assert np.allclose(m.points_m[m.group_nodes(g), 1], y, atol=1e-12)
        assert np.allclose(m.face_normals(g), [0.0, ny, 0.0], atol=1e-9)
    # boundary area = box surface (outward orientation: divergence theorem gives the volume)
    bf = m.boundary_faces()[:, :3]
    p = m.points_m
    a, b, c = p[bf[:, 0]], p[bf[:, 1]], p[bf[:, 2]]
    vol_div = np.einsum("ij,ij->i", a, np.cross(b, c)).sum() / 6.0
    assert vol_div == pytest.approx(lx * ly * lz, rel=1e-9)
    q = m.quality()
    assert q.dofs == 3 * m.n_nodes and 0.1 < q.min_quality <= q.mean_quality <= 1.0


def test_quadratic_order_is_skfems():
    m = mesh_box(0.01, 0.03, 0.004, order=2, size_m=0.003)
    p = m.points_m
    for j, (a, b) in enumerate(TET10_EDGES):
        assert np.allclose(p[m.tets[:, 4 + j]], 0.5 * (p[m.tets[:, a]] + p[m.tets[:, b]]), atol=1e-12)
    sm = m.to_skfem()
    from skfem import Basis, ElementTetP2
    basis = Basis(sm, ElementTetP2())
    assert basis.N == m.n_nodes
    # skfem's own edge-dof locations must be our midside nodes (no reordering surprises)
    ed = sm.t2e  # (6, nelems) edge ids, in RefTet.edges order
    e_nodes = sm.edges  # (2, nedges)
    mid = 0.5 * (sm.p[:, e_nodes[0]] + sm.p[:, e_nodes[1]])
    dof_of_edge = basis.element_dofs[4:]  # (6, nelems)
    assert np.allclose(sm.doflocs[:, dof_of_edge], mid[:, ed], atol=1e-12)
    # and skfem integrates the same volume
    from skfem import Functional
    vol = Functional(lambda w: 1.0 + 0.0 * w.x[0]).assemble(basis)
    assert vol == pytest.approx(m.volume_m3(), rel=1e-9)


def test_check_refuses_inverted_and_missing_groups():
    m = mesh_box(0.01, 0.02, 0.004, order=1, size_m=0.004)
    t = m.tets.copy()
    t[0, [1, 2]] = t[0, [2, 1]]
    bad = TetMesh(m.points_m, t, 1, face_groups=m.face_groups)
    with pytest.raises(ValueError, match="inverted"):
        bad.check()
    with pytest.raises(ValueError, match="hinge"):
        m.check(required=("root", "hinge"))
    with pytest.raises(ValueError, match="empty"):
        TetMesh(m.points_m, m.tets, 1, face_groups={"root": np.zeros((0, 3), int)}).check()


@pytest.mark.parametrize("kw", [dict(lx=float("nan")), dict(lx=-1.0), dict(order=3), dict(size_m=0.0),
                                dict(size_m=float("inf"))])
def test_box_refuses_bad_input(kw):
    args = dict(lx=0.01, ly=0.02, lz=0.004, order=1, size_m=0.004)
    args.update(kw)
    with pytest.raises(ValueError, match=next(iter(kw))):
        mesh_box(**args)
