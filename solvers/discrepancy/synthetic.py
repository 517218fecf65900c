"""Synthetic benchtop recordings with concealed effects (issue 8 item 5; tests and benchmark).

The truth is the reduced benchtop model with chosen parameters (mis-set
nominal values and/or concealed effects); its steady cycle is laid out as a
recording by the kinematics room's generator
(:func:`solvers.calibrate.synthetic.synthesize`: 400 Hz, 0.9 mm noise,
dropouts, frequency jitter, starting mid-cycle). The wing-root marker ``WR``
sits at the origin; the driver marker ``S020`` is on the driver arm, 20 mm
from the root (so a clamp compliance or a driver lag acts between it and the
spar). The diagnosis is given only the recording and the rig.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from solvers.calibrate.synthetic import periodic_interpolator, synthesize
from solvers.kinematics.rig import Rig, RigCCM
from .model import BenchtopRig, Driver, ModelParams, ReducedModel

__all__ = ["SyntheticCase", "make_case", "nominal_rig", "rig_for", "DEFAULT_MARKERS"]

DEFAULT_MARKERS = (("S100", 0.10), ("S250", 0.25), ("S330", 0.33), ("S420", 0.42), ("S500", 0.50))


def nominal_rig(markers=DEFAULT_MARKERS) -> BenchtopRig:
    """The CSA-40 benchtop rig of §3.6 (Table 3.3), reduced-model form."""
    return BenchtopRig(markers=tuple(markers))


def rig_for(b: BenchtopRig, nominal: ModelParams) -> Rig:
    """The ``rig/1`` description a user would write for this rig (nominal CJ values)."""
    m = {"WR": 0.0, "S020": 0.02}
    m.update({k: v for k, v in b.markers})
    ccm = RigCCM(b.ccm_center_frac, b.ccm_length_m, b.ccm_mass_kg, nominal.ks_nm_per_rad, nominal.ka_rel,
                 nominal.phi_sc_rad, nominal.beta_c_s, "CSA")
    return Rig("benchtop", b.spar_length_m, b.spar_diameter_m, b.spar_modulus_pa, b.spar_density_kg_m3, m, ccm,
               (0.0, 0.0, b.gravity_m_s2), 400.0, {}, ("WR", "S020"), nominal.beta_s_s, None, None, "CSA-40 benchtop")


@dataclass(frozen=True, eq=False)
class SyntheticCase:
    """A recording, the rig a user would describe, and (for scoring only) the truth."""

    name: str
    recording: object
    rig: Rig
    truth: ModelParams
    concealed: dict
    truth_rmse_noise_m: float


def make_case(name: str, concealed: dict | None = None, mis_set: dict | None = None, *, n_cycles: int = 6,
              noise_m: float = 0.9e-3, dropout: float = 0.0, jitter: float = 0.0, seed: int = 0,
              driver: Driver | None = None, nominal: ModelParams | None = None,
              rig: BenchtopRig | None = None) -> SyntheticCase:
    """Build a case: the truth = ``nominal`` with ``mis_set`` nominal values and ``concealed`` effect values."""
    nominal = nominal or ModelParams()
    rig = rig or nominal_rig()
    driver = driver or Driver.sinusoid()
    truth = nominal.with_values(**(mis_set or {}), **(concealed or {}))
    model = ReducedModel(rig, driver, steady_tol_m=1e-8, max_cycles=80)
    sim = model.simulate(truth, samples_per_cycle=256)
    tau = sim.phase
    drv = driver(tau / driver.frequency_hz)
    arm = np.zeros((tau.size, 2, 3))
    arm[:, 1, 1] = 0.02 * np.cos(drv)
    arm[:, 1, 2] = 0.02 * np.sin(drv)
    arm = ReducedModel._camera(arm, truth)
    allm = np.concatenate([arm, sim.markers_m], axis=1)
    labels = ("WR", "S020") + rig.marker_names
    cyc = periodic_interpolator(tau, allm)
    drv_f = periodic_interpolator(tau, drv)
    syn = synthesize(cyc, labels, drv_f, frequency_hz=driver.frequency_hz, n_cycles=n_cycles, noise_m=noise_m,
                     dropout=dropout, jitter=jitter, seed=seed, source=f"synthetic:{name}")
    return SyntheticCase(name, syn.recording, rig_for(rig, nominal), truth, dict(concealed or {}), noise_m)
