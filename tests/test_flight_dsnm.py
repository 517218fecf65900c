"""The DSNM's free body (issue 19, deliverable 5): an ornithopter body in symmetric flight with its
flexible wing (3R spar joints, leading-edge and diagonal spars), checked by conservation laws the way
the benchtop model is (tests/test_dsnm_energy.py):

* flapping, gravity on: linear momentum P_x constant, P_z(t) − P_z(0) = M g t (gravity is the only
  external force in the x–z plane; the symmetric-flight constraints act along y only);
* flapping, no gravity: the angular momentum about the inertial y axis through the origin is constant
  (the driver torque is internal; the symmetric-flight reactions are forces along y and torques about
  x and z);
* driver locked, rigid spars, no gravity, random initial velocities: kinetic energy constant.

* driver locked, flexible spars, βs = 0, no gravity, random initial velocities: kinetic + spring
  energy constant; and the same body left at rest stays at rest.

The last two were once reported as "the undamped flexible full wing diverges at rest within 0.3 s":
that was simulate() taking an explicit Runge–Kutta trial stage with a non-finite derivative (the
first step from rest is sized by ẏ ≈ 0 and spans the whole interval) for a diverged state, not the
model.

And an independent engine: the same free body with both spars flexible, flapping under gravity, built in
Exudyn (rigid bodies, the body held to the x–z plane by a generic joint with its pitch free, the driver
as a generic joint with a prescribed offset, spherical joints with the 3-D spring law, generalized-α).
"""
from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from dsnm_cases import spin_up, still
from geometry.wing import layout_preset
from solvers.dsnm import build_model, simulate, spring_energy


def _free(gravity, driver=None, beta_s=0.0):
    lay = replace(layout_preset("solid"), body_mode="free", gravity_m_s2=gravity)
    return build_model(lay, spar_flex=True, beta_s=beta_s, driver=driver,
                       frequency_hz=None if driver is None else 1.0)


def _angular_momentum_y(tr) -> np.ndarray:
    R = tr.rotations()                                              # (nt, nb, 3, 3) link → inertial
    h_orb = np.einsum("n,tni->tni", tr.link_mass_kg, np.cross(tr.r_m, tr.v_m_s))
    h_spin = np.einsum("tnij,nj,tnj->tni", R, tr.link_inertia_kg_m2, tr.wl_rad_s)
    return (h_orb + h_spin)[:, :, 1].sum(1)


@pytest.mark.slow
def test_free_body_with_flexible_wing_momentum_under_gravity():
    m = _free((0.0, 0.0, 9.81))
    assert m.links[0].name == "body" and m.n_links > 6
    tr = simulate(m, cycles=1, min_cycles=1, max_cycles=1, method="DOP853", rtol=1e-9, atol=1e-11,
                  samples_per_cycle=100)
    M = tr.link_mass_kg.sum()
    P = np.einsum("n,tni->ti", tr.link_mass_kg, tr.v_m_s)
    t = tr.t_s - tr.t_s[0]
    flap = np.ptp(tr.r_m[:, 0, 2])
    assert flap > 0.005                                             # the wing moves the body
    scale = M * 9.81 * t[-1]
    assert np.max(np.abs(P[:, 2] - P[0, 2] - M * 9.81 * t)) < 1e-6 * scale
    assert np.max(np.abs(P[:, 0] - P[0, 0])) < 1e-6 * scale
    assert np.max(np.abs(tr.r_m[:, 0, 1])) < 1e-8
    assert np.ptp(tr.q_rad[:, :, 0]) > np.radians(0.5)              # the spar really bends


@pytest.mark.slow
def test_free_body_angular_momentum_about_y_without_gravity():
    m = _free((0.0, 0.0, 0.0))
    tr = simulate(m, cycles=1, min_cycles=1, max_cycles=1, method="DOP853", rtol=1e-9, atol=1e-11,
                  samples_per_cycle=100)
    H = _angular_momentum_y(tr)
    pitch_rate = np.abs(tr.wl_rad_s[:, 0, 1]).max()
    I_body = tr.link_inertia_kg_m2[0, 1]
    assert pitch_rate > 0.01                                        # the flapping pitches the body
    assert np.ptp(H) < 1e-6 * I_body * pitch_rate + 1e-12, (np.ptp(H), I_body * pitch_rate)


def test_free_body_energy_with_locked_driver():
    """Rigid spars, driver locked: body and wing move as one constrained system from random velocities;
    its kinetic energy and linear momentum stay constant (the constraint forces do no work)."""
    lay = replace(layout_preset("solid"), body_mode="free", gravity_m_s2=(0.0, 0.0, 0.0))
    m = spin_up(build_model(lay, spar_flex=False, beta_s=0.0, driver=still, frequency_hz=1.0), seed=3, scale=2.0)
    tr = simulate(m, cycles=1, min_cycles=1, max_cycles=1, method="DOP853", rtol=1e-10, atol=1e-12,
                  samples_per_cycle=100)
    E = tr.kinetic_energy()
    P = np.einsum("n,tni->ti", tr.link_mass_kg, tr.v_m_s)
    assert np.ptp(tr.r_m[:, 0, 2]) > 0.01                          # it really moves
    assert np.max(np.abs(E - E[0])) < 1e-9 * E[0]
    assert np.max(np.abs(P - P[0])) < 1e-9 * np.abs(P[0]).max()


def _free_locked_flex(scale):
    lay = replace(layout_preset("solid"), body_mode="free", gravity_m_s2=(0.0, 0.0, 0.0))
    m = build_model(lay, spar_flex=True, beta_s=0.0, driver=still, frequency_hz=3.0)
    return spin_up(m, seed=3, scale=scale) if scale else m


@pytest.mark.slow
def test_free_body_flexible_wing_energy_with_locked_driver():
    """3R flexible LES and DS, undamped, the body free: from random velocities the kinetic energy and
    the spar springs trade energy (both change by ≥ 5 %) while their sum stays constant."""
    m = _free_locked_flex(0.1)
    tr = simulate(m, cycles=1, min_cycles=1, max_cycles=1, method="DOP853", rtol=1e-10, atol=1e-12,
                  samples_per_cycle=60)
    E = tr.kinetic_energy()
    U = spring_energy(m, tr)
    assert np.ptp(E) > 0.05 * E.mean() and U.max() > 0.05 * E.mean()      # a real exchange
    assert np.ptp(E + U) < 1e-9 * E.mean(), np.ptp(E + U) / E.mean()


def test_free_body_flexible_wing_at_rest_stays_at_rest():
    """No load, no velocity: nothing moves (DOP853's first step from rest spans the whole run)."""
    m = _free_locked_flex(0.0)
    tr = simulate(m, cycles=1, min_cycles=1, max_cycles=1, method="DOP853", rtol=1e-10, atol=1e-12,
                  samples_per_cycle=20)
    assert np.max(np.abs(tr.r_m - tr.r_m[0])) < 1e-12
    assert tr.kinetic_energy().max() < 1e-20


@pytest.mark.slow
def test_free_body_matches_exudyn_twin():
    """One flapping cycle of the free body (solid preset, 3R LES and DS, gravity): the body falls and
    pitches while the wing flaps; every LES marker (inertial frame, body motion included) within 0.05 mm
    RMS and 0.2 mm max of Exudyn's (its own fixed-step error at 2e-4 s is ≈ 0.06 mm at the tip)."""
    pytest.importorskip("exudyn")
    from scipy.interpolate import interp1d

    from solvers.dsnm.exudyn_model import simulate_exudyn
    lay = replace(layout_preset("solid"), body_mode="free", gravity_m_s2=(0.0, 0.0, 9.81))
    m = build_model(lay, spar_flex=True)
    T = 1 / lay.driver.frequency_hz
    st = [0.1, 0.2, 0.3, 0.4, lay.les_reach_m]
    te, pe = simulate_exudyn(m, T, step=2e-4, stations_m=st)
    tr = simulate(m, cycles=1, min_cycles=1, max_cycles=1, rtol=1e-8, atol=1e-10, samples_per_cycle=400)
    ours = interp1d(tr.t_s, tr.markers(st), axis=0)(np.clip(te, 0, tr.t_s[-1]))
    d = np.linalg.norm(ours - pe, axis=-1)
    assert np.ptp(tr.r_m[:, 0, 2]) > 0.1 and np.ptp(pe[:, -1, 2]) > 0.3      # the body falls, the tip flaps
    assert np.ptp(tr.q_rad[:, :, 0]) > np.radians(0.5)                       # the spars bend
    assert np.sqrt(np.mean(d ** 2, axis=0)).max() < 5e-5, d
    assert d.max() < 2e-4
