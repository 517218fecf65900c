"""Structural candidates beyond load laws (issue 16 deliverable 3): an added point mass (an inertial
change), a skewed compliance axis at the CCM hinge and the mount (a coupling K_φψ / K_φθ), a mount
with play (dead band) and the lift-like link force. Each is checked against a closed form: angular
momentum and beam theory for the mass, the analytic compliance for the skew, the dead band's static
sag, and the words a mechanic (and the blind suite's scorer) reads."""
from __future__ import annotations

import math

import numpy as np
import pytest

from geometry.wing import layout_from_rig
from solvers.dsnm import build_model, simulate
from solvers.identify.cases import benchtop_rig
from solvers.identify.effects.structural import (BACKLASH_RIGID_C, backlash_law, skew_matrix,
                                                 structural_candidates)
from solvers.identify.model import setup_for
from solvers.kinematics.cycles import FourierSeries


def _layout(ccm: bool):
    return layout_from_rig(benchtop_rig(ccm=ccm).to_dict())


def _cands(layout):
    return {e.name: e for e in structural_candidates(layout)}


def _still(phi_rad: float = 0.0) -> FourierSeries:
    """A driver that holds the wing root at a constant angle (rad)."""
    return FourierSeries(4.0, np.array([phi_rad, 0.0]), np.array([0.0, 0.0]))


def _static(st, *, cycles: int = 8, params=None):
    """The DSNM of setup ``st`` held still under gravity: joint angles (ns, 3) at the end, the model."""
    model = build_model(st.layout, params=params or None, spar_flex=st.spar_flex, driver=_still().as_driver(),
                        frequency_hz=4.0, beta_s=st.beta_s)
    for e in st.edits:
        e(model)
    for f in st.terms:
        model.add_term(f(model, {}))
    tr = simulate(model, cycles=cycles, method="BDF", rtol=1e-8, atol=1e-12)
    return tr.q_rad[-1], model, tr


def _angular_momentum_x(model) -> float:
    """H_x (kg·m²/s) of the start state about the wing root: Σ A_k (J_k ∘ ω'_k) + m_k (r_k − wr) × v_k."""
    y, nb = model.y0, model.nb
    H = np.zeros(3)
    for k in range(nb):
        r = y[3 * k:3 * k + 3] - model.wing_root
        p = y[3 * nb + 4 * k:3 * nb + 4 * k + 4]
        e0, e = p[0], p[1:]
        ex = np.array([[0, -e[2], e[1]], [e[2], 0, -e[0]], [-e[1], e[0], 0]])
        A = (2 * e0 ** 2 - 1) * np.eye(3) + 2 * (np.outer(e, e) + e0 * ex)
        v = y[7 * nb + 3 * k:7 * nb + 3 * k + 3]
        wl = y[10 * nb + 3 * k:10 * nb + 3 * k + 3]
        H += A @ (model.inertia[k] * wl) + model.mass[k] * np.cross(r, v)
    return float(H[0])


# ------------------------------------------------------------------------------------------ point mass
@pytest.mark.parametrize("flex", [False, True])
def test_point_mass_adds_m_s_squared_to_the_spars_angular_momentum(flex):
    """A spar turning rigidly at φ̇ about the wing root: the point mass m at station s adds exactly
    m s² φ̇ to H_x (its CM shift and the parallel-axis inertia of the link holding it), on the rigid
    spar and on the 3R chain, at the tip and between joints."""
    lay = _layout(ccm=False)
    c = _cands(lay)
    base = build_model(lay, spar_flex=flex)
    phid = float(base.driver(0.0)[1])
    assert abs(phid) > 1.0
    H0 = _angular_momentum_x(base)
    for name, s in (("pointmass@tip", lay.les_reach_m), ("pointmass@mid-span", 0.5 * lay.les_reach_m)):
        e = c[name]
        m = 0.0013
        st = setup_for(lay, None, {e.params[0].name: m}, [e])
        assert st.layout.point_masses == (("les", pytest.approx(s), m),)
        model = build_model(st.layout, spar_flex=flex)
        assert sum(model.mass) == pytest.approx(sum(base.mass) + m, rel=1e-12)
        H = _angular_momentum_x(model)
        assert H - H0 == pytest.approx(m * s ** 2 * phid, rel=1e-6), name


def test_point_mass_at_a_joint_goes_to_the_outer_link():
    lay = _layout(ccm=False)
    base = build_model(lay, spar_flex=True)
    sj = base.springs[1].station_m
    from dataclasses import replace

    model = build_model(replace(lay, point_masses=(("les", sj, 0.002),)), spar_flex=True)
    k = base.springs[1].outer
    assert model.mass[k] == pytest.approx(base.mass[k] + 0.002)
    assert model.mass[k - 1] == pytest.approx(base.mass[k - 1])
    with pytest.raises(ValueError, match="point_masses\\[0\\] mass_kg"):
        replace(lay, point_masses=(("les", 0.3, -0.001),))
    with pytest.raises(ValueError, match="point_masses\\[0\\] station_m"):
        replace(lay, point_masses=(("les", 0.7, 0.001),))
    assert type(lay).from_dict(replace(lay, point_masses=(("les", 0.3, 0.001),)).to_dict()).point_masses == \
        (("les", 0.3, 0.001),)


def test_tip_mass_sags_the_3r_spar_as_a_cantilever_with_an_end_load():
    """Held still under gravity, a tip mass m sags the flexible (3R) spar's tip by the 3R chain's end-load
    deflection (Table 3.1 joints and coefficients) and within 3 % of Euler–Bernoulli's m g L³/(3 EI)."""
    lay = _layout(ccm=False)
    e = _cands(lay)["pointmass@tip"]
    m = 0.004
    tips = []
    for mass in (0.0, m):
        st = setup_for(lay, None, {e.params[0].name: mass}, [e], beta_s=0.02)
        _q, model, tr = _static(st, cycles=8)
        tips.append(float(tr.markers([lay.les_reach_m])[-1, 0, 2]))
    from solvers.dsnm.model import PRB_3R_COEFFS, PRB_3R_FRACTIONS

    EI = lay.les.ei_nm2
    L = lay.les_reach_m - lay.spar_rod_start_m("les")
    F = m * 9.81
    # the 3R chain's own closed form: Σ F (L − s_i)² / K_i, K_i = c_i EI / L (+2.1 % over 1/3)
    prb = F * L ** 3 / EI * sum((1 - f) ** 2 / c for f, c in zip(PRB_3R_FRACTIONS, PRB_3R_COEFFS))
    assert tips[1] - tips[0] == pytest.approx(prb, rel=0.005)
    assert tips[1] - tips[0] == pytest.approx(F * L ** 3 / (3 * EI), rel=0.03)      # Euler–Bernoulli


# ------------------------------------------------------------------------------------------ skew
def test_skew_matrix_turns_the_principal_axes():
    K = np.diag([1.7, 17.0, 17.0])
    al = math.radians(12.0)
    Kp = skew_matrix(K, 0, 2, al)
    n = np.array([math.cos(al), 0.0, math.sin(al)])
    assert Kp @ n == pytest.approx(1.7 * n)
    assert Kp[0, 2] == pytest.approx((1.7 - 17.0) * math.sin(al) * math.cos(al))
    assert np.allclose(Kp, Kp.T)


def test_ccm_skew_static_sweep_against_the_analytic_compliance():
    """The rigid spar held still under gravity (a flapping moment M at the CCM hinge): with the hinge's
    compliance axis skewed by α toward sweep, the hinge sweeps by ψ = φ · C_ψφ / C_φφ, C = K'⁻¹ of the
    skewed stiffness (analytic: sin α cos α (1/kφ − 1/kψ) / (cos² α/kφ + sin² α/kψ)); without skew ψ = 0."""
    lay = _layout(ccm=True)
    e = _cands(lay)["skew@CCM:phi-psi"]
    al = math.radians(8.0)
    params = {"beta_c": 0.05}
    st0 = setup_for(lay, None, {}, [], spar_flex=False)
    q0, model0, _ = _static(st0, params=params)
    j = next(k for k, s in enumerate(model0.springs) if s.kind == "cj")
    kphi, kpsi = float(model0.sK[j, 0, 0]), float(model0.sK[j, 2, 2])
    assert abs(q0[j, 0]) > 1e-3 and abs(q0[j, 2]) < 1e-6 * abs(q0[j, 0]) + 1e-12
    st = setup_for(lay, None, {e.params[0].name: al}, [e], spar_flex=False)
    q, model, _ = _static(st, params=params)
    s, c = math.sin(al), math.cos(al)
    ratio = s * c * (1 / kphi - 1 / kpsi) / (c * c / kphi + s * s / kpsi)
    assert q[j, 2] / q[j, 0] == pytest.approx(ratio, rel=0.02)
    assert e.place.startswith("the CCM hinge") and "about x" in e.axis and "about z" in e.axis


def test_mount_skew_needs_the_mount_and_turns_its_axis():
    lay = _layout(ccm=True)
    c = _cands(lay)
    e = c["law@mount:phi:skew_psi"]
    assert e.requires == ("clamp_compliance",)
    from solvers.identify.effects import REGISTRY

    clamp = REGISTRY["clamp_compliance"]
    st = setup_for(lay, None, {"clamp_compliance_rad_per_nm": 0.02, e.params[0].name: 0.3}, [clamp, e])
    model = build_model(st.layout, spar_flex=True)
    K0 = model.sK[model.spring_index("clamp")].copy()
    for f in st.edits:
        f(model)
    assert model.sK[model.spring_index("clamp")] == pytest.approx(skew_matrix(K0, 0, 2, 0.3))
    assert "mount" in e.title and "about x" in e.title and "about z" in e.title
    own = c["mount:skew_psi"]                          # its own joint: a candidate from round 1
    assert not own.requires
    vals = {own.params[0].name: 0.02, own.params[1].name: 0.3}
    st = setup_for(lay, None, vals, [own])
    model = build_model(st.layout, spar_flex=True)
    for f in st.edits:
        f(model)
    assert model.sK[model.spring_index("clamp")] == pytest.approx(skew_matrix(np.diag([50.0, 500.0, 500.0]), 0, 2, 0.3))
    assert not setup_for(lay, None, {own.params[1].name: 0.3}, [own]).edits      # no mount, no skew
    # … so its axis is screened on a mount of the probe compliance (select._screen_one holds probe_with while
    # α is probed): the α column's model has the skewed joint (from c = 0 it had none: Δχ² 0 on the blind case)
    held = dict(own.probe_with)
    assert held == {own.params[0].name: own.params[0].probe}
    st = setup_for(lay, None, {**held, own.params[1].name: own.params[1].probe}, [own])
    model = build_model(st.layout, spar_flex=True)
    for f in st.edits:
        f(model)
    K = model.sK[model.spring_index("clamp")]
    assert K[0, 2] == pytest.approx((100.0 - 1000.0) * math.sin(0.1) * math.cos(0.1))   # K_φψ = (K_φ − K_ψ) s c


def test_added_compliance_divides_one_axis_stiffness_only():
    """compliance@<joint>:<axis> with x: K_aa → K_aa/(1 + x), every other entry of that joint's and the
    other joints' stiffness unchanged; x = 0 leaves the model alone (no edit)."""
    lay = _layout(ccm=False)
    e = _cands(lay)["compliance@3r-les-1:theta"]
    st = setup_for(lay, None, {e.params[0].name: 0.5}, [e])
    model = build_model(st.layout, spar_flex=True)
    K0 = model.sK.copy()
    for f in st.edits:
        f(model)
    j = model.spring_index("3r-les-1")
    want = K0.copy()
    want[j, 1, 1] = K0[j, 1, 1] / 1.5
    assert model.sK == pytest.approx(want)
    assert not setup_for(lay, None, {e.params[0].name: 0.0}, [e]).edits


# ------------------------------------------------------------------------------------------ backlash
def test_backlash_law_and_its_dsnm_torque():
    """The mount joint's linear spring plus the dead-band correction equals k(q ∓ b) outside ±b, 0 inside."""
    lay = _layout(ccm=False)
    e = _cands(lay)["mount:backlash"]
    c, b = 0.01, math.radians(0.5)
    st = setup_for(lay, None, {"mount_backlash_compliance_rad_per_nm": c, "mount_backlash_rad": b}, [e])
    model = build_model(st.layout, spar_flex=True)
    term = st.terms[0](model, {})
    k = 1.0 / (BACKLASH_RIGID_C + c)
    j = model.spring_index("clamp")
    assert float(model.sK[j, 0, 0]) == pytest.approx(k)
    for q in (-3 * b, -1.01 * b, -0.5 * b, 0.0, 0.3 * b, b, 2 * b, 0.5):
        total = k * q + term.law(np.array([q, 0.0, 0.0]), np.zeros(3))
        assert total == pytest.approx(backlash_law(q, k, b), abs=1e-12 * k), q
    assert backlash_law(0.5 * b, k, b) == 0.0 and backlash_law(2 * b, k, b) == pytest.approx(k * b)


def test_backlash_mount_sags_through_its_play():
    """The rigid spar held still under gravity sags at the mount by M/K without play and by b + M/K
    with it (M the spar's weight moment about the mount joint)."""
    lay = _layout(ccm=False)
    e = _cands(lay)["mount:backlash"]
    c, b = 0.01, math.radians(0.5)
    qs = []
    for bb in (0.0, b):
        st = setup_for(lay, None, {"mount_backlash_compliance_rad_per_nm": c, "mount_backlash_rad": bb}, [e],
                       spar_flex=False, beta_s=0.005)
        q, model, _ = _static(st, cycles=10)
        qs.append(float(q[model.spring_index("clamp"), 0]))
    j = model.spring_index("clamp")
    s0 = model.springs[j].station_m
    M = sum(float(model.mass[k]) * 9.81 * (L.cm_station_m - s0) for k, L in enumerate(model.links)
            if k >= model.springs[j].outer)
    K = 1.0 / (BACKLASH_RIGID_C + c)
    assert abs(qs[0]) == pytest.approx(M / K, rel=0.02)
    assert abs(qs[1]) - abs(qs[0]) == pytest.approx(b, rel=0.01)
    assert math.copysign(1, qs[0]) == math.copysign(1, qs[1])


# ------------------------------------------------------------------------------------------ words, count
def test_new_candidates_name_place_and_axis_as_a_mechanic_and_the_scorer_read_them():
    """Each new candidate's words name its place and axis ("tip" … "along z", "mount" … "about x",
    "hinge" … "about z", "spar" … "along x"): what benchmarks/blind/score.py's place_axis_match reads."""
    import importlib.util
    from pathlib import Path

    spec = importlib.util.spec_from_file_location("score", Path(__file__).parent.parent / "benchmarks/blind/score.py")
    score = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(score)
    ccm, solid = _cands(_layout(True)), _cands(_layout(False))
    lift = next(n for n in ccm if n.endswith(":x:quad<z") and "les7" in n)

    def finding(e):
        return {"effect": e.name, "title": e.title, "place": e.place, "axis": e.axis}

    cases = [(solid["pointmass@tip"], "spar tip", ["z"]), (ccm["skew@CCM:phi-psi"], "ccm", ["x", "z"]),
             (ccm["mount:skew_psi"], "mount", ["x", "z"]),
             (ccm["mount:backlash"], "mount", ["x"]), (ccm["law@mount:phi:skew_psi"], "mount", ["x", "z"]),
             (ccm[lift], "outboard spar", ["x"])]
    for e, place, axis in cases:
        assert score.place_axis_match(finding(e), {"place": place, "axis": axis}), e.name
    # the candidate count (docs/decisions.md): solid 39 → 48, CCM 74 → 87 (14 of them wait for a mount joint),
    # + 1 each for sel21's compound candidate (the clamp compliance with its cubic law)
    assert (len(solid), len(ccm)) == (49, 88)
