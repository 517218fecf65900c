"""The DSNM as a calibration model (dissertation §3.6.4, Fig. 3.20).

:func:`dsnm_model` turns a wing layout (usually ``geometry.wing.layout_from_rig``)
and a :class:`CycleAverage` into ``model(params) -> ModelCycle``: the DSNM is
driven by the recording's own Fourier driver function (§3.7.1), run to steady
state, and its last cycle's markers are sampled on the recording's τ grid.

Parameter names are the DSNM's (``solvers.dsnm.PARAMETER_NAMES``): ``Es`` (Pa)
or ``Es_rel``, ``beta_s`` (s), ``ks`` (N·m/rad), ``ka`` (relative), ``phi_sc``
(rad), ``beta_c`` (s); ``cj<i>.`` prefixes address one CJ.

Extra physics (for synthetic recordings and the diagnosis): each item
of ``extra_terms`` is either a DSNM load term ``term(t, r, A, v, w, q, qd)`` or
a factory ``f(model, params) -> term`` (marked by a ``factory = True``
attribute) that is given the built model and the parameter dict.
"""
from __future__ import annotations

import math
from typing import Callable, Mapping, Sequence

import numpy as np

from solvers.kinematics.cycles import CycleAverage, FourierSeries, line_angle
from .calibrate import FitReport, ModelCycle, calibrate
from .params import Parameter

__all__ = ["dsnm_model", "corrected_driver", "simulate_cycle", "default_param_specs", "DSNM_TUNABLE", "CALIBRATION_SIM",
           "POLISH_SIM", "calibrate_dsnm", "driver_markers_reach"]

#: Parameters of eq. 3.32–3.33 (our names).
DSNM_TUNABLE = ("Es", "beta_s", "ks", "ka", "phi_sc", "beta_c")


#: DSNM integration settings used for calibration runs (looser than the DSNM defaults:
#: rtol 1e-4 moves the tip by ~0.03 mm, 30× below the camera noise, at half the cost).
CALIBRATION_SIM = {"method": "LSODA", "rtol": 1e-4, "atol": 1e-6, "min_cycles": 4, "samples_per_cycle": 200}

#: DSNM settings for the local polish, the driver correction and synthetic truth. The loose
#: settings stop at the eq. 3.31 steady-state tolerance of the DSNM (0.5 mm between cycles):
#: on CSA-40 the cycle then still carries ~0.06 mm (rms, 0.1 mm at the tip) of start-up
#: transient, which changes with the parameters and is larger than the effect of a 10 %
#: change of ka (0.04 mm rms). Steady to 0.02 mm and rtol 1e-5 leave ~0.002 mm (~3× the cost).
POLISH_SIM = {"method": "LSODA", "rtol": 1e-5, "atol": 1e-7, "min_cycles": 4, "samples_per_cycle": 200,
              "steady_tol_m": 2e-5, "max_cycles": 24}


def simulate_cycle(layout, driver: FourierSeries, tau: np.ndarray, *, params: Mapping | None = None,
                   spar_flex: bool = True, extra_terms: Sequence = (), labels: Sequence[str] | None = None,
                   max_cycles: int = 12, model_edits: Sequence = (), **simulate_kw) -> tuple[tuple[str, ...], np.ndarray, dict]:
    """Run the DSNM of ``layout`` with ``driver`` to steady state; markers of the last cycle at ``tau``.

    Returns (labels, positions (n, m, 3) [m], info). ``labels`` default to the
    layout's markers. ``model_edits``: functions ``f(model)`` applied to the built model first.
    ``simulate_kw`` override :data:`CALIBRATION_SIM` (``initial_state``: a warm
    start, see :func:`solvers.dsnm.simulate`). ``info["final_state"]`` is the state at the end
    (a warm start for the next run of the same model structure), ``info["cycle_links_m"]`` the link
    centres of the last cycle.
    """
    simulate_kw = {**CALIBRATION_SIM, **simulate_kw}
    from solvers.dsnm import build_model, simulate

    p = dict(params or {})
    beta_s = p.pop("beta_s", None)
    kw = {} if beta_s is None else {"beta_s": float(beta_s)}
    model = build_model(layout, params=p or None, spar_flex=spar_flex, driver=driver.as_driver(),
                        frequency_hz=driver.frequency_hz, **kw)
    for edit in model_edits:          # structural edits of the built model (a joint's stiffness, ...)
        edit(model)
    for term in extra_terms:
        model.add_term(term(model, dict(params or {})) if getattr(term, "factory", False) else term)
    traj = simulate(model, max_cycles=max_cycles, **simulate_kw)
    st = dict(layout.markers)
    labs = tuple(labels) if labels is not None else tuple(st)
    stations = np.array([st[s] for s in labs])
    sl = traj.cycle_slice(-1)
    t = traj.t_s[sl]
    pos = traj.markers(stations)[sl]
    T = 1.0 / driver.frequency_hz
    tc = (t - t[0]) / T
    out = np.empty((len(tau), len(labs), 3))
    tau = np.asarray(tau, float) % 1.0
    for j in range(len(labs)):
        for a in range(3):
            out[:, j, a] = np.interp(tau, tc, pos[:, j, a], period=1.0)
    info = {"cycles_run": int(traj.cycles_run), "steady": bool(traj.steady), "seconds": float(traj.seconds),
            "dof": int(traj.dof), "links": int(traj.n_links), "max_constraint_error": float(traj.max_constraint_error),
            "final_state": traj.final_state(),
            # the link centres of the last cycle (n + 1, nb, 3) [m]: the reference of a relative
            # steady-state test (solvers.dsnm.simulate ``steady_ref_m``) for a run started from this one
            "cycle_links_m": traj.r_m[sl],
            # the links' masses (nb,) [kg], in the order of the link centres: the wing's momentum (Σ m r̈,
            # the root's reaction force) from the cycle above (a compliant pivot bearing, effects.pivot)
            "link_mass_kg": np.array(model.mass, float),
            # the spring joints' angle and rate ranges over the last cycle (ns, 3): where a joint-law
            # correction has to be defined (the nonparametric term's knots)
            "spring_names": tuple(s.name for s in model.springs),
            "q_min": np.min(traj.q_rad[sl], axis=0) if traj.q_rad.size else np.zeros((0, 3)),
            "q_max": np.max(traj.q_rad[sl], axis=0) if traj.q_rad.size else np.zeros((0, 3)),
            "qd_absmax": np.max(np.abs(traj.qd_rad_s[sl]), axis=0) if traj.qd_rad_s.size else np.zeros((0, 3))}
    return labs, out, info


def corrected_driver(layout, ca: CycleAverage, params: Mapping | None = None, *, spar_flex: bool = True,
                     extra_terms: Sequence = (), iterations: int = 1, max_distance_m: float = 0.07,
                     **simulate_kw) -> FourierSeries:
    """The recording's driver, corrected for spar bending inboard of the driver markers.

    The recorded driver angle is the angle of the line WR → a spar marker. If a
    3R equivalent joint (or a CJ) lies between them, that line also turns by the
    spar's bending there, which the DSNM would add a second time. One DSNM run
    at ``params`` predicts, for every spar marker within ``max_distance_m`` of the
    root, the extra angle δ_j(τ) = model line angle − model driver; the driver is
    then the weighted mean over those markers of (recorded averaged line angle −
    δ_j), weights ∝ distance² (the angle noise falls as 1/distance), and its
    Fourier fit gives the twice-differentiable driver. Several markers make it
    less noisy than the first marker alone; the bending correction is small
    close to the root, so its dependence on ``params`` matters little.
    ``iterations`` > 1 repeats the run with the corrected driver. The runs use
    :data:`POLISH_SIM` (``simulate_kw`` override it).
    """
    dc = _DriverCorrection.of(layout, ca, max_distance_m)
    if dc is None:
        return ca.driver
    drv = ca.driver
    sim = {**POLISH_SIM, **simulate_kw}
    for _ in range(max(1, int(iterations))):
        labs, pos, _info = simulate_cycle(layout, drv, ca.tau, params=params, spar_flex=spar_flex,
                                          extra_terms=extra_terms, labels=dc.labels, **sim)
        drv = dc.estimate(labs, pos, drv)
    return drv


class _DriverCorrection:
    """The recorded angles of the lines root → near markers, and the driver estimate of
    :func:`corrected_driver` from one model cycle (positions on the ``ca.tau`` grid)."""

    def __init__(self, ca: CycleAverage, root: str, near: Sequence[str], dist_m: np.ndarray):
        self.ca, self.root, self.near = ca, root, tuple(near)
        self.labels = (root, *near)
        self.w = dist_m ** 2 / np.sum(dist_m ** 2)
        rec_root = ca.marker(root)
        self.rec_angles = np.stack([line_angle(rec_root, ca.marker(s)) for s in near], axis=1)

    @classmethod
    def of(cls, layout, ca: CycleAverage, max_distance_m: float):
        if ca.driver_pair is None:
            return None
        root = ca.driver_pair[0]
        st = dict(layout.markers)
        if root not in st or root not in ca.labels:
            return None
        near = [s for s in ca.labels if s in st and s != root and 0 < st[s] <= max_distance_m]
        if not near:
            near = [ca.driver_pair[1]] if ca.driver_pair[1] in st else []
        if not near:
            return None
        return cls(ca, root, near, np.array([st[s] for s in near], float))

    def estimate(self, labels: Sequence[str], pos: np.ndarray, drv: FourierSeries) -> FourierSeries:
        from solvers.kinematics.cycles import fourier_fit

        ca, labels = self.ca, list(labels)
        r = pos[:, labels.index(self.root)]
        model_angles = np.stack([line_angle(r, pos[:, labels.index(s)]) for s in self.near], axis=1)
        delta = model_angles - drv(ca.times_s)[:, None]
        est = np.sum(self.w[None, :] * (self.rec_angles - delta), axis=1)
        # keep the harmonics the pooled-sample BIC chose: the grid values are averages with
        # correlated noise, on which BIC would admit spurious high harmonics (they excite the spar)
        a, b, _K = fourier_fit(ca.tau, est, harmonics=max(1, ca.driver.harmonics))
        return FourierSeries(ca.frequency_hz, a, b)


def dsnm_model(layout, ca: CycleAverage, *, spar_flex: bool = True, extra_terms: Sequence = (),
               max_cycles: int = 12, driver: FourierSeries | None = None, polish_sim: Mapping | None = None,
               driver_update: bool = False, driver_max_distance_m: float | None = None,
               **simulate_kw) -> Callable[[dict], ModelCycle]:
    """``model(params) -> ModelCycle`` for :func:`solvers.identify.calibrate.calibrate` (module docstring).

    ``driver``: the DSNM driver (default: the recording's Fourier driver
    ``ca.driver``; pass :func:`corrected_driver` when the driver marker is not
    on the DSNM's driving link). The returned callable runs with
    :data:`CALIBRATION_SIM` (+ ``simulate_kw``); its attribute ``polish_model``
    is the same model with the tighter :data:`POLISH_SIM` (+ ``polish_sim``),
    which :func:`~solvers.identify.calibrate.calibrate` uses for its local polish.

    ``driver_update``: in the polish model, every evaluation re-estimates the driver as
    :func:`corrected_driver` would at its parameters (markers within
    ``driver_max_distance_m``, default :func:`driver_markers_reach`) from a first run with
    ``driver``, and runs again with that driver — so the parameters cannot absorb a driver
    correction made at other parameters (twice the cost per polish evaluation). A rigid
    turn of the markers by the driver change was tried instead and recovered only a
    third of the difference: the flexible wing responds dynamically to the change.
    """
    labels = tuple(s for s, _ in layout.markers if s in ca.labels)
    if not labels:
        raise ValueError(f"the layout's markers {[s for s, _ in layout.markers]} are not in the recording "
                         f"({list(ca.labels)})")
    drv = driver if driver is not None else ca.driver
    dc = None
    if driver_update:
        reach = driver_markers_reach(ca) if driver_max_distance_m is None else float(driver_max_distance_m)
        dc = _DriverCorrection.of(layout, ca, reach)
        if dc is not None:
            labels = tuple(dict.fromkeys((*labels, *dc.labels)))

    def model(params: dict) -> ModelCycle:
        labs, pos, info = simulate_cycle(layout, drv, ca.tau, params=params, spar_flex=spar_flex,
                                         extra_terms=extra_terms, labels=labels, max_cycles=max_cycles,
                                         **simulate_kw)
        return ModelCycle(labs, pos, info=info)

    fine_kw = {**POLISH_SIM, "max_cycles": max(max_cycles, POLISH_SIM["max_cycles"]), **simulate_kw,
               **dict(polish_sim or {})}

    def polish_model(params: dict) -> ModelCycle:
        labs, pos, info = simulate_cycle(layout, drv, ca.tau, params=params, spar_flex=spar_flex,
                                         extra_terms=extra_terms, labels=labels, **fine_kw)
        if dc is None:
            return ModelCycle(labs, pos, info=info)
        new = dc.estimate(labs, pos, drv)
        delta = new(ca.times_s) - drv(ca.times_s)
        labs, pos, info2 = simulate_cycle(layout, new, ca.tau, params=params, spar_flex=spar_flex,
                                          extra_terms=extra_terms, labels=labels, **fine_kw)
        info2 = {**info2, "driver_update_rms_deg": math.degrees(float(np.sqrt(np.mean(delta ** 2)))),
                 "seconds": info["seconds"] + info2["seconds"]}
        return ModelCycle(labs, pos, info=info2)

    model.polish_model = polish_model
    return model


def driver_markers_reach(ca: CycleAverage, default_m: float = 0.07) -> float:
    """How far from the root :func:`corrected_driver` takes markers [m]: with a CCM, every
    marker inboard of it (the CCM's inboard marker pair ends there); else ``default_m``."""
    if ca.ccm_pairs is not None:
        d = ca.marker_distance_m[ca.labels.index(ca.ccm_pairs[0][1])]
        if np.isfinite(d) and d > 0:
            return float(d) + 1e-9
    return float(default_m)


def calibrate_dsnm(layout, ca: CycleAverage, params: Sequence[Parameter], *, fixed: Mapping | None = None,
                   spar_flex: bool = True, extra_terms: Sequence = (), max_cycles: int = 12,
                   correct_driver: bool = True, driver_rounds: int = 1, driver_max_distance_m: float | None = None,
                   driver_update: bool = True, **calibrate_kw) -> FitReport:
    """Calibrate the DSNM of ``layout`` to ``ca``, the driver corrected at the parameters tried.

    :func:`corrected_driver` at the nominal (+ ``fixed``) parameters drives the GA
    (:func:`~solvers.identify.calibrate.calibrate`, ``calibrate_kw`` as there); the polish model
    corrects the driver again at each point's own parameters (``driver_update``, see
    :func:`dsnm_model`). Reason: the bending correction inboard of the driver markers
    depends on the parameters (on CSA-40, nominal vs true ks, ka, φsc change it by
    0.05–0.1°), and a driver corrected at other parameters is absorbed by the spar
    parameters — ka by up to 20 % at 0.9 mm noise. ``driver_max_distance_m`` (default
    :func:`driver_markers_reach`: all markers inboard of the CCM) sets the markers the
    driver is taken from; more markers, less driver noise. ``driver_rounds`` > 1 repeats
    the polish (no GA) from the tuned parameters with the driver re-corrected there.
    ``correct_driver=False`` drives the model with ``ca.driver`` as recorded (one round).

    The report's nominal, ``rmse_pct_before`` (nominal parameters, round-1 driver),
    evaluations (incl. the driver runs), seconds and history cover all rounds.
    """
    import dataclasses
    import time

    t0 = time.perf_counter()
    fixed = dict(fixed or {})
    specs = list(params)
    rounds = int(driver_rounds) if correct_driver else 1
    if rounds < 1:
        raise ValueError(f"driver_rounds = {driver_rounds!r} must be ≥ 1")
    reach = driver_markers_reach(ca) if driver_max_distance_m is None else float(driver_max_distance_m)
    current = {**fixed, **{s.name: s.nominal for s in specs}}
    first = rep = None
    evals, history = 0, []
    for k in range(rounds):
        drv = None
        if correct_driver:
            drv = corrected_driver(layout, ca, current, spar_flex=spar_flex, extra_terms=extra_terms,
                                   max_distance_m=reach)
            evals += 1
        model = dsnm_model(layout, ca, spar_flex=spar_flex, extra_terms=extra_terms, max_cycles=max_cycles,
                           driver=drv, driver_update=bool(driver_update and correct_driver),
                           driver_max_distance_m=reach)
        if k == 0:
            rep = calibrate(ca, model, specs, fixed=fixed, **calibrate_kw)
            first = rep
        else:
            kw = {**calibrate_kw, "generations": 0}
            start = [dataclasses.replace(s, nominal=min(max(rep.params[s.name], s.lower), s.upper)) for s in specs]
            rep = calibrate(ca, model, start, fixed=fixed, **kw)
        evals += rep.evaluations
        history += [({**p, "_round": k + 1}, r) for p, r in rep.history]
        current = {**fixed, **rep.params}
    return dataclasses.replace(rep, nominal=dict(first.nominal), rmse_pct_before=first.rmse_pct_before,
                               evaluations=evals, seconds=time.perf_counter() - t0, history=history)


def default_param_specs(rig, names: Sequence[str] | None = None) -> list[Parameter]:
    """Default bounds for eq. 3.33 around a rig's nominal values (see docs/decisions.md).

    Es: 0.5–1.5 × nominal; beta_s: 1e-5–1e-2 s (log), nominal 1e-3 (Table 3.4);
    ks: 0.3–3 × nominal (log); ka: 0.25–3 × nominal; phi_sc: nominal ± 10°,
    never crossing 0; beta_c: 1e-5–1e-1 s (log). Default names: Es, beta_s for a
    rig without a CCM (§3.7.2); ks, ka, phi_sc, beta_c and Es with one (§3.7.3, and the spar the rig
    states is flexible with its modulus re-tuned, issue 16).
    """
    ccm = rig.ccm
    if names is None:
        names = ("Es", "beta_s") if ccm is None else ("ks", "ka", "phi_sc", "beta_c", "Es")
    specs = []
    for n in names:
        if n == "Es":
            E = rig.spar_modulus_pa
            specs.append(Parameter("Es", 0.5 * E, 1.5 * E, E))
        elif n == "beta_s":
            b = rig.spar_beta_s if rig.spar_beta_s else 1.0e-3
            specs.append(Parameter("beta_s", 1e-5, 1e-2, min(max(b, 1e-5), 1e-2), log=True))
        elif n in ("ks", "ka", "phi_sc", "beta_c"):
            if ccm is None:
                raise ValueError(f"parameter {n!r} needs a CCM in the rig (rig.ccm is null)")
            if n == "ks":
                k = float(np.asarray(ccm.ks_nm_per_rad, float).reshape(-1)[0])
                specs.append(Parameter("ks", 0.3 * k, 3.0 * k, k, log=True))
            elif n == "ka":
                a = float(np.asarray(ccm.ka_rel, float).reshape(-1)[0])
                specs.append(Parameter("ka", 0.25 * a, 3.0 * a, a))
            elif n == "phi_sc":
                p = ccm.phi_sc_rad
                d = math.radians(10)
                lo, hi = (p - d, min(p + d, -math.radians(0.5))) if p < 0 else (max(p - d, math.radians(0.5)), p + d)
                specs.append(Parameter("phi_sc", lo, hi, p))
            else:
                b = min(max(ccm.beta, 1e-5), 1e-1)
                specs.append(Parameter("beta_c", 1e-5, 1e-1, b, log=True))
        else:
            raise ValueError(f"parameter {n!r} is not tunable; choose from {list(DSNM_TUNABLE)}")
    return specs
