"""The diagnosis estimator: least squares + BIC, selecting the missing physics (SPEC §11 (2)–(4); issues 8, 16).

1. Re-tune the nominal parameters (the spar's Es on every rig — its 3R joints are baseline —, kφφ,
   ka, φsc, βc with a CCM, βs on a solid spar, and every coefficient of the measured driver as
   nuisance parameters with the prior the driver-marker scatter gives) on the training cycles: the
   "calibrated model".
2. Screen the candidates by their predicted signature — the named effects first (with them the
   corrections of an accepted effect's law in shape, ``Effect.refines``, and the compound candidates of
   a named effect with its own law), those generated from the model's structure only when no named one
   pays — : the change of
   the model's markers when the effect is switched on at a typical size
   (``Parameter.probe``), with the part that re-tuning the nominal
   parameters could absorb projected out (Jacobian of the nominal fit). The
   score is the fraction of the residual χ² that signature explains
   (linearised; sign limits respected) — a signature match.
3. Refit the best few (and their declared rivals) with every nominal
   parameter re-tuned together with the effect's own.
4. Accept the best refit only on honest evidence, both reported: BIC on the
   training cycles (χ² with the recording's own scatter as σ, plus k·ln n)
   must drop by more than ``bic_margin`` AND the χ² on the held-out cycles
   (never fitted) must drop by more than ``heldout_margin``.
5. After each acceptance re-test every earlier accepted effect in the current model and drop
   what no longer pays (backward step); widen a bound an effect parameter sits at and refit; report
   a passing rival within ``ambiguity_margin`` of the winner's BIC, or whose held-out χ² differs from the
   winner's by less than :data:`AMBIGUITY_Z` noise deviations (:func:`heldout_z`), as "A or B".
6. Repeat until no candidate passes; if a significant residual remains, try the unnamed,
   regularised joint torque where the localisation points (:mod:`.effects.nonparametric`); then say
   what remains and whether it stands above the noise floor. A candidate whose simulation fails
   (diverges, stalls, exceeds its cost bound) is named and the search goes on.

Everything here sees only the recording and the rig — never a generator's settings.
"""
from __future__ import annotations

import math
import time
from contextlib import contextmanager, nullcontext
from dataclasses import dataclass, field, replace
from typing import Mapping, Sequence

import numpy as np
from scipy.interpolate import CubicSpline
from scipy.linalg import block_diag
from scipy.optimize import least_squares

from solvers.progress import Progress, report
from .effects import NOMINAL_SPECS, REGISTRY, Effect, WingCycle
from .localise import Localisation, localise
from .model import DSNM_SIM, setup_for
from .params import Parameter
from .recording import CycleSamples, fourier_design
from .synthetic import periodic_interpolator as _periodic

__all__ = ["FitResult", "Problem", "refit", "screen", "Candidate", "search", "SearchResult", "driver_specs",
           "at_noise_floor", "at_absent_bound", "indistinct", "BudgetExhausted", "SmallestEffect", "effect_size", "ORIGIN_NAMES",
           "origin_specs", "Jacobian", "REFIT_JACOBIAN", "COLUMN_CYCLES", "COLUMN_STEADY_REL", "heldout_z", "AMBIGUITY_Z"]


class BudgetExhausted(RuntimeError):
    """The diagnosis' CPU budget (``search(cpu_budget_s=...)``) ran out before a new DSNM run."""

def driver_specs(harmonics: int) -> tuple[Parameter, ...]:
    """Nuisance corrections of every coefficient of the measured driver's Fourier series, in the
    order of ``data.fourier_design``: centre, a1..aH (cos), b1..bH (sin), rad. A crank-rocker's
    higher harmonics are measured with the same noise as the first; left uncorrected they drive the
    spar's modes and bias what is re-tuned (a 2° second harmonic took Es −14 % on a solid spar)."""
    H = int(harmonics)
    out = [Parameter("driver_dc", -0.05, 0.05, 0.0, probe=1e-3, label="δφD centre", unit="rad")]
    out += [Parameter(f"driver_da{k}", -0.05, 0.05, 0.0, probe=1e-3, label=f"δφD a{k}", unit="rad")
            for k in range(1, H + 1)]
    out += [Parameter(f"driver_db{k}", -0.05, 0.05, 0.0, probe=1e-3, label=f"δφD b{k}", unit="rad")
            for k in range(1, H + 1)]
    return tuple(out)


#: the frame-origin nuisance (m): recorded markers = model markers (relative to the pivot) + δo
ORIGIN_NAMES = ("origin_dx", "origin_dy", "origin_dz")


def origin_specs() -> tuple[Parameter, ...]:
    """Nuisance offsets of the recording's origin (the mean wing-root marker) from the model's pivot,
    per axis [m]. The wing-root marker's mean carries its noise (0.9 mm / √2300 ≈ 0.02 mm per axis on
    a 25-cycle recording), common to every marker; 19 other markers resolve that, and with the origin
    held exact a camera rotation fitted it on the blind controls (issue 16). Prior: the root marker's
    own mean and standard error on the training cycles (:class:`CycleSamples` ``origin_train_m``)."""
    return tuple(Parameter(n, -0.005, 0.005, 0.0, probe=2e-5, label=f"δ origin {n[-1]}", unit="m",
                           report_scale=1e3, report_unit="mm") for n in ORIGIN_NAMES)


#: default of :attr:`SmallestEffect.noise_fraction` (module docstring of :class:`SmallestEffect`)
SMALLEST_NOISE_FRACTION = 0.1


@dataclass(frozen=True)
class SmallestEffect:
    """The smallest effect of interest, declared before the search (issue 16): a candidate that pays
    (BIC and held-out χ²) is accepted only if it is also of interest —

    * ``noise_fraction``: switching the effect off in its fitted model (every other value kept)
      changes the predicted markers by at least this fraction of the recording's single-sample
      scatter σ in some cell (marker × axis × 1/20 of the cycle; RMS over the cell's samples);
      0 turns the test off;
    * ``tolerances`` {parameter name: SI value}: overrides of the parameters' declared
      :attr:`Parameter.tolerance` (camera alignment 0.05° about each axis). An effect with a
      declared tolerance is of interest only when one of its parameters departs from its no-effect
      value by more than it; 0 removes a tolerance.

    20 markers × 400 Hz × 25 cycles resolve patterns far below a marker's noise (0.06 mm of camera
    yaw at the tip against 0.9 mm): without a declared size every such pattern of model-form error
    is a "finding". ``None`` for the whole rule (``search(smallest_effect=None)``) is the old
    behaviour (statistics alone)."""

    noise_fraction: float = SMALLEST_NOISE_FRACTION
    tolerances: Mapping[str, float] = field(default_factory=dict)

    def __post_init__(self) -> None:
        f = self.noise_fraction
        if isinstance(f, bool) or not isinstance(f, (int, float)) or not math.isfinite(f) or not 0.0 <= f <= 10.0:
            raise ValueError(f"smallest_effect.noise_fraction = {f!r}: allowed a number in [0, 10] (a fraction "
                             "of the single-sample scatter; 0 = off)")
        if not isinstance(self.tolerances, Mapping):
            raise ValueError(f"smallest_effect.tolerances = {self.tolerances!r}: allowed a mapping "
                             "{parameter name: tolerance in SI units ≥ 0}")
        for k, v in self.tolerances.items():
            if not isinstance(k, str) or isinstance(v, bool) or not isinstance(v, (int, float)) \
                    or not math.isfinite(v) or v < 0:
                raise ValueError(f"smallest_effect.tolerances[{k!r}] = {v!r}: allowed a finite number ≥ 0 "
                                 "(SI units of that parameter) keyed by a parameter name")
        object.__setattr__(self, "noise_fraction", float(f))
        object.__setattr__(self, "tolerances", {k: float(v) for k, v in self.tolerances.items()})

    @classmethod
    def of(cls, value) -> "SmallestEffect | None":
        """``None`` → None (no rule), ``"default"`` → the defaults, a number → that noise fraction
        with the declared tolerances, a mapping → its fields, a :class:`SmallestEffect` as is;
        anything else: ValueError."""
        if value is None or isinstance(value, SmallestEffect):
            return value
        if isinstance(value, str) and value == "default":
            return cls()
        if isinstance(value, (int, float)) and not isinstance(value, bool):
            return cls(noise_fraction=value)
        if isinstance(value, Mapping):
            bad = set(value) - {"noise_fraction", "tolerances"}
            if bad:
                raise ValueError(f"smallest_effect: unknown field(s) {sorted(bad)}; allowed: noise_fraction, tolerances")
            return cls(**dict(value))
        raise ValueError(f"smallest_effect = {value!r}: allowed None, a noise fraction in [0, 10], a mapping "
                         "{noise_fraction, tolerances} or a SmallestEffect")

    def tolerance(self, p: Parameter) -> float:
        return float(self.tolerances.get(p.name, p.tolerance))


def effect_size(problem: "Problem", fr: "FitResult", name: str) -> tuple[float, str]:
    """What effect ``name`` changes in its fitted model ``fr``: the largest RMS change of the
    predicted markers over one cell (marker × axis × 1/20 of the cycle) when it is switched off with
    every other value kept, in units of that marker/axis's single-sample scatter σ; and where
    (marker, axis, bin)."""
    e = problem.effects[name]
    off = {k: v for k, v in fr.values.items() if k not in e.param_names()}
    others = tuple(x for x in fr.effects if x != name)
    d = fr.pred_m - problem.predict(off, others)
    s = problem.samples
    d[~np.isfinite(s.y_m)] = np.nan
    loc = localise(d, s.tau, s.sigma_m, s.phase_tau, s.labels, s.distance_m, mean_params=2 * s.mean_harmonics + 1)
    j, a, b = np.unravel_index(int(np.argmax(loc.ratio_fine)), loc.ratio_fine.shape)
    peak = float(loc.ratio_fine[j, a, b])
    lo, hi = loc.fine_edges[b], loc.fine_edges[b + 1]
    return peak, f"{s.labels[j]} {'xyz'[a]} at τ {lo:.2f}–{hi:.2f}, {peak:.2f}× its single-sample scatter"


def _of_interest(problem: "Problem", fr: "FitResult", name: str, rule: SmallestEffect | None) -> str | None:
    """None when effect ``name`` (fitted in ``fr``) is of interest under ``rule``; else why not (words)."""
    if rule is None:
        return None
    e = problem.effects[name]
    why = []
    tol = [(p, rule.tolerance(p)) for p in e.params if rule.tolerance(p) > 0]
    if tol and not any(abs(fr.values[p.name] - p.absent) > t for p, t in tol):
        why.append("its parameters sit inside their declared tolerances (" + "; ".join(
            f"{p.label} = {p.fmt(fr.values[p.name]).split(' = ', 1)[1]} within ±{t * p.report_scale:.3g}"
            f"{(' ' + (p.report_unit or p.unit)) if (p.report_unit or p.unit) else ''}" for p, t in tol) + ")")
    if rule.noise_fraction > 0:
        peak, where = effect_size(problem, fr, name)
        if peak < rule.noise_fraction:
            why.append(f"switched off, it changes the prediction by at most {peak:.3f}× the single-sample scatter "
                       f"({where}), below the declared {rule.noise_fraction:g}×")
    return "; and ".join(why) if why else None


def _scale(spec: Parameter) -> float:
    """Typical size of a parameter for scaling the optimiser variables."""
    return spec.scale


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
    #: why the refit was stopped before its optimum (:data:`EARLY_STOP_FACTOR`), or None; its χ², BIC and
    #: held-out χ² are then those of the last iterate (an upper bound of the optimum's) and it has no half widths
    stopped_early: str | None = None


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
    4–10 from rest; the steady-state tolerance, 1e-6 m, bounds the difference). ``fit_origin``: the
    frame origin (the mean wing-root marker) is a nuisance offset with the prior the root marker's
    scatter gives (:func:`origin_specs`); False holds it exact (the behaviour before issue 16, session 8).
    """

    def __init__(self, samples: CycleSamples, layout, nominal: Mapping[str, float], *, beta_s: float = 0.0014,
                 sim_samples: int = 128, nominal_specs: Sequence[Parameter] = NOMINAL_SPECS,
                 sim_kw: Mapping | None = None, warm_start: bool = True, spar_flex: bool = True,
                 fit_origin: bool = True, column_runs: bool = True):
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
        self.nominal_specs = tuple(replace(s, nominal=float(np.clip(self.nominal.get(s.name, s.absent), s.lower,
                                                                    s.upper)), probe=s.scale)
                                   for s in nominal_specs)
        self.train, self.held = samples.split()
        self.w = 1.0 / samples.sigma_m  # (M, 3)
        nd = samples.driver_cov.shape[0]
        drv_specs = driver_specs((nd - 1) // 2)
        self._driver_names = tuple(d.name for d in drv_specs)
        L = np.linalg.cholesky(samples.driver_cov + 1e-18 * np.eye(nd))
        Lh = np.linalg.cholesky(samples.driver_held_cov + 1e-18 * np.eye(nd))
        pw, hw = np.linalg.inv(L), np.linalg.inv(Lh)
        # the nuisance parameters: the driver's Fourier coefficients, then the frame origin (when the
        # samples carry the root marker's statistics); their whitened priors are block-diagonal
        self._origin = bool(fit_origin) and samples.origin_train_m is not None
        if self._origin:
            drv_specs = drv_specs + origin_specs()
            pw = block_diag(pw, np.diag(1.0 / np.asarray(samples.origin_train_se_m, float)))
            hw = block_diag(hw, np.diag(1.0 / np.asarray(samples.origin_held_se_m, float)))
        #: every nuisance parameter (driver corrections and the origin offset), fitted in every fit
        self.driver_specs = drv_specs
        self._nuisance_names = tuple(d.name for d in drv_specs)
        self._prior_w = pw
        self._held_w = hw
        self._cache: dict = {}
        self._warm: dict = {}
        self.warm_start = bool(warm_start)
        #: finite-difference runs start from their anchor's state with the relative steady test
        #: (:meth:`differencing`); False: every run is a full one (the behaviour before session 10)
        self.column_runs = bool(column_runs) and self.warm_start
        self._anchors: dict = {}        # run key → (structure, end state, last cycle's link centres)
        self._fd_anchor = None
        self.n_column_runs = 0
        self.run_cycles = 0
        self.n_evaluations = 0
        self.sim_cpu_s = 0.0
        #: the candidate effects of this model: the named ones that apply to its kind (+ generated ones)
        self.effects: dict[str, Effect] = {n: e for n, e in REGISTRY.items() if self.kind in e.applies_to}
        #: widened bounds (name → (lower, upper)) set by the search when a parameter sits at a bound
        self.bounds_override: dict[str, tuple[float, float]] = {}
        #: candidate effects whose simulation stalled or diverged: name → message (the search goes on)
        self.failed: dict[str, str] = {}
        self.n_failed = 0
        self.last_failure = ""
        #: process-CPU deadline of the search (time.process_time() value; None: no budget) — every
        #: new DSNM run checks it first (:class:`BudgetExhausted`) and is capped to what remains
        self.cpu_deadline: float | None = None

    def remaining_cpu_s(self) -> float:
        """CPU seconds left of the search's budget (inf without one)."""
        return math.inf if self.cpu_deadline is None else self.cpu_deadline - time.process_time()

    def _origin_delta(self, values: Mapping[str, float]) -> np.ndarray:
        """The frame-origin offset δo (3,) [m] in ``values``."""
        return np.array([float(values.get(n, 0.0)) for n in ORIGIN_NAMES])

    def _nuisance(self, values: Mapping[str, float]) -> np.ndarray:
        """Every nuisance value minus its prior mean (driver: 0; origin: the root marker's mean), in
        the order of :attr:`driver_specs`, for the training prior (``held``: the held-out one)."""
        v = self._driver_delta(values)
        if self._origin:
            v = np.concatenate([v, self._origin_delta(values) - self.samples.origin_train_m])
        return v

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
    def _run_key(self, values: Mapping[str, float], effects: Sequence[str]) -> tuple:
        """What one DSNM run depends on: the dynamic values and the effects with a DSNM hook."""
        effs = [self.effects[e] for e in effects]
        out_only = {p.name for e in effs if e.dsnm is None for p in e.params} | set(ORIGIN_NAMES)
        dyn = {k: float(v) for k, v in values.items() if k not in out_only}
        return (tuple(sorted(dyn.items())), tuple(sorted(e.name for e in effs if e.dsnm is not None)))

    @contextmanager
    def differencing(self, values: Mapping[str, float], effects: Sequence[str]):
        """Inside: every new run is one side of a finite difference about the run at ``values`` /
        ``effects`` (the anchor, a run to the full steady-state rule already made): it starts from the
        anchor's end state, runs at least ``COLUMN_CYCLES[0]`` cycles and is steady when its
        last two cycles differ by less than :data:`COLUMN_STEADY_REL` of its distance from the anchor's
        cycle (or the absolute tolerance) — the transient left is then a small fraction of the
        *difference*, which is all a Jacobian column or a screen direction uses. Such runs are cached
        apart (a residual at the same values is run to the full rule). Without a stored anchor of the
        same model structure, runs are full ones."""
        prev = self._fd_anchor
        self._fd_anchor = self._run_key(values, effects) if self.column_runs else None
        try:
            yield
        finally:
            self._fd_anchor = prev

    def _cycle(self, values: Mapping[str, float], effects: Sequence[str]):
        """((spline of the steady cycle's markers in τ, its values at the samples, its
        :class:`~.effects.WingCycle` or None for a failed run), output effects)."""
        effs = [self.effects[e] for e in effects]
        key = self._run_key(values, effects)
        dyn = dict(key[0])
        out_effects = [e for e in effs if e.output is not None]
        anchor = self._anchors.get(self._fd_anchor) if self._fd_anchor is not None else None
        if anchor is not None and self._fd_anchor == key:
            anchor = None                       # the anchor itself: its own (full) run
        if anchor is not None:
            key = key + (("column", self._fd_anchor),)
        hit = self._cache.get(key)
        if hit is None:
            left = self.remaining_cpu_s()
            if left <= 0:
                raise BudgetExhausted("the CPU budget of the diagnosis is spent")
            drv = self.corrected_driver(values)
            grid = np.arange(self.sim_samples) / self.sim_samples
            c0 = time.process_time()
            wing = None
            try:
                # a combination the DSNM cannot build (two joints at one place) fails like a stalled run
                st = setup_for(self.layout, drv, {**self.nominal, **dyn}, [e for e in effs if e.dsnm is not None],
                               beta_s=self.beta_s, spar_flex=self.spar_flex)
                kw = dict(self.sim_kw)
                column = anchor is not None and anchor[0] == st.structure()
                if column:
                    warm = anchor[1]
                    kw.update(min_cycles=COLUMN_CYCLES[0], max_cycles=COLUMN_CYCLES[1], steady_ref_m=anchor[2],
                              steady_rel=COLUMN_STEADY_REL)
                else:
                    warm = self._warm.get(st.structure()) if self.warm_start else None
                if math.isfinite(left):      # no single run may outlast the budget
                    cap = kw.get("cpu_time_s", DSNM_SIM["cpu_time_s"])
                    kw["cpu_time_s"] = max(1.0, left if cap is None else min(cap, left))
                m = st.simulate(grid, self.samples.labels, initial_state=warm, **kw)
                if not np.all(np.isfinite(m)):
                    raise FloatingPointError("non-finite markers")
                wing = WingCycle.of(st)
                self.n_column_runs += int(column)
                self.run_cycles += int(st.info.get("cycles_run", 0))
                if not column:
                    # the next full run starts from this one; a difference run starts from it too
                    self._warm[st.structure()] = st.final_state
                    if self.column_runs:
                        if len(self._anchors) > 256:
                            self._anchors.clear()
                        self._anchors[key] = (st.structure(), st.final_state, st.cycle_links)
            except Exception as exc:  # noqa: BLE001 — DivergenceError, a stall, a corner the DSNM refuses
                if self.remaining_cpu_s() <= 0:     # cut short by the search's budget, not the candidate's fault
                    raise BudgetExhausted(f"the CPU budget of the diagnosis ran out during a DSNM run ({exc})") from None
                # report a far-off prediction so the optimiser steps back (never silently a good fit)
                m = np.full((self.sim_samples, len(self.samples.labels), 3), 10.0)
                self.n_failed += 1
                self.last_failure = f"{type(exc).__name__}: {exc}"[:300]
            self.sim_cpu_s += time.process_time() - c0
            self.n_evaluations += 1
            x = np.append(grid, 1.0)
            y = np.concatenate([m, m[:1]], axis=0)
            cs = CubicSpline(x, y, axis=0, bc_type="periodic")
            hit = (cs, cs(self.samples.tau % 1.0), wing)
            if len(self._cache) > 4000:
                self._cache.clear()
            self._cache[key] = hit
        return hit, out_effects

    def predict(self, values: Mapping[str, float], effects: Sequence[str] = ()) -> np.ndarray:
        """Model markers (n, M, 3) at every sample for ``values`` (nominal, effect and driver names)."""
        return self.predict_at(values, effects, None)

    def predict_at(self, values: Mapping[str, float], effects: Sequence[str], tau: np.ndarray | None) -> np.ndarray:
        """Model markers (len(tau), M, 3) at normalised times ``tau`` (for overlays; None: at the samples).
        The mount's motion (``Effect.mount_motion``) moves every marker; output transforms act after it."""
        (cs, cyc, wing), out_effects = self._cycle(values, effects)
        tau = self.samples.tau if tau is None else np.asarray(tau, float)
        if tau is not self.samples.tau:
            cyc = cs(tau % 1.0)
        u = self._mount_motion(values, effects, wing)
        if u is not None:
            cyc = cyc + _periodic(wing.tau, u)(tau % 1.0)[:, None, :]
        for e in out_effects:
            cyc = e.output(cyc, values)
        return cyc + self._origin_delta(values) if self._origin else cyc

    def _mount_motion(self, values: Mapping[str, float], effects: Sequence[str], wing: WingCycle | None = None):
        """The mount's translation (K, 3) [m] on the run's cycle grid (sum of the effects' ``mount_motion``),
        or None when no effect moves it (or the run failed)."""
        movers = [self.effects[e] for e in effects if self.effects[e].mount_motion is not None]
        if not movers:
            return None
        if wing is None:
            wing = self._cycle(values, effects)[0][2]
        if wing is None:
            return None
        return sum(e.mount_motion(wing, values) for e in movers)

    def _driver_seen(self, values: Mapping[str, float], effects: Sequence[str]) -> np.ndarray:
        """What the measured driver angle shows beyond the model's driver, as Fourier coefficients in the
        order of :meth:`_driver_delta` [rad]: zero, unless the mount moves (``Effect.mount_motion``) — the
        driver marker rides on the hub, the wing-root marker does not, so the line WR → driver marker turns by
        δ(τ) = atan2(a sin φ + u_z, a cos φ + u_y) − φ (a = ``samples.driver_arm_m``) besides φD."""
        nd = len(self._driver_names)
        u = self._mount_motion(values, effects) if effects else None
        if u is None:
            return np.zeros(nd)
        wing = self._cycle(values, effects)[0][2]
        drv = self.corrected_driver(values)
        phi = np.asarray(drv(wing.tau / drv.frequency_hz), float)
        a = float(self.samples.driver_arm_m)
        delta = np.arctan2(a * np.sin(phi) + u[:, 2], a * np.cos(phi) + u[:, 1]) - phi
        X = fourier_design(wing.tau, (nd - 1) // 2)
        return np.linalg.lstsq(X, delta, rcond=None)[0]

    def weighted(self, pred: np.ndarray, mask: np.ndarray) -> np.ndarray:
        """Residuals (y − pred)/σ of the valid samples in ``mask``, flattened."""
        r = (self.samples.y_m[mask] - pred[mask]) * self.w
        return r[np.isfinite(r)]

    def prior_residual(self, values: Mapping[str, float], effects: Sequence[str] = ()) -> np.ndarray:
        """Whitened nuisance values: the Gaussian prior the driver-angle scatter (and the root marker's
        scatter, for the origin) sets — the measured driver against the model's driver as the driver
        marker would show it (:meth:`_driver_seen`; the model's own with a mount that does not move)."""
        v = self._nuisance(values)
        if effects:
            v[:len(self._driver_names)] += self._driver_seen(values, effects)
        return self._prior_w @ v

    def penalty_residual(self, values: Mapping[str, float], effects: Sequence[str] = ()) -> np.ndarray:
        """Regularisation rows of the effects that have one (the nonparametric term's roughness)."""
        rows = [self.effects[e].penalty(values) for e in effects if self.effects[e].penalty is not None]
        return np.concatenate(rows) if rows else np.zeros(0)

    def held_driver_residual(self, values: Mapping[str, float], effects: Sequence[str] = ()) -> np.ndarray:
        """The model's driver (training measurement + corrections) against the held-out cycles'
        own driver measurement, whitened — part of the held-out check, so an effect absorbed by
        the driver corrections is tested on unseen driver data too."""
        d = self.samples.driver_train_coef + self._driver_delta(values) - self.samples.driver_held_coef
        if effects:
            d = d + self._driver_seen(values, effects)
        if self._origin:       # the model's origin against the held-out cycles' own root-marker mean
            d = np.concatenate([d, self._origin_delta(values) - self.samples.origin_held_m])
        return self._held_w @ d

    def specs_for(self, effects: Sequence[str]) -> tuple[Parameter, ...]:
        specs = list(self.nominal_specs) + list(self.driver_specs)
        for e in effects:
            specs += list(self.effects[e].params)
        return tuple(self._bounded(s) for s in specs)

    def _bounded(self, s: Parameter) -> Parameter:
        b = self.bounds_override.get(s.name)
        return s if b is None else replace(s, lower=b[0], upper=b[1], nominal_in_bounds=False)

    def spec(self, name: str) -> Parameter:
        """The parameter ``name`` (nominal, driver or any candidate's) with the bounds in force."""
        for s in (*self.nominal_specs, *self.driver_specs):
            if s.name == name:
                return self._bounded(s)
        for e in self.effects.values():
            for p in e.params:
                if p.name == name:
                    return self._bounded(p)
        raise ValueError(f"parameter {name!r} is unknown to this problem")

    def add_effects(self, effects: Sequence[Effect]) -> None:
        """Add generated candidates (structural, nonparametric) to this problem's effects."""
        for e in effects:
            if e.name in self.effects:
                raise ValueError(f"effect {e.name!r} already a candidate of this problem")
            self.effects[e.name] = e

    def candidate_names(self, candidates: Sequence[str] | None = None) -> list[str]:
        """The names the search considers (default: every candidate of this model); unknown or
        inapplicable names raise ValueError naming them."""
        if candidates is None:
            return [n for n, e in self.effects.items() if e.kind != "nonparametric"]
        names = list(candidates)
        for n in names:
            if n in self.effects:
                continue
            if n in REGISTRY:
                ok = sorted(self.effects)
                raise ValueError(f"candidates: effect {n!r} does not apply to a {self.kind} rig "
                                 f"({'a solid spar has no CCM' if self.kind == 'solid' else ''}"
                                 f"); candidates for it: {ok}")
            raise ValueError(f"candidates: effect {n!r} is unknown; registered: {sorted(self.effects)}")
        return names


#: forward-difference step in scaled variables (units of each parameter's probe size): the DSNM is
#: integrated adaptively (LSODA), so its output is smooth only down to ~1e-7 relative; scipy's
#: default step at x = 0 (1.5e-8) would difference integrator noise
FD_STEP = 0.02


#: a finite-difference run (:meth:`Problem.differencing`): at least / at most this many cycles from the
#: anchor's end state (a full warm run: 4 / 6)
COLUMN_CYCLES = (3, 6)
#: … and steady once its last two cycles differ by less than this fraction of its distance from the
#: anchor's cycle (eq. 3.31 measure): the transient left is then ≈ COLUMN_STEADY_REL·ρ/(1 − ρ) of the
#: difference, ρ the transient's decay a cycle (docs/decisions.md, session 10)
COLUMN_STEADY_REL = 0.2

#: the Jacobian of every least-squares fit of the search (:class:`Jacobian` mode)
REFIT_JACOBIAN = "nuisance"

#: a candidate's refit given a BIC to ``beat`` stops, after its second Jacobian, once either (a) this many
#: times the χ² reduction the Gauss–Newton step of its linearised model predicts (no bounds, no trust
#: region) or (b) this many times its last step's gain per residual evaluation over every evaluation it has
#: left (``max_nfev``) would leave its BIC above that: it will end (at its optimum, or at its cap) where it
#: can neither win nor come within the ambiguity margin of the winner. (b) assumes the gain per evaluation
#: does not grow by more than this factor for the rest of the fit.
EARLY_STOP_FACTOR = 3.0


class _CannotWin(Exception):
    """Raised inside a refit's least squares when it cannot reach the BIC it was given to beat."""


class Jacobian:
    """The Jacobian callable of a least-squares fit whose residual is one DSNM run per point.

    ``mode`` "fd": forward differences (:data:`FD_STEP`, backward at an upper bound) of every
    column at every iterate — one DSNM run per dynamic parameter each (the reference).
    "nuisance": the columns listed in ``frozen`` (the driver's Fourier corrections: nuisance
    parameters held near zero by their prior, each a DSNM run) are differenced at the first
    iterate and kept; every other column is differenced at every iterate. Only the path to the
    optimum depends on the mode: every residual (χ², BIC, held-out χ²) is an exact run, and
    :meth:`at` gives a forward-difference Jacobian of every column at the optimum for the half
    widths. ``n_fd``/``n_update``: how many full / partial Jacobians were taken."""

    def __init__(self, fun, lo: np.ndarray, hi: np.ndarray, mode: str = "fd", step: float = FD_STEP,
                 frozen: Sequence[int] = (), monitor=None, around=None):
        if mode not in ("fd", "nuisance"):
            raise ValueError(f"jacobian = {mode!r}: allowed 'fd' or 'nuisance'")
        self.fun, self.lo, self.hi, self.mode, self.step = fun, lo, hi, mode, float(step)
        #: ``around(z)``: a context manager the column runs about ``z`` are made in (the difference
        #: runs of :meth:`Problem.differencing`); None: plain calls
        self.around = around
        self.frozen = tuple(int(i) for i in frozen) if mode == "nuisance" else ()
        self.n_fd = 0
        self.n_update = 0
        #: ``monitor(z, f, J, n)`` after the n-th Jacobian (may raise to stop the fit)
        self.monitor = monitor
        self._last = None          # (z, f, J, fresh: every column of J is a forward difference at z)

    def _fd(self, z: np.ndarray, f0: np.ndarray, cols=None, J=None) -> np.ndarray:
        if cols is None:
            self.n_fd += 1
            cols = range(z.size)
        J = np.empty((f0.size, z.size)) if J is None else J
        with (self.around(z) if self.around is not None else nullcontext()):
            for i in cols:
                h = self.step if z[i] + self.step <= self.hi[i] else -self.step
                zz = z.copy()
                zz[i] += h
                J[:, i] = (self.fun(zz) - f0) / h
        return J

    def __call__(self, z, *args) -> np.ndarray:
        z = np.asarray(z, float)
        f = self.fun(z)
        fresh = True
        if self.mode == "fd" or self._last is None:
            J = self._fd(z, f)
        else:
            J = self._last[2].copy()
            self._fd(z, f, [i for i in range(z.size) if i not in self.frozen], J)
            self.n_update += 1
            fresh = not self.frozen
        self._last = (z.copy(), f, J, fresh)
        if self.monitor is not None:
            self.monitor(z, f, J, self.n_fd + self.n_update)
        return J.copy()

    def at(self, z) -> np.ndarray:
        """A forward-difference Jacobian of every column at ``z``: the last one when it was taken there
        (in "nuisance" mode only its frozen columns are differenced anew)."""
        z = np.asarray(z, float)
        if self._last is not None and np.array_equal(self._last[0], z):
            if self._last[3]:
                return self._last[2]
            if self.frozen:
                J = self._fd(z, self._last[1], self.frozen, self._last[2].copy())
                self._last = (z.copy(), self._last[1], J, True)
                return J
        return self._fd(z, self.fun(z))


def refit(problem: Problem, effects: Sequence[str] = (), start: Mapping[str, float] | None = None,
        *, max_nfev: int = 20, jacobian: str | None = None, beat: float | None = None) -> FitResult:
    """Least-squares refit of every nominal parameter (+ driver nuisance) and the effects' parameters.

    Minimises Σ((y − model)/σ)² over the training cycles plus the driver prior; scaled
    variables, bounds from the Parameters, trust-region reflective, at most ``max_nfev`` residual
    evaluations; ``jacobian``: :class:`Jacobian` mode (None: :data:`REFIT_JACOBIAN`).
    The 95 % half widths come from a forward-difference Jacobian at the optimum, inflated by
    √(χ²/dof) when > 1. ``beat``: a BIC this fit matters only below (the best passing rival's plus
    the ambiguity margin); the fit stops early when it cannot get there (:data:`EARLY_STOP_FACTOR`,
    ``FitResult.stopped_early``).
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
        return np.concatenate([problem.weighted(pred, problem.train), problem.prior_residual(v, effects),
                               problem.penalty_residual(v, effects)])

    k = len(specs)
    n_res = [0]

    def fun_counted(z):
        n_res[0] += 1
        return fun(z)

    history: list = []            # (residual evaluations so far, χ²) at each Jacobian

    def monitor(z, f, J, n_jac):
        now = float(f @ f)
        history.append((n_res[0], now))
        if beat is None or n_jac < 2:
            return
        step, *_ = np.linalg.lstsq(J, -f, rcond=None)
        lin = f + J @ step
        pen = k * math.log(int(np.count_nonzero(np.isfinite(problem.samples.y_m[problem.train]))))
        reach_gn = now - EARLY_STOP_FACTOR * (now - float(lin @ lin))
        (n0, c0), (n1, _) = history[-2], history[-1]
        rate = max(c0 - now, 0.0) / max(n1 - n0, 1)
        reach_rate = now - EARLY_STOP_FACTOR * rate * max(max_nfev - n1, 0)
        reach = max(reach_gn, reach_rate)
        if reach + pen > beat:
            how = "the linearised gain" if reach_gn >= reach_rate else \
                f"its last gain per evaluation over the {max(max_nfev - n1, 0)} evaluations left"
            raise _CannotWin(f"stopped after {n_jac} Jacobians at BIC {now + pen:.1f}: {EARLY_STOP_FACTOR:g}× {how} "
                             f"would leave it at {reach + pen:.1f}, above {beat:.1f}")

    drv = set(problem._driver_names)
    jac = Jacobian(fun, lo, hi, REFIT_JACOBIAN if jacobian is None else jacobian,
                   frozen=[i for i, nm in enumerate(names) if nm in drv], monitor=monitor,
                   around=lambda z: problem.differencing(values_of(z), effects))
    stopped = None
    try:
        res = least_squares(fun_counted, x0, bounds=(lo, hi), method="trf", jac=jac, x_scale=1.0,
                            max_nfev=max_nfev, xtol=1e-5, ftol=1e-5)
        x_end, success = res.x, bool(res.success)
        J = jac.at(res.x) if jac.mode != "fd" else res.jac
    except _CannotWin as exc:
        x_end, success, J, stopped = jac._last[0], False, None, str(exc)
    v = values_of(x_end)
    pred = problem.predict(v, effects)
    rt = problem.weighted(pred, problem.train)
    rh = problem.weighted(pred, problem.held)
    chi2_prior = float(np.sum(problem.prior_residual(v, effects) ** 2) + np.sum(problem.penalty_residual(v, effects) ** 2))
    n = rt.size
    chi2 = float(np.sum(rt ** 2))
    hw = {}
    try:
        if J is None:                   # stopped early: no half widths (they would cost a Jacobian)
            raise np.linalg.LinAlgError("no Jacobian")
        cov = np.linalg.pinv(J.T @ J)
        infl = max(1.0, (chi2 + chi2_prior) / max(n - k, 1))
        sd = np.sqrt(np.clip(np.diag(cov), 0, None) * infl) * scale
        hw = {nm: float(1.96 * s) for nm, s in zip(names, sd)}
    except np.linalg.LinAlgError:
        hw = {nm: float("nan") for nm in names}
    s = problem.samples
    chi2_h = float(np.sum(rh ** 2) + np.sum(problem.held_driver_residual(v, effects) ** 2))
    return FitResult(effects, names, v, hw, chi2, chi2_prior, n, k, chi2 + chi2_prior + k * math.log(n),
                     chi2_h, rh.size, s.rmse_m(pred, problem.train), s.rmse_m(pred, problem.held),
                     pred, n_res[0], success, stopped)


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
    drv_names = list(problem._nuisance_names)
    # data rows, then the driver-prior rows (a re-tuned driver pays its prior: absorbing an effect
    # into the driver nuisance is not free, so the screen must see that cost too)
    r = np.concatenate([problem.weighted(base.pred_m, tr), -problem.prior_residual(base.values, base.effects)])
    rr = float(r @ r)

    def prior_rows(name: str, h: float) -> np.ndarray:
        out = np.zeros(len(drv_names))
        if name in drv_names:
            out = problem._prior_w[:, drv_names.index(name)] * h
        return out

    # every screening run is a difference about the base run (Problem.differencing)
    with problem.differencing(base.values, base.effects):
        return _screen(problem, base, candidates, r, rr, prior_rows, tr, drv_names)


def _screen(problem: Problem, base: FitResult, candidates: Sequence[str], r: np.ndarray, rr: float, prior_rows,
            tr: np.ndarray, drv_names: list) -> list[Candidate]:
    """The runs of :func:`screen` (its arguments and residual)."""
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
        e = problem.effects[name]
        # single-parameter effects are probed at two sizes (probe and 0.3·probe): switching an effect
        # on can be strongly nonlinear (3R flexibility against a CJ already softened to absorb it)
        scales = (1.0, 0.3) if len(e.params) == 1 and e.kind == "named" else (1.0,)
        best = None
        nf0 = problem.n_failed
        for sc in scales:
            cand = _screen_one(problem, base, e, sc, Q, r_perp, rr, tr, len(drv_names))
            if best is None or cand.predicted_dchi2 > best.predicted_dchi2:
                best = cand
        if problem.n_failed > nf0:     # its simulation stalled or diverged: named, never ranked
            problem.failed.setdefault(name, problem.last_failure)
            best = Candidate(name, 0.0, 0.0, dict(best.start))
        out.append(best)
    out.sort(key=lambda c: -c.predicted_dchi2)
    return out


def _screen_one(problem: Problem, base: FitResult, e: Effect, scale: float, Q: np.ndarray, r_perp: np.ndarray,
                rr: float, tr: np.ndarray, n_prior: int) -> Candidate:
    """Linearised signature match of effect ``e`` switched on at ``scale``·probe (see :func:`screen`)."""
    effs = tuple(base.effects) + (e.name,)
    probes = [scale * p.probe for p in e.params]
    held = dict(e.probe_with)          # other parameters held at these values while one is probed
    S = []
    for p, pr in zip(e.params, probes):
        v = dict(base.values)
        for q in e.params:
            v[q.name] = q.absent
        ref = base.pred_m
        ref_prior = problem.prior_residual(base.values, base.effects)
        others = {k: x for k, x in held.items() if k != p.name}
        if others:                     # the change from the model with the others held there
            v.update(others)
            ref = problem.predict(v, effs)
            ref_prior = problem.prior_residual(v, effs)
        v[p.name] = float(np.clip(p.absent + pr, p.lower, p.upper))
        pr_eff = v[p.name] - p.absent
        f = pr / pr_eff if pr_eff else 1.0
        d = (problem.predict(v, effs) - ref) * f
        # the driver prior changes too when the effect moves the driver marker (a mount motion)
        dp = (problem.prior_residual(v, effs) - ref_prior) * f
        S.append(np.concatenate([_wcol(problem, d, tr), dp]))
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
    for k, x in held.items():          # a held parameter starts no nearer its no-effect value than it was probed at
        p = next(q for q in e.params if q.name == k)
        if abs(start[k] - p.absent) < abs(x - p.absent):
            start[k] = float(x)
    return Candidate(e.name, max(dchi2, 0.0) / rr if rr > 0 else 0.0, max(dchi2, 0.0), start)


def _wcol(problem: Problem, d: np.ndarray, mask: np.ndarray) -> np.ndarray:
    """Weighted change d/σ at the training samples, aligned with :meth:`Problem.weighted`."""
    valid = np.isfinite(problem.samples.y_m[mask])
    return (d[mask] * problem.w)[valid]


@dataclass(frozen=True, eq=False)
class Step:
    """One round of the search: the base fit, the screening, the refits, the accepted one (or None);
    dropped: effects the backward step removed after this acceptance, each with the refit without it
    ({name: FitResult of the model without it}); ambiguous: rivals the data cannot tell apart from the
    accepted one (ΔBIC within ``ambiguity_margin`` or held-out χ² within :data:`AMBIGUITY_Z` noise deviations,
    both passing); widened: parameters whose bound
    was widened (name → (old, new) bounds)."""

    base: FitResult
    screening: list
    refits: dict
    accepted: str | None
    localisation: Localisation
    dropped: dict = field(default_factory=dict)
    ambiguous: tuple = ()
    widened: dict = field(default_factory=dict)
    #: the accepted effect whose law the accepted one corrects in shape (``Effect.refines``; for a compound,
    #: its first part), or None
    refines: str | None = None


@dataclass(frozen=True, eq=False)
class SearchResult:
    nominal_untuned: FitResult
    retuned: FitResult
    steps: list
    final: FitResult
    accepted: tuple[str, ...]
    at_noise_floor: bool
    localisation_final: Localisation
    failed: dict = field(default_factory=dict)
    dropped: tuple = ()
    #: why the search stopped early (its CPU budget ran out), or None
    stopped: str | None = None
    #: candidates that paid but fell below the smallest effect of interest: name → the sentence
    below_interest: dict = field(default_factory=dict)
    #: the rule in force (:class:`SmallestEffect`) or None
    smallest_effect: "SmallestEffect | None" = None
    #: accepted refinements of the final model: {refinement: the accepted effect whose law it corrects}
    refinements: dict = field(default_factory=dict)
    #: accepted refinements whose effect's registry form the backward step dropped: {refinement: that effect}
    #: — the effect is reported in the refinement's form
    forms: dict = field(default_factory=dict)
    #: effects kept without the checks of their round (the CPU budget ran out after their refit had paid:
    #: structural challengers, an ambiguous rival's refit, the re-test of earlier effects) — in the final model,
    #: reported apart from the findings as paid but unconfirmed
    unconfirmed: tuple = ()


def _localise(problem: Problem, fr: FitResult) -> Localisation:
    s = problem.samples
    bias = fr.pred_m - s.mean_m
    bias[~np.isfinite(s.y_m)] = np.nan
    return localise(bias, s.tau, s.sigma_m, s.phase_tau, s.labels, s.distance_m,
                    mean_params=2 * s.mean_harmonics + 1)


def at_noise_floor(fr: FitResult) -> bool:
    """χ²/n of the training residual within 3 standard deviations of 1 (√(2/n))."""
    return fr.chi2_train / fr.n_train - 1.0 < 3.0 * math.sqrt(2.0 / fr.n_train)


def pays(fr: FitResult, base: FitResult, bic_margin: float, heldout_margin: float) -> bool:
    """An effect pays when adding it (``base`` → ``fr``) lowers the training BIC by more than
    ``bic_margin`` AND the held-out χ² by more than ``heldout_margin``."""
    return fr.bic - base.bic < -bic_margin and fr.chi2_held - base.chi2_held < -heldout_margin


#: two passing refits are also "A or B" when their held-out χ² differ by less than this many standard
#: deviations of what the recording's noise alone gives that difference (:func:`heldout_z`)
AMBIGUITY_Z = 2.0


def heldout_z(problem: Problem, a: FitResult, b: FitResult) -> float:
    """How many noise standard deviations the held-out χ² of fits ``a`` and ``b`` differ by (data part).

    With residuals r = e + m (e the noise, independent N(0, σ²) samples; m the model's systematic error) the
    difference Σ(r_b² − r_a²) over the held-out samples has noise variance 4 Σ((pred_a − pred_b)/σ)² (a
    paired, Vuong-type test with known σ): two models whose predictions differ much but whose held-out fit
    differs within ≈ 2 such deviations are not told apart by these cycles, however large the training
    ΔBIC. inf when the predictions are identical and the χ² differ, 0 when both are identical."""
    ra = problem.weighted(a.pred_m, problem.held)
    rb = problem.weighted(b.pred_m, problem.held)
    diff = float(rb @ rb - ra @ ra)
    sd = 2.0 * float(np.sqrt(np.sum((ra - rb) ** 2)))
    if sd == 0.0:
        return 0.0 if diff == 0.0 else math.inf
    return abs(diff) / sd


def at_bounds(problem: Problem, fr: FitResult) -> dict:
    """Effect parameters of ``fr`` sitting at a bound that is not their no-effect side:
    {name: 'lower'|'upper'}."""
    out = {}
    for e in fr.effects:
        for p in problem.effects[e].params:
            p = problem.spec(p.name)
            side = p.at_bound(fr.values[p.name])
            if side is None:
                continue
            absent_side = "lower" if p.absent <= p.lower + 1e-12 else ("upper" if p.absent >= p.upper - 1e-12 else None)
            if side != absent_side:
                out[p.name] = side
    return out


def indistinct(problem: Problem, fr: FitResult, name: str) -> str | None:
    """Why effect ``name``, fitted in ``fr``, cannot be told from its absence (None when it can): every
    parameter's 95 % interval includes its no-effect value, or the refit ended at its no-effect bound
    (:func:`at_absent_bound`). What such a refit gains over the base is the re-tuned nominal values' (the
    base fit had not reached their optimum), not the effect's: on the blind one-sided hardening a driver lag
    τ = 0.03 ± 0.31 ms "paid" ΔBIC −365 (issue 16, session 11). Parameters without a half width (a refit
    stopped early) count as distinct."""
    ps = [problem.spec(p.name) for p in problem.effects[name].params]
    if at_absent_bound(problem, fr, name):
        return "its refit ended at the bound nearest its no-effect value"
    hw = [fr.half_width.get(p.name, float("nan")) for p in ps]
    if ps and all(math.isfinite(h) and abs(fr.values[p.name] - p.absent) < h for p, h in zip(ps, hw)):
        return ("the 95 % interval of " + ("every parameter" if len(ps) > 1 else ps[0].label)
                + " includes its no-effect value (" + "; ".join(p.fmt(fr.values[p.name], h) for p, h in zip(ps, hw))
                + "): what it gains is the re-tuned nominal values'")
    return None


def at_absent_bound(problem: Problem, fr: FitResult, name: str) -> bool:
    """Whether every parameter of effect ``name`` in ``fr`` sits at the bound nearest its no-effect value
    when that value lies outside the bounds (a mount compliance at its stiffest, 1e-3 rad/(N·m)): the refit
    went as far toward "absent" as it could, so what it gains is the re-tuned nominal values', not the
    effect's (issue 16, session 11: such a clamp "paid" ΔBIC −429 on the one-sided hardening)."""
    ps = [problem.spec(p.name) for p in problem.effects[name].params]
    out = False
    for p in ps:
        if p.lower <= p.absent <= p.upper:
            return False
        side = "lower" if p.absent < p.lower else "upper"
        if p.at_bound(fr.values[p.name]) != side:
            return False
        out = True
    return out


def _widen(problem: Problem, fr: FitResult, max_widen: int, n_fev: int):
    """Widen every bound an effect parameter sits at (the range doubled on that side) and refit, up
    to ``max_widen`` times; returns (fit, {name: (old bounds, new bounds)}, names still at a bound)."""
    widened = {}
    for _ in range(max_widen):
        hit = at_bounds(problem, fr)
        if not hit:
            return fr, widened, {}
        for name, side in hit.items():
            p = problem.spec(name)
            span = p.upper - p.lower
            lo, hi = (p.lower - span, p.upper) if side == "lower" else (p.lower, p.upper + span)
            old = widened.get(name, ((p.lower, p.upper),))[0]
            problem.bounds_override[name] = (lo, hi)
            widened[name] = (old, (lo, hi))
        fr = refit(problem, fr.effects, fr.values, max_nfev=n_fev)
    return fr, widened, at_bounds(problem, fr)


def search(problem: Problem, *, candidates: Sequence[str] | None = None, n_refit: int = 3,
           bic_margin: float = 10.0, heldout_margin: float = 10.0, max_effects: int = 3,
           ambiguity_margin: float = 6.0, max_widen: int = 2, backward: bool = True, structural: bool = True,
           nonparametric: bool = True, progress: Progress | None = None,
           cpu_budget_s: float | None = None, smallest_effect="default", early_stop: bool = True,
           refinements: bool = True) -> SearchResult:
    """The whole selection loop (module docstring). After each acceptance every accepted effect is
    re-tested in the current model (backward step: refit without it; dropped unless it still pays on
    both BIC and held-out χ²); a parameter at a bound gets the bound widened and the fit redone; a
    rival within ``ambiguity_margin`` of the winner's BIC that passes too is reported beside it.

    ``cpu_budget_s``: the cost bound of the whole search in process CPU seconds (None: none). Every
    new DSNM run checks it and no run outlasts it; when it runs out the search stops with the model
    accepted so far and says so (``SearchResult.stopped``); if it runs out before the nominal
    parameters are re-tuned, :class:`BudgetExhausted` is raised.

    ``smallest_effect``: the smallest effect of interest (:class:`SmallestEffect`; "default": its
    defaults; a number: the noise fraction; None: no such rule). A candidate that pays but is not of
    interest is not accepted and is reported in ``SearchResult.below_interest``; the backward step
    drops an accepted effect that is no longer of interest too.

    ``early_stop``: a candidate's refit, once another candidate of the same round pays, stops when it
    cannot come within ``ambiguity_margin`` of that one's BIC (:func:`refit` ``beat``); such a refit is
    reported with the BIC it had reached (``FitResult.stopped_early``).

    ``refinements``: a correction of the shape of an accepted effect's law (``Effect.refines``) is screened
    and refitted with the named effects once that effect is in the model, and a compound candidate (a named
    effect with its own law, ``Effect.parts``, e.g. the mount compliance with its cubic law) is screened with
    the named effects from the first round (of one effect's compounds only the best-screened is refitted);
    accepted, it enters the model as its two effects. An accepted refinement
    is reported as part of the effect it refines (``SearchResult.refinements``). False: the behaviour
    before (refinements only in the structural tier, mount laws once the mount is in)."""
    rule = SmallestEffect.of(smallest_effect)
    if rule is not None:
        known = {p.name for e in problem.effects.values() for p in e.params}
        bad = sorted(set(rule.tolerances) - known)
        if bad:
            raise ValueError(f"smallest_effect.tolerances: unknown parameter(s) {bad}; allowed: the candidates' "
                             f"parameters, e.g. {sorted(known)[:8]}")
    names = problem.candidate_names(candidates)
    if cpu_budget_s is not None:
        if not (isinstance(cpu_budget_s, (int, float)) and math.isfinite(cpu_budget_s) and cpu_budget_s > 0):
            raise ValueError(f"cpu_budget_s = {cpu_budget_s!r} must be a finite number of CPU seconds > 0 or None")
        problem.cpu_deadline = time.process_time() + float(cpu_budget_s)
    try:
        return _search(problem, names, candidates, n_refit, bic_margin, heldout_margin, max_effects,
                       ambiguity_margin, max_widen, backward, structural, nonparametric, progress, cpu_budget_s,
                       rule, bool(early_stop), bool(refinements))
    finally:
        problem.cpu_deadline = None


#: a structural candidate challenges a named winner when its screened Δχ² exceeds CHALLENGE × the winner's
#: refitted χ² gain, and replaces it when its BIC is lower by more than CHALLENGE_MARGIN (0: no challenge;
#: docs/decisions.md, "structural challengers", issue 16, session 11). 1.05 (was 1.2): the screens of the
#: smooth candidates measured on the blind suite are 0.93–1.01 of their refit gains (within 8 %), so one
#: screening 5 % above the winner's gain can win (session 12, sel22)
CHALLENGE = 1.05
CHALLENGE_MARGIN = 20.0
#: … and a candidate whose linearised screen is a poor predictor (``Effect.linear_screen`` False: a dead band)
#: challenges from this fraction of the winner's gain (the best-screened such one, one a round); 0: off. Off:
#: measured at 0.5 on the blind suite (session 12, sel22), the mount's play (screened 0.76× the drag's gain on
#: backlash-mount-ccm) refitted to ΔBIC −4185…−4403 in 20 evaluations (path-dependent, not converged; 35 s
#: CPU) against a link force's −4302, so the case stayed wrong, and on softening it took round 2 from a
#: spurious friction (−377) as a spurious play (−455): cost without gain
CHALLENGE_NONLINEAR = 0.0

#: a model whose simulated cycle costs at most this much CPU (s; measured over the re-tune of the nominal
#: parameters) is cheap: beside the ``n_refit`` best-screened candidates above the threshold, every one among the
#: n_refit + CHEAP_EXTRA best that screens within a factor CHEAP_CLOSE of the best one is refitted (a solid 3R
#: spar: 0.005–0.0075 s a cycle, a refit ≈ 1 s; a CCM rig: 0.014–0.016 s a cycle, 10–60 s a refit, so never
#: there); docs/decisions.md, "cheap refits", issue 16, session 12
CHEAP_CYCLE_CPU_S = 0.009
CHEAP_CLOSE = 4.0
CHEAP_EXTRA = 3


def _search(problem, names, candidates, n_refit, bic_margin, heldout_margin, max_effects, ambiguity_margin,
            max_widen, backward, structural, nonparametric, progress, cpu_budget_s, rule=None,
            early_stop: bool = True, refinements: bool = True) -> SearchResult:
    """The loop of :func:`search` (its arguments, checked)."""
    # tiers: the named physics first; the candidates generated from the model's structure when no
    # named one pays (affordable: a structural screen is one linearised run per candidate), or when one
    # screens above CHALLENGE × the named winner's gain (then refitted beside it; it wins by a BIC margin).
    # Refinements (Effect.refines: a correction of the shape of an accepted effect's law at its place and
    # axis, e.g. the CCM's one-sided stiffness after the stiffness nonlinearity, the mount's cubic law after
    # its compliance) are screened with the named ones once that effect is in the model, so a shape
    # correction competes with a new unrelated named effect; a compound (the named effect with its own
    # law, effects.compound) competes from the first round.
    if not (structural and refinements):
        names = [n for n in names if problem.effects[n].kind != "compound"]
    refining = {}                       # accepted refinement → the accepted effect whose law it corrects
    forms = {}                          # accepted refinement → the effect it replaced (its registry form dropped)

    def tiers_for(in_model) -> list:
        if not structural:
            return [names]
        first = [n for n in names if problem.effects[n].kind in ("named", "compound")
                 or (refinements and any(r in in_model for r in problem.effects[n].refines))
                 or problem.effects[n].requires]
        return [first, [n for n in names if n not in first]]
    start = {s.name: s.absent for s in problem.nominal_specs}
    # the rig's values, untuned (only the driver nuisance fitted)
    try:
        untuned = _fit_fixed(problem, start)
        report(progress, 0.08, "re-tuning the nominal parameters")
        runs0, cpu0 = problem.run_cycles, problem.sim_cpu_s
        base = refit(problem, (), start)
        cheap = (problem.sim_cpu_s - cpu0) <= CHEAP_CYCLE_CPU_S * max(problem.run_cycles - runs0, 1)
    except BudgetExhausted:
        raise BudgetExhausted(f"cpu_budget_s = {cpu_budget_s:g}: the CPU budget ran out before the nominal "
                              "parameters were re-tuned; nothing to report (give the diagnosis more CPU time)") from None
    retuned = base
    steps: list[Step] = []
    accepted: list[str] = []
    dropped_all: list[str] = []
    below: dict[str, str] = {}          # paid but below the smallest effect of interest: name → why
    frac = 0.15
    stage = ["screening"]
    stopped = None

    def rep(f: float, msg: str) -> None:
        stage[0] = msg
        report(progress, f, msg)

    def eligible(n: str) -> bool:
        """A candidate still to try in the current model (not accepted, dropped, failed or below interest;
        available; none of a compound's parts already decided)."""
        return (n not in accepted and n not in dropped_all and n not in problem.failed and n not in below
                and _available(problem.effects[n], base.effects)
                and not any(q in accepted or q in dropped_all or q in problem.failed for q in problem.effects[n].parts))

    def refit_one(n: str, start: Mapping[str, float], max_nfev: int, beat: float | None = None) -> FitResult:
        """The current model plus candidate ``n`` refitted from ``start``; a failed simulation is recorded."""
        st = dict(base.values)
        st.update(start)
        nf0 = problem.n_failed
        fr = refit(problem, tuple(base.effects) + (n,), st, max_nfev=max_nfev, beat=beat)
        if problem.n_failed > nf0:
            problem.failed.setdefault(n, problem.last_failure)
        return fr

    def admit(n: str, fr: FitResult, before: FitResult) -> tuple[tuple[str, ...], FitResult]:
        """Candidate ``n``, refitted as ``fr`` on the model ``before``, into the model: a compound as its parts, a
        refinement noted with the effect whose law it corrects. Returns (its effects, the new base fit)."""
        e = problem.effects[n]
        if e.parts:
            refining[e.parts[1]] = e.parts[0]
            return e.parts, replace(fr, effects=tuple(before.effects) + e.parts)
        par = next((r for r in e.refines if r in before.effects), None) if refinements else None
        if par is not None:
            refining[n] = par
        return (n,), fr

    def acceptable(fr: FitResult, n: str) -> bool:
        """Candidate ``n``'s refit pays (BIC and held-out χ²), is distinct from its absence and of interest."""
        return pays(fr, base, bic_margin, heldout_margin) and indistinct(problem, fr, n) is None \
            and _of_interest(problem, fr, n, rule) is None

    # the round's winner once its refit has paid. Should the budget run out later in its round (the
    # challengers, the re-tests), it is kept, and the note says so
    pending: str | None = None
    unconfirmed: tuple = ()
    try:
        while len(accepted) < max_effects:
            pending = None
            loc = _localise(problem, base)
            refits: dict[str, FitResult] = {}
            scr_all: list = []
            best = None
            for tier in tiers_for(base.effects):
                remaining = [n for n in tier if eligible(n)]
                if not remaining:
                    continue
                rep(frac, f"screening {len(remaining)} candidates")
                scr = screen(problem, base, remaining)
                scr_all += scr
                thresh = bic_margin
                seen, ranked = set(), []       # of the compounds of one effect only the best-screened
                for c in scr:
                    parts = problem.effects[c.effect].parts
                    if parts and parts[0] in seen:
                        continue
                    seen.update(parts[:1])
                    ranked.append(c)
                picks = [c for c in ranked[:n_refit] if c.predicted_dchi2 > thresh + math.log(base.n_train)]
                if picks and cheap:
                    # cheap refits: every candidate among the n_refit + CHEAP_EXTRA best-screened within CHEAP_CLOSE
                    # of the best one is a contender (the linearised screen under-reads a candidate that moves the
                    # re-tuned values, e.g. a tip mass against Es), so it is refitted too
                    top, chosen = picks[0].predicted_dchi2, {c.effect for c in picks}
                    picks = [c for c in ranked[:n_refit + CHEAP_EXTRA]
                             if c.effect in chosen or c.predicted_dchi2 >= top / CHEAP_CLOSE]
                pick_names = [c.effect for c in picks]
                by_name = {c.effect: c for c in scr}
                if picks:
                    for rv in problem.effects[picks[0].effect].rivals:
                        if rv in remaining and rv not in pick_names:
                            if problem.effects[rv].expensive and \
                                    by_name[rv].predicted_dchi2 <= thresh + math.log(base.n_train):
                                continue
                            pick_names.append(rv)
                best_bic = math.inf          # the best refit so far that pays and is of interest
                for i, n in enumerate(pick_names):
                    rep(frac + 0.1 * (i + 1) / max(len(pick_names), 1), f"refitting with {n}")
                    fr = refit_one(n, by_name[n].start, 10 if problem.effects[n].expensive else 20,
                                   beat=best_bic + ambiguity_margin if early_stop and math.isfinite(best_bic) else None)
                    refits[n] = fr
                    if fr.bic < best_bic and n not in problem.failed and fr.stopped_early is None and acceptable(fr, n):
                        best_bic = fr.bic
                passing = {n: fr for n, fr in refits.items() if pays(fr, base, bic_margin, heldout_margin)
                           and n not in problem.failed}
                for n in list(passing):        # the smallest effect of interest, declared up front
                    why = indistinct(problem, passing[n], n) or _of_interest(problem, passing[n], n, rule)
                    if why is not None:
                        below[n] = _below_text(problem, passing[n], base, n, why)
                        del passing[n]
                best = min(passing, key=lambda n: passing[n].bic) if passing else None
                if best is not None:
                    break
            if best is not None:
                pending = best
            tiers_now = tiers_for(base.effects)
            if best is not None and CHALLENGE and structural and len(tiers_now) > 1 and best in tiers_now[0]:
                # a structural candidate that screens clearly better than the named winner's refit gain
                # is refitted too, and wins when its BIC is lower by more than the named preference margin
                gain = base.chi2_train - refits[best].chi2_train
                rest = [n for n in tiers_now[1] if eligible(n)]
                if rest:
                    rep(frac + 0.15, f"screening {len(rest)} structural challengers of {best}")
                    scr2 = screen(problem, base, rest)
                    scr_all += scr2
                    chall = [c for c in scr2[:n_refit] if c.predicted_dchi2 > CHALLENGE * gain]
                    nl = next((c for c in scr2 if not problem.effects[c.effect].linear_screen and c not in chall
                               and c.predicted_dchi2 > CHALLENGE_NONLINEAR * gain), None) if CHALLENGE_NONLINEAR else None
                    chall += [nl] if nl is not None else []
                    # in the order of what each may gain: its screen, a dead band's up to 1/CHALLENGE_NONLINEAR × it
                    chall.sort(key=lambda c: -c.predicted_dchi2 / (
                        CHALLENGE_NONLINEAR if CHALLENGE_NONLINEAR and not problem.effects[c.effect].linear_screen
                        else 1.0))
                    for c in chall:
                        rep(frac + 0.18, f"refitting with {c.effect} (challenging {best})")
                        # it matters only below the round's best BIC + the ambiguity margin (early stop; not for a
                        # dead band, whose gain per evaluation grows as its play opens: stopped at −4184 on the blind
                        # mount backlash, it ends at −5201)
                        lin = problem.effects[c.effect].linear_screen
                        fr = refit_one(c.effect, c.start, 20,
                                       beat=refits[best].bic + ambiguity_margin if early_stop and lin else None)
                        if c.effect in problem.failed:
                            continue
                        refits[c.effect] = fr
                        if fr.stopped_early is None and acceptable(fr, c.effect):
                            passing[c.effect] = fr
                            if fr.bic < refits[best].bic - CHALLENGE_MARGIN:
                                best = c.effect
                                pending = best
            scr_all.sort(key=lambda c: -c.predicted_dchi2)
            scr = scr_all
            if best is None and nonparametric and candidates is None and loc.significant and not at_noise_floor(base):
                # nothing named or structural pays: the unnamed, regularised torque where the residual points
                from .effects.nonparametric import nonparametric_candidate

                rep(frac + 0.2, "fitting an unnamed generalised torque")
                npc = nonparametric_candidate(problem, base, loc)
                if npc is not None and npc.name not in problem.effects:
                    problem.add_effects([npc])
                    nf0 = problem.n_failed
                    fr = refit(problem, tuple(base.effects) + (npc.name,), dict(base.values), max_nfev=12)
                    if problem.n_failed > nf0:
                        problem.failed.setdefault(npc.name, problem.last_failure)
                    refits[npc.name] = fr
                    if pays(fr, base, bic_margin, heldout_margin) and npc.name not in problem.failed:
                        why = _of_interest(problem, fr, npc.name, rule)
                        if why is None:
                            best = npc.name
                            pending = best
                        else:
                            below[npc.name] = _below_text(problem, fr, base, npc.name, why)
            if best is None:
                steps.append(Step(base, scr, refits, None, loc))
                break
            widened = {}
            if at_bounds(problem, refits[best]):
                fr, widened, _still = _widen(problem, refits[best], max_widen, 20)
                refits[best] = fr
            for n, fr in list(passing.items()):
                # a rival stopped early that the held-out noise cannot rank below the winner even at its last
                # iterate (an upper bound of its χ²) is fitted to its end: it may be "A or B"
                if n != best and fr.stopped_early is not None and heldout_z(problem, refits[best], fr) < AMBIGUITY_Z:
                    rep(frac + 0.19, f"refitting {n} to its end (the held-out cycles may not tell it from {best})")
                    fr = refits[n] = refit_one(n, fr.values, 20)
                    if n in problem.failed or not acceptable(fr, n):
                        del passing[n]
                    else:
                        passing[n] = fr
            ambiguous = tuple(n for n, fr in passing.items() if n != best and (
                fr.bic - refits[best].bic < ambiguity_margin
                or (fr.stopped_early is None and heldout_z(problem, refits[best], fr) < AMBIGUITY_Z)))
            new_effects, new_base = admit(best, refits[best], base)
            accepted.extend(new_effects)
            # backward step: re-test every earlier accepted effect in the current model
            dropped: dict[str, FitResult] = {}
            if backward and len(accepted) > 1:
                changed = True
                while changed and len(accepted) > 1:
                    changed = False
                    for old in [a for a in accepted if a not in new_effects]:
                        # what needs ``old`` in the model (a mount's law) goes with it
                        gone = {old} | {a for a in accepted if problem.effects[a].requires and not any(
                            r in new_base.effects and r != old for r in problem.effects[a].requires)}
                        others = tuple(a for a in new_base.effects if a not in gone)
                        rep(frac + 0.2, f"re-testing {old} with {best} in the model")
                        without = refit(problem, others, {k: v for k, v in new_base.values.items()}, max_nfev=20)
                        if not pays(new_base, without, bic_margin, heldout_margin) or \
                                _of_interest(problem, new_base, old, rule) is not None:
                            dropped[old] = without
                            for g in [a for a in accepted if a in gone]:
                                accepted.remove(g)
                                dropped_all.append(g)
                                refining.pop(g, None)
                            for r in [r for r, par in refining.items() if par in gone]:
                                # its parent's registry form gone: the refinement is that effect, in its form
                                forms[r] = refining.pop(r)
                            new_base = without
                            changed = True
                            break
            steps.append(Step(base, scr, refits, best, loc, dropped, ambiguous, widened,
                              refining.get(new_effects[-1]) if new_effects[-1] in accepted else None))
            frac = min(frac + 0.25, 0.9)
            base = new_base
            pending = None
            if problem.effects[best].kind == "nonparametric":
                break                      # the unnamed term is the last word
    except BudgetExhausted:
        # keep the model as accepted so far; a winner whose refit had already paid in the interrupted round
        # is kept too, without the challenge or re-tests the budget did not leave room for
        kept = ""
        unconfirmed = ()
        if pending is not None:
            n = pending
            effs, nb = admit(n, refits[n], base)      # its latest refit (bounds widened, if that was done)
            steps.append(Step(base, sorted(scr_all, key=lambda c: -c.predicted_dchi2), refits, n, loc, {}, (), {},
                              refining.get(effs[-1])))
            base = nb
            unconfirmed = effs
            kept = (f"; {n} had already paid in that round and is kept, without the checks of that round the "
                    f"budget did not leave room for (structural challengers, an ambiguous rival's refit, the re-test "
                    f"of the effects accepted before it)")
        accepted = list(base.effects)
        dropped_all = [d for d in dropped_all if d not in accepted]
        stopped = (f"the CPU budget of {cpu_budget_s:g} s ran out while {stage[0]}; the search stopped "
                   f"there with the effects accepted so far ({', '.join(accepted) or 'none'}){kept}")
    loc_final = _localise(problem, base)
    if not steps or steps[-1].accepted is not None:
        steps.append(Step(base, [], {}, None, loc_final))
    report(progress, 1.0, "done")
    return SearchResult(untuned, retuned, steps, base, tuple(accepted), at_noise_floor(base), loc_final,
                        dict(problem.failed), tuple(dropped_all), stopped, below, rule,
                        {r: par for r, par in refining.items() if r in accepted and par in accepted},
                        {r: par for r, par in forms.items() if r in accepted and par not in accepted},
                        tuple(e for e in unconfirmed if e in accepted))


def _available(e: Effect, in_model: Sequence[str]) -> bool:
    """Whether candidate ``e`` applies to a model with the effects ``in_model`` (``Effect.requires``)."""
    return not e.requires or any(r in in_model for r in e.requires)


def _below_text(problem: "Problem", fr: "FitResult", base: "FitResult", name: str, why: str) -> str:
    e = problem.effects[name]
    return (f"{e.title} pays (ΔBIC {fr.bic - base.bic:+.1f}, held-out Δχ² {fr.chi2_held - base.chi2_held:+.1f}) but "
            f"{why}; not reported as a finding")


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
    res = least_squares(fun, np.zeros(len(specs)), bounds=(lo, hi), max_nfev=30,
                        jac=Jacobian(fun, lo, hi, around=lambda z: problem.differencing(
                            {**fixed, **dict(zip(names, (z * scale).tolist()))}, ())))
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
