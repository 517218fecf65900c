"""Selecting the missing physics (SPEC §11 (2)–(4); issue 8 item 3).

1. Re-tune the nominal parameters (kφφ, ka, φsc, βc, and the driver's centre
   and first harmonic as nuisance parameters with the prior the driver-marker
   scatter gives) on the training cycles: the "calibrated model".
2. Screen every registered effect by its predicted signature: the change of
   the model's markers when the effect is switched on at a typical size
   (``ParamSpec.probe``), with the part that re-tuning the nominal
   parameters could absorb projected out (Jacobian of the nominal fit). The
   score is the fraction of the residual χ² that signature explains
   (linearised; sign limits respected) — a signature match.
3. Refit the best few (and their declared rivals) with every nominal
   parameter re-tuned together with the effect's own.
4. Accept the best refit only on honest evidence, both reported: BIC on the
   training cycles (χ² with the recording's own scatter as σ, plus k·ln n)
   must drop by more than ``bic_margin`` AND the χ² on the held-out cycles
   (never fitted) must drop by more than ``heldout_margin``.
5. Repeat with the accepted effect in the model until no candidate passes;
   then say what remains and whether it stands above the noise floor.

Everything here sees only the recording and the rig — never a generator's settings.
"""
from __future__ import annotations

import math
import time
from dataclasses import dataclass, field
from typing import Mapping, Sequence

import numpy as np
from scipy.interpolate import CubicSpline
from scipy.optimize import least_squares

from solvers.progress import Progress, report
from .data import CycleSamples
from .effects import NOMINAL_SPECS, REGISTRY, Effect, ParamSpec
from .localise import Localisation, localise
from .dsnm_terms import setup_for

__all__ = ["FitResult", "Problem", "fit", "screen", "Candidate", "search", "SearchResult", "driver_specs"]

def driver_specs(harmonics: int) -> tuple[ParamSpec, ...]:
    """Nuisance corrections of every coefficient of the measured driver's Fourier series, in the
    order of ``data.fourier_design``: centre, a1..aH (cos), b1..bH (sin), rad. A crank-rocker's
    higher harmonics are measured with the same noise as the first; left uncorrected they drive the
    spar's modes and bias what is re-tuned (a 2° second harmonic took Es −14 % on a solid spar)."""
    H = int(harmonics)
    out = [ParamSpec("driver_dc", "δφD centre", "rad", -0.05, 0.05, 0.0, 1e-3)]
    out += [ParamSpec(f"driver_da{k}", f"δφD a{k}", "rad", -0.05, 0.05, 0.0, 1e-3) for k in range(1, H + 1)]
    out += [ParamSpec(f"driver_db{k}", f"δφD b{k}", "rad", -0.05, 0.05, 0.0, 1e-3) for k in range(1, H + 1)]
    return tuple(out)



def _scale(spec: ParamSpec) -> float:
    """Typical size of a parameter for scaling the optimiser variables."""
    s = abs(spec.probe) if spec.probe else 0.0
    return s if s > 0 else 0.1 * (spec.upper - spec.lower)


@dataclass(frozen=True, eq=False)
class FitResult:
    """One fit: which effects, fitted values (SI, by parameter/driver name), 95 % half widths,
    χ² on the training cycles (data part; + prior), n, k, BIC, χ² and RMSE on held-out cycles,
    predictions at every sample (n, M, 3)."""

    effects: tuple[str, ...]
    names: tuple[str, ...]
    values: dict
    half_width: dict
    chi2_train: float
    chi2_prior: float
    n_train: int
    k: int
    bic: float
    chi2_held: float
    n_held: int
    rmse_train_m: float
    rmse_held_m: float
    pred_m: np.ndarray
    nfev: int
    success: bool


class Problem:
    """The recording (as :class:`CycleSamples`), the rig's DSNM layout and its nominal values.

    samples: the recorded cycles; layout: the DSNM :class:`geometry.wing.WingLayout` of the rig
    (markers = the rig's); nominal: the rig's values of the nominal parameters (our names,
    ``effects.NOMINAL_SPECS``: ks_nm_per_rad, ka_rel, phi_sc_rad, beta_c_s); beta_s: the spar's
    damping (s, fixed); sim_samples: τ grid of each DSNM run (periodic spline in between);
    spar_flex: the baseline model has the spar's 3R joints (a solid spar: nominal_specs are then
    ``effects.SPAR_SPECS``). sim_kw: overrides of ``dsnm_terms.DSNM_SIM``. Every prediction is one steady DSNM cycle
    (:meth:`dsnm_terms.DSNMSetup.simulate`), cached by its values; with ``warm_start`` each run
    starts from the end state of the last run of the same model structure (2 cycles instead of
    4–10 from rest; the steady-state tolerance, 1e-6 m, bounds the difference).
    """

    def __init__(self, samples: CycleSamples, layout, nominal: Mapping[str, float], *, beta_s: float = 0.0014,
                 sim_samples: int = 128, nominal_specs: Sequence[ParamSpec] = NOMINAL_SPECS,
                 sim_kw: Mapping | None = None, warm_start: bool = True, spar_flex: bool = False):
        self.samples = samples
        self.layout = layout
        self.nominal = dict(nominal)
        self.beta_s = float(beta_s)
        self.driver = samples.driver
        self.sim_samples = int(sim_samples)
        self.sim_kw = dict(sim_kw or {})
        self.spar_flex = bool(spar_flex)
        #: the model kind effects are candidates for (effects.RIG_KINDS)
        self.kind = "ccm" if layout.placements else "solid"
        # nominal specs start at the rig's values (bounds from NOMINAL_SPECS)
        self.nominal_specs = tuple(ParamSpec(s.name, s.label, s.unit, s.lower, s.upper,
                                             float(np.clip(self.nominal.get(s.name, s.absent), s.lower, s.upper)),
                                             _scale(s), s.report_scale, s.report_unit) for s in nominal_specs)
        self.train, self.held = samples.split()
        self.w = 1.0 / samples.sigma_m  # (M, 3)
        nd = samples.driver_cov.shape[0]
        self.driver_specs = driver_specs((nd - 1) // 2)
        self._driver_names = tuple(d.name for d in self.driver_specs)
        L = np.linalg.cholesky(samples.driver_cov + 1e-18 * np.eye(nd))
        self._prior_w = np.linalg.inv(L)
        Lh = np.linalg.cholesky(samples.driver_held_cov + 1e-18 * np.eye(nd))
        self._held_w = np.linalg.inv(Lh)
        self._cache: dict = {}
        self._warm: dict = {}
        self.warm_start = bool(warm_start)
        self.n_evaluations = 0
        self.sim_cpu_s = 0.0

    def _driver_delta(self, values: Mapping[str, float]) -> np.ndarray:
        """The driver corrections in ``values`` as a coefficient vector (c, a1..aH, b1..bH), rad."""
        return np.array([float(values.get(n, 0.0)) for n in self._driver_names])

    def corrected_driver(self, values: Mapping[str, float]):
        """The recorded driver with every Fourier coefficient corrected by ``values``' driver_* (rad)."""
        d = self.driver
        a, b = np.array(d.a, float), np.array(d.b, float)
        dd = self._driver_delta(values)
        H = (dd.size - 1) // 2
        a[0] += dd[0]
        a[1:H + 1] += dd[1:H + 1]
        b[1:H + 1] += dd[H + 1:]
        return type(d)(d.frequency_hz, a, b, d.t0_s)

    # -- prediction ----------------------------------------------------------------------
    def _cycle(self, values: Mapping[str, float], effects: Sequence[str]):
        """(spline of the steady cycle's markers in τ, its values at the samples, output effects)."""
        effs = [REGISTRY[e] for e in effects]
        out_only = {p.name for e in effs if e.dsnm is None for p in e.params}
        dyn = {k: float(v) for k, v in values.items() if k not in out_only}
        key = (tuple(sorted(dyn.items())), tuple(sorted(e.name for e in effs if e.dsnm is not None)))
        out_effects = [e for e in effs if e.output is not None]
        hit = self._cache.get(key)
        if hit is None:
            drv = self.corrected_driver(values)
            st = setup_for(self.layout, drv, {**self.nominal, **dyn}, [e for e in effs if e.dsnm is not None],
                           beta_s=self.beta_s, spar_flex=self.spar_flex)
            grid = np.arange(self.sim_samples) / self.sim_samples
            c0 = time.process_time()
            warm = self._warm.get(st.structure()) if self.warm_start else None
            try:
                m = st.simulate(grid, self.samples.labels, initial_state=warm, **self.sim_kw)
                if not np.all(np.isfinite(m)):
                    raise FloatingPointError("non-finite markers")
                self._warm[st.structure()] = st.final_state
            except Exception:  # noqa: BLE001 — DivergenceError, a parameter corner the DSNM refuses
                # report a far-off prediction so the optimiser steps back (never silently a good fit)
                m = np.full((self.sim_samples, len(self.samples.labels), 3), 10.0)
            self.sim_cpu_s += time.process_time() - c0
            self.n_evaluations += 1
            x = np.append(grid, 1.0)
            y = np.concatenate([m, m[:1]], axis=0)
            cs = CubicSpline(x, y, axis=0, bc_type="periodic")
            hit = (cs, cs(self.samples.tau % 1.0))
            if len(self._cache) > 4000:
                self._cache.clear()
            self._cache[key] = hit
        return hit, out_effects

    def predict(self, values: Mapping[str, float], effects: Sequence[str] = ()) -> np.ndarray:
        """Model markers (n, M, 3) at every sample for ``values`` (nominal, effect and driver names)."""
        (cs, cyc), out_effects = self._cycle(values, effects)
        for e in out_effects:
            cyc = e.output(cyc, values)
        return cyc

    def predict_at(self, values: Mapping[str, float], effects: Sequence[str], tau: np.ndarray) -> np.ndarray:
        """Model markers (len(tau), M, 3) at normalised times ``tau`` (for overlays)."""
        (cs, _), out_effects = self._cycle(values, effects)
        cyc = cs(np.asarray(tau, float) % 1.0)
        for e in out_effects:
            cyc = e.output(cyc, values)
        return cyc

    def weighted(self, pred: np.ndarray, mask: np.ndarray) -> np.ndarray:
        """Residuals (y − pred)/σ of the valid samples in ``mask``, flattened."""
        r = (self.samples.y_m[mask] - pred[mask]) * self.w
        return r[np.isfinite(r)]

    def prior_residual(self, values: Mapping[str, float]) -> np.ndarray:
        """Whitened driver corrections: the Gaussian prior the driver-angle scatter sets."""
        return self._prior_w @ self._driver_delta(values)

    def held_driver_residual(self, values: Mapping[str, float]) -> np.ndarray:
        """The model's driver (training measurement + corrections) against the held-out cycles'
        own driver measurement, whitened — part of the held-out check, so an effect absorbed by
        the driver corrections is tested on unseen driver data too."""
        d = self.samples.driver_train_coef + self._driver_delta(values)
        return self._held_w @ (d - self.samples.driver_held_coef)

    def specs_for(self, effects: Sequence[str]) -> tuple[ParamSpec, ...]:
        specs = list(self.nominal_specs) + list(self.driver_specs)
        for e in effects:
            specs += list(REGISTRY[e].params)
        return tuple(specs)


#: forward-difference step in scaled variables (units of each parameter's probe size): the DSNM is
#: integrated adaptively (LSODA), so its output is smooth only down to ~1e-7 relative; scipy's
#: default step at x = 0 (1.5e-8) would difference integrator noise
FD_STEP = 0.02


def _fd_jac(fun, lo: np.ndarray, hi: np.ndarray, step: float = FD_STEP):
    """Jacobian of ``fun`` by forward differences with a fixed step (backward at an upper bound)."""
    def jac(z, *args):
        f0 = fun(z)
        J = np.empty((f0.size, z.size))
        for i in range(z.size):
            h = step if z[i] + step <= hi[i] else -step
            zz = z.copy()
            zz[i] += h
            J[:, i] = (fun(zz) - f0) / h
        return J
    return jac


def fit(problem: Problem, effects: Sequence[str] = (), start: Mapping[str, float] | None = None,
        *, max_nfev: int = 20) -> FitResult:
    """Least-squares refit of every nominal parameter (+ driver nuisance) and the effects' parameters.

    Minimises Σ((y − model)/σ)² over the training cycles plus the driver prior; scaled
    variables, bounds from the ParamSpecs, trust-region reflective, finite differences.
    The 95 % half widths come from the Jacobian at the optimum, inflated by √(χ²/dof) when > 1.
    """
    effects = tuple(effects)
    specs = problem.specs_for(effects)
    names = tuple(s.name for s in specs)
    scale = np.array([_scale(s) for s in specs])
    lo = np.array([s.lower for s in specs]) / scale
    hi = np.array([s.upper for s in specs]) / scale
    x0 = np.array([(start or {}).get(s.name, s.absent) for s in specs], float) / scale
    x0 = np.clip(x0, lo + 1e-9 * (hi - lo), hi - 1e-9 * (hi - lo))

    def values_of(z):
        return dict(zip(names, (z * scale).tolist()))

    def fun(z):
        v = values_of(z)
        pred = problem.predict(v, effects)
        return np.concatenate([problem.weighted(pred, problem.train), problem.prior_residual(v)])

    res = least_squares(fun, x0, bounds=(lo, hi), method="trf", jac=_fd_jac(fun, lo, hi), x_scale=1.0,
                        max_nfev=max_nfev, xtol=1e-5, ftol=1e-5)
    v = values_of(res.x)
    pred = problem.predict(v, effects)
    rt = problem.weighted(pred, problem.train)
    rh = problem.weighted(pred, problem.held)
    chi2_prior = float(np.sum(problem.prior_residual(v) ** 2))
    n = rt.size
    k = len(specs)
    chi2 = float(np.sum(rt ** 2))
    J = res.jac
    hw = {}
    try:
        cov = np.linalg.pinv(J.T @ J)
        infl = max(1.0, (chi2 + chi2_prior) / max(n - k, 1))
        sd = np.sqrt(np.clip(np.diag(cov), 0, None) * infl) * scale
        hw = {nm: float(1.96 * s) for nm, s in zip(names, sd)}
    except np.linalg.LinAlgError:  # pragma: no cover
        hw = {nm: float("nan") for nm in names}
    s = problem.samples
    chi2_h = float(np.sum(rh ** 2) + np.sum(problem.held_driver_residual(v) ** 2))
    return FitResult(effects, names, v, hw, chi2, chi2_prior, n, k, chi2 + chi2_prior + k * math.log(n),
                     chi2_h, rh.size, s.rmse_m(pred, problem.train), s.rmse_m(pred, problem.held),
                     pred, int(res.nfev), bool(res.success))


@dataclass(frozen=True)
class Candidate:
    """Screening result: ``score`` = fraction of the residual χ² the effect's signature explains
    after re-tuning is allowed for; ``predicted_dchi2`` = that χ²; ``start`` = linearised estimate."""

    effect: str
    score: float
    predicted_dchi2: float
    start: dict


def screen(problem: Problem, base: FitResult, candidates: Sequence[str]) -> list[Candidate]:
    """Signature screening of ``candidates`` against the base fit's residual (module docstring, 2)."""
    tr = problem.train
    drv_names = list(problem._driver_names)
    # data rows, then the driver-prior rows (a re-tuned driver pays its prior: absorbing an effect
    # into the driver nuisance is not free, so the screen must see that cost too)
    r = np.concatenate([problem.weighted(base.pred_m, tr), -problem.prior_residual(base.values)])
    rr = float(r @ r)

    def prior_rows(name: str, h: float) -> np.ndarray:
        out = np.zeros(len(drv_names))
        if name in drv_names:
            out = problem._prior_w[:, drv_names.index(name)] * h
        return out

    # nominal sensitivities (absorbable directions), from the base's own parameters
    cols = []
    for name in base.names:
        spec = next(s for s in problem.specs_for(base.effects) if s.name == name)
        h = 0.05 * _scale(spec)
        v = dict(base.values)
        v[name] = float(np.clip(v[name] + h, spec.lower, spec.upper))
        if v[name] == base.values[name]:
            v[name] = base.values[name] - h
        d = problem.predict(v, base.effects) - base.pred_m
        cols.append(np.concatenate([_wcol(problem, d, tr), prior_rows(name, v[name] - base.values[name])]))
    Jn = np.array(cols).T if cols else np.zeros((r.size, 0))
    Q, _ = np.linalg.qr(Jn) if Jn.shape[1] else (np.zeros((r.size, 0)), None)
    r_perp = r - Q @ (Q.T @ r)
    out = []
    for name in candidates:
        e = REGISTRY[name]
        # single-parameter effects are probed at two sizes (probe and 0.3·probe): switching an effect
        # on can be strongly nonlinear (3R flexibility against a CJ already softened to absorb it)
        scales = (1.0, 0.3) if len(e.params) == 1 else (1.0,)
        best = None
        for sc in scales:
            cand = _screen_one(problem, base, e, sc, Q, r_perp, rr, tr, len(drv_names))
            if best is None or cand.predicted_dchi2 > best.predicted_dchi2:
                best = cand
        out.append(best)
    out.sort(key=lambda c: -c.predicted_dchi2)
    return out


def _screen_one(problem: Problem, base: FitResult, e: Effect, scale: float, Q: np.ndarray, r_perp: np.ndarray,
                rr: float, tr: np.ndarray, n_prior: int) -> Candidate:
    """Linearised signature match of effect ``e`` switched on at ``scale``·probe (see :func:`screen`)."""
    effs = tuple(base.effects) + (e.name,)
    probes = [scale * p.probe for p in e.params]
    S = []
    for p, pr in zip(e.params, probes):
        v = dict(base.values)
        for q in e.params:
            v[q.name] = q.absent
        v[p.name] = float(np.clip(p.absent + pr, p.lower, p.upper))
        pr_eff = v[p.name] - p.absent
        d = (problem.predict(v, effs) - base.pred_m) * (pr / pr_eff if pr_eff else 1.0)
        S.append(np.concatenate([_wcol(problem, d, tr), np.zeros(n_prior)]))
    S = np.array(S).T
    S_perp = S - Q @ (Q.T @ S)
    # residual r = y − pred; switching the effect on changes pred by S·c: want S·c ≈ r
    active = list(range(S.shape[1]))
    coef = np.zeros(S.shape[1])
    for _ in range(S.shape[1] + 1):
        if not active:
            break
        c, *_ = np.linalg.lstsq(S_perp[:, active], r_perp, rcond=None)
        bad = []
        for i, ci in zip(active, c):
            p = e.params[i]
            val = p.absent + ci * probes[i]
            if val < p.lower - 1e-12 or val > p.upper + 1e-12:
                if (p.absent <= p.lower and ci < 0) or (p.absent >= p.upper and ci > 0):
                    bad.append(i)
        if not bad:
            coef[:] = 0
            coef[active] = c
            break
        active = [i for i in active if i not in bad]
    fitted = S_perp @ coef
    dchi2 = float(2 * fitted @ r_perp - fitted @ fitted)
    start = {p.name: float(np.clip(p.absent + coef[i] * probes[i], p.lower, p.upper)) for i, p in enumerate(e.params)}
    return Candidate(e.name, max(dchi2, 0.0) / rr if rr > 0 else 0.0, max(dchi2, 0.0), start)


def _wcol(problem: Problem, d: np.ndarray, mask: np.ndarray) -> np.ndarray:
    """Weighted change d/σ at the training samples, aligned with :meth:`Problem.weighted`."""
    valid = np.isfinite(problem.samples.y_m[mask])
    return (d[mask] * problem.w)[valid]


@dataclass(frozen=True, eq=False)
class Step:
    """One round of the search: the base fit, the screening, the refits, the accepted one (or None)."""

    base: FitResult
    screening: list
    refits: dict
    accepted: str | None
    localisation: Localisation


@dataclass(frozen=True, eq=False)
class SearchResult:
    nominal_untuned: FitResult
    retuned: FitResult
    steps: list
    final: FitResult
    accepted: tuple[str, ...]
    at_noise_floor: bool
    localisation_final: Localisation


def _localise(problem: Problem, fr: FitResult) -> Localisation:
    s = problem.samples
    bias = fr.pred_m - s.mean_m
    bias[~np.isfinite(s.y_m)] = np.nan
    return localise(bias, s.tau, s.sigma_m, s.phase_tau, s.labels, s.distance_m,
                    mean_params=2 * s.mean_harmonics + 1)


def at_noise_floor(fr: FitResult) -> bool:
    """χ²/n of the training residual within 3 standard deviations of 1 (√(2/n))."""
    return fr.chi2_train / fr.n_train - 1.0 < 3.0 * math.sqrt(2.0 / fr.n_train)


def search(problem: Problem, *, candidates: Sequence[str] | None = None, n_refit: int = 3,
           bic_margin: float = 10.0, heldout_margin: float = 10.0, max_effects: int = 3,
           progress: Progress | None = None) -> SearchResult:
    """The whole selection loop (module docstring)."""
    names = [n for n in REGISTRY if problem.kind in REGISTRY[n].applies_to] if candidates is None \
        else list(candidates)
    for n in names:
        if n not in REGISTRY:
            raise ValueError(f"candidates: effect {n!r} is unknown; registered: {sorted(REGISTRY)}")
        if problem.kind not in REGISTRY[n].applies_to:
            ok = sorted(k for k, e in REGISTRY.items() if problem.kind in e.applies_to)
            raise ValueError(f"candidates: effect {n!r} does not apply to a {problem.kind} rig "
                             f"({'a solid spar: its model has the 3R joints already' if problem.kind == 'solid' else ''}"
                             f"); candidates for it: {ok}")
    report(progress, 0.02, "nominal model")
    start = {s.name: s.absent for s in problem.nominal_specs}
    # the rig's values, untuned (only the driver nuisance fitted)
    untuned = _fit_fixed(problem, start)
    report(progress, 0.08, "re-tuning the nominal parameters")
    base = fit(problem, (), start)
    retuned = base
    steps: list[Step] = []
    accepted: list[str] = []
    frac = 0.15
    while len(accepted) < max_effects:
        loc = _localise(problem, base)
        remaining = [n for n in names if n not in accepted]
        if not remaining:
            steps.append(Step(base, [], {}, None, loc))
            break
        report(progress, frac, f"screening {len(remaining)} candidates")
        scr = screen(problem, base, remaining)
        thresh = bic_margin
        picks = [c for c in scr[:n_refit] if c.predicted_dchi2 > thresh + math.log(base.n_train)]
        pick_names = [c.effect for c in picks]
        by_name = {c.effect: c for c in scr}
        if picks:
            for rv in REGISTRY[picks[0].effect].rivals:
                if rv in remaining and rv not in pick_names:
                    if REGISTRY[rv].expensive and by_name[rv].predicted_dchi2 <= thresh + math.log(base.n_train):
                        continue
                    pick_names.append(rv)
        refits: dict[str, FitResult] = {}
        for i, n in enumerate(pick_names):
            report(progress, frac + 0.1 * (i + 1) / max(len(pick_names), 1), f"refitting with {n}")
            st = dict(base.values)
            st.update(by_name[n].start)
            # expensive effects (3R chain) get fewer iterations; the start is the screening estimate
            refits[n] = fit(problem, tuple(base.effects) + (n,), st, max_nfev=10 if REGISTRY[n].expensive else 20)
        best, best_bic = None, None
        for n, fr in refits.items():
            dbic = fr.bic - base.bic
            dheld = fr.chi2_held - base.chi2_held
            if dbic < -bic_margin and dheld < -heldout_margin and (best_bic is None or fr.bic < best_bic):
                best, best_bic = n, fr.bic
        steps.append(Step(base, scr, refits, best, loc))
        frac = min(frac + 0.25, 0.9)
        if best is None:
            break
        accepted.append(best)
        base = refits[best]
    loc_final = _localise(problem, base)
    if not steps or steps[-1].accepted is not None:
        steps.append(Step(base, [], {}, None, loc_final))
    report(progress, 1.0, "done")
    return SearchResult(untuned, retuned, steps, base, tuple(accepted), at_noise_floor(base), loc_final)


def _fit_fixed(problem: Problem, values: Mapping[str, float]) -> FitResult:
    """The rig's nominal values with only the driver nuisance fitted (the model before calibration)."""
    fixed = dict(values)
    specs = problem.driver_specs
    names = tuple(s.name for s in specs)
    scale = np.array([_scale(s) for s in specs])

    def fun(z):
        v = {**fixed, **dict(zip(names, (z * scale).tolist()))}
        pred = problem.predict(v)
        return np.concatenate([problem.weighted(pred, problem.train), problem.prior_residual(v)])

    lo = np.array([s.lower for s in specs]) / scale
    hi = np.array([s.upper for s in specs]) / scale
    res = least_squares(fun, np.zeros(len(specs)), bounds=(lo, hi), jac=_fd_jac(fun, lo, hi), max_nfev=30)
    v = {**fixed, **dict(zip(names, (res.x * scale).tolist()))}
    pred = problem.predict(v)
    rt = problem.weighted(pred, problem.train)
    rh = problem.weighted(pred, problem.held)
    cp = float(np.sum(problem.prior_residual(v) ** 2))
    n = rt.size
    s = problem.samples
    chi2_h = float(rh @ rh + np.sum(problem.held_driver_residual(v) ** 2))
    return FitResult((), names, v, {}, float(rt @ rt), cp, n, len(specs), float(rt @ rt) + cp + len(specs) * math.log(n),
                     chi2_h, rh.size, s.rmse_m(pred, problem.train), s.rmse_m(pred, problem.held),
                     pred, int(res.nfev), bool(res.success))
