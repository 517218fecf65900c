"""DSNM physics checks against analytic results and the behaviour of §3.4–3.5 (issue 4 acceptance)."""
import math

import numpy as np
import pytest

from geometry.wing import CJPlacement, layout_preset
from solvers.dsnm import (DivergenceError, Trajectory, WallTimeExceeded, build_model, project_velocities,
                          simulate)

from dsnm_cases import benchtop, case_ab_layout, cj, still


def _cj_q(tr, cycle=-1):
    k = tr.spring_kinds.index("cj")
    return tr.q_rad[tr.cycle_slice(cycle), k, :]


def test_model_sizes_table_4_2():
    """Solid LES with 3R joints: 5 links / 9 DOF; one CJ in the LES: 9 links / 21 DOF (Table 4.2, 3.2)."""
    m = build_model(layout_preset("benchtop-solid"))
    assert (m.n_links, m.dof, m.n_states) == (5, 9, 65)
    m = build_model(layout_preset("csa-40"))
    assert (m.n_links, m.dof, m.n_states, m.n_constraints) == (9, 21, 117, 33)   # Table 3.2 case A
    assert build_model(layout_preset("csa-40"), spar_flex=False).dof == 3


def test_small_motion_frequency_matches_sqrt_k_over_i():
    """One CJ, rigid links, no gravity, root held: small bending oscillation at √(k/I) within 1 %."""
    k = 2.0
    lay = benchtop([CJPlacement("les", 0.5, cj(k=(k, 3.0, 4.0)))], gravity=(0, 0, 0))
    m = build_model(lay, spar_flex=False, driver=still, frequency_hz=1.0)
    outer = m.springs[0].outer
    joint = m.springs[0].station_m
    L = m.links[outer]
    I = L.inertia_kg_m2[0] + L.mass_kg * (L.cm_station_m - joint) ** 2
    y = m.y0.copy()
    y[10 * m.nb + 3 * outer] = 1e-3                     # ω′x of the outer link
    m.y0 = project_velocities(m, y, 0.0)
    tr = simulate(m, cycles=1, rtol=1e-10, atol=1e-12, samples_per_cycle=4000)
    phi = tr.q_rad[:, 0, 0]
    t = tr.t_s
    s = np.sign(phi[1:]) != np.sign(phi[:-1])
    idx = np.nonzero(s & (np.abs(phi[1:]) + np.abs(phi[:-1]) > 0))[0][1:]
    tz = t[idx] - phi[idx] * (t[idx + 1] - t[idx]) / (phi[idx + 1] - phi[idx])
    period = 2 * np.mean(np.diff(tz))
    w_sim = 2 * math.pi / period
    w_ref = math.sqrt(k / I)
    assert len(tz) > 10
    assert abs(w_sim / w_ref - 1) < 0.01, (w_sim, w_ref)


def test_constraint_stabilisation_fig_3_8():
    """100 cycles of a one-CJ benchtop model: with Baumgarte stabilisation max |Φ| and |Φ̇| stay
    below 1e-4; without it (same integrator tolerance) they grow past 1e-4 (Fig. 3.8)."""
    lay = case_ab_layout(ka=3.22)
    kw = dict(cycles=100, rtol=1e-5, atol=1e-7, samples_per_cycle=50)
    on = simulate(build_model(lay, spar_flex=False), stabilize=True, **kw)
    off = simulate(build_model(lay, spar_flex=False), stabilize=False, **kw)
    assert on.max_constraint_error < 1e-4 and on.max_velocity_error < 1e-4
    assert off.max_constraint_error > 1e-4 and off.max_velocity_error > 1e-4
    # the unstabilised error grows: last 10 cycles worse than the first 10
    n = 50 * 10
    assert off.constraint_error[-n:].max() > 10 * off.constraint_error[:n].max()


@pytest.fixture(scope="module")
def cases_ab():
    a = simulate(case_ab_layout(ka=0.0), cycles=6)
    b = simulate(case_ab_layout(ka=3.22), cycles=6)
    return a, b


def test_cases_a_b_bilinear_contact(cases_ab):
    """§3.5.1: with φsc = −1°, the bilinear CJ (B, ka 322 %) never passes the contact angle by more
    than its post-contact elastic deflection; the linear one (A) does, by far."""
    a, b = cases_ab
    phi_sc = math.radians(-1.0)
    qa, qb = _cj_q(a), _cj_q(b)
    over_a = phi_sc - qa[:, 0].min()
    over_b = phi_sc - qb[:, 0].min()
    # static post-contact deflection under the peak moment the linear joint carries: k|φA| = k|φsc| + k(1+ka)δ
    delta = (abs(qa[:, 0].min()) - abs(phi_sc)) / (1 + 3.22)
    assert over_b <= 1.5 * delta, (math.degrees(over_b), math.degrees(delta))
    assert over_a > 3 * delta
    # on the open side both behave alike (similar φ at the downstroke-to-upstroke transition)
    assert abs(qb[:, 0].max() / qa[:, 0].max() - 1) < 0.1


def test_coupling_cases_c_d_e():
    """§3.5.2: θ and ψ at the CJ grow with the coupling 0 → 25 → 50 %, θ with the sign of φ (Case C),
    ψ opposite to φ (Case D, negative coupling), both together in Case E; φ changes < 2 %."""
    res = {}
    for p in (0.0, 0.25, 0.5):
        for case, cpl in (("C", (p * 7.0, 0.0)), ("D", (0.0, -p * 11.2)), ("E", (p * 7.0, -p * 11.2))):
            # rigid spars keep this 9-run sweep fast; the CJ behaviour is the point here
            res[case, p] = _cj_q(simulate(case_ab_layout(ka=3.22, coupling=cpl), cycles=4, spar_flex=False))
    phi0 = np.sqrt(np.mean(res["C", 0.0][:, 0] ** 2))
    for case in "CDE":
        th = [np.max(np.abs(res[case, p][:, 1])) for p in (0.0, 0.25, 0.5)]
        ps = [np.max(np.abs(res[case, p][:, 2])) for p in (0.0, 0.25, 0.5)]
        if case in "CE":
            assert th[0] < 1e-6 < th[1] < th[2] and th[2] > 1.8 * th[1]
            assert np.corrcoef(res[case, 0.5][:, 0], res[case, 0.5][:, 1])[0, 1] > 0.9
        if case in "DE":
            assert ps[0] < 1e-6 < ps[1] < ps[2] and ps[2] > 1.8 * ps[1]
            assert np.corrcoef(res[case, 0.5][:, 0], res[case, 0.5][:, 2])[0, 1] < -0.9
        for p in (0.25, 0.5):
            phi = np.sqrt(np.mean(res[case, p][:, 0] ** 2))
            assert abs(phi / phi0 - 1) < 0.02


@pytest.mark.slow
def test_diagonal_spar_changes_theta_at_les_cj():
    """§3.5.3: the same coupled CJ with the DS and collar has a different twist θ at the CJ."""
    cpl = (0.25 * 7.0, -0.25 * 11.2)
    les = _cj_q(simulate(case_ab_layout(ka=3.22, coupling=cpl), cycles=5))
    full_tr = simulate(case_ab_layout(ka=3.22, coupling=cpl, full=True), cycles=5)
    full = _cj_q(full_tr)
    rms = lambda q: np.sqrt(np.mean(q ** 2))
    assert abs(rms(full[:, 1]) / rms(les[:, 1]) - 1) > 0.1
    assert full_tr.max_constraint_error < 1e-4


def test_steady_state_rule_and_npz(tmp_path):
    """Eq. 3.31: 5 cycles, then 2 at a time, until ε_ss < 0.5 mm; the trajectory survives an npz round trip."""
    tr = simulate(layout_preset("csa-40"), cycles=None, spar_flex=False)
    assert tr.steady and tr.cycles_run >= 5 and (tr.cycles_run - 5) % 2 == 0
    assert tr.eps_ss_m[-1] < 5e-4
    if tr.cycles_run > 5:
        assert tr.eps_ss_m[tr.cycles_run - 4] >= 5e-4
    p = tmp_path / "t.npz"
    tr.save_npz(p)
    tr2 = Trajectory.load_npz(p)
    assert np.array_equal(tr2.r_m, tr.r_m) and tr2.spring_names == tr.spring_names
    assert tr2.objectives() == tr.objectives()
    np.load(p, allow_pickle=False)   # no object arrays inside
    # phases: A at t = 0 (driver crosses 0 moving up), B at the driver minimum (upstroke end)
    ph = tr.phase_times_s[0]
    T = 1 / tr.frequency_hz
    assert abs(ph[0]) < 1e-9 and 0.1 * T < ph[1] < ph[2] < ph[3] < T


def test_markers_and_tip_relative():
    """Markers sit on the spar axis; a rigid, still wing has zero tip motion relative to the root link."""
    lay = layout_preset("csa-40")
    tr = simulate(lay, cycles=1, spar_flex=False, driver=still)
    mk = tr.marker_positions()
    assert set(mk) == {m[0] for m in lay.markers}
    wr = np.array(lay.wing_root_m)
    for lab, s in lay.markers:
        assert np.allclose(np.linalg.norm(mk[lab] - wr, axis=1), s, atol=2e-3)   # gravity sag at CJ only
    ang, x = tr.tip_relative()
    # the CJ sags under gravity (tip down = +φ) but nothing moves chordwise
    assert np.all(np.abs(x) < 1e-9) and np.max(ang[:, 0]) > 0


def test_divergence_and_wall_cap_stop_with_message():
    lay = layout_preset("csa-40")

    def blow_up(t, r, A, v, w, q, qd):
        F = np.zeros_like(r)
        if t > 0.01:
            F[:] = np.nan
        return F, None

    with pytest.raises(DivergenceError, match=r"t = .*worst constraint"):
        simulate(lay, cycles=1, spar_flex=False, terms=[blow_up])
    # an explicit method rejects a non-finite trial stage and shrinks its step; a state that stays
    # non-finite still ends the run as a divergence (the step shrinks below what t can resolve)
    with pytest.raises(DivergenceError, match=r"t = 0\.01"):
        simulate(lay, cycles=1, spar_flex=False, terms=[blow_up], method="DOP853")
    with pytest.raises(WallTimeExceeded):
        simulate(lay, cycles=50, wall_time_s=1e-3)
    with pytest.raises(ValueError, match="cycles"):
        simulate(lay, cycles=0)
    with pytest.raises(ValueError, match="parameter"):
        simulate(lay, cycles=1, params={"bogus": 1.0})


def test_registered_term_dissipates_and_params_by_name():
    """Extension point: a registered drag law (no core edit) removes energy from a free,
    undamped chain, which otherwise keeps it; named parameters reach the model."""
    from dsnm_cases import spin_up
    from solvers.dsnm import spring_energy
    lay = benchtop([CJPlacement("les", 0.5, cj(k=(2.0, 0.05, 4.0)))], gravity=(0, 0, 0))

    def energy(with_drag):
        m = spin_up(build_model(lay, spar_flex=False, driver=still, frequency_hz=2.0), scale=5.0)
        if with_drag:
            m.add_term(lambda t, r, A, v, w, q, qd: (-0.02 * v, None))      # N per m/s at link centres
        tr = simulate(m, cycles=1, method="DOP853", rtol=1e-9, atol=1e-11, samples_per_cycle=100)
        return tr.kinetic_energy() + spring_energy(m, tr)

    e0, e1 = energy(False), energy(True)
    assert np.ptp(e0) < 1e-5 * e0[0]
    assert e1[-1] < 0.9 * e1[0] and np.all(np.diff(e1) <= 1e-9 * e1[0])
    base = simulate(layout_preset("csa-40"), cycles=2, spar_flex=False)
    stiff = simulate(layout_preset("csa-40"), cycles=2, spar_flex=False, params={"ks": 17.0})
    assert np.ptp(_cj_q(stiff)[:, 0]) < 0.5 * np.ptp(_cj_q(base)[:, 0])
    m = build_model(layout_preset("csa-40"), params={"Es_rel": 0.8, "beta_s": 1e-3, "cj0.phi_sc": math.radians(-10)})
    assert abs(m.sphisc[m.spring_index("CSA")] - math.radians(-10)) < 1e-15
    assert m.layout.les.modulus_pa == pytest.approx(0.8 * 134e9)


@pytest.mark.slow
def test_table_4_8_pattern_solid_vs_ga10_41():
    """Table 4.8: the solid wing barely sweeps (0.14 % of R forward in downstroke); GA10-41 reaches
    the ≥ 2 % forward downstroke sweep it was chosen for, with more tip bending and upstroke sweep."""
    solid = simulate(layout_preset("solid"), cycles=None).objectives()
    ga = simulate(layout_preset("ga10-41"), cycles=None).objectives()
    assert solid["x_tip_ds_pct"] < 0.5 and ga["x_tip_ds_pct"] > 2.0
    assert ga["phi_tip_deg"] > solid["phi_tip_deg"] and ga["x_tip_us_pct"] > solid["x_tip_us_pct"]
    assert 1.0 < solid["phi_tip_deg"] < 4.0                     # dissertation 2.1°


def test_full_wing_rigid_spars_not_singular():
    """spar_flex=False on the full wing (one rigid DS link): the collar keeps only independent rows
    (the h_DS·d dot-2 is redundant there and dropped), so the constraint Jacobian has full row rank at
    t = 0, DOF = 6·links − constraints, and the run holds the constraints. A solid wing is then one
    rigid body turned by the driver (no relative tip motion); GA10-41 bends only at its CJ."""
    from solvers.dsnm.kernel import _constraints
    for name, dof in (("solid", 0), ("configuration-1", 3)):
        m = build_model(layout_preset(name), spar_flex=False)
        C = _constraints(m.y0, m.nb, m.cint, m.cdat, m.nrows, 0.0, float(m.driver(0.0)[1]), 0.0)[0]
        sv = np.linalg.svd(C, compute_uv=False)
        assert np.linalg.matrix_rank(C) == m.nrows and sv[-1] > 1e-3 * sv[0], (name, sv[-3:])
        assert m.dof == dof and len([L for L in m.links if L.spar == "ds"]) == 1
        tr = simulate(m, cycles=2)
        assert tr.max_constraint_error < 1e-4 and tr.max_velocity_error < 1e-3, name
        ang, x = tr.tip_relative()
        if dof == 0:
            assert np.max(np.abs(ang)) < 1e-3 and np.max(np.abs(x)) < 1e-6
        else:
            assert np.ptp(_cj_q(tr)[:, 0]) > math.radians(0.5)
