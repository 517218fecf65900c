"""The CCM stand-in (declared: not FE) is calibrated to FSCM474A and shows the behaviour
SPEC §4 expects of the real CCM, so studies on it exercise the real trade-offs."""
import math

import pytest

from solvers.optimize.families import ccm_length_m, ccm_standin, evaluate_design

FSCM474A = dict(phi_c_deg=66, phi_j_deg=105, theta_a_deg=120, rc_mm=3.6, rt_mm=3.6)
BTSCM456A = dict(phi_c_deg=84.3, phi_j_deg=121.2, rc_mm=3.4, rt_mm=4.0)


def test_calibrated_to_fscm474a_cj():
    down = ccm_standin(FSCM474A, {"case": "downstroke"})
    k_phiphi = 0.635 / math.radians(down["abs_phi_tip_deg"])
    assert k_phiphi == pytest.approx(7.4, rel=0.05)                     # SPEC §5: 7.4 N·m/rad
    # eq. 5.9 coupling ratio θ/φ = kθφ/kθθ = 1.1/5.9
    assert down["theta_tip_deg"] / down["phi_tip_deg"] == pytest.approx(1.1 / 5.9, rel=0.2)
    assert down["mass_kg"] == pytest.approx(7.4e-3, rel=0.02)           # "weighed 7.4 g as made"
    assert down["psi_tip_deg"] < 0                                       # forward sweep in downstroke


def test_length_eq_2_1():
    L = ccm_length_m(math.radians(90), math.radians(90), 3e-3, 3e-3)
    assert L == pytest.approx(2 * 4.5e-3 + 0 + 0 + 31.75e-3)


def test_trends_of_spec_section_4():
    thin = ccm_standin({**BTSCM456A, "rt_mm": 2.6}, {"case": "upstroke"})
    thick = ccm_standin(BTSCM456A, {"case": "upstroke"})
    assert thin["phi_tip_deg"] > thick["phi_tip_deg"] > 0
    assert thin["peak_von_mises_pa"] > thick["peak_von_mises_pa"]
    # φj > 90° gives negative twist in upstroke; φj = 90° none
    assert thick["theta_tip_deg"] < 0
    assert abs(ccm_standin({**BTSCM456A, "phi_j_deg": 90}, {"case": "upstroke", "sweep_moment_nm": 0})["theta_tip_deg"]) < 1e-9
    # BTSCM: the gap closes in downstroke → stiffer in −φ than in +φ
    down = ccm_standin(BTSCM456A, {"case": "downstroke", "sweep_moment_nm": 0})
    up = ccm_standin(BTSCM456A, {"case": "upstroke", "sweep_moment_nm": 0})
    assert abs(down["phi_tip_deg"]) < 0.8 * up["phi_tip_deg"]
    # FSCM with ϑa in [90°, 180°]: the gap closes in upstroke, downstroke is the flexible stroke
    fu = ccm_standin(FSCM474A, {"case": "upstroke", "sweep_moment_nm": 0})
    fd = ccm_standin(FSCM474A, {"case": "downstroke", "sweep_moment_nm": 0})
    assert abs(fd["phi_tip_deg"]) > abs(fu["phi_tip_deg"])
    # ϑa couples bending to sweep: none at ϑa = 0 with φj = 90°, some at 120°
    z = ccm_standin({**FSCM474A, "theta_a_deg": 0, "phi_j_deg": 90}, {"case": "downstroke", "sweep_moment_nm": 0})
    assert abs(z["psi_tip_deg"]) < 1e-9 and abs(fd["psi_tip_deg"]) > 0.5


def test_impossible_design_fails_cleanly():
    r = evaluate_design("fscm_standin", {}, {**FSCM474A, "rc_mm": 1.0, "rt_mm": 2.0})
    assert r["status"] == "failed" and "inner radius" in r["error"]
