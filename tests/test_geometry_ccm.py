"""CCM solids (SPEC §3): bounds and constraints, eq. 2.1/5.1 length, volume three ways,
topology through the hinge, mirror symmetry, exports."""
import math

import numpy as np
import pytest
import trimesh

from geometry.ccm import (DELRIN_DENSITY_KG_M3, DESIGN_PRESETS, CCMDesign, build_solid, design_preset,
                          gap_faces, hinge_solid, joint_frame, split_without_hinge)

BASE = dict(kind="fscm", phi_c_deg=66.0, phi_j_deg=105.0, rc_mm=3.6, rt_mm=3.6, theta_a_deg=120.0)


def make(**kw):
    a = dict(BASE)
    a.update(kw)
    return CCMDesign.from_deg_mm(**a)


# --- bounds, constraints, NaN/inf -------------------------------------------------

@pytest.mark.parametrize("field,value,bound", [
    ("phi_c", 34.0, "35"), ("phi_c", 146.0, "145"), ("phi_j", 30.0, "35"), ("phi_j", 150.0, "145"),
    ("theta_a", 89.0, "90"), ("theta_a", 181.0, "180"), ("rc", 2.4, "2.5"), ("rc", 4.1, "4"),
    ("rt", 2.0, "2.5"), ("rt", 4.5, "4"), ("gap", 0.0, "0.1"), ("gap", 3.0, "2"),
])
def test_out_of_bounds_names_field_value_and_bound(field, value, bound):
    key = {"phi_c": "phi_c_deg", "phi_j": "phi_j_deg", "theta_a": "theta_a_deg", "rc": "rc_mm",
           "rt": "rt_mm", "gap": "gap_mm"}[field]
    with pytest.raises(ValueError) as e:
        make(**{key: value})
    msg = str(e.value)
    assert field in msg and f"{value:g}" in msg and bound in msg


@pytest.mark.parametrize("rc,rt,text", [(2.5, 4.0, "inner radius"), (2.9, 4.0, "inner radius"),
                                        (4.0, 4.0 + 1e-3, "rt")])
def test_linear_constraints_eq_2_5(rc, rt, text):
    with pytest.raises(ValueError, match=text):
        make(rc_mm=rc, rt_mm=rt)


def test_outer_radius_constraint(monkeypatch):
    # within the Rc, Rt bounds Rc + Rt/2 <= 6 mm holds (4 + 2); widen the Rt bound to reach it
    assert make(rc_mm=4.0, rt_mm=4.0).outer_radius_m == pytest.approx(6e-3)
    import geometry.ccm as ccm
    monkeypatch.setitem(ccm.BOUNDS_DEG_MM, "rt", (2.5, 5.0))
    with pytest.raises(ValueError, match=r"outer radius.*6 mm"):
        make(rc_mm=4.0, rt_mm=4.2)


@pytest.mark.parametrize("bad", [float("nan"), float("inf"), -float("inf")])
@pytest.mark.parametrize("key", ["phi_c_deg", "phi_j_deg", "theta_a_deg", "rc_mm", "rt_mm", "gap_mm",
                                 "clearance_mm"])
def test_nan_and_inf_refused_naming_the_field(key, bad):
    with pytest.raises(ValueError) as e:
        make(**{key: bad})
    assert key.rsplit("_", 1)[0] in str(e.value)


def test_kind_and_theta_a_rules():
    with pytest.raises(ValueError, match="kind"):
        make(kind="cube")
    with pytest.raises(ValueError, match="theta_a"):
        make(kind="btscm", theta_a_deg=120.0)
    with pytest.raises(ValueError, match="theta_a"):
        CCMDesign.from_deg_mm("fscm", 66, 105, 3.6, 3.6)
    assert make(kind="btscm", theta_a_deg=None).theta_a_rad == 0.0


def test_dict_roundtrip_and_unknown_fields():
    d = design_preset("fscm474a")
    assert CCMDesign.from_dict(d.to_dict()) == d
    with pytest.raises(ValueError, match="unknown"):
        CCMDesign.from_dict({**d.to_dict(), "rx": 1})
    with pytest.raises(ValueError, match="preset"):
        design_preset("fscm999")


# --- length, mass, volume -------------------------------------------------------------

def test_length_eq_2_1_by_hand_and_fscm474a_window():
    d = design_preset("fscm474a")
    by_hand = (2 * (3.6 + 1.8) * math.sin(math.radians(105)) + 6 * abs(math.cos(math.radians(66)))
               + 12.7 * abs(math.cos(math.radians(105))) + 31.75)
    assert d.length_m * 1e3 == pytest.approx(by_hand, rel=1e-12)
    assert 45.0 <= d.length_m * 1e3 <= 52.0
    s = build_solid(d)
    assert 6.0 <= s.mass_kg * 1e3 <= 11.0
    assert s.mass_kg == pytest.approx(s.volume_m3 * DELRIN_DENSITY_KG_M3)
    # |cos|: φ and 180°−φ give the same length
    assert make(phi_c_deg=50.0).length_m == pytest.approx(make(phi_c_deg=130.0).length_m)


def _analytic_volume_phi_j_90(d):
    """Block minus the section's cut area × width, for φj = 90° (prismatic along x)."""
    lw, lh, L = d.lw_m, d.lh_m, d.length_m
    ri, ro, c, g = d.inner_radius_m, d.outer_radius_m, d.clearance_m, d.gap_m
    s = np.linspace(-g / 2, g / 2, 2001)
    slab_in_hole = np.trapezoid(np.sqrt(ri ** 2 - s ** 2), s)
    area = (math.pi * ri ** 2 + 2 * (ro + c) * (lw - lh) - 0.5 * math.pi * ro ** 2
            + g * lh / math.sin(d.phi_c_rad) - slab_in_hole)
    return lw * (lw * L - area)


@pytest.mark.parametrize("phi_c", [40.0, 66.0, 90.0, 120.0, 145.0])
@pytest.mark.parametrize("rc,rt", [(3.0, 2.5), (3.6, 3.6), (4.0, 4.0)])
def test_volume_matches_closed_form_for_planar_spine(phi_c, rc, rt):
    d = CCMDesign.from_deg_mm("btscm", phi_c, 90.0, rc, rt)
    s = build_solid(d)
    exact = _analytic_volume_phi_j_90(d)
    assert s.volume_m3 == pytest.approx(exact, rel=2e-3)  # 64-gon circles: < 0.2 % of the cut area
    assert s.trimesh.volume == pytest.approx(s.volume_m3, rel=1e-9)


@pytest.mark.parametrize("name", sorted(DESIGN_PRESETS))
def test_presets_build_watertight_single_body(name):
    s = build_solid(design_preset(name))
    assert s.watertight and s.bodies == 1
    assert s.trimesh.volume == pytest.approx(s.volume_m3, rel=1e-9)
    assert s.trimesh.is_volume
    # bounding box is the block
    lo, hi = s.trimesh.bounds
    assert np.allclose(lo, [-6.35e-3, 0, -6.35e-3], atol=1e-9)
    assert np.allclose(hi, [6.35e-3, s.length_m, 6.35e-3], atol=1e-9)


# --- topology ---------------------------------------------------------------------------

@pytest.mark.parametrize("kind,theta_a", [("btscm", None), ("fscm", 90.0), ("fscm", 120.0), ("fscm", 135.0),
                                          ("fscm", 150.0), ("fscm", 180.0)])
@pytest.mark.parametrize("phi_j", [60.0, 90.0, 121.2])
def test_removing_hinge_leaves_root_and_tip(kind, theta_a, phi_j):
    d = make(kind=kind, theta_a_deg=theta_a, phi_j_deg=phi_j, phi_c_deg=75.0)
    s = build_solid(d)
    assert len(s.manifold.decompose()) == 1
    parts = split_without_hinge(s)
    assert len(parts) == 2
    # the same by a plain 3D boolean: solid minus the grown hinge body
    direct = [p for p in (s.manifold - hinge_solid(d, grow_m=0.05e-3)).decompose() if p.volume() > 1e-12]
    assert len(direct) == 2
    assert sum(p.volume() for p in direct) == pytest.approx(sum(p.volume() for p in parts), rel=1e-6)
    bbs = sorted((np.asarray(p.bounding_box()) for p in parts), key=lambda b: b[1])
    assert bbs[0][1] == pytest.approx(0.0, abs=1e-9) and bbs[0][4] < s.length_m - 1e-3  # root part
    assert bbs[1][4] == pytest.approx(s.length_m, abs=1e-9) and bbs[1][1] > 1e-3  # tip part
    # the hinge is really in the solid: its volume ≈ half an annulus swept across the section
    hv = s.hinge.volume()
    assert (s.manifold ^ hinge_solid(d)).volume() == pytest.approx(hv, rel=1e-6)
    assert hv > 0.5 * 0.5 * math.pi * (d.outer_radius_m ** 2 - d.inner_radius_m ** 2) * d.lw_m


# --- symmetry ---------------------------------------------------------------------------

def _mirror_x(m):
    return m.mirror((1.0, 0.0, 0.0))


@pytest.mark.parametrize("d", [CCMDesign.from_deg_mm("btscm", 70.0, 90.0, 3.5, 3.0),
                               CCMDesign.from_deg_mm("fscm", 100.0, 90.0, 3.6, 3.6, theta_a_deg=180.0)],
                         ids=["btscm-phij90", "fscm-theta180"])
def test_mirror_symmetric_about_x0(d):
    s = build_solid(d).manifold
    m = _mirror_x(s)
    assert (s - m).volume() < 1e-6 * s.volume()
    assert (m - s).volume() < 1e-6 * s.volume()


def test_skewed_joint_mirrors_to_supplementary_joint_angle():
    a = build_solid(CCMDesign.from_deg_mm("btscm", 70.0, 121.2, 3.4, 4.0)).manifold
    b = build_solid(CCMDesign.from_deg_mm("btscm", 70.0, 180 - 121.2, 3.4, 4.0)).manifold
    assert (a - b).volume() > 1e-3 * a.volume()  # not symmetric by itself
    assert (_mirror_x(a) - b).volume() < 1e-6 * a.volume()


def test_gap_face_planes_are_parallel_g_apart_and_on_the_solid():
    for name in DESIGN_PRESETS:
        d = design_preset(name)
        r, t = gap_faces(d)
        assert np.dot(r.normal, t.normal) == pytest.approx(-1.0)
        assert r.distance_m(t.point_m[None])[0] == pytest.approx(d.gap_m)
        assert r.normal[1] > 0  # root-side face looks toward the tip
        # solid vertices lie on both planes (the faces exist)
        v = build_solid(d).vertices_m
        for f in (r, t):
            assert np.sum(np.abs(f.distance_m(v)) < 1e-10) >= 3  # a planar polygon
        jf = joint_frame(d)
        assert np.allclose(np.cross(jf.axis, jf.across), jf.down)


# --- exports ------------------------------------------------------------------------------

@pytest.mark.parametrize("ext,scale", [(".stl", 1e3), (".3mf", 1e3), (".glb", 1.0)])
def test_exports_reload_with_same_volume(tmp_path, ext, scale):
    s = build_solid(design_preset("fscm145b"))
    p = s.export(tmp_path / f"part{ext}")
    assert p.exists() and not list(tmp_path.glob(".*.tmp"))
    loaded = trimesh.load(p, force="mesh")
    assert abs(loaded.volume) == pytest.approx(s.volume_m3 * scale ** 3, rel=1e-4)


def test_export_path_validated(tmp_path):
    s = build_solid(design_preset("btscm354b"))
    with pytest.raises(ValueError, match="extension"):
        s.export(tmp_path / "part.obj")
    with pytest.raises(ValueError, match="does not exist"):
        s.export(tmp_path / "nope" / "part.stl")
    with pytest.raises(ValueError, match="folder"):
        (tmp_path / "d.stl").mkdir()
        s.export(tmp_path / "d.stl")


@pytest.mark.parametrize("name", ["btscm456a", "fscm474a"])
def test_volume_matches_independent_cad_kernel(name):
    """OpenCASCADE (true circles) and manifold3d (64-gons) agree on the same features
    (the §5.3 FE solid; geometry.occ does not model the as-made bores and taper)."""
    from geometry.ccm import plain
    from geometry.occ import occ_volume_m3
    d = plain(design_preset(name))
    assert build_solid(d).volume_m3 == pytest.approx(occ_volume_m3(d), rel=1e-3)


def test_as_made_bores_and_taper_remove_their_closed_form_volume():
    """FSCM474A as made (§5.6.1) = the FE solid − two 64-gon bores − two frustum shells, each
    over its end region; 7.4 g within 0.1 % (the taper's end side was fitted to it)."""
    from geometry.ccm import end_regions_m, plain
    d = design_preset("fscm474a")
    assert d.as_made and not plain(d).as_made
    t0, t1 = end_regions_m(d)
    assert 10e-3 < t0 < 16e-3 and 10e-3 < t1 < 16e-3
    lw, s_, r = d.lw_m, d.end_side_m, d.bore_diameter_m / 2
    bore_area = 0.5 * 64 * r * r * math.sin(2 * math.pi / 64)
    shell = lw * lw - (lw * lw + lw * s_ + s_ * s_) / 3          # mean removed area of a square frustum
    expect = build_solid(plain(d)).volume_m3 - (t0 + t1) * (bore_area + shell)
    made = build_solid(d)
    assert made.volume_m3 == pytest.approx(expect, rel=1e-6)
    assert made.watertight and made.bodies == 1
    assert made.mass_kg * 1e3 == pytest.approx(7.4, rel=1e-3)
    with pytest.raises(ValueError, match="end_side"):
        CCMDesign.from_deg_mm("fscm", 66, 105, 3.6, 3.6, theta_a_deg=120, bore_mm=3.96, end_side_mm=5.0)
    with pytest.raises(ValueError, match="bore_diameter"):
        CCMDesign.from_deg_mm("fscm", 66, 105, 3.6, 3.6, theta_a_deg=120, bore_mm=11.0)


def test_end_margin_constraint_agrees_with_the_validity_rule():
    """The FE families' ``end_margin`` study constraint (g ≤ 0 feasible) marks exactly the designs
    that build_solid refuses for coming within 2 mm of an end face — the two corner designs of the
    issue-17 40 × 10 study that failed as invalid solids among them — and its value is the margin
    build_solid reports."""
    import itertools
    import re
    from solvers.optimize.families import get_family
    from solvers.optimize.families.ccm_fe import design_of

    seen = {True: 0, False: 0}
    for kind, extra in (("btscm", [{}]), ("fscm", [{"theta_a_deg": 100.0}, {"theta_a_deg": 160.0}])):
        g = get_family(f"{kind}_fe").constraints["end_margin"]
        for pc, pj, rc, rt, ex in itertools.product((35.0, 90.0, 145.0), (35.0, 90.0, 145.0), (3.806, 4.0),
                                                    (2.5,), extra):
            inp = {"phi_c_deg": pc, "phi_j_deg": pj, "rc_mm": rc, "rt_mm": rt, **ex}
            val = g(inp, {"gap_mm": 0.38})
            try:
                build_solid(design_of(inp, {"gap_mm": 0.38}, kind))
                end_refused = False
            except ValueError as e:
                m = re.search(r"come within ([\d.]+) mm of the (root|tip) face", str(e))
                end_refused = m is not None or "cut the" in str(e)
                if m:
                    assert val == pytest.approx(2.0 - float(m.group(1)), abs=0.006)
            assert (val > 0) == end_refused, (kind, inp, val)
            seen[end_refused] += 1
    assert seen[True] >= 2 and seen[False] >= 10        # the grid has both kinds of design
    g = get_family("btscm_fe").constraints["end_margin"]
    assert g({"phi_c_deg": 145.0, "phi_j_deg": 145.0, "rc_mm": 4.0, "rt_mm": 2.5}, {"gap_mm": 0.38}) == \
        pytest.approx(2.0 - 1.96, abs=0.006)
