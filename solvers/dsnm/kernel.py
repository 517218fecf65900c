"""Compiled right-hand side of the DSNM equations of motion (eq. 3.30), numba.

State (eq. 3.1) for ``nb`` moving links: ``y = [r (3nb), p (4nb), ṙ (3nb), ω′ (3nb)]``
— inertial CM positions (m), Euler parameters (e0, e1, e2, e3), inertial CM
velocities (m/s) and body-frame angular velocities (rad/s). Link index −1 is the
ground (the clamped body frame = inertial frame).

Constraint rows (type codes in ``cint[:, 0]``; link indices in ``cint[:, 1:3]``;
body-fixed vectors in ``cdat``):

* 0 spherical, 3 rows: ``r_i + A_i s_i′ − r_j − A_j s_j′ = 0``; cdat[0:3] s_i′, cdat[3:6] s_j′.
* 1 dot-1, 1 row: ``(A_i a_i′)·(A_j a_j′) = 0``; cdat[0:3] a_i′, cdat[3:6] a_j′.
* 2 dot-2, 1 row: ``(A_i a_i′)·(r_j + A_j s_j′ − r_i − A_i s_i′) = 0``; cdat[0:3] a_i′, [3:6] s_i′, [6:9] s_j′.
* 3 driver, 1 row: dot-1 with the time-varying vector ``c′(t) = cos φDr·h′ − sin φDr·g′`` on
  link i (g′ = cdat[6:9], h′ = cdat[9:12]) against a_j′ = cdat[3:6]: equals sin(φ − φDr).
* 4 coordinate, 1 row: ``e·(r_i + A_i s_i′) − c = 0`` (e = cdat[0:3], s_i′ = cdat[3:6], c = cdat[6]).

Accelerations come from the Newton–Euler equations with the multipliers
eliminated by a Schur complement (equivalent to solving eq. 3.30) and the
Baumgarte-stabilised acceleration constraint of eq. 3.21:
``Φ̈ = γ − 2α Φ̇ − β² Φ``.

Joint springs (CJ of eq. 3.26–3.29 and 3R joints of eq. 3.28) act on the joint
angles q of eq. 3.25 of the outer link relative to the inner link; the
resistive generalised torque T_q is mapped to a physical torque by the angle
Jacobian Q (q̇ = Q ω_rel): τ = −Qᵀ T_q on the outer link (reaction on the
inner). For small angles Q = I, the dissertation's direct mapping; for any
angle a symmetric spring is conservative (docs/decisions.md).
"""
from __future__ import annotations

import numpy as np
from numba import njit

__all__ = ["rhs", "constraint_residuals", "rot", "joint_angles_jac"]


@njit(cache=True, fastmath=False)
def rot(e0, e1, e2, e3):
    """Rotation matrix A (local → inertial) from (normalised) Euler parameters."""
    n = np.sqrt(e0 * e0 + e1 * e1 + e2 * e2 + e3 * e3)
    e0 /= n
    e1 /= n
    e2 /= n
    e3 /= n
    A = np.empty((3, 3))
    A[0, 0] = e0 * e0 + e1 * e1 - e2 * e2 - e3 * e3
    A[0, 1] = 2 * (e1 * e2 - e0 * e3)
    A[0, 2] = 2 * (e1 * e3 + e0 * e2)
    A[1, 0] = 2 * (e1 * e2 + e0 * e3)
    A[1, 1] = e0 * e0 - e1 * e1 + e2 * e2 - e3 * e3
    A[1, 2] = 2 * (e2 * e3 - e0 * e1)
    A[2, 0] = 2 * (e1 * e3 - e0 * e2)
    A[2, 1] = 2 * (e2 * e3 + e0 * e1)
    A[2, 2] = e0 * e0 - e1 * e1 - e2 * e2 + e3 * e3
    return A


@njit(cache=True)
def _cross(a, b):
    c = np.empty(3)
    c[0] = a[1] * b[2] - a[2] * b[1]
    c[1] = a[2] * b[0] - a[0] * b[2]
    c[2] = a[0] * b[1] - a[1] * b[0]
    return c


@njit(cache=True)
def _dot(a, b):
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]


@njit(cache=True)
def joint_angles_jac(R):
    """Joint angles q = (φ, θ, ψ) of eq. 3.25 from the relative rotation R, and Q = ∂q/∂δ.

    φ = atan2(g_z, g_y), θ = atan2(−f_z, f_x), ψ = atan2(−g_x, g_y) with f, g the
    first two columns of R; q̇ = Q ω_rel for ω_rel in the inner frame.
    """
    fx, fy, fz = R[0, 0], R[1, 0], R[2, 0]
    gx, gy, gz = R[0, 1], R[1, 1], R[2, 1]
    q = np.empty(3)
    q[0] = np.arctan2(gz, gy)
    q[1] = np.arctan2(-fz, fx)
    q[2] = np.arctan2(-gx, gy)
    d1 = gy * gy + gz * gz
    d2 = fx * fx + fz * fz
    d3 = gx * gx + gy * gy
    Q = np.empty((3, 3))
    Q[0, 0] = 1.0
    Q[0, 1] = -gx * gy / d1
    Q[0, 2] = -gx * gz / d1
    Q[1, 0] = -fx * fy / d2
    Q[1, 1] = 1.0
    Q[1, 2] = -fy * fz / d2
    Q[2, 0] = -gx * gz / d3
    Q[2, 1] = -gy * gz / d3
    Q[2, 2] = 1.0
    return q, Q


@njit(cache=True)
def _kin(y, nb):
    """Unpack positions, rotation matrices, velocities, inertial angular velocities."""
    r = np.empty((nb, 3))
    A = np.empty((nb, 3, 3))
    v = np.empty((nb, 3))
    wl = np.empty((nb, 3))
    w = np.empty((nb, 3))
    o_p = 3 * nb
    o_v = 7 * nb
    o_w = 10 * nb
    for i in range(nb):
        for k in range(3):
            r[i, k] = y[3 * i + k]
            v[i, k] = y[o_v + 3 * i + k]
            wl[i, k] = y[o_w + 3 * i + k]
        A[i] = rot(y[o_p + 4 * i], y[o_p + 4 * i + 1], y[o_p + 4 * i + 2], y[o_p + 4 * i + 3])
        for k in range(3):
            w[i, k] = A[i, k, 0] * wl[i, 0] + A[i, k, 1] * wl[i, 1] + A[i, k, 2] * wl[i, 2]
    return r, A, v, wl, w


@njit(cache=True)
def _link(i, r, A, v, w):
    if i < 0:
        return np.zeros(3), np.eye(3), np.zeros(3), np.zeros(3)
    return r[i].copy(), A[i].copy(), v[i].copy(), w[i].copy()


@njit(cache=True)
def _put(C, row, i, coef_r, coef_w, A):
    """C[row, link i] += [coef_rᵀ, (coef_w)ᵀ A_i] (ω̇′ columns)."""
    if i < 0:
        return
    for k in range(3):
        C[row, 6 * i + k] += coef_r[k]
    for k in range(3):
        C[row, 6 * i + 3 + k] += coef_w[0] * A[i, 0, k] + coef_w[1] * A[i, 1, k] + coef_w[2] * A[i, 2, k]


@njit(cache=True)
def _constraints(y, nb, cint, cdat, nrows, phi_dr, dphi_dr, ddphi_dr):
    """Jacobian C (rows × 6nb, columns [r̈_i, ω̇′_i]), γ, Φ and Φ̇ (eq. 3.6–3.20)."""
    r, A, v, wl, w = _kin(y, nb)
    C = np.zeros((nrows, 6 * nb))
    gam = np.zeros(nrows)
    Phi = np.zeros(nrows)
    dPhi = np.zeros(nrows)
    zero = np.zeros(3)
    row = 0
    cph = np.cos(phi_dr)
    sph = np.sin(phi_dr)
    for c in range(cint.shape[0]):
        typ = cint[c, 0]
        i = cint[c, 1]
        j = cint[c, 2]
        ri, Ai, vi, wi = _link(i, r, A, v, w)
        rj, Aj, vj, wj = _link(j, r, A, v, w)
        if typ == 0:
            ui = Ai @ cdat[c, 0:3]
            uj = Aj @ cdat[c, 3:6]
            qi = _cross(wi, _cross(wi, ui))
            qj = _cross(wj, _cross(wj, uj))
            vpi = vi + _cross(wi, ui)
            vpj = vj + _cross(wj, uj)
            for k in range(3):
                e = np.zeros(3)
                e[k] = 1.0
                # d/dẇ of (ẇ×u)_k = (u×e_k)·ẇ
                _put(C, row + k, i, e, _cross(ui, e), A)
                _put(C, row + k, j, -e, -_cross(uj, e), A)
                gam[row + k] = -(qi[k] - qj[k])
                Phi[row + k] = ri[k] + ui[k] - rj[k] - uj[k]
                dPhi[row + k] = vpi[k] - vpj[k]
            row += 3
        elif typ == 1 or typ == 3:
            aj = Aj @ cdat[c, 3:6]
            if typ == 1:
                ai = Ai @ cdat[c, 0:3]
                dai_loc = zero
                ddai_loc = zero
            else:
                gl = cdat[c, 6:9]
                hl = cdat[c, 9:12]
                cl = cph * hl - sph * gl
                dl = -sph * hl - cph * gl
                ai = Ai @ cl
                dai_loc = Ai @ (dphi_dr * dl)
                ddai_loc = Ai @ (ddphi_dr * dl - dphi_dr * dphi_dr * cl)
            dai = _cross(wi, ai) + dai_loc
            daj = _cross(wj, aj)
            _put(C, row, i, zero, _cross(ai, aj), A)
            _put(C, row, j, zero, _cross(aj, ai), A)
            known_i = _cross(wi, _cross(wi, ai)) + 2.0 * _cross(wi, dai_loc) + ddai_loc
            known_j = _cross(wj, _cross(wj, aj))
            gam[row] = -(_dot(known_i, aj) + _dot(ai, known_j) + 2.0 * _dot(dai, daj))
            Phi[row] = _dot(ai, aj)
            dPhi[row] = _dot(dai, aj) + _dot(ai, daj)
            row += 1
        elif typ == 2:
            ai = Ai @ cdat[c, 0:3]
            ui = Ai @ cdat[c, 3:6]
            uj = Aj @ cdat[c, 6:9]
            d = rj + uj - ri - ui
            dd = vj + _cross(wj, uj) - vi - _cross(wi, ui)
            dai = _cross(wi, ai)
            _put(C, row, i, -ai, _cross(ai, d + ui), A)
            _put(C, row, j, ai, _cross(uj, ai), A)
            known = (_dot(_cross(wi, dai), d) + 2.0 * _dot(dai, dd)
                     + _dot(ai, _cross(wj, _cross(wj, uj)) - _cross(wi, _cross(wi, ui))))
            gam[row] = -known
            Phi[row] = _dot(ai, d)
            dPhi[row] = _dot(dai, d) + _dot(ai, dd)
            row += 1
        else:  # typ == 4
            e = cdat[c, 0:3]
            ui = Ai @ cdat[c, 3:6]
            _put(C, row, i, e, _cross(ui, e), A)
            gam[row] = -_dot(e, _cross(wi, _cross(wi, ui)))
            Phi[row] = _dot(e, ri + ui) - cdat[c, 6]
            dPhi[row] = _dot(e, vi + _cross(wi, ui))
            row += 1
    return C, gam, Phi, dPhi, r, A, v, wl, w


@njit(cache=True)
def _spring_loads(r, A, w, sint, sK, sKa, sphisc, sqsc, sbeta, sR0, F, T):
    """Add CJ and 3R spring-damper torques (eq. 3.24–3.29) to the inertial torques T."""
    for s in range(sint.shape[0]):
        i = sint[s, 0]
        j = sint[s, 1]
        Ai = np.eye(3) if i < 0 else A[i]
        wi = np.zeros(3) if i < 0 else w[i]
        Bi = Ai @ sR0[s]
        R = Bi.T @ A[j]
        q, Q = joint_angles_jac(R)
        wrel = Bi.T @ (w[j] - wi)
        qd = Q @ wrel
        Keff = sK[s].copy()
        Tq = sK[s] @ q
        phisc = sphisc[s]
        if phisc != 0.0 and q[0] / phisc - 1.0 > 0.0:
            Tq += sKa[s] @ (q - sqsc[s])
            Keff += sKa[s]
        Tq += sbeta[s] * (np.abs(Keff) @ qd)
        tau = Bi @ (-(Q.T @ Tq))
        for k in range(3):
            T[j, k] += tau[k]
            if i >= 0:
                T[i, k] -= tau[k]


@njit(cache=True)
def rhs(t, y, nb, mass, J, grav, cint, cdat, nrows, sint, sK, sKa, sphisc, sqsc, sbeta, sR0,
        Fext, Text, phi_dr, dphi_dr, ddphi_dr, alpha, beta):
    """ẏ for the DSNM state y (see module docstring). Fext, Text: inertial extra loads (nb×3)."""
    C, gam, Phi, dPhi, r, A, v, wl, w = _constraints(y, nb, cint, cdat, nrows, phi_dr, dphi_dr, ddphi_dr)
    F = np.empty((nb, 3))
    T = np.zeros((nb, 3))
    for i in range(nb):
        for k in range(3):
            F[i, k] = mass[i] * grav[k] + Fext[i, k]
            T[i, k] = Text[i, k]
    _spring_loads(r, A, w, sint, sK, sKa, sphisc, sqsc, sbeta, sR0, F, T)
    n = 6 * nb
    f = np.empty(n)
    minv = np.empty(n)
    for i in range(nb):
        Tl = A[i].T @ T[i]
        Jw = J[i] * wl[i]
        gyro = _cross(wl[i], Jw)
        for k in range(3):
            f[6 * i + k] = F[i, k]
            f[6 * i + 3 + k] = Tl[k] - gyro[k]
            minv[6 * i + k] = 1.0 / mass[i]
            minv[6 * i + 3 + k] = 1.0 / J[i, k]
    rhs_c = gam - 2.0 * alpha * dPhi - beta * beta * Phi
    CM = C * minv
    S = CM @ C.T
    lam = np.linalg.solve(S, CM @ f - rhs_c)
    acc = minv * (f - C.T @ lam)
    yd = np.empty(13 * nb)
    o_p = 3 * nb
    o_v = 7 * nb
    o_w = 10 * nb
    for i in range(nb):
        e0 = y[o_p + 4 * i]
        e1 = y[o_p + 4 * i + 1]
        e2 = y[o_p + 4 * i + 2]
        e3 = y[o_p + 4 * i + 3]
        wx, wy, wz = wl[i, 0], wl[i, 1], wl[i, 2]
        nn = e0 * e0 + e1 * e1 + e2 * e2 + e3 * e3 - 1.0
        kk = 10.0 * nn
        yd[o_p + 4 * i] = 0.5 * (-e1 * wx - e2 * wy - e3 * wz) - kk * e0
        yd[o_p + 4 * i + 1] = 0.5 * (e0 * wx + e2 * wz - e3 * wy) - kk * e1
        yd[o_p + 4 * i + 2] = 0.5 * (e0 * wy + e3 * wx - e1 * wz) - kk * e2
        yd[o_p + 4 * i + 3] = 0.5 * (e0 * wz + e1 * wy - e2 * wx) - kk * e3
        for k in range(3):
            yd[3 * i + k] = v[i, k]
            yd[o_v + 3 * i + k] = acc[6 * i + k]
            yd[o_w + 3 * i + k] = acc[6 * i + 3 + k]
    return yd


@njit(cache=True)
def constraint_residuals(y, nb, cint, cdat, nrows, phi_dr, dphi_dr, ddphi_dr):
    """Φ (eq. 3.19) and Φ̇ = ε_v (eq. 3.20) at state y."""
    C, gam, Phi, dPhi, r, A, v, wl, w = _constraints(y, nb, cint, cdat, nrows, phi_dr, dphi_dr, ddphi_dr)
    return Phi, dPhi


@njit(cache=True)
def spring_state(y, nb, sint, sR0):
    """Joint angles q (ns×3, rad) and rates q̇ (ns×3, rad/s) of every spring joint."""
    r, A, v, wl, w = _kin(y, nb)
    ns = sint.shape[0]
    qa = np.empty((ns, 3))
    qda = np.empty((ns, 3))
    for s in range(ns):
        i = sint[s, 0]
        j = sint[s, 1]
        Ai = np.eye(3) if i < 0 else A[i]
        wi = np.zeros(3) if i < 0 else w[i]
        Bi = Ai @ sR0[s]
        q, Q = joint_angles_jac(Bi.T @ A[j])
        qa[s] = q
        qda[s] = Q @ (Bi.T @ (w[j] - wi))
    return qa, qda
