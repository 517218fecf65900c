"""Time integration of the DSNM (§3.4): stiff adaptive integrator, fixed-step output, steady state.

:func:`simulate` integrates eq. 3.30 with Baumgarte stabilisation (eq. 3.21)
by an adaptive stiff integrator (variable-order (1–5) backward differentiation
formulas, the analogue of MATLAB's ode15s, with a compiled finite-difference
Jacobian: the compiled port in :mod:`.bdf`, or scipy's ``BDF`` for custom drivers
and load terms), resamples its dense output at a fixed step, and applies the
steady-state rule of eq. 3.31 (run 5 cycles, then 2 at a time, until the
largest per-link RMS distance between consecutive cycles is below 0.5 mm).
Diverging or NaN states stop the run with :class:`DivergenceError` naming the
time and the worst constraint; ``wall_time_s`` caps the run
(:class:`WallTimeExceeded`). Every run has a cost bound (issue 16): at most
``max_steps_per_cycle`` integrator steps per simulated cycle, a step size of at
least ``min_step_s`` and, if given, ``cpu_time_s`` seconds of process CPU time; a
model that turns stiff, chatters at a discontinuous law or crawls stops with
:class:`SimulationStalled` (the simulated time reached and the reason).
"""
from __future__ import annotations

import math
import time
from typing import Mapping, Sequence

import numpy as np
from scipy.integrate._ivp.ivp import METHODS

from geometry.wing import WingLayout
from solvers.progress import Progress, report

from . import bdf as _bdf
from . import kernel
from .model import DEFAULT_BETA_S, DriverFn, Model, build_model
from .trajectory import Trajectory, rotation_matrices

__all__ = ["spring_energy", "simulate", "DivergenceError", "WallTimeExceeded", "SimulationStalled", "make_rhs", "make_jac",
           "steady_state_error", "constraint_errors", "phase_times", "DEFAULT_MAX_STEPS_PER_CYCLE",
           "DEFAULT_MIN_STEP_CYCLES"]

#: default cost bound: integrator steps per simulated cycle. A steady benchtop cycle takes ~100–1500
#: steps at rtol 1e-4…1e-8 (compiled BDF or LSODA); 20 000 is > 10× the dearest seen (docs/decisions.md).
DEFAULT_MAX_STEPS_PER_CYCLE = 20000
#: default smallest step size as a fraction of the cycle period (2.5e-10 s at 4 Hz); contact onsets
#: and the tanh friction law need steps of ~1e-6 s at most
DEFAULT_MIN_STEP_CYCLES = 1e-9
#: scipy's integrators: right-hand-side evaluations allowed per allowed step (their own difference
#: Jacobians cost 13·nb evaluations each); bounds a run stuck inside steps
RHS_PER_STEP = 200


class DivergenceError(RuntimeError):
    """The state became NaN/inf or left the physical range; message names time and worst constraint."""


class WallTimeExceeded(RuntimeError):
    """The run exceeded its wall-time cap."""


class SimulationStalled(RuntimeError):
    """The run hit its cost bound (too many steps, a run of steps below the minimum size, or its CPU time).

    Attributes: ``t_s`` the simulated time reached (s), ``t_end_s`` the end time of the current
    integration span (s), ``reason`` (one of "max_steps", "min_step", "cpu_time"), ``detail`` (words),
    ``steps`` integrator steps taken, ``cpu_s`` CPU seconds spent in the run, ``step_s`` the last step
    size (s) when known."""

    def __init__(self, reason: str, detail: str, t_s: float, t_end_s: float, steps: int, cpu_s: float,
                 step_s: float | None = None):
        self.reason, self.detail, self.t_s, self.t_end_s = reason, detail, float(t_s), float(t_end_s)
        self.steps, self.cpu_s, self.step_s = int(steps), float(cpu_s), step_s
        h = "" if step_s is None else f", step size {step_s:.3g} s"
        super().__init__(f"DSNM run stalled at t = {t_s:.6g} s (of {t_end_s:.6g} s): {detail} "
                         f"[{reason}; {steps} steps, {cpu_s:.3g} s CPU{h}]")

    def __reduce__(self):
        return (type(self), (self.reason, self.detail, self.t_s, self.t_end_s, self.steps, self.cpu_s, self.step_s))


class _Budget:
    """The cost bound of one run: steps per simulated cycle, minimum step size, CPU seconds."""

    def __init__(self, period_s: float, max_steps_per_cycle: int | None, min_step_s: float | None,
                 cpu_time_s: float | None):
        self.cpu0 = time.process_time()
        self.max_per_cycle = max_steps_per_cycle
        self.min_step = 0.0 if min_step_s is None else float(min_step_s)
        self.cpu_time_s = cpu_time_s
        self.period = period_s
        self.steps = 0

    def limit(self, t: float) -> float:
        """Steps allowed by simulated time t: ``max_steps_per_cycle`` × (cycles simulated + 1)."""
        return math.inf if self.max_per_cycle is None else self.max_per_cycle * (t / self.period + 1.0)

    def cpu(self) -> float:
        return time.process_time() - self.cpu0

    def check(self, t: float, t_end: float, h: float | None = None) -> None:
        if self.steps > self.limit(t):
            raise SimulationStalled("max_steps", f"more than {self.max_per_cycle} integrator steps per cycle "
                                    f"({self.steps} steps by t = {t:.4g} s)", t, t_end, self.steps, self.cpu(), h)
        if h is not None and h < self.min_step:
            raise SimulationStalled("min_step", f"more than {_bdf.MIN_STEP_RUN} steps in a row below the minimum "
                                    f"step size {self.min_step:.3g} s (last {h:.3g} s)", t, t_end, self.steps,
                                    self.cpu(), h)
        if self.cpu_time_s is not None:
            c = self.cpu()
            if c > self.cpu_time_s:
                raise SimulationStalled("cpu_time", f"CPU time {c:.3g} s exceeded the cap of {self.cpu_time_s:g} s",
                                        t, t_end, self.steps, c, h)


def _extra_loads(model: Model, t: float, y: np.ndarray):
    nb = model.nb
    F = np.zeros((nb, 3))
    T = np.zeros((nb, 3))
    if not model.terms:
        return F, T
    r = y[:3 * nb].reshape(nb, 3)
    A = rotation_matrices(y[3 * nb:7 * nb].reshape(nb, 4))
    v = y[7 * nb:10 * nb].reshape(nb, 3)
    wl = y[10 * nb:].reshape(nb, 3)
    w = np.einsum("nij,nj->ni", A, wl)
    q, qd = kernel.spring_state(y, nb, model.sint, model.sR0)
    for term in model.terms:
        out = term(t, r, A, v, w, q, qd)
        if out is None:
            continue
        f, tq = out
        if f is not None:
            F += np.asarray(f, dtype=float).reshape(nb, 3)
        if tq is not None:
            T += np.asarray(tq, dtype=float).reshape(nb, 3)
    return F, T


def make_rhs(model: Model, alpha: float = 20.0, beta: float = 20.0):
    """Return ``f(t, y) -> ẏ`` for the model (Baumgarte α, β in 1/s; 0, 0 = unstabilised)."""
    nb = model.nb
    args = _args(model)
    kt = model.kterms.arrays()
    zeros = np.zeros((nb, 3))
    drv = model.driver

    def f(t, y):
        phi, dphi, ddphi = drv(t)
        if model.terms:
            F, T = _extra_loads(model, t, y)
        else:
            F, T = zeros, zeros
        try:
            return kernel.rhs(t, y, *args, F, T, *kt, float(phi), float(dphi), float(ddphi), alpha, beta)
        except (ZeroDivisionError, np.linalg.LinAlgError):
            # a trial state far outside the physical one (an explicit method's first step from rest is
            # sized by ẏ ≈ 0 and can span the whole interval): non-finite, so the step control rejects
            # it and shrinks the step, instead of the run ending on an exception
            return np.full_like(y, np.nan)

    return f


def make_jac(model: Model, alpha: float = 20.0, beta: float = 20.0):
    """Compiled forward-difference Jacobian ``J(t, y)`` of :func:`make_rhs` (compiled load terms,
    :class:`~.model.KernelTerms`, included); None when Python load terms are registered — the
    integrator then differences itself."""
    if model.terms:
        return None
    margs = _margs(model)
    drv = model.driver

    def jac(t, y):
        phi, dphi, ddphi = (float(x) for x in drv(t))
        f0 = kernel.rhs(t, y, *margs, phi, dphi, ddphi, alpha, beta)
        return kernel.fd_jacobian(t, y, f0, *margs, phi, dphi, ddphi, alpha, beta)

    return jac


def _compilable(model: Model) -> bool:
    """The compiled BDF runs every model whose load terms all have their compiled form
    (:mod:`solvers.dsnm.terms`, ``Model.compiled_terms``) and whose driver is the layout's sinusoid
    or a Fourier series (a recording's driver; :func:`.bdf.driver_array`)."""
    return not model.terms and _bdf.driver_array(model.driver) is not None


def _args(model: Model) -> tuple:
    return (model.nb, model.mass, model.inertia, model.grav, model.cint, model.cdat, model.nrows, model.sint,
            model.sK, model.sKa, model.sphisc, model.sqsc, model.sbeta, model.sR0)


def _margs(model: Model) -> tuple:
    """The kernel's model arguments: arrays, zero extra loads, compiled load terms."""
    nb = model.nb
    return (*_args(model), np.zeros((nb, 3)), np.zeros((nb, 3)), *model.kterms.arrays())


def _advance_compiled(model: Model, state, t1: float, t_eval: np.ndarray, progress, t_start: float,
                      wall_time_s: float | None, t_total: float, budget: _Budget) -> np.ndarray:
    """Run the compiled BDF to t1 in slices of 100 steps (cost bound, wall-time cap and progress
    between slices; the minimum step size inside)."""
    Y = np.full((len(t_eval), state.n), np.nan)
    k = 0
    last = time.perf_counter()
    while True:
        n0 = state.stats["nsteps"]
        status, k = state.advance(t1, t_eval, k, Y, 100)
        budget.steps += state.stats["nsteps"] - n0
        if status == 0:
            break
        if status == 2:
            raise DivergenceError(f"integrator failed: step size too small; "
                                  f"{_divergence_message(model, state.t, state.y)}")
        if status == 3:
            raise DivergenceError(_divergence_message(model, state.t, state.y_bad))
        if status == 4:
            budget.check(state.t, t1, float(state.st[1]))
        budget.check(state.t, t1, None)
        now = time.perf_counter()
        if wall_time_s is not None and now - t_start > wall_time_s:
            raise WallTimeExceeded(f"DSNM run exceeded its wall-time cap of {wall_time_s:g} s at t = {state.t:.5g} s")
        if progress is not None and now - last > 0.5:
            last = now
            report(progress, state.t / t_total, f"t = {state.t:.3f} s")
    if k < len(t_eval):      # the last sample sits at t1 exactly
        Y[k:] = state.y
    return Y


def _advance_scipy(model: Model, f, method: str, t0: float, t1: float, y: np.ndarray, t_eval: np.ndarray,
                   rtol: float, atol: float, kw: dict, budget: _Budget) -> np.ndarray:
    """scipy's integrator ``method`` from t0 to t1, stepped here (what solve_ivp does, with its dense
    output at t_eval) so the cost bound is checked after every step."""
    try:
        solver = METHODS[method](f, t0, y, t1, rtol=rtol, atol=atol, **kw)
    except KeyError:
        raise ValueError(f"method = {method!r} is unknown; allowed: 'auto', 'BDF', 'scipy-BDF', {sorted(METHODS)}") from None
    Y = np.empty((len(t_eval), len(y)))
    k = 0
    tiny = 0
    try:
        while solver.status == "running":
            msg = solver.step()
            if solver.status == "failed":
                raise DivergenceError(f"integrator failed: {msg}; {_divergence_message(model, solver.t, solver.y)}")
            budget.steps += 1
            t_new = solver.t
            k2 = int(np.searchsorted(t_eval, t_new, side="right"))
            if k2 > k:
                Y[k:k2] = solver.dense_output()(t_eval[k:k2]).T
                k = k2
            # a stall is a run of steps below the minimum (single tiny steps happen: LSODA's method switches)
            h = solver.step_size
            tiny = tiny + 1 if solver.status == "running" and h < budget.min_step else 0
            budget.check(t_new, t1, h if tiny > _bdf.MIN_STEP_RUN else None)
    except (np.linalg.LinAlgError, ZeroDivisionError, FloatingPointError) as e:
        raise DivergenceError(f"{_divergence_message(model, solver.t, solver.y)} ({e})") from None
    if k < len(t_eval):
        Y[k:] = solver.y
    return Y


def constraint_errors(model: Model, t: np.ndarray, Y: np.ndarray):
    """Per-sample max |Φ| and max |Φ̇| (eq. 3.19–3.20) and the index of the worst row."""
    pe = np.empty(len(t))
    ve = np.empty(len(t))
    worst = np.empty(len(t), dtype=int)
    for k in range(len(t)):
        phi, dphi, ddphi = model.driver(t[k])
        P, V = kernel.constraint_residuals(Y[k], model.nb, model.cint, model.cdat, model.nrows,
                                           float(phi), float(dphi), float(ddphi))
        # the driver row's time derivative: Φ_t (eq. 3.14) enters ε_v
        pe[k] = np.max(np.abs(P))
        ve[k] = np.max(np.abs(V))
        worst[k] = int(np.argmax(np.abs(P)))
    return pe, ve, worst


def steady_state_error(r_prev: np.ndarray, r_cur: np.ndarray, t: np.ndarray) -> float:
    """Eq. 3.31: max over links of the RMS (over the cycle) distance between the link
    centres in two consecutive cycles; r_* (n, nb, 3) sampled at the same phases, t (n,)."""
    d2 = np.sum((r_cur - r_prev) ** 2, axis=-1)          # (n, nb)
    T = t[-1] - t[0]
    return float(np.max(np.sqrt(np.trapezoid(d2, t, axis=0) / T)))


def phase_times(driver: DriverFn, t0: float, period: float, n: int = 2000) -> np.ndarray:
    """Times of phases A (φDr crosses 0 decreasing = moving up), B (UDT, min φDr), C (MDS, 0
    increasing), D (DUT, max φDr) in the cycle [t0, t0 + period]."""
    ts = t0 + np.linspace(0.0, period, n + 1)
    ph = _bdf.driver_values(driver, ts)[:, 0]
    a_, b_ = ph[:-1], ph[1:]

    def cross(sign):
        hit = (a_ >= 0) & (b_ < 0) if sign < 0 else (a_ <= 0) & (b_ > 0)
        if not hit.any():
            return math.nan
        k = int(np.argmax(hit))
        a, b = ph[k], ph[k + 1]
        return ts[k] + (ts[k + 1] - ts[k]) * a / (a - b)

    tA = cross(-1)
    if math.isnan(tA) or tA - t0 > 0.5 * period:
        tA = t0 if abs(ph[0]) < 1e-9 else tA
    return np.array([tA, ts[int(np.argmin(ph))], cross(+1), ts[int(np.argmax(ph))]])


def simulate(layout_or_model: WingLayout | Model, *, cycles: int | None = None,
             params: Mapping | None = None, driver: DriverFn | None = None,
             frequency_hz: float | None = None, spar_flex: bool = True, beta_s: float = DEFAULT_BETA_S,
             terms: Sequence = (), stabilize: bool = True, alpha: float = 20.0, beta: float = 20.0,
             method: str = "BDF", rtol: float = 1e-4, atol: float = 1e-6,
             samples_per_cycle: int = 200, steady_tol_m: float = 5e-4, min_cycles: int = 5,
             max_cycles: int = 41, wall_time_s: float | None = None,
             initial_state: np.ndarray | None = None, progress: Progress | None = None,
             max_steps_per_cycle: int | None = DEFAULT_MAX_STEPS_PER_CYCLE, min_step_s: float | None = None,
             cpu_time_s: float | None = None, steady_ref_m: np.ndarray | None = None,
             steady_rel: float = 0.0) -> Trajectory:
    """Simulate a wing layout (or a prebuilt :class:`Model`) and return a :class:`Trajectory`.

    cycles: a fixed number of flapping cycles; None = steady-state rule (eq. 3.31:
    ``min_cycles`` then 2 at a time up to ``max_cycles`` until ε_ss < steady_tol_m).
    params / driver / frequency_hz / spar_flex / beta_s: passed to
    :func:`build_model` when a layout is given (params by name, see
    ``PARAMETER_NAMES``: Es, Es_rel, beta_s, ks, ka, phi_sc, beta_c, optionally "cj<i>.").
    terms: extra load laws registered on the model (:class:`LoadTerm`).
    stabilize: Baumgarte stabilisation with α, β (1/s) per eq. 3.21.
    method, rtol, atol: integrator and tolerances. "auto" is the compiled BDF where it runs the
    model (below), LSODA otherwise (what calibration and diagnosis use). "BDF" runs the compiled BDF of
    :mod:`.bdf` when the driver is the layout sinusoid or a Fourier series and every load term
    has its compiled form (else scipy's BDF); "scipy-BDF" forces scipy's; any other solve_ivp
    method name ("LSODA", "Radau", ...) runs scipy's.
    samples_per_cycle: fixed output step.
    wall_time_s: cap on the run's wall time (raises WallTimeExceeded).
    max_steps_per_cycle, min_step_s, cpu_time_s: the cost bound (raises :class:`SimulationStalled`
    with the simulated time reached): at most this many integrator steps per simulated cycle (by
    time t: max_steps_per_cycle × (t/T + 1); None: no limit), no run of 50 steps shorter than min_step_s (default :data:`DEFAULT_MIN_STEP_CYCLES` × the period;
    0: only the integrator's own floor), at most cpu_time_s of process CPU time (None: no cap).
    initial_state: the state at t = 0 (13·nb, the layout of ``Model.y0``) instead of the model's
    rest state, e.g. :meth:`Trajectory.final_state` of a run of a nearby model (a warm start:
    the driver is T-periodic, so the state at t = k·T is a valid start at t = 0; Baumgarte
    stabilisation absorbs the small constraint violation of a changed model).
    steady_ref_m, steady_rel: a steady-state test relative to a reference cycle (for a run that is one
    side of a finite difference, started from the other side's end state): ``steady_ref_m`` the link
    centres (samples_per_cycle + 1, nb, 3) [m] of the reference's last cycle, and the run is steady once
    ε_ss < max(steady_tol_m, steady_rel · d), d the eq. 3.31 distance between the reference cycle and this
    run's last cycle. With geometric decay of the transient by ρ a cycle, the last cycle's distance from
    the steady one is ≈ ε_ss·ρ/(1 − ρ), so the difference of the two cycles is then exact to a relative
    ≈ steady_rel·ρ/(1 − ρ) of itself (ρ ≈ 0.1–0.2 measured on the 3R CCM benchtop).
    """
    t_start = time.perf_counter()
    if isinstance(layout_or_model, Model):
        model = layout_or_model
        if params or driver is not None:
            raise ValueError("params/driver are applied when building a model; pass a WingLayout instead")
    elif isinstance(layout_or_model, WingLayout):
        model = build_model(layout_or_model, params=params, spar_flex=spar_flex, beta_s=beta_s,
                            driver=driver, frequency_hz=frequency_hz)
    else:
        raise ValueError(f"simulate needs a WingLayout or a Model, got {type(layout_or_model).__name__}")
    for term in terms:
        model.add_term(term)
    if cycles is not None:
        if int(cycles) != cycles or not 1 <= cycles <= 10000:
            raise ValueError(f"cycles = {cycles!r} must be an integer in [1, 10000]")
        cycles = int(cycles)
    if not 20 <= samples_per_cycle <= 100000:
        raise ValueError(f"samples_per_cycle = {samples_per_cycle} must be in [20, 100000]")
    if wall_time_s is not None and not wall_time_s > 0:
        raise ValueError(f"wall_time_s = {wall_time_s!r} must be > 0")
    if max_steps_per_cycle is not None and (int(max_steps_per_cycle) != max_steps_per_cycle or max_steps_per_cycle < 1):
        raise ValueError(f"max_steps_per_cycle = {max_steps_per_cycle!r} must be an integer ≥ 1 or None")
    if min_step_s is not None and not (math.isfinite(min_step_s) and min_step_s >= 0):
        raise ValueError(f"min_step_s = {min_step_s!r} must be a finite step size ≥ 0 s or None")
    if cpu_time_s is not None and not cpu_time_s > 0:
        raise ValueError(f"cpu_time_s = {cpu_time_s!r} must be > 0 s or None")
    if not (math.isfinite(steady_rel) and 0.0 <= steady_rel <= 1.0):
        raise ValueError(f"steady_rel = {steady_rel!r} must be a number in [0, 1]")
    if steady_ref_m is not None:
        steady_ref_m = np.asarray(steady_ref_m, dtype=float)
        if steady_ref_m.shape != (samples_per_cycle + 1, model.nb, 3) or not np.all(np.isfinite(steady_ref_m)):
            raise ValueError(f"steady_ref_m must be a finite array of shape {(samples_per_cycle + 1, model.nb, 3)} "
                             f"(one cycle of link centres at samples_per_cycle = {samples_per_cycle}), got "
                             f"shape {steady_ref_m.shape}")
    if initial_state is None:
        y_init = model.y0
    else:
        y_init = np.asarray(initial_state, dtype=float)
        if y_init.shape != model.y0.shape or not np.all(np.isfinite(y_init)):
            raise ValueError(f"initial_state must be a finite array of shape {model.y0.shape} (this model's "
                             f"state), got shape {y_init.shape}")
    a, b = (alpha, beta) if stabilize else (0.0, 0.0)
    f = make_rhs(model, a, b)
    jac = make_jac(model, a, b)
    T = 1.0 / model.frequency_hz
    nb = model.nb
    n = samples_per_cycle
    ncalls = [0]
    last_report = [t_start]
    target_cycles = cycles if cycles is not None else min_cycles
    total_guess = float(target_cycles)
    budget = _Budget(T, max_steps_per_cycle, DEFAULT_MIN_STEP_CYCLES * T if min_step_s is None else min_step_s,
                     cpu_time_s)

    def guarded(t, y):
        ncalls[0] += 1
        if ncalls[0] % 50 == 0:
            if ncalls[0] > RHS_PER_STEP * budget.limit(t):
                raise SimulationStalled("max_steps", f"more than {RHS_PER_STEP} right-hand-side evaluations per "
                                        f"allowed step ({ncalls[0]} by t = {t:.4g} s)", t, t_end[0], budget.steps,
                                        budget.cpu())
            if cpu_time_s is not None:
                budget.check(t, t_end[0], None)
        if ncalls[0] % 200 == 0:
            now = time.perf_counter()
            if wall_time_s is not None and now - t_start > wall_time_s:
                raise WallTimeExceeded(f"DSNM run exceeded its wall-time cap of {wall_time_s:g} s at t = {t:.5g} s")
            if progress is not None and now - last_report[0] > 0.5:
                last_report[0] = now
                report(progress, t / (total_guess * T), f"t = {t:.3f} s")
        yd = f(t, y)
        if not np.all(np.isfinite(yd)) or not np.all(np.isfinite(y)):
            if explicit:
                # an explicit Runge–Kutta stage, not an accepted state: its step is rejected and shrunk
                # (scipy's error norm is nan → not < 1); accepted states are checked below
                return np.full_like(y, np.nan)
            raise DivergenceError(_divergence_message(model, t, y))
        return yd

    compiled = None
    if method == "auto":          # the compiled BDF when it runs this model, else LSODA (no Python BDF)
        method = "BDF" if _compilable(model) else "LSODA"
    if method == "scipy-BDF":
        method = "BDF"
    elif method == "BDF" and _compilable(model):
        compiled = _bdf.BdfState(y_init, 0.0, target_cycles * T, rtol, atol, _margs(model),
                                 _bdf.driver_array(model.driver), a, b, h_min=budget.min_step)
        if not compiled.ok:
            raise DivergenceError(_divergence_message(model, 0.0, y_init))
    explicit = method in ("RK45", "RK23", "DOP853")   # read by guarded() at call time
    t_end = [0.0]
    ts_all = [np.array([0.0])]
    ys_all = [y_init[None, :]]
    y = y_init.copy()
    done = 0
    eps: list[float] = []
    steady = False
    while True:
        chunk = target_cycles - done
        t0, t1 = done * T, (done + chunk) * T
        t_eval = t0 + T * np.arange(1, chunk * n + 1) / n
        t_eval[-1] = t1
        t_end[0] = t1
        if compiled is not None:
            Yc = _advance_compiled(model, compiled, t1, t_eval, progress, t_start, wall_time_s, total_guess * T,
                                   budget)
            sol_t = t_eval
        else:
            kw = {} if jac is None or method in ("RK45", "RK23", "DOP853") else {"jac": jac}
            Yc = _advance_scipy(model, guarded, method, t0, t1, y, t_eval, rtol, atol, kw, budget)
            sol_t = t_eval
        if not np.all(np.isfinite(Yc)):
            bad = int(np.argmax(~np.all(np.isfinite(Yc), axis=1)))
            raise DivergenceError(_divergence_message(model, float(sol_t[bad]), Yc[max(bad - 1, 0)]))
        _check_bounded(model, sol_t, Yc)
        ts_all.append(sol_t)
        ys_all.append(Yc)
        y = Yc[-1].copy()
        done += chunk
        Y = np.concatenate(ys_all)
        R = Y[:, :3 * nb].reshape(-1, nb, 3)
        eps = [steady_state_error(R[(k - 1) * n:k * n + 1], R[k * n:(k + 1) * n + 1], np.linspace(0, T, n + 1))
               for k in range(1, done)]
        tol = steady_tol_m
        if steady_ref_m is not None and steady_rel > 0 and done >= 1:
            d_ref = steady_state_error(steady_ref_m, R[(done - 1) * n:done * n + 1], np.linspace(0, T, n + 1))
            tol = max(steady_tol_m, steady_rel * d_ref)
        if cycles is not None:
            steady = bool(eps and eps[-1] < tol)
            break
        if eps and eps[-1] < tol:
            steady = True
            break
        if done + 2 > max_cycles:
            break
        target_cycles = done + 2
        total_guess = float(target_cycles)
        report(progress, done / max_cycles, f"cycle {done}: eps_ss = {1e3 * eps[-1]:.3f} mm")

    t = np.concatenate(ts_all)
    Y = np.concatenate(ys_all)
    # constraint errors, spring states and the driver at every sample, compiled (one call, not one a sample)
    dtab = _bdf.driver_values(model.driver, t)
    pe, ve, _worst, qa, qda = kernel.trajectory_checks(np.ascontiguousarray(Y), nb, model.cint, model.cdat,
                                                       model.nrows, model.sint, model.sR0, dtab)
    drv = dtab[:, 0].copy()
    phases = np.array([phase_times(model.driver, k * T, T) for k in range(done)])
    lay = model.layout
    mk = [m for m in lay.markers]
    traj = Trajectory(
        t_s=t, r_m=Y[:, :3 * nb].reshape(-1, nb, 3), p=Y[:, 3 * nb:7 * nb].reshape(-1, nb, 4),
        v_m_s=Y[:, 7 * nb:10 * nb].reshape(-1, nb, 3), wl_rad_s=Y[:, 10 * nb:].reshape(-1, nb, 3),
        link_mass_kg=model.mass.copy(), link_inertia_kg_m2=model.inertia.copy(), q_rad=qa,
        qd_rad_s=qda, driver_rad=drv, phase_times_s=phases,
        link_spar=np.array([L.spar for L in model.links]), link_s0_m=np.array([L.s0_m for L in model.links]),
        link_s1_m=np.array([L.s1_m for L in model.links]),
        link_cm_station_m=np.array([L.cm_station_m for L in model.links]), eps_ss_m=np.array(eps),
        constraint_error=pe, velocity_error=ve, frequency_hz=model.frequency_hz, half_span_m=lay.half_span_m,
        root_link=model.root_link, tip_link=model.tip_link, cycles_run=done, steady=steady,
        seconds=time.perf_counter() - t_start, dof=model.dof, n_links=model.n_links,
        max_constraint_error=float(np.max(pe)), max_velocity_error=float(np.max(ve)),
        link_names=tuple(L.name for L in model.links), spring_names=tuple(s.name for s in model.springs),
        spring_kinds=tuple(s.kind for s in model.springs), marker_labels=tuple(m[0] for m in mk),
        marker_stations_m=np.array([m[1] for m in mk], dtype=float))
    report(progress, 1.0, f"done: {done} cycles")
    return traj


def spring_energy(model: Model, traj: Trajectory) -> np.ndarray:
    """Elastic energy (nt,) J of all spring joints: ½ qᵀ K_s q (+ ½ (q−q_sc)ᵀ (Ka∘Ks) (q−q_sc) in contact).

    Exact potential for symmetric Ks and Ka∘Ks (uncoupled joints); coupled joints are
    not conservative by design (eq. 3.27) and have no potential.
    """
    q = traj.q_rad
    e = 0.5 * np.einsum("tsi,sij,tsj->t", q, model.sK, q)
    for s in range(len(model.springs)):
        ph = model.sphisc[s]
        if ph == 0.0:
            continue
        on = q[:, s, 0] / ph - 1.0 > 0
        d = q[:, s, :] - model.sqsc[s]
        e += np.where(on, 0.5 * np.einsum("ti,ij,tj->t", d, model.sKa[s], d), 0.0)
    return e


def _divergence_message(model: Model, t: float, y: np.ndarray) -> str:
    try:
        phi, dphi, ddphi = model.driver(t)
        P, V = kernel.constraint_residuals(np.nan_to_num(y), model.nb, model.cint, model.cdat, model.nrows,
                                           float(phi), float(dphi), float(ddphi))
        k = int(np.argmax(np.abs(P)))
        worst = f"worst constraint {model.row_names[k]!r} |Φ| = {abs(P[k]):.3g}"
    except Exception:  # noqa: BLE001 - diagnostics only
        worst = "constraints could not be evaluated"
    return f"DSNM state diverged (NaN/inf or unbounded) at t = {t:.6g} s; {worst}"


def _check_bounded(model: Model, t: np.ndarray, Y: np.ndarray) -> None:
    """Stop runs whose links leave a generous box around the wing (divergence)."""
    nb = model.nb
    R = Y[:, :3 * nb].reshape(-1, nb, 3)
    lim = 10.0 * max(model.layout.les_reach_m, model.layout.ds_reach_m, 0.1)
    ref = model.wing_root if model.body_clamped else R[:, :1, :] + model.wing_root
    bad = np.nonzero(np.max(np.abs(R - ref), axis=(1, 2)) > lim)[0]
    if len(bad):
        k = int(bad[0])
        raise DivergenceError(_divergence_message(model, float(t[k]), Y[k]))
