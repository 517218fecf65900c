"""DSNM conservation checks (issue 4 acceptance 1)."""
import numpy as np

from solvers.dsnm import build_model, simulate, spring_energy

from dsnm_cases import benchtop, cj, spin_up, still
from geometry.wing import CJPlacement


def _chain(gravity, ka=0.0):
    # soft twist (0.05 N·m/rad) keeps the tiny polar inertia of the links from setting a kHz mode
    c = cj(k=(2.0, 0.05, 4.0), ka=ka, phi_sc_deg=-2.0)
    lay = benchtop([CJPlacement("les", 0.3, c), CJPlacement("les", 0.7, c)], gravity=gravity)
    m = build_model(lay, spar_flex=False, driver=still, frequency_hz=1.0)
    return spin_up(m, scale=10.0)


def test_energy_conserved_without_gravity():
    """Undamped, unforced, gravity-free chain: total energy drift < 1e-5 relative over 5 s."""
    m = _chain((0.0, 0.0, 0.0))
    tr = simulate(m, cycles=5, method="DOP853", rtol=1e-10, atol=1e-12, samples_per_cycle=50)
    E = tr.kinetic_energy() + spring_energy(m, tr)
    assert tr.t_s[-1] >= 5.0 - 1e-12
    assert np.ptp(tr.q_rad[:, :, 0]) > 0.05          # the chain really moves
    drift = np.max(np.abs(E - E[0])) / E[0]
    assert drift < 1e-5, drift


def test_energy_exchange_balances_with_gravity_and_contact():
    """Gravity and a bilinear (contact) spring, no damping: kinetic, elastic and gravitational
    energy exchange and their sum stays constant."""
    m = _chain((0.0, 0.0, 9.81), ka=3.0)
    tr = simulate(m, cycles=5, method="DOP853", rtol=1e-10, atol=1e-12, samples_per_cycle=50)
    K = tr.kinetic_energy()
    V = spring_energy(m, tr)
    G = tr.gravity_energy(m.grav)
    E = K + V + G
    swing = np.ptp(K)
    assert np.ptp(G) > 0.1 * swing and np.ptp(V) > 0.1 * swing      # real exchange between all three
    assert np.any(tr.q_rad[:, :, 0] < np.radians(-2.0))              # contact was reached
    assert np.max(np.abs(E - E[0])) < 1e-5 * swing


def test_free_body_symmetric_flight_conserves_momentum():
    """Free body in symmetric flight, no gravity: the wing's flapping moves the body, yet the
    total linear momentum in x and z (no external force there) stays constant."""
    from dataclasses import replace
    from geometry.wing import layout_preset
    lay = replace(layout_preset("solid"), body_mode="free", gravity_m_s2=(0.0, 0.0, 0.0))
    m = build_model(lay, spar_flex=False)
    assert m.n_links == 3 and m.links[0].name == "body"
    tr = simulate(m, cycles=2, rtol=1e-8, atol=1e-10)
    P = np.einsum("n,tni->ti", tr.link_mass_kg, tr.v_m_s)
    moved = np.ptp(tr.r_m[:, 0, 2])
    assert moved > 0.01                                    # the body heaves by centimetres
    scale = tr.link_mass_kg.sum() * moved * tr.frequency_hz
    assert np.ptp(P[:, 0]) < 1e-9 * scale and np.ptp(P[:, 2]) < 1e-9 * scale
    assert np.all(np.abs(tr.r_m[:, 0, 1]) < 1e-8)           # the body stays in the x–z plane
