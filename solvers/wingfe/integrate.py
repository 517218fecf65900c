"""Static Newton solver and the generalised-α integrator with adaptive steps.

Time integration follows Arnold & Brüls (2007), the generalised-α method of
Chung & Hulbert (1993) written with equilibrium at the step points::

    q_{n+1} = q_n + h·v_n + h²(½ − β)·a_n + h²β·a_{n+1}
    v_{n+1} = v_n + h(1 − γ)·a_n + hγ·a_{n+1}
    (1 − αm)·a_{n+1} + αm·a_n = (1 − αf)·q̈_{n+1} + αf·q̈_n
    M·q̈_{n+1} + f(q_{n+1}, v_{n+1}) = 0          (free DOFs)

with αm = (2ρ∞ − 1)/(ρ∞ + 1), αf = ρ∞/(ρ∞ + 1), γ = ½ + αf − αm,
β = ¼(γ + ½)². ρ∞ = 1 is the trapezoidal rule (no numerical dissipation);
ρ∞ < 1 damps the unresolved high modes. Steps adapt by the local error
estimate h²|β − 1/6|·‖q̈_{n+1} − q̈_n‖ (Zienkiewicz & Xie) and are cut when
Newton fails — e.g. at the CCM contact switch, where the stiffness jumps.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.linalg as sla

from solvers.progress import Progress, report
from .model import Structure

__all__ = ["solve_static", "GenAlpha", "integrate", "StepHistory"]
_DEBUG = False


def solve_static(s: Structure, f_ext, n_load_steps: int = 10, tol: float = 1e-8,
                 max_iter: int = 50, q0: np.ndarray | None = None, t: float = 0.0) -> np.ndarray:
    """Equilibrium f(q) = λ·f_ext(q) for λ = 1/n … 1 (Newton, full tangent).

    f_ext: a vector or a callable q -> vector (for configuration-dependent moments).
    Prescribed DOFs take their values at time t. Returns q (ndof,).
    """
    q = np.zeros(s.ndof) if q0 is None else q0.copy()
    qp, _, _ = s.prescribed(t)
    q[s.presc] = qp[s.presc]
    v = np.zeros(s.ndof)
    fr = s.free
    fx = f_ext if callable(f_ext) else (lambda _q, F=np.asarray(f_ext, float): F)
    for k in range(1, n_load_steps + 1):
        lam = k / n_load_steps
        for it in range(max_iter):
            f, K, _ = s.forces(q, v, want_tangent=True)
            r = (f - lam * fx(q))[fr]
            scale = max(1.0, np.abs(lam * fx(q)).max())
            if np.abs(r).max() < tol * scale:
                break
            dq = np.linalg.solve(K[np.ix_(fr, fr)], -r)
            q[fr] += dq
        else:
            raise RuntimeError(f"static Newton did not converge at load factor {lam:.3g}")
    return q


@dataclass(frozen=True)
class GenAlpha:
    """Integrator settings. rho_inf: spectral radius at infinity (0–1);
    h_max_s, h_min_s: step bounds (s); atol_m, atol_rad: local error tolerances
    on translations (m) and rotations (rad); newton_tol: relative residual;
    tangent: "material" (Bᵀ·K_l·B from each residual evaluation, no geometric
    terms: cheap, linear convergence), "exact" (differenced, at the predicted
    and first corrected state of every step) or "reuse" (differenced, kept
    across steps until convergence slows)."""

    rho_inf: float = 0.8
    h_max_s: float = 1e-3
    h_min_s: float = 1e-7
    atol_m: float = 2e-5
    atol_rad: float = 2e-4
    newton_tol: float = 1e-8
    max_iter: int = 12
    adaptive: bool = True
    tangent: str = "material"
    rigid_predictor: bool = True

    @property
    def coeffs(self):
        r = self.rho_inf
        am = (2 * r - 1) / (r + 1)
        af = r / (r + 1)
        g = 0.5 + af - am
        b = 0.25 * (g + 0.5) ** 2
        return am, af, g, b


@dataclass
class StepHistory:
    """Accepted steps: t (n,), q, v, qdd (n, ndof); counters."""

    t: np.ndarray
    q: np.ndarray
    v: np.ndarray
    qdd: np.ndarray
    rejected: int
    newton_iterations: int
    tangents: int


def integrate(s: Structure, t_end: float, q0: np.ndarray | None = None, v0: np.ndarray | None = None,
              opts: GenAlpha = GenAlpha(), f_ext=None, progress: Progress | None = None,
              t0: float = 0.0) -> StepHistory:
    """Integrate M·q̈ + f(q, q̇) = f_ext from t0 to t_end; returns every accepted step.

    q0, v0 default to the rigid pose and velocity of the prescribed motion at t0
    (zero deformation). Modified Newton: the iteration matrix is reused across
    steps until convergence slows.
    """
    am, af, gam, bet = opts.coeffs
    fr = s.free
    M = s.M
    Mff = M[np.ix_(fr, fr)]
    fx = (lambda t: 0.0) if f_ext is None else f_ext

    def rigid(t):
        qp, vp, ap = s.prescribed(t)
        return qp, vp, ap

    qp, vp, ap = rigid(t0)
    q = qp.copy() if q0 is None else q0.copy()
    v = vp.copy() if v0 is None else v0.copy()
    if q0 is None and s.carried:
        # carry the free nodes with the rigid shoulder motion too
        q, v = _rigid_field(s, t0)
    q[s.presc] = qp[s.presc]
    v[s.presc] = vp[s.presc]
    f = s.forces(q, v) - fx(t0)
    qdd = ap.copy()
    qdd[fr] = np.linalg.solve(Mff, -(f + M @ qdd)[fr])  # qdd is zero on free DOFs here
    a = qdd.copy()
    t = t0
    T, Q, V, A = [t], [q.copy()], [v.copy()], [qdd.copy()]
    h = opts.h_max_s
    rejected = iters = tangents = 0
    lu = None
    lu_h = None
    bp = bet * (1 - af) / (1 - am)
    gp = gam * (1 - af) / (1 - am)
    fscale = max(1e-12, np.abs(s.f_grav).max(), np.abs(M @ qdd).max())
    span = t_end - t0
    rot_f = s.is_rot[fr]
    last_report = -1.0
    while t < t_end - 1e-14:
        h = min(h, t_end - t)
        tn = t + h
        qp, vp, ap = rigid(tn)
        qdd1 = qdd.copy()
        qdd1[s.presc] = ap[s.presc]
        ok = False

        def stage(x):
            a1 = (af * qdd + (1 - af) * x - am * a) / (1 - am)
            q1 = q + h * v + h * h * (0.5 - bet) * a + h * h * bet * a1
            v1 = v + h * (1 - gam) * a + h * gam * a1
            q1[s.presc] = qp[s.presc]
            v1[s.presc] = vp[s.presc]
            return q1, v1

        xpred = qdd1.copy()
        if s.carried and opts.rigid_predictor:
            qr = _rigid_transport(s, q, v, t, tn, h)
            a1p = (qr - q - h * v - h * h * (0.5 - bet) * a) / (h * h * bet)
            xpred[fr] = (((1 - am) * a1p + am * a - af * qdd) / (1 - af))[fr]
        for attempt in range(2):
            x = xpred.copy()
            q1, v1 = stage(x)
            material = opts.tangent == "material" and attempt == 0
            if not material and (lu is None or lu_h != h or opts.tangent == "exact" or attempt):
                _, K, C = s.forces(q1, v1, want_tangent=True)
                lu = sla.lu_factor((M + gp * h * C + bp * h * h * K)[np.ix_(fr, fr)])
                lu_h = h
                tangents += 1
            last = np.inf
            dq_small = False
            for it in range(opts.max_iter):
                q1, v1 = stage(x)
                if material:
                    f1, K, C = s.forces(q1, v1, want_tangent="material")
                else:
                    f1 = s.forces(q1, v1)
                r = (M @ x + f1 - fx(tn))[fr]
                iters += 1
                rn = np.abs(r).max()
                if _DEBUG:
                    print(it, rn, opts.newton_tol * fscale)
                if not np.isfinite(rn):
                    break
                if rn < opts.newton_tol * fscale or (it > 0 and dq_small):
                    ok = True
                    break
                if it > 2 and rn > 0.5 * last:
                    break  # slow: refresh the tangent
                if material:
                    lu = sla.lu_factor((M + gp * h * C + bp * h * h * K)[np.ix_(fr, fr)])
                    lu_h = None
                elif attempt == 1 or (it == 1 and opts.tangent == "exact"):
                    # the predictor's error makes a spurious axial force (EA is large) and with
                    # it a spurious geometric stiffness: refresh once at the corrected state
                    _, K, C = s.forces(q1, v1, want_tangent=True)
                    lu = sla.lu_factor((M + gp * h * C + bp * h * h * K)[np.ix_(fr, fr)])
                    tangents += 1
                last = rn
                dx = sla.lu_solve(lu, r)
                x[fr] -= dx
                dqc = np.abs(bp * h * h * dx)
                # converged also when the correction is negligible (residual at its noise floor)
                dq_small = (dqc[~rot_f].max(initial=0) < 100 * opts.newton_tol * opts.atol_m
                            and dqc[rot_f].max(initial=0) < 100 * opts.newton_tol * opts.atol_rad)
            if ok:
                break
            lu = None  # retry once with a fresh exact tangent at this step
        if not ok:
            if _DEBUG:
                print("newton fail", t, h)
            rejected += 1
            lu = None
            h *= 0.25
            if h < opts.h_min_s:
                raise RuntimeError(f"wing FE: step size fell below {opts.h_min_s:g} s at t = {t:.6g} s")
            continue
        err = 0.0
        if opts.adaptive:
            e = h * h * abs(bet - 1.0 / 6.0) * (x - qdd)[fr]
            rot = s.is_rot[fr]
            err = max(np.abs(e[~rot]).max(initial=0) / opts.atol_m, np.abs(e[rot]).max(initial=0) / opts.atol_rad)
            if err > 1.0 and h > opts.h_min_s * 4:
                if _DEBUG:
                    print("error reject", t, h, err)
                rejected += 1
                h *= max(0.2, 0.9 * err ** (-1 / 3))
                lu = None
                continue
        a = (af * qdd + (1 - af) * x - am * a) / (1 - am)
        q, v, qdd, t = q1, v1, x, tn
        T.append(t); Q.append(q.copy()); V.append(v.copy()); A.append(qdd.copy())
        if opts.adaptive:
            grow = 2.0 if err == 0 else min(2.0, max(1.0, 0.9 * err ** (-1 / 3)))
            hn = min(opts.h_max_s, h * grow)
            if hn > 1.2 * h or hn < h:
                h = hn
                lu = None
        frac = (t - t0) / span
        if frac - last_report >= 0.005 or t >= t_end - 1e-14:  # throttled: ≤ 200 calls per run
            report(progress, frac, f"t = {t:.4f} s")
            last_report = frac
    return StepHistory(np.array(T), np.array(Q), np.array(V), np.array(A), rejected, iters, tangents)


def _rigid_transport(s: Structure, q, v, t0: float, t1: float, h: float) -> np.ndarray:
    """Predictor: the state at t0 advanced by its velocity relative to the shoulder's
    rigid rotation, then carried by that rotation to t1 (no spurious axial strain)."""
    from .rotation import expm, logm
    p0, pd0, _ = s.driver(t0)
    p1, _, _ = s.driver(t1)
    ax = s.axis
    dR = expm((p1 - p0) * ax)
    w = pd0 * ax
    out = q.copy()
    X = s.X
    tr = s.dof[:, :3]
    rt = s.dof[:, 3:]
    r = X + q[tr] - s.pivot
    vrel = v[tr] - np.cross(w, r)
    out[tr] = s.pivot + (r + h * vrel) @ dR.T - X
    psi = q[rt] + h * (v[rt] - w)
    out[rt] = logm(dR[None] @ expm(psi))
    if s.grounded:  # nodes the shoulder does not carry (the DS): plain extrapolation
        g = np.array(sorted(s.grounded), int)
        gi = np.concatenate([tr[g].ravel(), rt[g].ravel()])
        out[gi] = q[gi] + h * v[gi]
    return out


def _rigid_field(s: Structure, t: float):
    """Every node carried rigidly by the shoulder at time t: (q, v)."""
    phi, phid, _ = s.driver(t)
    from .rotation import expm
    R = expm(phi * s.axis)
    q = np.zeros(s.ndof)
    v = np.zeros(s.ndof)
    w = phid * s.axis
    for i in range(len(s.X)):
        r0 = s.X[i] - s.pivot
        r = R @ r0
        q[s.dof[i, :3]] = r - r0
        v[s.dof[i, :3]] = np.cross(w, r)
        q[s.dof[i, 3:]] = phi * s.axis
        v[s.dof[i, 3:]] = w
    for i in s.clamped:
        q[s.dof[i]] = 0.0
        v[s.dof[i]] = 0.0
    for i in s.grounded:
        q[s.dof[i]] = 0.0
        v[s.dof[i]] = 0.0
    if s.initial_hook is not None:
        q, v = s.initial_hook(q, v, t)
    return q, v
