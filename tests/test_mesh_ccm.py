"""CCM tet meshes: groups, DOF window, orientation, volume three ways, gap faces g apart,
and the hinge as the only element path from root to tip."""
import numpy as np
import pytest
import scipy.sparse as sp
from scipy.sparse.csgraph import connected_components

from geometry.ccm import CCMDesign, build_solid, design_preset, end_regions_m, gap_faces, hinge_solid, plain
from geometry.mesh import CCM_ELEM_GROUPS, CCM_FACE_GROUPS, mesh_ccm


@pytest.fixture(scope="module")
def fscm474a_q():
    """The §5.3 FE solid of FSCM474A (the preset is the part as made, with spar bores)."""
    return mesh_ccm(plain(design_preset("fscm474a")), order=2)


@pytest.fixture(scope="module")
def thin_gap_linear():
    d = CCMDesign.from_deg_mm("btscm", 84.3, 121.2, 3.4, 4.0, gap_mm=0.25)
    return d, mesh_ccm(d, order=1)


def _plane_fit(points):
    c = points.mean(axis=0)
    _, sv, vt = np.linalg.svd(points - c)
    return c, vt[2], sv[2] / np.sqrt(len(points))


def test_fscm474a_quadratic_default_mesh(fscm474a_q):
    m = fscm474a_q
    d = plain(design_preset("fscm474a"))
    q = m.quality()
    assert m.order == 2 and m.tets.shape[1] == 10
    assert 15_000 <= q.dofs <= 60_000, q
    assert q.min_quality > 0.02 and q.mean_quality > 0.6
    assert np.all(m.signed_volumes_m3() > 0)
    m.check(required=CCM_FACE_GROUPS + CCM_ELEM_GROUPS)
    for g in CCM_FACE_GROUPS:
        assert len(m.face_groups[g]) > 0
    assert len(m.elem_groups["hinge"]) > 0
    # volume three ways: manifold, trimesh, tets
    s = build_solid(d)
    assert s.trimesh.volume == pytest.approx(s.volume_m3, rel=5e-3)
    assert m.volume_m3() == pytest.approx(s.volume_m3, rel=5e-3)
    # end faces are whole squares lw × lw
    assert m.face_area_m2("root") == pytest.approx(d.lw_m ** 2, rel=1e-6)
    assert m.face_area_m2("tip") == pytest.approx(d.lw_m ** 2, rel=1e-6)
    assert np.allclose(m.points_m[m.group_nodes("tip"), 1], d.length_m, atol=1e-9)


def test_gap_faces_parallel_and_g_apart_on_the_mesh(fscm474a_q, thin_gap_linear):
    for d, m in ((design_preset("fscm474a"), fscm474a_q), thin_gap_linear):
        cr, nr, rms_r = _plane_fit(m.points_m[m.group_nodes("gap_root_side")])
        ct, nt, rms_t = _plane_fit(m.points_m[m.group_nodes("gap_tip_side")])
        assert rms_r < 1e-8 and rms_t < 1e-8  # planar
        assert abs(np.dot(nr, nt)) == pytest.approx(1.0, abs=1e-9)  # parallel
        assert abs(np.dot(ct - cr, nr)) == pytest.approx(d.gap_m, rel=1e-6)  # g apart
        # outward normals face each other across the gap
        n_root = m.face_normals("gap_root_side").mean(axis=0)
        n_tip = m.face_normals("gap_tip_side").mean(axis=0)
        assert np.dot(n_root, ct - cr) > 0 and np.dot(n_tip, cr - ct) > 0
        # each face of the gap is a sizeable patch (the slot runs across the section)
        assert m.face_area_m2("gap_root_side") > 0.5 * d.lw_m * (d.lh_m - d.inner_radius_m)


def _element_components(m, drop):
    """Connected components of elements sharing a face, without the elements in ``drop``."""
    keep = np.setdiff1d(np.arange(m.n_elements), drop)
    t = m.tets[keep, :4]
    faces = np.concatenate([np.sort(t[:, list(f)], axis=1) for f in ((0, 1, 2), (0, 1, 3), (0, 2, 3), (1, 2, 3))])
    owner = np.tile(np.arange(len(keep)), 4)
    _, inv = np.unique(faces, axis=0, return_inverse=True)
    inv = inv.ravel()
    order = np.argsort(inv, kind="stable")
    a, b = order[:-1], order[1:]
    same = inv[a] == inv[b]
    g = sp.coo_matrix((np.ones(same.sum()), (owner[a[same]], owner[b[same]])), shape=(len(keep),) * 2)
    n, lab = connected_components(g, directed=False)
    return keep, n, lab


@pytest.mark.parametrize("which", ["fscm474a", "thin"])
def test_hinge_elements_are_the_only_path_root_to_tip(which, fscm474a_q, thin_gap_linear):
    d, m = (design_preset("fscm474a"), fscm474a_q) if which == "fscm474a" else thin_gap_linear
    keep, n, lab = _element_components(m, np.array([], int))
    assert n == 1
    keep, n, lab = _element_components(m, m.elem_groups["hinge"])
    # the hinge group is the half ring: its volume matches the hinge solid
    v = m.signed_volumes_m3()[m.elem_groups["hinge"]].sum()
    assert v == pytest.approx(hinge_solid(d).volume(), rel=0.05)
    sizes = np.bincount(lab)
    big = np.flatnonzero(sizes > 0.01 * len(keep))
    assert len(big) == 2
    # one of them holds the root face, the other the tip face
    node_comp = {}
    for c in big:
        nodes = np.unique(m.tets[keep[lab == c], :4])
        node_comp[c] = (np.isin(m.group_nodes("root"), nodes).any(), np.isin(m.group_nodes("tip"), nodes).any())
    assert sorted(node_comp.values()) == [(False, True), (True, False)]


def test_mesh_ccm_refuses_bad_input():
    d = design_preset("btscm354b")
    with pytest.raises(ValueError, match="size_m"):
        mesh_ccm(d, size_m=float("nan"))
    with pytest.raises(ValueError, match="hinge_size_m"):
        mesh_ccm(d, hinge_size_m=1e-6)
    with pytest.raises(ValueError, match="order"):
        mesh_ccm(d, order=3)
    with pytest.raises(ValueError, match="CCMDesign"):
        mesh_ccm({"kind": "btscm"})


def test_refined_zones_are_finer():
    d = design_preset("btscm354b")
    m = mesh_ccm(d, order=1)
    vol = m.signed_volumes_m3()
    hinge = np.zeros(m.n_elements, bool)
    hinge[m.elem_groups["hinge"]] = True
    # elements far from the hinge and the gap (near the ends) are much bigger
    cy = m.points_m[m.tets].mean(axis=1)[:, 1]
    ends = (cy < 0.15 * d.length_m) | (cy > 0.85 * d.length_m)
    assert np.median(vol[ends]) > 3 * np.median(vol[hinge])
    gr, _ = gap_faces(d)
    assert m.quality().min_quality > 0.02


def test_progress_can_cancel_and_gmsh_recovers():
    class Stop(Exception):
        pass

    seen = []

    def cb(frac, msg):
        seen.append((frac, msg))
        if frac >= 0.1:
            raise Stop()

    with pytest.raises(Stop):
        mesh_ccm(design_preset("btscm456a"), progress=cb)
    assert [f for f, _ in seen] == [0.0, 0.1]
    from geometry.mesh import mesh_box
    assert mesh_box(0.01, 0.02, 0.004, order=1, size_m=0.004).volume_m3() == pytest.approx(8e-7)


def test_as_made_spar_bores_belong_to_the_rigid_ends():
    """FSCM474A as made: the bonded spar fills each bore, so the bore's wall and bottom join
    the root / tip group (the mesh facets the Ø3.96 mm bore coarsely: its areas within 25 %,
    the volume within 3 %; the CJ takes its mass from the exact solid, solvers.fe)."""
    import math
    d = design_preset("fscm474a")
    m = mesh_ccm(d, order=1, size_m=4e-3, hinge_size_m=2e-3, gap_size_m=2e-3)
    t0, t1 = end_regions_m(d)
    r, s_ = d.bore_diameter_m / 2, d.end_side_m
    for g, depth in (("root", t0), ("tip", t1)):
        expect = s_ * s_ + 2 * math.pi * r * depth          # end face − bore + wall + bottom
        assert m.face_area_m2(g) == pytest.approx(expect, rel=0.10)
        assert m.face_area_m2(g) > s_ * s_ - math.pi * r * r + 0.75 * 2 * math.pi * r * depth
    y = m.points_m[:, 1]
    assert y[m.group_nodes("root")].max() == pytest.approx(t0, abs=1e-6)
    assert y[m.group_nodes("tip")].min() == pytest.approx(d.length_m - t1, abs=1e-6)
    assert m.volume_m3() == pytest.approx(build_solid(d).volume_m3, rel=3e-2)
