"""Synthetic benchtop recordings with concealed effects (issue 8 item 5; tests and benchmark).

The truth is the DSNM of the rig (solvers.dsnm through
:func:`solvers.identify.dsnm_model.simulate_cycle`; the spar flexible, 3R, as on every real rig) with chosen parameters: mis-set nominal values and/or
concealed effects, put into the DSNM by the effects' own hooks
(:mod:`.effects`), integrated more tightly than the diagnosis does (rtol
1e-8, steady to 1e-8 m, 400 samples per cycle). The driver is a crank-rocker
like Fourier series (:func:`solvers.identify.synthetic.default_driver`, with a
second harmonic). Its steady cycle is laid out as a recording by the kinematics
room's generator (:func:`solvers.identify.synthetic.synthesize`: 400 Hz, 0.9 mm
noise, dropouts, frequency jitter, starting mid-cycle). The wing-root marker
``WR`` sits at the origin; the driver marker ``S020`` is on the driver arm, 20 mm
from the root (so a clamp compliance or a driver lag acts between it and the
spar). The diagnosis is given only the recording and the rig.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from solvers.kinematics.rig import Rig, RigCCM
from .effects import REGISTRY, WingCycle
from .model import setup_for
from .synthetic import default_driver, periodic_interpolator, synthesize

__all__ = ["SyntheticCase", "make_case", "benchtop_rig", "DEFAULT_MARKERS", "NOMINAL", "TRUTH_SIM", "EXAMPLE_CONCEALED",
           "EXAMPLE_MIS_SET"]

DEFAULT_MARKERS = (("S100", 0.10), ("S250", 0.25), ("S330", 0.33), ("S420", 0.42), ("S500", 0.50))

#: the CSA-40 benchtop CJ of §3.6 (Table 3.3) as a user would enter it (our nominal names, SI)
NOMINAL = {"ks_nm_per_rad": 1.7, "ka_rel": 3.88, "phi_sc_rad": math.radians(-4.0), "beta_c_s": 0.0028}

#: the out-of-box example (sessions/benchtop-ccm-*, scripts/make_diagnose_example.py) and the
#: benchmark's "drag" case: a concealed spar drag and a CJ stiffer than the rig file says
EXAMPLE_CONCEALED = {"drag_cd": 2.5}
EXAMPLE_MIS_SET = {"ks_nm_per_rad": 1.9}

#: integration of the truth (tighter than the diagnosis' DSNM_SIM; the compiled BDF: 2.0 s CPU for the
#: drag case against 5.1 s with LSODA, recordings within 0.01 µm of each other)
TRUTH_SIM = {"method": "auto", "rtol": 1e-8, "atol": 1e-11, "min_cycles": 6, "steady_tol_m": 1e-8, "cpu_time_s": None,
             "samples_per_cycle": 400, "max_cycles": 80}


def benchtop_rig(nominal: dict | None = None, markers=DEFAULT_MARKERS, *, beta_s: float = 0.0014,
                 ccm: bool = True) -> Rig:
    """The ``rig/1`` description a user would write for the CSA-40 benchtop (§3.6, nominal CJ values);
    ``ccm=False``: the same spar solid (no CCM, ``ccm: null``)."""
    nv = {**NOMINAL, **(nominal or {})}
    m = {"WR": 0.0, "S020": 0.02}
    m.update({k: v for k, v in markers})
    c = RigCCM(0.40, 0.1143, 0.0142, nv["ks_nm_per_rad"], nv["ka_rel"], nv["phi_sc_rad"], nv["beta_c_s"], "CSA") \
        if ccm else None
    return Rig("benchtop", 0.5, 0.004, 134e9, 1600.0, m, c, (0.0, 0.0, 9.81), 400.0, {}, ("WR", "S020"), beta_s,
               None, None, "CSA-40 benchtop" if ccm else "solid-spar benchtop")


@dataclass(frozen=True, eq=False)
class SyntheticCase:
    """A recording, the rig a user would describe, and (for scoring only) the truth."""

    name: str
    recording: object
    rig: Rig
    truth: dict
    concealed: dict
    truth_rmse_noise_m: float


def _effects_of(concealed: dict, layout=None) -> list:
    """The effects (named, or generated from ``layout``'s structure) whose parameters ``concealed`` sets."""
    pool = list(REGISTRY.values())
    if layout is not None and any("@" in k or k.startswith("mount_") for k in concealed):
        from .effects.structural import structural_candidates

        pool += structural_candidates(layout, spar_flex=True)
    out = [e for e in pool if any(p.name in concealed for p in e.params)]
    unknown = set(concealed) - {p.name for e in out for p in e.params}
    if unknown:
        raise ValueError(f"concealed: {sorted(unknown)} are no effect parameters; known: "
                         f"{sorted(p.name for e in REGISTRY.values() for p in e.params)} and the structural "
                         "candidates' (solvers.identify.effects.structural)")
    return out


def make_case(name: str, concealed: dict | None = None, mis_set: dict | None = None, *, n_cycles: int = 6,
              noise_m: float = 0.9e-3, dropout: float = 0.0, jitter: float = 0.0, seed: int = 0,
              frequency_hz: float = 4.3, nominal: dict | None = None, samples_per_cycle: int = 400,
              solid: bool = False, second_harmonic_deg: float = 0.0, spar_flex: bool = True) -> SyntheticCase:
    """Build a case: the truth = ``nominal`` with ``mis_set`` nominal values and ``concealed`` effect values.
    ``solid``: the spar has no CCM. The truth model has the spar's 3R joints on every rig;
    ``mis_set`` may name ``spar_es_rel`` (Es/Enominal; also on a CCM rig) and, on a solid spar, ``spar_beta_s`` (s). second_harmonic_deg: the crank's second
    harmonic (0: a sinusoidal crank, the default; a crank-rocker has a few degrees). ``spar_flex=False``:
    the truth's spar is rigid (a CCM rig only; diagnose it with ``diagnose(..., spar_flex=False)``)."""
    from geometry.wing import layout_from_rig

    concealed = dict(concealed or {})
    rig = benchtop_rig(nominal, ccm=not solid)
    nv = {"spar_es_rel": 1.0, "spar_beta_s": rig.spar_beta_s} if solid else {**NOMINAL, "spar_es_rel": 1.0,
                                                                             **(nominal or {})}
    bad = set(mis_set or {}) - set(nv)
    if bad:
        raise ValueError(f"mis_set: {sorted(bad)} are not nominal parameters; allowed: {sorted(nv)}")
    if not spar_flex:
        if solid:
            raise ValueError("spar_flex = False needs a CCM rig (solid = False): a rigid solid spar has no compliance")
        if "spar_es_rel" in (mis_set or {}):
            raise ValueError("mis_set: spar_es_rel means nothing on a rigid spar (spar_flex = False)")
        nv.pop("spar_es_rel")
    truth = {**nv, **(mis_set or {}), **concealed}
    layout = layout_from_rig(rig.to_dict())
    # a sinusoidal crank (no second harmonic): the diagnosis re-tunes the measured driver's centre and first
    # harmonic as nuisance parameters; higher measured harmonics would carry uncorrected marker noise
    driver = default_driver(frequency_hz, second_harmonic_deg=second_harmonic_deg)
    effs = _effects_of(concealed, layout)
    st = setup_for(layout, driver, truth, [e for e in effs if e.dsnm is not None], beta_s=rig.spar_beta_s,
                   spar_flex=bool(spar_flex))
    labels = tuple(n for n, _ in DEFAULT_MARKERS)
    tau = np.arange(samples_per_cycle) / samples_per_cycle
    spar = st.simulate(tau, labels, **TRUTH_SIM)
    T = 1.0 / frequency_hz
    drv = driver(tau * T)                       # the driver arm follows φD(t) (a lag acts after it)
    arm = np.zeros((tau.size, 2, 3))
    arm[:, 1, 1] = 0.02 * np.cos(drv)
    arm[:, 1, 2] = 0.02 * np.sin(drv)
    allm = np.concatenate([arm, spar], axis=1)
    movers = [e for e in effs if e.mount_motion is not None]
    if movers:                                  # the hub translates: the driver marker and the spar with it, WR not
        wing = WingCycle.of(st)
        u = sum(e.mount_motion(wing, truth) for e in movers)
        allm[:, 1:] += periodic_interpolator(wing.tau, u)(tau)[:, None, :]
    for e in effs:
        if e.output is not None:
            allm = e.output(allm, truth)
    cyc = periodic_interpolator(tau, allm)
    drv_f = periodic_interpolator(tau, drv)
    syn = synthesize(cyc, ("WR", "S020") + labels, drv_f, frequency_hz=frequency_hz, n_cycles=n_cycles,
                     noise_m=noise_m, dropout=dropout, jitter=jitter, seed=seed, source=f"synthetic:{name}")
    return SyntheticCase(name, syn.recording, rig, truth, concealed, noise_m)
