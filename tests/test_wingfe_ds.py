"""Diagonal spar and LES–DS collar of the wing FE (issue 15): analytic statics of the collar,
the full wing against the DSNM (which has the same DS and collar), and the CJ cache."""
import json
import math

import numpy as np
import pytest

from solvers.wingfe.beam import BeamSection, circular_section
from solvers.wingfe.integrate import solve_static
from solvers.wingfe.model import Structure

L, A_DS = 0.4, 0.15
SEC = circular_section(3.96e-3, 134e9, 1600.0)
GJ = 5e9 * math.pi * 3.96e-3 ** 4 / 32
ROD = BeamSection(SEC.ea_n, GJ, SEC.ei2_nm2, SEC.ei3_nm2, SEC.mass_per_m)
DS = circular_section(1.8e-3, 134e9, 1600.0, stiffness_scale=1e4)  # a rigid lever (the analytic case)


def les_with_collar(k_t, k_r, n=10):
    """LES cantilever along y (clamped at 0), its tip collared to a DS pinned at (−a, L, 0)
    that runs along +x to the tip."""
    s = Structure(gravity=(0, 0, 0))
    les = [s.add_node((0, L * i / n, 0)) for i in range(n + 1)]
    for i in range(n):
        s.add_beam(les[i], les[i + 1], ROD)
    ds = [s.add_node((-A_DS + A_DS * i / 4, L, 0)) for i in range(5)]
    for i in range(4):
        s.add_beam(ds[i], ds[i + 1], DS)
    s.clamp(les[0])
    s.pin(ds[0])
    s.add_collar(les[-1], ds[-1], (1, 0, 0), (0, 0, 1), k_t, k_r)
    return s.finalize(), les[-1], ds[-1]


@pytest.mark.parametrize("k_r, expected", [
    # rotational alignment rigid: the pinned DS rolls with the tip's bending slope (its roll is free),
    # and a deflection w must twist the LES by w/a (the DS is a lever pinned a from the tip):
    # F = (3EI/L³ + GJ/(L a²))·w
    (1e4, lambda F: F / (3 * ROD.ei2_nm2 / L ** 3 + GJ / (L * A_DS ** 2))),
    # point-on-line only: the pinned DS swings and the tip slides along it, so nothing resists
    (0.0, lambda F: F * L ** 3 / (3 * ROD.ei2_nm2)),
])
def test_collar_kinematics_match_analytic_cantilever(k_r, expected):
    s, tip, dtip = les_with_collar(1e7, k_r)
    F = np.zeros(s.ndof)
    F[s.dof[tip, 2]] = 1e-3
    q = solve_static(s, F, n_load_steps=1)
    w = q[s.dof[tip, 2]]
    assert w == pytest.approx(expected(1e-3), rel=0.01)
    g = s.collar_gaps(q)[0]
    assert np.abs(g[:3]).max() < 1e-3 * w            # the tip stays on the DS line
    if k_r:
        assert q[s.dof[dtip, 3]] == pytest.approx(q[s.dof[tip, 3]], rel=1e-3)  # DS roll = LES slope
        assert abs(q[s.dof[tip, 4]]) == pytest.approx(w / A_DS, rel=0.01)       # twist = w / a
    else:
        assert abs(q[s.dof[tip, 4]]) < 1e-6 * w / A_DS                          # no twist


def test_full_wing_model_has_the_ds_pinned_and_collared():
    from geometry.wing import layout_preset
    from solvers.wingfe import WingFEOptions, build_wing
    lay = layout_preset("solid")
    m = build_wing(lay)
    s = m.structure
    assert len(m.ds_nodes) > 4 and s.pinned == [m.ds_nodes[0]] and len(s.collars) == 1
    # spar masses: LES 503 mm Ø3.96 + DS 510 mm Ø1.8 at 1600 kg/m³ (Table 6.1–6.2)
    assert s.mass_total == pytest.approx(lay.les.mass_kg + lay.ds.mass_kg, rel=1e-6)
    c = s.collars[0]
    assert np.allclose(s.X[c.les], lay.interface_point) and np.allclose(s.X[c.ds], lay.interface_point)
    m0 = build_wing(lay, WingFEOptions(ds="none"))
    assert not m0.ds_nodes and not m0.structure.collars
    assert m0.structure.mass_total == pytest.approx(lay.les.mass_kg, rel=1e-6)
    with pytest.raises(ValueError, match="ds"):
        WingFEOptions(ds="rigid")


def test_cj_cache_offline_miss_names_the_command(tmp_path):
    from geometry.joint import cj_preset
    from solvers.wingfe.sensitivity import CJCache, FSCM474A_DESIGN
    p = tmp_path / "c.json"
    c = CJCache(p, "coarse", 5, offline=True)
    with pytest.raises(ValueError, match="workbench cj fscm --phi-c 66 --phi-j 115"):
        c({**FSCM474A_DESIGN, "phi_j_deg": 115.0})
    # a saved entry is found again by design, mesh and steps (not by other keys such as ll_pct)
    cj = cj_preset("fscm474a")
    c.entries[(__import__("solvers.wingfe.sensitivity", fromlist=["x"])._design_key(FSCM474A_DESIGN), "coarse", 5)] = (
        {"design": dict(FSCM474A_DESIGN), "mesh": "coarse", "steps": 5, "command": "x", "cj": cj.to_dict()}, cj)
    c.save(regenerate="cmd")
    assert json.loads(p.read_text())["schema"] == "wingfe-cj-cache/1"
    c2 = CJCache(p, "coarse", 5, offline=True)
    assert c2({"ll_pct": 40.0, **FSCM474A_DESIGN}).k_phiphi == pytest.approx(7.4)
    with pytest.raises(ValueError, match="mesh"):
        CJCache(p, "fine")


@pytest.mark.slow
def test_full_wing_with_ds_matches_dsnm_with_its_collar():
    """FSCM474A wing (§6.4.2 layout) with the DS: two independent models (beams + penalty collar vs
    rigid links + 3R joints + constraint collar) of the same wing. Tip marker within 0.5 % of R,
    CCM bending within 0.2°, every objective within 25 % (twist: 0.2°)."""
    from solvers.wingfe import WingFEOptions, compare_with_dsnm
    from workbench.commands.wingfe import layout_for
    c = compare_with_dsnm(layout_for("fscm474a"), cycles=4)
    assert c.tip_marker_rmse_pct < 0.5 and c.cj_bending_rmse_deg < 0.2
    for k, tol in (("phi_tip_deg", 0.25), ("x_tip_us_pct", 0.25), ("x_tip_ds_pct", 0.25)):
        assert c.objectives_fe[k] == pytest.approx(c.objectives_dsnm[k], rel=tol), k
    assert c.objectives_fe["theta_tip_deg"] == pytest.approx(c.objectives_dsnm["theta_tip_deg"], abs=0.2)
    # the DS matters: without it the twist drops to the LES-alone value (Table 6.4's FEA: 0.12°)
    c0 = compare_with_dsnm(layout_for("fscm474a"), cycles=4, options=WingFEOptions(ds="none"))
    assert c0.objectives_fe["theta_tip_deg"] < 0.5 * c.objectives_fe["theta_tip_deg"]


def test_gravity_sag_of_the_les_matches_beam_theory_and_the_ds_adds_to_it():
    """At the rest pose (driver 0) gravity alone: the benchtop LES (0.5 m, Ø4 mm, clamped at the
    wing root) sags wL⁴/8EI with w = ρAg (+z down); the full wing's LES sags more with the DS
    hanging from it through the collar than alone."""
    from geometry.wing import layout_preset
    from solvers.wingfe import WingFEOptions, build_wing
    lay = layout_preset("benchtop-solid")
    m = build_wing(lay)
    q = solve_static(m.structure, np.zeros(m.structure.ndof), n_load_steps=1)
    sp = lay.les
    w = sp.density_kg_m3 * sp.area_m2 * 9.81
    tip = m.point(q, lay.les_reach_m)
    assert tip[2] - m.point(np.zeros_like(q), lay.les_reach_m)[2] == pytest.approx(
        w * sp.length_m ** 4 / (8 * sp.ei_nm2), rel=0.02)
    full = layout_preset("solid")
    sag = {}
    for ds in ("none", "collar"):
        mf = build_wing(full, WingFEOptions(ds=ds))
        qf = solve_static(mf.structure, np.zeros(mf.structure.ndof), n_load_steps=2)
        sag[ds] = mf.point(qf, full.les_reach_m)[2] - mf.point(np.zeros_like(qf), full.les_reach_m)[2]
        if ds == "collar":
            assert np.abs(mf.structure.collar_gaps(qf)[0, :3]).max() < 1e-5
    assert 0 < sag["none"] < sag["collar"]
