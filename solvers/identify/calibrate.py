"""The calibration estimator: GA + polish on the cycle average (dissertation §3.6.4, eq. 3.32–3.34).

The model is any callable ``model(params: dict[str, float]) -> ModelCycle``
that returns marker positions on the :class:`CycleAverage` τ grid (the DSNM
adapter is :func:`solvers.identify.dsnm_model.dsnm_model`). :func:`calibrate`
minimises the eq. 3.34 RMSE over any subset of named parameters with bounds:
a pymoo genetic algorithm (global, as the dissertation's MATLAB GA) followed by
a bounded Powell polish from the GA's best (local). Every evaluation is cached
and kept in the report's history.

Error measure, eq. 3.34 (all positions relative to the wing-root marker, as §3.7):

    RMSE = sqrt( (1/t_f) ∫_0^t_f (1/Y_tip) ∫_0^Y_tip |r_m − r_e|² dY dt )

with the Y integral by the trapezoid rule over the markers' spar distances and
the t integral as the mean over the uniform periodic grid. Reported in % of
the rig's reference length (the half span).
"""
from __future__ import annotations

import math
import time
from dataclasses import dataclass, field
from typing import Callable, Mapping, Sequence

import numpy as np

from geometry.validate import check_finite, check_range
from solvers.kinematics.cycles import CycleAverage, line_angle, trapezoid_weights
from solvers.progress import Progress, report
from .params import Parameter

__all__ = ["ModelCycle", "FitReport", "rmse_eq334", "evaluate", "calibrate", "PHASE_SEGMENTS"]

PHASE_SEGMENTS = ("A-B", "B-C", "C-D", "D-A")


@dataclass(frozen=True, eq=False)
class ModelCycle:
    """A model's steady cycle on the recording's τ grid.

    positions_m: (n, m, 3) [m] in the same frame as the recording, with
    ``labels`` (a subset of, or equal to, the recording's). driver_rad: optional
    (n,) model driver angle (else computed from the driver marker pair).
    ccm_angle_rad: optional (n,) model CCM bending angle.
    """

    labels: tuple[str, ...]
    positions_m: np.ndarray
    driver_rad: np.ndarray | None = None
    ccm_angle_rad: np.ndarray | None = None
    info: dict = field(default_factory=dict)


@dataclass(frozen=True, eq=False)
class FitReport:
    """Result of :func:`calibrate` (or :func:`evaluate` for one parameter set).

    params: tuned values (SI); nominal: the starting values; bounds: name → (lo, hi).
    rmse_pct_before/after: eq. 3.34 at nominal / tuned, % of the reference length.
    rmse_pct_per_marker: label → % (time RMS of the 3-D distance at that marker).
    rmse_pct_per_phase: 'A-B', 'B-C', 'C-D', 'D-A' → % (eq. 3.34 over that part of the cycle).
    rmse_pct_per_axis: 'x','y','z' → %.
    driver_rmse_deg: model vs recorded (moving-average) driver angle.
    ccm_rmse_deg: model vs recorded CCM angle (None without a CCM).
    noise_floor_pct: the recording's cycle-to-cycle scatter (CycleAverage.noise_floor_pct).
    evaluations: model runs used; history: list of (params dict, rmse_pct).
    overlay: arrays for plots — tau, labels, recorded and model positions (n, m, 3) [m],
        recorded and model driver [rad], recorded/model CCM angle.
    """

    params: dict
    nominal: dict
    bounds: dict
    rmse_pct_before: float
    rmse_pct_after: float
    rmse_pct_per_marker: dict
    rmse_pct_per_phase: dict
    rmse_pct_per_axis: dict
    driver_rmse_deg: float
    ccm_rmse_deg: float | None
    noise_floor_pct: float
    n_cycles: int
    evaluations: int
    seconds: float
    history: list
    overlay: dict

    def summary(self) -> dict:
        """The JSON-ready part (SPEC §9 ``fit``: rmse_pct_before, rmse_pct_after, params, driver_rmse_deg, cycles)."""
        return {
            "rmse_pct_before": self.rmse_pct_before, "rmse_pct_after": self.rmse_pct_after,
            "params": dict(self.params), "nominal": dict(self.nominal),
            "driver_rmse_deg": self.driver_rmse_deg, "ccm_rmse_deg": self.ccm_rmse_deg,
            "cycles": self.n_cycles, "noise_floor_pct": self.noise_floor_pct,
            "rmse_pct_per_marker": dict(self.rmse_pct_per_marker),
            "rmse_pct_per_phase": dict(self.rmse_pct_per_phase),
            "rmse_pct_per_axis": dict(self.rmse_pct_per_axis),
            "evaluations": self.evaluations, "seconds": self.seconds,
        }


def _relative(pos: np.ndarray, labels: Sequence[str], root: str | None) -> np.ndarray:
    if root is None or root not in labels:
        return pos
    return pos - pos[:, list(labels).index(root), :][:, None, :]


def _aligned(ca: CycleAverage, mc: ModelCycle, root: str | None, smooth: bool = True):
    """Recorded and model positions on common, distance-known markers, relative to the root marker."""
    rec_pos = _relative(ca.positions_m, ca.labels, root)
    mod_pos = _relative(np.asarray(mc.positions_m, float), mc.labels, root)
    if mod_pos.shape[0] != ca.tau.size:
        raise ValueError(f"model returned {mod_pos.shape[0]} samples; the recording grid has {ca.tau.size}")
    if smooth:
        mod_pos = ca.apply_averaging(mod_pos)
    common = [s for s in ca.labels if s in mc.labels and np.isfinite(ca.marker_distance_m[ca.labels.index(s)])]
    if not common:
        raise ValueError("model and recording share no marker with a known spar distance")
    ir = [ca.labels.index(s) for s in common]
    im = [mc.labels.index(s) for s in common]
    Y = ca.marker_distance_m[ir]
    return common, rec_pos[:, ir, :], mod_pos[:, im, :], Y


class _Budget(Exception):
    pass


def _residual_vector(ca: CycleAverage, mc: ModelCycle, root: str | None) -> np.ndarray:
    """The vector whose 2-norm is eq. 3.34's RMSE in % (trapezoid weights along the span, mean over time)."""
    _common, re, rm, Y = _aligned(ca, mc, root)
    w = trapezoid_weights(Y)
    d = np.nan_to_num(rm - re)
    v = d * np.sqrt(w)[None, :, None] / math.sqrt(d.shape[0])
    return 100.0 * v.ravel() / ca.reference_length_m


def rmse_eq334(diff: np.ndarray, Y: np.ndarray, time_mask: np.ndarray | None = None) -> float:
    """eq. 3.34 on a difference array (n, m, 3) [m]: sqrt(mean_t Σ_Y w_Y |Δr|²). NaN samples are skipped."""
    d2 = np.sum(diff ** 2, axis=-1)  # (n, m)
    if time_mask is not None:
        d2 = d2[time_mask]
    w = trapezoid_weights(Y)
    ok = np.isfinite(d2)
    num = np.sum(np.where(ok, d2, 0.0) * w[None, :], axis=1)
    den = np.sum(ok * w[None, :], axis=1)
    good = den > 0
    return float(math.sqrt(np.mean(num[good] / den[good])))


def _measures(ca: CycleAverage, mc: ModelCycle, root: str | None, driver_pair: tuple[str, str] | None) -> dict:
    driver_pair = driver_pair or ca.driver_pair
    common, re, rm, Y = _aligned(ca, mc, root)
    L = ca.reference_length_m
    diff = rm - re
    total = rmse_eq334(diff, Y)
    per_marker = {s: 100 * float(np.sqrt(np.nanmean(np.sum(diff[:, j] ** 2, -1)))) / L for j, s in enumerate(common)}
    phases = ca.phase_of(ca.tau)
    per_phase = {p: 100 * rmse_eq334(diff, Y, phases == p) / L for p in PHASE_SEGMENTS if np.any(phases == p)}
    w = trapezoid_weights(Y)
    per_axis = {ax: 100 * float(np.sqrt(np.nanmean(np.nansum(diff[:, :, k] ** 2 * w[None, :], axis=1)))) / L
                for k, ax in enumerate("xyz")}
    if mc.driver_rad is not None:
        mdrv = np.asarray(mc.driver_rad, float)
    elif driver_pair is not None and all(s in mc.labels for s in driver_pair):
        p = np.asarray(mc.positions_m, float)
        mdrv = line_angle(p[:, mc.labels.index(driver_pair[0])], p[:, mc.labels.index(driver_pair[1])])
    else:
        mdrv = None
    if mdrv is not None:
        mdrv = ca.apply_averaging(mdrv)
    drv_rmse = float("nan") if mdrv is None else math.degrees(float(np.sqrt(np.nanmean((mdrv - ca.driver_avg_rad) ** 2))))
    ccm_rmse = None
    mccm = mc.ccm_angle_rad
    if mccm is None and ca.ccm_pairs is not None and all(s in mc.labels for pr in ca.ccm_pairs for s in pr):
        from solvers.kinematics.cycles import ccm_angle
        mccm = ccm_angle(np.asarray(mc.positions_m, float), mc.labels, *ca.ccm_pairs)
    if mccm is not None:
        mccm = ca.apply_averaging(np.asarray(mccm, float))
    if ca.ccm_angle_rad is not None and mccm is not None:
        ccm_rmse = math.degrees(float(np.sqrt(np.nanmean((np.asarray(mccm) - ca.ccm_angle_rad) ** 2))))
    return {"rmse_m": total, "rmse_pct": 100 * total / L, "per_marker": per_marker, "per_phase": per_phase,
            "per_axis": per_axis, "driver_rmse_deg": drv_rmse, "ccm_rmse_deg": ccm_rmse,
            "common": common, "re": re, "rm": rm, "mdrv": mdrv, "mccm": mccm}


def _report(ca, mc, m, params, nominal, bounds, before_pct, evals, seconds, history) -> FitReport:
    overlay = {"tau": ca.tau, "times_s": ca.times_s, "labels": list(m["common"]),
               "recorded_m": m["re"], "model_m": m["rm"], "recorded_driver_rad": ca.driver_avg_rad,
               "model_driver_rad": m["mdrv"], "recorded_ccm_rad": ca.ccm_angle_rad, "model_ccm_rad": m["mccm"],
               "phase_tau": dict(ca.phase_tau)}
    return FitReport(params=dict(params), nominal=dict(nominal), bounds=dict(bounds), rmse_pct_before=before_pct,
                     rmse_pct_after=m["rmse_pct"], rmse_pct_per_marker=m["per_marker"],
                     rmse_pct_per_phase=m["per_phase"], rmse_pct_per_axis=m["per_axis"],
                     driver_rmse_deg=m["driver_rmse_deg"], ccm_rmse_deg=m["ccm_rmse_deg"],
                     noise_floor_pct=ca.noise_floor_pct, n_cycles=ca.n_cycles, evaluations=evals,
                     seconds=seconds, history=history, overlay=overlay)


def evaluate(ca: CycleAverage, model: Callable[[dict], ModelCycle], params: Mapping[str, float] | None = None, *,
             root: str | None = "WR", driver_pair: tuple[str, str] | None = None) -> FitReport:
    """Score one parameter set (no tuning): a FitReport with before = after."""
    t0 = time.perf_counter()
    p = dict(params or {})
    mc = model(p)
    m = _measures(ca, mc, root, driver_pair)
    return _report(ca, mc, m, p, p, {}, m["rmse_pct"], 1, time.perf_counter() - t0, [(p, m["rmse_pct"])])


def calibrate(ca: CycleAverage, model: Callable[[dict], ModelCycle], params: Sequence[Parameter], *,
              fixed: Mapping[str, float] | None = None, pop_size: int = 16, generations: int = 8,
              polish: bool = True, polish_evals: int = 60, polish_method: str = "least_squares",
              polish_step: float = 0.03, seed: int = 0, root: str | None = "WR",
              driver_pair: tuple[str, str] | None = None, progress: Progress | None = None,
              polish_model: Callable[[dict], ModelCycle] | None = None) -> FitReport:
    """Tune ``params`` (any subset of the model's named parameters) to minimise eq. 3.34.

    GA: pymoo ``GA`` (pop ``pop_size``, ``generations``; the initial population is
    the nominal point plus Latin-hypercube samples; ``generations=0`` skips it), then a local polish from the
    best point with at most ``polish_evals`` further model runs: ``"least_squares"``
    (scipy trust-region reflective on the eq. 3.34 residual vector, forward
    differences of ``polish_step`` in unit-cube coordinates — a few model runs per
    iteration, since eq. 3.34 is a sum of squares) or ``"Powell"``. ``fixed``
    values are passed to every model call. Model failures (exceptions) score as
    a large RMSE so the search continues; the count is in the history.

    ``polish_model``: the model the polish uses (default ``model.polish_model`` if
    the model has one, as :func:`~solvers.identify.dsnm_model.dsnm_model` does — the
    DSNM integrated tightly to its steady state, so that finite differences see the
    parameters, not integration and start-up noise; else ``model``). With a separate
    polish model, the nominal and the final RMSE are both scored with it, and the
    result is the polish model's best point.
    """
    from pymoo.algorithms.soo.nonconvex.ga import GA
    from pymoo.core.problem import Problem
    from pymoo.optimize import minimize as pymoo_minimize
    from pymoo.core.population import Population
    from scipy.optimize import minimize as sp_minimize

    specs = list(params)
    if not specs:
        raise ValueError("params is empty; name at least one parameter to tune")
    names = [s.name for s in specs]
    if len(set(names)) != len(names):
        raise ValueError(f"params names {names} repeat a parameter")
    pop_size = int(check_range("pop_size", pop_size, 4, 10000))
    if polish_method not in ("least_squares", "Powell"):
        raise ValueError(f"polish_method = {polish_method!r}; choose 'least_squares' or 'Powell'")
    generations = int(check_range("generations", generations, 0, 10000))
    fixed = dict(fixed or {})
    do_polish = bool(polish and polish_evals > 0)
    fine_model = polish_model if polish_model is not None else getattr(model, "polish_model", None)
    if not do_polish or fine_model is None:
        fine_model = model
    two_stage = fine_model is not model
    t0 = time.perf_counter()
    history: list = []
    budget = pop_size * generations + (polish_evals + 2 if do_polish else 0) + 1
    state = {"n": 0}

    def values(u) -> dict:
        return {**fixed, **{s.name: s.from_unit(x) for s, x in zip(specs, u)}}

    def runner(mdl, stage):
        cache: dict[tuple, float] = {}
        resid_cache: dict[tuple, np.ndarray] = {}

        def run(u) -> tuple[float, np.ndarray | None]:
            u = np.clip(np.asarray(u, float), 0.0, 1.0)
            key = tuple(np.round(u, 9))
            if key in cache:
                return cache[key], resid_cache.get(key)
            p = values(u)
            vec = None
            try:
                mc = mdl(p)
                r = _measures(ca, mc, root, driver_pair)["rmse_pct"]
                vec = _residual_vector(ca, mc, root)
                if not math.isfinite(r):
                    r, vec = 1e3, None
            except (ArithmeticError, RuntimeError, np.linalg.LinAlgError) as e:
                r = 1e3
                p = {**p, "_failed": f"{type(e).__name__}: {e}"}
            cache[key] = r
            if vec is not None:
                resid_cache[key] = vec
            history.append(({**p, "_stage": stage} if two_stage else dict(p), r))
            state["n"] += 1
            report(progress, state["n"] / budget, f"evaluation {state['n']}: RMSE {r:.3f} %")
            return r, vec

        run.cache = cache
        return run

    run = runner(model, "global")
    frun = runner(fine_model, "polish") if two_stage else run

    def score(u) -> float:
        return run(u)[0]

    def fscore(u) -> float:
        return frun(u)[0]

    u0 = np.array([s.to_unit(s.nominal) for s in specs])
    before = score(u0)

    class _P(Problem):
        def __init__(self):
            super().__init__(n_var=len(specs), n_obj=1, xl=0.0, xu=1.0)

        def _evaluate(self, X, out, *a, **k):
            out["F"] = np.array([[score(x)] for x in X])

    from scipy.stats import qmc
    if generations > 0:
        X0 = qmc.LatinHypercube(d=len(specs), seed=seed).random(pop_size - 1)
        X0 = np.vstack([u0[None, :], X0])
        algo = GA(pop_size=pop_size, sampling=Population.new("X", X0), eliminate_duplicates=True)
        res = pymoo_minimize(_P(), algo, ("n_gen", generations), seed=seed, verbose=False)
        u_best = np.clip(np.atleast_1d(res.X).astype(float), 0, 1)
    else:                       # no global stage: polish from the nominal point
        u_best = u0
    best = score(u_best)
    # the best point ever evaluated (the GA result is its best survivor)
    kbest = min(run.cache, key=run.cache.get)
    if run.cache[kbest] < best:
        u_best, best = np.array(kbest), run.cache[kbest]
    if do_polish:
        if two_stage:
            before = fscore(u0)
        n_start = state["n"]
        if polish_method == "least_squares":
            from scipy.optimize import least_squares

            _, v0 = frun(u_best)
            big = None if v0 is None else np.full(v0.shape, 10.0)

            def fun(u):
                if state["n"] - n_start >= polish_evals:
                    raise _Budget()
                _, v = frun(u)
                return v if v is not None else big

            if v0 is not None:
                try:
                    least_squares(fun, u_best, bounds=(0.0, 1.0), diff_step=polish_step, x_scale=1.0,
                                  max_nfev=polish_evals, xtol=1e-4, ftol=1e-5)
                except _Budget:
                    pass
        else:
            def fs(u):
                if state["n"] - n_start >= polish_evals:
                    raise _Budget()
                return fscore(u)

            try:
                sp_minimize(fs, u_best, method="Powell", bounds=[(0.0, 1.0)] * len(specs),
                            options={"maxfev": polish_evals, "xtol": 1e-3, "ftol": 1e-4,
                                     "direc": np.eye(len(specs)) * 0.05})
            except _Budget:
                pass
        kbest = min(frun.cache, key=frun.cache.get)
        u_best, best = np.array(kbest), frun.cache[kbest]
    p_best = values(u_best)
    mc = fine_model(p_best)
    m = _measures(ca, mc, root, driver_pair)
    nominal = {s.name: s.nominal for s in specs}
    bounds = {s.name: (s.lower, s.upper) for s in specs}
    tuned = {s.name: p_best[s.name] for s in specs}
    report(progress, 1.0, f"calibrated: RMSE {before:.3f} % → {m['rmse_pct']:.3f} %")
    return _report(ca, mc, m, tuned, nominal, bounds, before, state["n"], time.perf_counter() - t0, history)
