"""Shared model builders for the DSNM tests (not a test module)."""
import math

import numpy as np

from geometry.joint import CompliantJoint, ks_matrix
from geometry.wing import CJPlacement, Driver, Spar, WingLayout
from solvers.dsnm import build_model, project_velocities


def still(t):
    """A driver held at 0 (the root link is clamped)."""
    return 0.0, 0.0, 0.0


def cj(k=(2.0, 3.0, 4.0), ka=0.0, phi_sc_deg=-5.0, beta=0.0, mass=0.007, length=0.0508, coupling=(0.0, 0.0)):
    return CompliantJoint(ks_matrix(*k, k_thetaphi=coupling[0], k_psiphi=coupling[1]), ka_rel=ka,
                          phi_sc_rad=math.radians(phi_sc_deg), beta_s=beta, mass_kg=mass, length_m=length)


def benchtop(placements, gravity=(0.0, 0.0, 9.81), freq=4.3, reach=0.5):
    return WingLayout(kind="benchtop", les=Spar(reach, 0.004), ds=None, placements=tuple(placements),
                      shoulder_length_m=0.0, shoulder_mass_kg=0.0, gravity_m_s2=gravity,
                      driver=Driver(frequency_hz=freq))


def spin_up(model, seed=0, scale=3.0):
    """Give every link random velocities, then project them onto the velocity constraints."""
    rng = np.random.default_rng(seed)
    nb = model.nb
    y = model.y0.copy()
    y[7 * nb:] = scale * rng.standard_normal(6 * nb) * np.r_[np.full(3 * nb, 0.05), np.ones(3 * nb)]
    model.y0 = project_velocities(model, y, 0.0)
    return model


def case_ab_layout(ka, phi_sc_deg=-1.0, ks=(2.3, 7.0, 11.2), coupling=(0.0, 0.0), full=False):
    """§3.5.1–3.5.3: one CJ at 40 % of the wing root → LES tip, 4.3 Hz sinusoid, gravity."""
    c = cj(ks, ka=ka, phi_sc_deg=phi_sc_deg, beta=0.0014, mass=0.007, length=0.0508, coupling=coupling)
    if full:
        return WingLayout(kind="full", placements=(CJPlacement("les", 0.40, c),))
    base = WingLayout()
    return WingLayout(kind="benchtop", les=base.les, ds=None, placements=(CJPlacement("les", 0.40, c),),
                      shoulder_length_m=base.shoulder_length_m, shoulder_mass_kg=base.shoulder_mass_kg)
