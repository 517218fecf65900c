"""Compiled variable-order BDF integrator for the DSNM (numba port of scipy's ``BDF``).

The algorithm of :class:`scipy.integrate.BDF` (variable order 1–5 NDF/BDF
with quasi-constant step size, Shampine & Reichelt 1997 — the ode15s
analogue the dissertation used, §3.4): the same error estimate, order and
step selection, simplified Newton iteration, Jacobian refresh on Newton
failure and dense output. Two changes, both from CVODE: the LU of I − c·J is
kept while c changes by less than 10 % (Newton update scaled by
2/(1 + c/c_LU)), and a failed Newton iteration is first retried with a fresh
LU at the exact c before the (expensive) Jacobian is recomputed. On
Configuration 1 this halves the CPU time at equal accuracy (benchmarks/dsnm.py).
What also differs is where it runs: the whole step loop, the model
right-hand side (:func:`kernel.rhs`), the compiled finite-difference Jacobian
(:func:`kernel.fd_jacobian`) and the LU factorisation (LAPACK getrf through
numba) stay in machine code, with no Python call per RHS evaluation. Used by
:func:`solvers.dsnm.simulate` (method "BDF") when the driver is the layout's
sinusoid (:class:`geometry.wing.Driver`) or a Fourier series (a recording's
driver, :class:`solvers.kinematics.cycles.FourierSeries`), both compiled
(:func:`driver_array`), and every load term has its compiled form
(:mod:`solvers.dsnm.terms`); otherwise scipy's BDF runs the same model
(method "scipy-BDF" forces it).

State between calls (so a run can pause for wall-time checks and progress
reports, and resume exactly): ``st = [t, h_abs, order, n_equal_steps,
lu_valid, nfev, njev, nlu, nsteps, c of the LU, consecutive steps below h_min]``, the difference array ``D``, the
Jacobian ``J`` and the LU factors.
"""
from __future__ import annotations

import math
import os

import numpy as np
from numba import njit
from numba.core.extending import overload
from numba.np.linalg import F_INT_nptype, _LAPACK, _dummy_liveness_func, ensure_lapack, get_blas_kind

from . import kernel

__all__ = ["BdfState", "bdf_init", "bdf_advance", "driver_array"]

MAX_ORDER = 5
NEWTON_MAXITER = 4
MIN_FACTOR = 0.2
MAX_FACTOR = 10.0
#: keep the LU of I − c·J while c = h/α_k changes by less than this fraction (CVODE keeps it up
#: to 0.3; at 0.3 the Fig. 3.8 benchtop's velocity-constraint error at rtol 1e-5 rose from 0.89e-4
#: to 1.19e-4, at 0.1 it did not); scipy refactors at every step-size change. The Newton update is
#: scaled by 2/(1 + c/c_LU) (CVODE's correction) and a failed iteration first refactors with the exact c.
LU_C_CHANGE = 0.1
#: a run stalls (status 4) after this many consecutive steps shorter than h_min: integrators take
#: single tiny steps and recover (LSODA at a method switch, any at a contact onset)
MIN_STEP_RUN = 50
EPS = np.finfo(float).eps
#: a Newton correction that does not contract (rate ≥ 1) but whose norm (error-test units,
#: atol + rtol·|y|) is below NEWTON_FLOOR is rounding, not divergence: the iteration is taken as
#: converged (CVODE's test del·min(1, rate) ≤ 0.1·(error bound); ode15s accepts 0.05). Contracting
#: iterations keep scipy's tighter min(0.03, √rtol), so neighbouring parameter values still differ
#: smoothly. scipy's rule alone failed such iterations and halved the step: a static run at rtol 1e-9,
#: atol 1e-11 (velocities at rest, scale 1e-11, rounding of the constrained accelerations far above
#: that) did so at every step down to 10⁻¹² s, where it stalled.
NEWTON_FLOOR = 0.03

# scipy's NDF coefficients
_KAPPA = np.array([0.0, -0.1850, -1.0 / 9.0, -0.0823, -0.0415, 0.0])
_GAMMA = np.hstack((0.0, np.cumsum(1.0 / np.arange(1, MAX_ORDER + 1))))
_ALPHA = (1.0 - _KAPPA) * _GAMMA
_ERRC = _KAPPA * _GAMMA + 1.0 / np.arange(1, MAX_ORDER + 2)


def _getrf(a, ipiv):  # pragma: no cover - replaced by the overload in compiled code
    raise NotImplementedError


@overload(_getrf)
def _getrf_ol(a, ipiv):
    """LU factorisation in place of a Fortran-ordered square matrix (LAPACK xgetrf)."""
    ensure_lapack()
    xgetrf = _LAPACK().numba_xxgetrf(a.dtype)
    kind = ord(get_blas_kind(a.dtype, "getrf"))

    def impl(a, ipiv):
        n = a.shape[0]
        r = xgetrf(kind, n, n, a.ctypes, n, ipiv.ctypes)
        _dummy_liveness_func([a.size, ipiv.size])
        return r

    return impl


@njit(cache=True)
def _lu_solve(a, ipiv, b):
    """Solve A x = b with the getrf factors of a Fortran-ordered A (row swaps, L, then U)."""
    n = b.shape[0]
    x = b.copy()
    for i in range(n):
        p = ipiv[i] - 1
        if p != i:
            tmp = x[i]
            x[i] = x[p]
            x[p] = tmp
    for j in range(n):
        xj = x[j]
        if xj != 0.0:
            for i in range(j + 1, n):
                x[i] -= a[i, j] * xj
    for j in range(n - 1, -1, -1):
        x[j] /= a[j, j]
        xj = x[j]
        if xj != 0.0:
            for i in range(j):
                x[i] -= a[i, j] * xj
    return x


@njit(cache=True)
def _norm(x):
    return math.sqrt(np.sum(x * x) / x.shape[0])


@njit(cache=True)
def _compute_R(order, factor):
    M = np.zeros((order + 1, order + 1))
    for i in range(1, order + 1):
        for j in range(1, order + 1):
            M[i, j] = (i - 1 - factor * j) / i
    for j in range(order + 1):
        M[0, j] = 1.0
    for i in range(1, order + 1):
        for j in range(order + 1):
            M[i, j] *= M[i - 1, j]
    return M


@njit(cache=True)
def _change_D(D, order, factor):
    RU = _compute_R(order, factor) @ _compute_R(order, 1.0)
    Dn = RU.T @ D[:order + 1]
    D[:order + 1] = Dn


@njit(cache=True)
def _drv(t, drv):
    """The driver φDr(t), φ̇Dr, φ̈Dr (rad, rad/s, rad/s²) from its array (:func:`driver_array`):

    * drv[0] = 0, sinusoid (geometry.wing.Driver): drv[1:5] = (amplitude, ω, phase0, centre),
      φ = centre − amplitude · sin(ωt + phase0);
    * drv[0] = 1, Fourier series (solvers.kinematics.cycles.FourierSeries): drv[1] = ω = 2π f0,
      drv[2] = t0, drv[3] = K, then a_0 … a_K and b_0 … b_K:
      φ = a_0 + Σ_k a_k cos(kω(t − t0)) + b_k sin(kω(t − t0)) (the same sums as ``FourierSeries.triple``).
    """
    if drv[0] == 0.0:
        s = math.sin(drv[2] * t + drv[3])
        c = math.cos(drv[2] * t + drv[3])
        return drv[4] - drv[1] * s, -drv[1] * drv[2] * c, drv[1] * drv[2] * drv[2] * s
    w = drv[1]
    x = w * (t - drv[2])
    K = int(drv[3])
    phi = drv[4]
    d1 = 0.0
    d2 = 0.0
    for k in range(1, K + 1):
        wk = w * k
        c = math.cos(k * x)
        s = math.sin(k * x)
        ak = drv[4 + k]
        bk = drv[5 + K + k]
        phi += ak * c + bk * s
        d1 += wk * (bk * c - ak * s)
        d2 -= wk * wk * (ak * c + bk * s)
    return phi, d1, d2


def driver_array(driver) -> np.ndarray | None:
    """The compiled form of a DSNM driver (see :func:`_drv`), or None when the driver is an arbitrary
    callable: a :class:`geometry.wing.Driver`, a :class:`~solvers.kinematics.cycles.FourierSeries`
    or its ``as_driver()`` (the bound ``triple``)."""
    from geometry.wing import Driver
    from solvers.kinematics.cycles import FourierSeries

    if type(driver) is Driver:
        return np.array([0.0, driver.amplitude_rad, 2 * math.pi * driver.frequency_hz, driver.phase0_rad,
                         driver.center_rad])
    fs = getattr(driver, "__self__", None)
    if isinstance(fs, FourierSeries) and getattr(driver, "__func__", None) is FourierSeries.triple:
        driver = fs
    if isinstance(driver, FourierSeries):
        a = np.asarray(driver.a, float).reshape(-1)
        b = np.asarray(driver.b, float).reshape(-1)
        if a.shape != b.shape or a.size < 1:
            return None
        K = a.size - 1
        return np.concatenate([[1.0, 2 * math.pi * float(driver.frequency_hz), float(driver.t0_s), float(K)], a, b])
    return None


@njit(cache=True)
def _f(t, y, margs, drv, alpha, beta):
    phi, dphi, ddphi = _drv(t, drv)
    return kernel.rhs(t, y, *margs, phi, dphi, ddphi, alpha, beta)


@njit(cache=True)
def _jac(t, y, f0, margs, drv, alpha, beta):
    phi, dphi, ddphi = _drv(t, drv)
    return kernel.fd_jacobian(t, y, f0, *margs, phi, dphi, ddphi, alpha, beta)


@njit(cache=True)
def _finite(x):
    for k in range(x.shape[0]):
        if not np.isfinite(x[k]):
            return False
    return True


@njit(cache=True)
def _factor(LU, J, c, ipiv):
    n = J.shape[0]
    for j in range(n):
        for i in range(n):
            LU[i, j] = -c * J[i, j]
        LU[j, j] += 1.0
    return _getrf(LU, ipiv)


@njit(cache=True)
def bdf_init(t0, y0, t_bound, rtol, atol, D, J, st, margs, drv, alpha, beta):
    """Initial step (scipy's ``select_initial_step``), D and J; returns False if f(t0, y0) is not finite."""
    f0 = _f(t0, y0, margs, drv, alpha, beta)
    if not _finite(f0) or not _finite(y0):
        return False
    scale = atol + np.abs(y0) * rtol
    d0 = _norm(y0 / scale)
    d1 = _norm(f0 / scale)
    h0 = 1e-6 if (d0 < 1e-5 or d1 < 1e-5) else 0.01 * d0 / d1
    h0 = min(h0, abs(t_bound - t0))
    f1 = _f(t0 + h0, y0 + h0 * f0, margs, drv, alpha, beta)
    d2 = _norm((f1 - f0) / scale) / h0
    if d1 <= 1e-15 and d2 <= 1e-15:
        h1 = max(1e-6, h0 * 1e-3)
    else:
        h1 = (0.01 / max(d1, d2)) ** 0.5
    h_abs = min(100 * h0, h1, abs(t_bound - t0))
    D[:, :] = 0.0
    D[0] = y0
    D[1] = f0 * h_abs
    J[:, :] = _jac(t0, y0, f0, margs, drv, alpha, beta)
    st[0] = t0
    st[1] = h_abs
    st[2] = 1.0
    st[3] = 0.0
    st[4] = 0.0
    st[5] = 2.0
    st[6] = 1.0
    st[7] = 0.0
    st[8] = 0.0
    st[9] = 1.0
    return True


@njit(cache=True)
def bdf_advance(st, D, J, LU, ipiv, t_bound, rtol, atol, t_eval, k_eval, Y_out, max_steps, y_bad,
                margs, drv, alpha, beta, lu_keep=LU_C_CHANGE, h_min=0.0):
    """Take up to ``max_steps`` BDF steps toward ``t_bound``, writing the dense output at
    ``t_eval[k_eval:]`` into ``Y_out``. Returns (status, k_eval): 0 reached t_bound, 1 paused,
    2 step size too small (10 ulp of t), 3 non-finite state or right-hand side (its t in st[0], y in
    y_bad), 4 more than MIN_STEP_RUN steps in a row shorter than ``h_min`` (s; the cost bound of a
    stalling run; the last step's size in st[1])."""
    n = D.shape[1]
    gamma = np.empty(MAX_ORDER + 1)
    alpha_c = np.empty(MAX_ORDER + 1)
    errc = np.empty(MAX_ORDER + 2)
    kap = (0.0, -0.1850, -1.0 / 9.0, -0.0823, -0.0415, 0.0)
    gamma[0] = 0.0
    for k in range(1, MAX_ORDER + 1):
        gamma[k] = gamma[k - 1] + 1.0 / k
    for k in range(MAX_ORDER + 1):
        alpha_c[k] = (1.0 - kap[k]) * gamma[k]
        errc[k] = kap[k] * gamma[k] + 1.0 / (k + 1)
    errc[MAX_ORDER + 1] = 1.0 / (MAX_ORDER + 2)
    newton_tol = max(10 * EPS / rtol, min(0.03, rtol ** 0.5))
    for _ in range(max_steps):
        t = st[0]
        if t >= t_bound:
            return 0, k_eval
        order = int(st[2])
        h_abs = st[1]
        min_step = 10 * abs(np.nextafter(t, np.inf) - t)
        if h_abs < min_step:
            _change_D(D, order, min_step / h_abs)
            h_abs = min_step
            st[3] = 0.0
        lu_valid = st[4] != 0.0
        current_jac = False
        accepted = False
        n_iter = 0
        t_new = t
        y_new = D[0].copy()
        d = np.zeros(n)
        error_norm = 0.0
        safety = 0.0
        scale = np.empty(n)
        while not accepted:
            if h_abs < min_step:
                return 2, k_eval
            t_new = t + h_abs
            if t_new - t_bound > 0:
                t_new = t_bound
                _change_D(D, order, abs(t_new - t) / h_abs)
                st[3] = 0.0
            h = t_new - t
            h_abs = abs(h)
            y_predict = np.zeros(n)
            for i in range(order + 1):
                y_predict += D[i]
            scale = atol + rtol * np.abs(y_predict)
            psi = np.zeros(n)
            for i in range(1, order + 1):
                psi += D[i] * gamma[i]
            psi /= alpha_c[order]
            converged = False
            c = h / alpha_c[order]
            while not converged:
                if not lu_valid or abs(c / st[9] - 1.0) > lu_keep:
                    _factor(LU, J, c, ipiv)
                    st[7] += 1
                    st[9] = c
                    lu_valid = True
                cscale = 2.0 / (1.0 + c / st[9])
                # simplified Newton iteration (scipy solve_bdf_system)
                dd = np.zeros(n)
                y = y_predict.copy()
                dy_norm_old = -1.0
                converged = False
                k = 0
                for k in range(NEWTON_MAXITER):
                    f = _f(t_new, y, margs, drv, alpha, beta)
                    st[5] += 1
                    if not _finite(f) or not _finite(y):
                        st[0] = t_new
                        y_bad[:] = y
                        return 3, k_eval
                    dy = _lu_solve(LU, ipiv, c * f - psi - dd)
                    if cscale != 1.0:
                        dy *= cscale
                    dy_norm = _norm(dy / scale)
                    rate = -1.0 if dy_norm_old < 0 else dy_norm / dy_norm_old
                    if rate >= 1 and dy_norm < max(NEWTON_FLOOR, newton_tol):
                        # corrections at the rounding floor do not contract: the iterate is as good as
                        # the right-hand side's rounding allows (CVODE's test, del·min(1, rate) ≤ tol)
                        y += dy
                        dd += dy
                        converged = True
                        break
                    if rate >= 0 and (rate >= 1 or rate ** (NEWTON_MAXITER - k) / (1 - rate) * dy_norm > newton_tol):
                        break
                    y += dy
                    dd += dy
                    if dy_norm == 0 or (rate >= 0 and rate / (1 - rate) * dy_norm < newton_tol):
                        converged = True
                        break
                    dy_norm_old = dy_norm
                n_iter = k + 1
                if not converged:
                    if c != st[9]:
                        lu_valid = False      # first refactor with the exact c (cheap), then refresh J
                        continue
                    if current_jac:
                        break
                    f0 = _f(t_new, y_predict, margs, drv, alpha, beta)
                    J[:, :] = _jac(t_new, y_predict, f0, margs, drv, alpha, beta)
                    st[5] += 1
                    st[6] += 1
                    lu_valid = False
                    current_jac = True
                else:
                    y_new = y
                    d = dd
            if not converged:
                h_abs *= 0.5
                _change_D(D, order, 0.5)
                st[3] = 0.0
                continue
            safety = 0.9 * (2 * NEWTON_MAXITER + 1) / (2 * NEWTON_MAXITER + n_iter)
            scale = atol + rtol * np.abs(y_new)
            error_norm = _norm(errc[order] * d / scale)
            if error_norm > 1:
                factor = max(MIN_FACTOR, safety * error_norm ** (-1.0 / (order + 1)))
                h_abs *= factor
                _change_D(D, order, factor)
                st[3] = 0.0
            else:
                accepted = True
        st[3] += 1
        st[8] += 1
        t_old = t
        st[0] = t_new
        # cost bound: a run that keeps taking steps below h_min (MIN_STEP_RUN in a row) is stalled
        if t_new - t < h_min:
            st[10] += 1
        else:
            st[10] = 0.0
        st[1] = h_abs
        D[order + 2] = d - D[order + 1]
        D[order + 1] = d
        for i in range(order, -1, -1):
            D[i] += D[i + 1]
        if st[3] >= order + 1:
            em = errc[order - 1] * D[order] / scale
            ep = errc[order + 1] * D[order + 2] / scale
            e_m = _norm(em) if order > 1 else np.inf
            e_p = _norm(ep) if order < MAX_ORDER else np.inf
            best = -1.0
            delta = 0
            for q, en in enumerate((e_m, error_norm, e_p)):
                fq = np.inf if en == 0.0 else en ** (-1.0 / (order + q))
                if fq > best:
                    best = fq
                    delta = q - 1
            order += delta
            st[2] = order
            factor = min(MAX_FACTOR, safety * best)
            st[1] = h_abs * factor
            _change_D(D, order, factor)
            st[3] = 0.0
        st[4] = 1.0 if lu_valid else 0.0
        if st[10] > MIN_STEP_RUN:
            st[1] = t_new - t_old
            return 4, k_eval
        # dense output on (t_old, t_new] (scipy BdfDenseOutput with the post-step state)
        hh = st[1]
        while k_eval < t_eval.shape[0] and t_eval[k_eval] <= t_new:
            te = t_eval[k_eval]
            if te > t_old or (te == t_old and k_eval == 0):
                p = 1.0
                for i in range(n):
                    Y_out[k_eval, i] = D[0, i]
                for j in range(order):
                    p *= (te - (t_new - hh * j)) / (hh * (1 + j))
                    for i in range(n):
                        Y_out[k_eval, i] += D[j + 1, i] * p
            k_eval += 1
    return 1, k_eval


class BdfState:
    """Persistent state of a compiled BDF run of one model (see module docstring)."""

    def __init__(self, y0: np.ndarray, t0: float, t_bound: float, rtol: float, atol: float, margs: tuple,
                 drv, alpha: float, beta: float, h_min: float = 0.0):
        n = y0.shape[0]
        self.n = n
        self.D = np.zeros((MAX_ORDER + 3, n))
        self.J = np.zeros((n, n))
        self.LU = np.asfortranarray(np.zeros((n, n)))
        self.ipiv = np.zeros(n, dtype=F_INT_nptype)
        self.st = np.zeros(11)
        self.y_bad = np.zeros(n)
        self.rtol, self.atol = float(rtol), float(atol)
        self.lu_keep = LU_C_CHANGE
        self.margs, self.alpha, self.beta = margs, float(alpha), float(beta)
        self.drv = np.ascontiguousarray(drv, dtype=float)      # driver_array(); a 4-tuple = sinusoid
        if self.drv.shape == (4,):
            self.drv = np.r_[0.0, self.drv]
        self.h_min = float(h_min)
        self.ok = bdf_init(float(t0), np.ascontiguousarray(y0, dtype=float), float(t_bound), self.rtol, self.atol,
                           self.D, self.J, self.st, margs, self.drv, self.alpha, self.beta)

    @property
    def t(self) -> float:
        return float(self.st[0])

    @property
    def y(self) -> np.ndarray:
        return self.D[0].copy()

    def advance(self, t_bound: float, t_eval: np.ndarray, k_eval: int, Y_out: np.ndarray, max_steps: int):
        return bdf_advance(self.st, self.D, self.J, self.LU, self.ipiv, float(t_bound), self.rtol, self.atol,
                           t_eval, int(k_eval), Y_out, int(max_steps), self.y_bad, self.margs, self.drv,
                           self.alpha, self.beta, self.lu_keep, self.h_min)

    @property
    def stats(self) -> dict:
        return {"nfev": int(self.st[5]), "njev": int(self.st[6]), "nlu": int(self.st[7]), "nsteps": int(self.st[8])}


@njit(cache=True)
def driver_table(ts, drv):
    """(φDr, φ̇Dr, φ̈Dr) (len(ts), 3) at every time of ``ts`` from the driver's array (:func:`_drv`)."""
    out = np.empty((ts.shape[0], 3))
    for k in range(ts.shape[0]):
        a, b, c = _drv(ts[k], drv)
        out[k, 0] = a
        out[k, 1] = b
        out[k, 2] = c
    return out


def driver_values(driver, ts: np.ndarray) -> np.ndarray:
    """(φDr, φ̇Dr, φ̈Dr) (len(ts), 3) of any DSNM driver at times ``ts`` [s]: compiled for the drivers
    :func:`driver_array` knows, one Python call per time otherwise."""
    ts = np.ascontiguousarray(ts, dtype=float).reshape(-1)
    arr = driver_array(driver)
    if arr is not None:
        return driver_table(ts, arr)
    return np.array([[float(x) for x in driver(t)] for t in ts]).reshape(-1, 3)


# ------------------------------------------------------------------ numba cache of this module
def _drop_stale_cache() -> None:
    """numba's on-disk cache of a function is valid while that function's own file is unchanged (its
    stamp): this module's compiled functions inline :mod:`.kernel`'s, so after kernel.py changes (an update
    of the package, a developer's edit) they would load machine code built from the old kernel — wrong
    loads without an error, or a crash such as "NRT_adapt_ndarray_to_python: descr is NULL" (session 11,
    after the distributed-force coefficients went from 9 to 21 columns). The digest of kernel.py is kept
    beside this module's cache entries; when it differs, those entries are removed (numba compiles them
    again, once) before any of them is loaded. Nothing happens where the cache folder cannot be written."""
    import hashlib
    from pathlib import Path

    try:
        folder = Path(_f._cache._cache_path)
        digest = hashlib.sha256(Path(kernel.__file__).read_bytes()).hexdigest()
    except (AttributeError, OSError):
        return
    marker = folder / "bdf.kernel-digest"
    try:
        if marker.read_text().strip() == digest:
            return
    except OSError:
        pass
    for p in folder.glob("bdf.*.nb[ic]"):
        try:
            p.unlink()
        except OSError:
            pass
    try:
        folder.mkdir(parents=True, exist_ok=True)
        tmp = marker.with_name(f"{marker.name}.{os.getpid()}.tmp")
        tmp.write_text(digest)
        os.replace(tmp, marker)
    except OSError:
        pass


_drop_stale_cache()
