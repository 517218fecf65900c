"""Slow physics checks of the wing FE model: DSNM agreement (Table 6.3) and sensitivity signs (Table 6.8)."""
import math

import numpy as np
import pytest

from geometry.wing import layout_preset
from solvers.wingfe import Perturbation, WingFEOptions, compare_with_dsnm, fscm_maker, sensitivity

pytestmark = pytest.mark.slow


def test_solid_benchtop_tip_marker_matches_dsnm_3r():
    """Two independent models of the same solid spar: co-rotational beams vs rigid links
    with 3R joints. Issue acceptance: tip marker RMS difference < 2 % of the half span."""
    c = compare_with_dsnm(layout_preset("benchtop-solid"), cycles=4)
    assert c.tip_marker_rmse_pct < 2.0
    assert c.markers_rmse_pct < 2.0
    # both bend the same amount at the tip (f1), which a rigid spar would not (f1 = 0)
    assert c.objectives_fe["phi_tip_deg"] > 1.0
    assert c.objectives_fe["phi_tip_deg"] == pytest.approx(c.objectives_dsnm["phi_tip_deg"], rel=0.25)


def test_csa40_ccm_bending_angle_matches_dsnm_cj():
    """Same CJ (CSA, eq. 3.26) in both models: CCM bending-angle RMS difference < 2°."""
    c = compare_with_dsnm(layout_preset("csa-40"), cycles=4)
    assert c.cj_bending_rmse_deg is not None and c.cj_bending_rmse_deg < 2.0
    assert c.tip_marker_rmse_pct < 2.0


def test_sensitivity_signs_match_tables_6_6_and_6_8():
    """FSCM474A CJ in the LES (§6.4.2). Moving the CCM inboard (lL 42 → 40 %) increases
    both sweeps (Table 6.8 signs); a 10 % softer bending stiffness — what a thinner Rt
    does to the CJ — increases bending and sweep (Table 6.6 signs; Table 6.8's Rt row)."""
    base = {"ll_pct": 42.0, "k_phiphi": 7.4}
    tab = sensitivity(fscm_maker(), base,
                      [Perturbation("ll_pct", 40.0, "cm", 0.518, "Location lL"),
                       Perturbation("k_phiphi", 6.66, "N·m/rad", 1.0, "kφφ")], cycles=4,
                      options=WingFEOptions(ds="none"))  # the LES alone, as §6.4.2's FEA
    y0 = tab.base_objectives
    # the model lands near the dissertation's FEA FSCM474A objectives (Table 6.4:
    # 1.96°, 0.12°, 0.52 %, 1.1 %)
    assert 1.0 < y0["phi_tip_deg"] < 4.0
    assert y0["theta_tip_deg"] < 0.5
    assert 0.2 < y0["x_tip_us_pct"] < 1.5 and 0.3 < y0["x_tip_ds_pct"] < 2.5
    loc, kpp = tab.rows
    for k in ("x_tip_us_pct", "x_tip_ds_pct"):
        assert loc.rates[k] > 0, (k, loc.rates)          # Table 6.8: +0.5, +0.7 %/cm
    # with the CCM as a CJ, bending hardly depends on location (DSNM Table 6.6: 0.02 °/cm);
    # Table 6.8's 1.8 °/cm came from the full FE CCM — see docs/decisions.md
    assert abs(loc.rates["phi_tip_deg"]) < 0.1
    for k in ("phi_tip_deg", "x_tip_us_pct", "x_tip_ds_pct"):
        assert kpp.rates[k] > 0, (k, kpp.rates)
    assert "Location lL" in tab.markdown()


def test_time_step_convergence_through_contact():
    """CCM with self-contact at −2°: a 4× finer step and 10× tighter error tolerance move the
    CCM angle by < 0.25° and the tip by < 1 mm (marker accuracy, §3.6) over a cycle with
    several contact switches."""
    from dataclasses import replace
    from geometry.joint import cj_preset
    from geometry.wing import CJPlacement
    from solvers.wingfe import simulate
    cj = replace(cj_preset("csa"), phi_sc_rad=math.radians(-2.0))
    lay = replace(layout_preset("csa-40"), placements=(CJPlacement("les", 0.4, cj),))
    a = simulate(lay, cycles=2, options=WingFEOptions(samples_per_cycle=100))
    b = simulate(lay, cycles=2, options=WingFEOptions(samples_per_cycle=100, steps_per_cycle=400,
                                                       atol_m=5e-6, atol_rad=5e-5))
    sl = a.cycle_slice(-1)
    phi = a.joint_angles_rad[sl, 0, 0]
    assert phi.min() < math.radians(-2.0) < phi.max()  # it does cross into contact
    assert np.degrees(np.abs(phi - b.joint_angles_rad[sl, 0, 0])).max() < 0.25
    assert np.abs(a.markers_m["S500"][sl] - b.markers_m["S500"][sl]).max() < 1e-3
