"""Physics of the reduced benchtop model: analytic frequency response, energy conservation, dissipation."""
from __future__ import annotations

import math

import numpy as np
import pytest

from solvers.discrepancy.model import (BenchtopRig, Driver, ModelParams, ReducedModel, _build_chain, _run)


def _energy(ch, x, p: ModelParams, g: float) -> float:
    """Kinetic + CJ/3R spring + gravity potential of the chain state x = [θ, θ̇] (no contact)."""
    n = ch.length.size
    th, om = x[:n], x[n:]
    M = ch.Cm * np.cos(th[:, None] - th[None, :]) + np.diag(ch.inertia)
    T = 0.5 * om @ M @ om
    V = 0.0
    for j in range(1, n):
        q = th[j] - th[j - 1]
        k = p.ks_nm_per_rad if ch.jkind[j] == 1 else ch.jk[j] / p.spar_flex
        V += 0.5 * k * q * q
        if ch.jkind[j] == 1:
            V += 0.25 * p.stiffness_cubic_1_rad2 * p.ks_nm_per_rad * q ** 4
    # gravity +z: potential −g Σ m z, z of COM k = Σ_j a_kj sin θj  →  −g Σ_j gm_j sin θj
    V -= g * np.sum(ch.gm * np.sin(th))
    return T + V


def _free_run(flexible: bool, p: ModelParams, steps: int, dt_cycles: int = 1):
    rig = BenchtopRig()
    ch = _build_chain(rig, flexible)
    n = ch.length.size
    x0 = np.zeros(2 * n)
    x0[ch.cj_index:n] = 0.15  # CJ bent by 0.15 rad (open side, no contact), driver link at rest
    pv = np.array([p.ks_nm_per_rad, p.ka_rel, p.phi_sc_rad, p.beta_c_s, p.beta_s_s, p.drag_cd,
                   p.mass_damping_1_s, p.stiffness_cubic_1_rad2, p.neutral_offset_rad, p.friction_nm,
                   p.clamp_compliance_rad_per_nm, p.driver_lag_s, max(p.spar_flex, 1e-9)])
    omega = 2 * math.pi * 4.3
    hist, x = _run(x0, 0.0, 1, steps, steps // 16, pv, ch.length, ch.Cm, ch.gm, ch.inertia, ch.jkind, ch.jk,
                   ch.drag_link, ch.drag_s, ch.drag_w, 0.0, np.zeros(1), np.zeros(1), omega, 9.81, 1.2)
    return ch, x0, x, hist


@pytest.mark.parametrize("flexible, steps", [(False, 4000), (True, 60000)])
def test_energy_conserved_without_damping(flexible, steps):
    p = ModelParams(beta_c_s=0.0, beta_s_s=0.0, phi_sc_rad=-1.5, stiffness_cubic_1_rad2=2.0,
                    spar_flex=1.0 if flexible else 0.0)
    ch, x0, x, _ = _free_run(flexible, p, steps)
    e0, e1 = _energy(ch, x0, p, 9.81), _energy(ch, x, p, 9.81)
    swing = 0.5 * p.ks_nm_per_rad * 0.15 ** 2
    assert abs(e1 - e0) < 1e-5 * swing, (e0, e1)


@pytest.mark.parametrize("extra", [dict(drag_cd=2.0), dict(mass_damping_1_s=5.0), dict(friction_nm=0.01),
                                   dict(beta_c_s=0.003)])
def test_every_loss_term_dissipates(extra):
    base = dict(beta_c_s=0.0, beta_s_s=0.0, phi_sc_rad=-1.5)
    base.update(extra)
    p = ModelParams(**base)
    ch, x0, x, _ = _free_run(False, p, 4000)
    e0, e1 = _energy(ch, x0, p, 9.81), _energy(ch, x, p, 9.81)
    assert e1 < e0 - 0.02 * (0.5 * p.ks_nm_per_rad * 0.15 ** 2)


def test_small_amplitude_response_matches_the_analytic_frequency_response():
    """Linearised 2-link chain: J1 q̈ + c q̇ + k q = −(J1 + J10) θ̈0, q = θ1 − θ0 (no gravity, no contact)."""
    rig = BenchtopRig(gravity_m_s2=0.0)
    amp = 0.005
    drv = Driver.sinusoid(4.3, amp, 0.0)
    p = ModelParams(ks_nm_per_rad=1.7, phi_sc_rad=-1.5, beta_c_s=0.0028)
    m = ReducedModel(rig, drv, steady_tol_m=1e-10, max_cycles=200)
    sim = m.simulate(p, samples_per_cycle=128)
    q = sim.cj_angle_rad
    Q1 = 2 * np.fft.rfft(q)[1] / q.size
    D1 = 2 * np.fft.rfft(sim.driver_rad)[1] / q.size
    ch = _build_chain(rig, False)
    J1 = ch.Cm[1, 1] + ch.inertia[1]
    J10 = ch.Cm[1, 0]
    w = 2 * math.pi * 4.3
    k = p.ks_nm_per_rad
    H = (J1 + J10) * w ** 2 / (k - J1 * w ** 2 + 1j * p.beta_c_s * k * w)
    assert abs(Q1 / D1 - H) / abs(H) < 5e-3, (Q1 / D1, H)


def test_gravity_sag_matches_statics():
    """Driver held level, heavy damping: the CJ settles where k·q = gravity moment of the outboard link."""
    rig = BenchtopRig()
    drv = Driver(4.3, 0.0, (0.0,), (0.0,))
    p = ModelParams(ks_nm_per_rad=1.7, phi_sc_rad=-1.5, beta_c_s=0.03)
    sim = ReducedModel(rig, drv, steady_tol_m=1e-10, max_cycles=400).simulate(p)
    ch = _build_chain(rig, False)
    q = float(np.mean(sim.cj_angle_rad))
    # outboard link 1 about the CJ: k q = g m1 c1 cos(q)
    expected = 9.81 * ch.mass[1] * ch.com[1] * math.cos(q) / p.ks_nm_per_rad
    assert q > 0 and abs(q - expected) < 0.01 * expected


def test_bad_parameters_are_named():
    with pytest.raises(ValueError, match="phi_sc_rad"):
        ModelParams(phi_sc_rad=0.0)
    with pytest.raises(ValueError, match="drag_cd"):
        ModelParams(drag_cd=float("nan"))
    with pytest.raises(ValueError, match="ccm_center_frac"):
        BenchtopRig(ccm_center_frac=0.99)


@pytest.mark.slow
@pytest.mark.parametrize("flexible, tol_m", [(False, 5e-5), (True, 1e-3)])
def test_reduced_model_matches_the_dsnm_on_the_csa40_benchtop(flexible, tol_m):
    """Independent engine: the 3-D absolute-coordinate DSNM (solvers.dsnm, LSODA) on the CSA-40
    benchtop layout, rigid spars and 3R spars; the reduced planar chain must give the same markers
    (0.05 mm rigid; 1 mm with 3R joints, ~3 % of what the flexibility itself moves the tip)."""
    from geometry.wing import layout_preset
    from solvers.dsnm import DEFAULT_BETA_S, simulate

    lay = layout_preset("csa-40")
    cj = lay.placements[0].cj
    n = 128
    tr = simulate(lay, cycles=6, spar_flex=flexible, samples_per_cycle=n)
    st = [0.25, 0.42, 0.5]
    ref = tr.markers(st)[-n - 1:-1] - tr.markers([0.0])[-n - 1:-1]
    rig = BenchtopRig(spar_length_m=lay.les.length_m, spar_diameter_m=lay.les.diameter_m,
                      spar_density_kg_m3=lay.les.density_kg_m3, ccm_center_frac=lay.placements[0].center_frac,
                      ccm_length_m=cj.length_m, ccm_mass_kg=cj.mass_kg,
                      markers=tuple((f"S{int(s * 1000)}", s) for s in st))
    d = lay.driver
    m = ReducedModel(rig, Driver.sinusoid(d.frequency_hz, d.amplitude_rad, d.center_rad), steady_tol_m=1e-9,
                     max_cycles=100)
    sim = m.simulate(ModelParams(ks_nm_per_rad=cj.k_phiphi, ka_rel=cj.ka_phiphi, phi_sc_rad=cj.phi_sc_rad,
                                 beta_c_s=cj.beta_s, spar_flex=1.0 if flexible else 0.0,
                                 beta_s_s=DEFAULT_BETA_S), samples_per_cycle=n)
    err = np.abs(sim.markers_m - ref).max()
    assert np.ptp(ref[:, -1, 2]) > 0.4          # the tip sweeps half a metre
    assert err < tol_m, err


@pytest.mark.slow
def test_drag_term_agrees_between_the_dsnm_and_the_reduced_model():
    """The blade-element drag registered on the 3-D DSNM as a load term (dsnm_terms.SparDragTerm) and
    the reduced model's drag (two independent implementations) move the markers alike."""
    from geometry.wing import layout_preset
    from solvers.discrepancy.dsnm_terms import SparDragTerm
    from solvers.dsnm import build_model, simulate

    lay = layout_preset("csa-40")
    cj = lay.placements[0].cj
    n, st = 128, [0.25, 0.42, 0.5]
    ref = {}
    for cd in (0.0, 2.5):
        model = build_model(lay, spar_flex=False)
        model.add_term(SparDragTerm.for_model(model, cd))
        tr = simulate(model, cycles=6, samples_per_cycle=n)
        ref[cd] = tr.markers(st)[-n - 1:-1] - tr.markers([0.0])[-n - 1:-1]
    rig = BenchtopRig(ccm_center_frac=lay.placements[0].center_frac, ccm_length_m=cj.length_m,
                      ccm_mass_kg=cj.mass_kg, markers=tuple((f"S{int(s * 1000)}", s) for s in st))
    d = lay.driver
    m = ReducedModel(rig, Driver.sinusoid(d.frequency_hz, d.amplitude_rad, d.center_rad), steady_tol_m=1e-9,
                     max_cycles=100)
    mine = {cd: m.simulate(ModelParams(ks_nm_per_rad=cj.k_phiphi, ka_rel=cj.ka_phiphi, phi_sc_rad=cj.phi_sc_rad,
                                       beta_c_s=cj.beta_s, drag_cd=cd), samples_per_cycle=n).markers_m
            for cd in (0.0, 2.5)}
    eff_dsnm, eff_mine = ref[2.5] - ref[0.0], mine[2.5] - mine[0.0]
    assert np.abs(eff_dsnm).max() > 1e-3                       # drag moves the tip by millimetres
    assert np.abs(eff_dsnm - eff_mine).max() < 0.05 * np.abs(eff_dsnm).max()
