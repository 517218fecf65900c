"""A compliant pivot bearing at the wing root (mount): the hub that carries the wing root gives
vertically (along z) under the root's reaction force (issue 16, session 12).

The hub (moving mass m_h besides the wing) sits on a spring k = 1/c and a damper d to the clamped
body along z; the wing is driven about x on it. Momentum balance of hub and wing along z in the
clamped body's (inertial) frame, u the hub's displacement (z down, m):

    (m_h + M) ü + d u̇ + k u = (m_h + M) g_z − G̈_z(t),     G = Σ m_i r_i,

r_i the DSNM links' centres of mass relative to the mount, M = Σ m_i the wing's mass (a rigidly
translating wing adds its mass to the hub's). The steady cycle is periodic, so per harmonic n (ω_n = 2π n f, u = Σ u_n e^{iω_n t}):

    u_n = ω_n² G_n / (k − (m_h + M) ω_n² + i ω_n d),    u_0 = (m_h + M) g_z / k,

computed from the run's own cycle (:class:`~.base.WingCycle`). The bearing's acceleration also loads
every link by −m_i ü: the run is made in the mount's frame with gravity g − ü ẑ (``base_gravity``; the
kernel's periodic gravity), ü in a first run from the rigid wing's first moment, then, in a second run from
the first's end state (``DSNMSetup.second_pass``), from the first run's own. On the CSA benchtop at
k = 1800 N/m against the independent engine with a vertical slider (truth values, clean markers) the tip's
bounce misses by 1.26 mm without the base load (the CCM's mode near the 3rd harmonic answers the mount's
acceleration), 0.43 mm with the first run's, 0.14 mm with the second's — the model-form floor without a
bearing is 0.10 mm (docs/decisions.md, session 12, pivot22). A run of this candidate costs ≈ 2 plain runs.
Every spar marker moves by u ẑ; the wing-root marker WR sits on the clamped body and does not; the
driver marker (S020, on the hub) does, so the measured driver angle is that of WR → S020 + u ẑ, not
φD (a 1 mm bounce at 20 mm is 3° — the driver prior accounts for it, ``select.Problem.prior_residual``).
Applied loads other than gravity (drag, …) are left out of the momentum balance. Along x a wing flapping
about x puts no force on the bearing, so a fore-aft compliance would show nothing on a benchtop; only z is
a candidate.
"""
from __future__ import annotations

import math
from typing import Mapping

import numpy as np

from ..params import Parameter
from .base import Effect, WingCycle, register_effect

#: gravity along z of the benchtop frame (z down), m/s² (the DSNM layouts' gravity)
G_Z = 9.81

PARAMS = (Parameter("pivot_compliance_m_per_n", 0.0, 5e-3, 0.0, probe=2e-4, label="c (along z)", unit="m/N",
                    report_scale=1e3, report_unit="mm/N"),
          Parameter("pivot_hub_mass_kg", 0.0, 0.2, 0.0, probe=0.01, label="m_hub", unit="kg",
                    report_scale=1e3, report_unit="g"))

#: the damping of the bearing [N·s/m]: not a parameter (at 4 Hz, 8× below the bearing's resonance, a
#: damping ratio of 0.06 shifts the first harmonic by 0.9°, 0.015 mm of a 1 mm bounce)
DAMPING_NS_PER_M = 0.0


def bearing_motion(cycle: WingCycle, compliance_m_per_n: float, hub_mass_kg: float = 0.0,
                   damping_ns_per_m: float = DAMPING_NS_PER_M, axis: int = 2, g: float = G_Z) -> np.ndarray:
    """The hub's displacement u (K,) [m] along ``axis`` (2 = z, down) over the cycle (module docstring):
    (m_h + M) ü + d u̇ + u/c = (m_h + M) g − G̈, solved per harmonic of the cycle's first moment G."""
    c = float(compliance_m_per_n)
    if c == 0.0:
        return np.zeros(cycle.tau.size)
    if not (math.isfinite(c) and c > 0):
        raise ValueError(f"pivot_compliance_m_per_n = {c!r}: allowed a finite value ≥ 0 (m/N)")
    if hub_mass_kg < 0 or damping_ns_per_m < 0:
        raise ValueError(f"hub mass {hub_mass_kg!r} kg, damping {damping_ns_per_m!r} N·s/m: allowed values ≥ 0")
    Gz = np.asarray(cycle.first_moment_kg_m, float)[:, axis]
    K = Gz.size
    Gn = np.fft.rfft(Gz)
    w = 2 * math.pi * cycle.frequency_hz * np.arange(Gn.size)
    m = float(hub_mass_kg) + float(cycle.mass_kg)
    un = w ** 2 * Gn / (1.0 / c - m * w ** 2 + 1j * w * damping_ns_per_m)
    un[0] = m * g * c * K if axis == 2 else 0.0       # rfft scaling: the mean times K
    return np.fft.irfft(un, n=K)


#: harmonics of the mount's acceleration put into the run (the bearing's resonance sits near the 8th at
#: 1800 N/m on the CSA benchtop; beyond the 12th the bounce is < 0.01 mm)
BASE_HARMONICS = 12


def base_gravity(model, driver, compliance_m_per_n: float, hub_mass_kg: float = 0.0,
                 harmonics: int = BASE_HARMONICS, samples: int = 256, cycle: WingCycle | None = None) -> np.ndarray:
    """The model's gravity with the mount's acceleration in it, ``model.grav`` of the form of
    ``solvers.dsnm.kernel._gravity_at``: g − ü ẑ, ü from :func:`bearing_motion` of ``cycle``'s first moment
    (a run's own, with the spar's flexing) or, without one, of the *rigid* wing's G = S1 (0, cos φD, sin φD)
    (S1 = Σ m_i s_i, the links' CM stations)."""
    f = float(driver.frequency_hz)
    m = np.asarray(model.mass, float)
    if cycle is None:
        tau = np.arange(samples) / samples
        phi = np.asarray(driver(tau / f), float)
        S1 = float(np.sum(m * np.array([L.cm_station_m for L in model.links])))
        cycle = WingCycle(tau, S1 * np.c_[np.zeros(samples), np.cos(phi), np.sin(phi)], float(np.sum(m)), f)
    u = bearing_motion(cycle, compliance_m_per_n, hub_mass_kg)
    U = np.fft.rfft(u)[1:harmonics + 1] / u.size
    w = 2 * math.pi * f * np.arange(1, U.size + 1)
    a, b = 2 * U.real, -2 * U.imag                    # u = u0 + Σ a_n cos nωt + b_n sin nωt
    g0 = np.asarray(model.grav, float)[:3]
    rows = np.zeros((U.size, 6))
    rows[:, 2], rows[:, 5] = w ** 2 * a, w ** 2 * b   # −ü along z
    return np.concatenate([g0, [2 * math.pi * f], rows.reshape(-1)])


def hook(st, v: Mapping[str, float]) -> None:
    """Put the mount's acceleration into the run: every link feels −m_i ü (``base_gravity``) — in a first
    run ü from the rigid wing's momentum, in the second (``DSNMSetup.second_pass``) from the first run's own."""
    c = float(v.get("pivot_compliance_m_per_n", 0.0))
    if c > 0:
        mh = float(v.get("pivot_hub_mass_kg", 0.0))
        drv = st.driver
        ran = {"cycle": None}

        def edit(model, _c=c, _mh=mh, _d=drv):
            model.grav = base_gravity(model, _d, _c, _mh, cycle=ran["cycle"])

        def after(setup):
            ran["cycle"] = WingCycle.of(setup)
        st.add_edit(edit)
        st.second_pass.append(after)


def mount_motion(cycle: WingCycle, v: Mapping[str, float]) -> np.ndarray:
    """The mount's translation (K, 3) [m]: u along z (:func:`bearing_motion`)."""
    out = np.zeros((cycle.tau.size, 3))
    c = float(v.get("pivot_compliance_m_per_n", 0.0))
    if c > 0:
        out[:, 2] = bearing_motion(cycle, c, float(v.get("pivot_hub_mass_kg", 0.0)))
    return out


EFFECT = register_effect(Effect(
    "pivot_bearing", "compliant pivot bearing at the wing root (mount), vertical (along z)",
    "The pivot bearing at the wing root (mount) gives vertically (along z) under the root's reaction force: "
    "the hub, the driver marker and the whole wing bounce on it at the flapping harmonics.",
    "The mount translates by u along z: (m_hub + M) ü + u/c = (m_hub + M) g − Σ m_i z̈_i (the wing's momentum, "
    "per harmonic of the simulated cycle); every spar marker and the driver marker move by u, the wing-root "
    "marker does not.",
    PARAMS,
    "every spar marker, z, the same shift at every station (largest where the flapping acceleration peaks, "
    "the stroke transitions); the driver angle seen from the driver marker larger than the markers outboard show",
    mount_motion=mount_motion, dsnm=hook, place="the pivot bearing at the wing root (mount)",
    axis="vertical (along z)", probe_with=(("pivot_compliance_m_per_n", 2e-4),)))
