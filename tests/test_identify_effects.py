"""The candidate effects as DSNM terms (solvers.identify.effects, solvers.identify.model), checked against statics and
closed-form integrals — independent of the search that uses them."""
from __future__ import annotations

import math

import numpy as np
import pytest

from solvers.identify.effects import REGISTRY
from solvers.identify.effects.clamp import CLAMP_STATION_M
from solvers.identify.model import MassDampingTerm, SparDragTerm, ccm_spring_index, setup_for
from solvers.identify.cases import benchtop_rig
from solvers.kinematics.cycles import FourierSeries, line_angle

STATIC = {"rtol": 1e-9, "atol": 1e-11, "min_cycles": 8, "steady_tol_m": 1e-9, "max_cycles": 60}


def _layout():
    from geometry.wing import layout_from_rig

    rig = benchtop_rig(markers=(("S100", 0.10), ("S250", 0.25), ("S475", 0.475), ("S500", 0.50)))
    return layout_from_rig(rig.to_dict())


def _static(values: dict, effects=(), labels=("S100", "S250", "S475", "S500")) -> np.ndarray:
    """Markers (relative to WR) at rest under gravity with the driver held at 0 (mean of the last cycle)."""
    drv = FourierSeries(4.0, np.zeros(2), np.zeros(2))
    st = setup_for(_layout(), drv, values, [REGISTRY[e] for e in effects], spar_flex=False)
    return st.simulate(np.arange(16) / 16, labels, **STATIC).mean(axis=0)


def _cj_angle(m: np.ndarray) -> float:
    """CJ bending angle (CJ at 0.2 m): outer link line (S250→S500) minus inner link line (WR→S100), rad."""
    return float(line_angle(m[1], m[3]) - line_angle(np.zeros(3), m[0]))


@pytest.mark.slow
def test_contact_angle_offset_moves_the_spring_zero_by_q0():
    """Linear CJ (ka = 0): gravity sag + q0, so the offset changes the rest angle by exactly q0."""
    base = {"ks_nm_per_rad": 1.7, "ka_rel": 0.0, "phi_sc_rad": math.radians(-4.0), "beta_c_s": 0.01}
    q0 = math.radians(1.5)
    a0 = _cj_angle(_static(base))
    a1 = _cj_angle(_static({**base, "neutral_offset_rad": q0}, ("contact_angle_offset",)))
    assert abs(a0) > 1e-4                        # gravity bends the CJ
    assert abs((a1 - a0) - q0) < 0.01 * q0, (a0, a1)


@pytest.mark.slow
def test_cubic_stiffness_obeys_the_static_balance():
    """ks(q + κq³) = M: with a soft CJ the gravity moment M = ks·q_lin gives q_κ from the cubic."""
    from scipy.optimize import brentq

    base = {"ks_nm_per_rad": 0.08, "ka_rel": 0.0, "phi_sc_rad": math.radians(-40.0), "beta_c_s": 0.05}
    kap = 8.0
    q_lin = _cj_angle(_static(base))
    q_k = _cj_angle(_static({**base, "stiffness_cubic_1_rad2": kap}, ("stiffness_nonlinearity",)))
    # the gravity moment depends on the outer link's angle only through cos(): solve with that included
    expect = brentq(lambda q: q + kap * q ** 3 - q_lin * math.cos(q) / math.cos(q_lin), -1, 1)
    assert abs(q_lin) > 0.05
    assert abs(q_k - expect) < 0.02 * abs(q_lin - expect) + 1e-4, (q_lin, q_k, expect)


@pytest.mark.slow
def test_clamp_compliance_turns_the_spar_by_c_times_the_root_moment():
    """The clamp joint's static rotation equals c × the gravity moment of everything outboard of it."""
    from solvers.dsnm import build_model

    base = {"ks_nm_per_rad": 1.7, "ka_rel": 0.0, "phi_sc_rad": math.radians(-4.0), "beta_c_s": 0.01}
    c = 0.02
    m0 = _static(base)
    m1 = _static({**base, "clamp_compliance_rad_per_nm": c}, ("clamp_compliance",))
    pivot = np.array([0.0, CLAMP_STATION_M, 0.0])
    root_turn = float(line_angle(pivot, m1[0]) - line_angle(pivot, m0[0]))
    model = build_model(_layout(), spar_flex=False)
    M = sum(L.mass_kg * 9.81 * (L.cm_station_m - CLAMP_STATION_M) for L in model.links if L.spar == "les")
    assert abs(root_turn) > 5e-4
    assert abs(abs(root_turn) - c * M) < 0.03 * c * M, (root_turn, c * M)


def test_drag_moment_matches_the_blade_element_integral():
    """A straight spar spinning about x at ω through the wing root: the drag moment about the root is
    ½ρ Cd d ω² ∫ s³ ds over the rod outside the CCM block (midpoint rule, 4 stations per piece)."""
    from solvers.dsnm import build_model

    lay = _layout()
    model = build_model(lay, spar_flex=False)
    cd, om = 1.5, 12.0
    term = SparDragTerm.for_model(model, cd)
    nb = model.nb
    wr = np.asarray(model.wing_root, float)
    r = np.array([wr + np.array([0.0, L.cm_station_m, 0.0]) for L in model.links])
    A = np.repeat(np.eye(3)[None], nb, axis=0)
    w = np.tile([om, 0.0, 0.0], (nb, 1))
    v = np.cross(w, r - wr)
    F, T = term(0.0, r, A, v, w, None, None)
    Mx = float(np.sum(np.cross(r - wr, F)[:, 0] + T[:, 0]))
    pl = lay.placements[0]
    c = pl.center_frac * lay.les.length_m
    a, b = c - pl.cj.length_m / 2, c + pl.cj.length_m / 2
    L = lay.les.length_m
    integral = (a ** 4 - 0.0) / 4 + (L ** 4 - b ** 4) / 4
    expect = -0.5 * 1.2 * cd * lay.les.diameter_m * om ** 2 * integral
    assert abs(Mx / expect - 1) < 0.02, (Mx, expect)


def test_mass_damping_dissipates_and_is_proportional_to_mass():
    from solvers.dsnm import build_model

    model = build_model(_layout(), spar_flex=False)
    term = MassDampingTerm.for_model(model, 3.0)
    rng = np.random.default_rng(0)
    nb = model.nb
    from scipy.spatial.transform import Rotation

    A = Rotation.random(nb, random_state=1).as_matrix()
    v, w = rng.normal(size=(nb, 3)), rng.normal(size=(nb, 3))
    F, T = term(0.0, None, A, v, w, None, None)
    assert np.allclose(F, -3.0 * model.mass[:, None] * v)
    power = float(np.sum(F * v) + np.sum(T * w))
    assert power < 0
    with pytest.raises(ValueError, match="mass_damping_1_s"):
        MassDampingTerm.for_model(model, -1.0)


def test_every_effect_changes_the_dsnm_or_its_output():
    """Each registered effect reaches the DSNM (a hook) or the markers (an output transform)."""
    from solvers.dsnm import build_model

    model = build_model(_layout(), spar_flex=False)
    assert model.springs[ccm_spring_index(model)].kind == "cj"
    for e in REGISTRY.values():
        assert e.dsnm is not None or e.output is not None, e.name
        if e.dsnm is None:
            continue
        st = setup_for(_layout(), FourierSeries(4.0, np.array([0.0, 0.3]), np.zeros(2)),
                       {p.name: p.absent + p.probe for p in e.params}, [e], spar_flex=False)
        changed = bool(st.terms) or bool(st.edits) or st.spar_flex or len(st.layout.placements) != len(_layout().placements) or \
            st.driver.t0_s != 0.0 or st.params.get("cj0.phi_sc") is not None
        assert changed, e.name


# the compiled-vs-numpy equality of every term moved to tests/test_dsnm_terms.py (the terms live in solvers/dsnm/terms)


@pytest.mark.slow
def test_compiled_terms_simulate_like_the_python_path():
    """One steady cycle with drag + friction + cubic stiffness compiled equals the same model run with
    the terms as Python callables (scipy differencing its own Jacobian) to integrator accuracy."""
    drv = FourierSeries(4.3, np.array([0.0, 0.5]), np.zeros(2))
    vals = {"ks_nm_per_rad": 1.7, "ka_rel": 3.88, "phi_sc_rad": math.radians(-4.0), "beta_c_s": 0.0028,
            "drag_cd": 2.0, "friction_nm": 0.008, "stiffness_cubic_1_rad2": 4.0}
    effs = [REGISTRY[e] for e in ("aero_drag", "joint_friction", "stiffness_nonlinearity")]
    st = setup_for(_layout(), drv, vals, effs, spar_flex=False)
    tau = np.arange(64) / 64
    sim = {"rtol": 1e-8, "atol": 1e-10, "steady_tol_m": 1e-8, "min_cycles": 6}
    fast = st.simulate(tau, ("S250", "S500"), **sim)
    st_py = setup_for(_layout(), drv, vals, effs, spar_flex=False)
    wrapped = []
    for fac in st_py.terms:
        wrapped.append(type(fac)(lambda model, fac=fac: (lambda t=fac(model, {}): (lambda *a: t(*a)))()))
    st_py.terms = wrapped
    slow = st_py.simulate(tau, ("S250", "S500"), **sim)
    plain = setup_for(_layout(), drv, {k: vals[k] for k in list(vals)[:4]}, spar_flex=False).simulate(tau, ("S250", "S500"), **sim)
    assert np.max(np.abs(fast - plain)) > 1e-3       # the terms matter (> 1 mm)
    assert np.max(np.abs(fast - slow)) < 2e-6, np.max(np.abs(fast - slow))


def test_clamp_is_a_root_placement_and_the_3r_chain_starts_after_it():
    """With clamp compliance and 3R flexibility together, the spar inboard of the clamp is rigid and the
    3R joints of the inboard segment sit at Table 3.1's fractions of [clamp end, CCM start] — not in the
    10 mm clamp piece (tiny stiff links) and not removed as "between two CJs"."""
    from solvers.dsnm import PRB_3R_FRACTIONS, build_model

    drv = FourierSeries(4.3, np.array([0.0, 0.5]), np.zeros(2))
    vals = {"clamp_compliance_rad_per_nm": 0.02}
    st = setup_for(_layout(), drv, vals, [REGISTRY["clamp_compliance"]], spar_flex=True)   # the 3R baseline
    clamp = st.layout.placements[-1]
    assert clamp.kind == "root" and st.spar_flex
    model = build_model(st.layout, spar_flex=True)
    r3 = sorted(s.station_m for s in model.springs if s.kind == "3r")
    lay = st.layout
    a0, _c, b0, _p = [x for x in lay.cj_intervals("les") if x[3].kind == "cj"][0]
    clamp_end = CLAMP_STATION_M + clamp.cj.length_m / 2
    expect = [clamp_end + f * (a0 - clamp_end) for f in PRB_3R_FRACTIONS]
    assert len(r3) == 6
    assert np.allclose(r3[:3], expect, atol=1e-9), (r3, expect)
    assert min(r3) > CLAMP_STATION_M
    from geometry.wing import CJPlacement
    with pytest.raises(ValueError, match="placement.kind"):
        CJPlacement("les", 0.1, clamp.cj, kind="clamp")
    back = CJPlacement.from_dict(clamp.to_dict())
    assert back.kind == "root" and back.to_dict() == clamp.to_dict()
