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

Gravity ``grav`` (m/s², inertial): 3 entries, or more for a periodic part (:func:`_gravity_at`) — the
d'Alembert field −ü of a mount that translates (a compliant pivot bearing: the DSNM's frame is then
the mount's, which accelerates by ü).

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


@njit(cache=True, inline="always")
def _v(a, k):
    return (a[k, 0], a[k, 1], a[k, 2])


@njit(cache=True, inline="always")
def cr(a, b):
    return (a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0])


@njit(cache=True, inline="always")
def dt(a, b):
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]


@njit(cache=True, inline="always")
def ad(a, b):
    return (a[0] + b[0], a[1] + b[1], a[2] + b[2])


@njit(cache=True, inline="always")
def sb(a, b):
    return (a[0] - b[0], a[1] - b[1], a[2] - b[2])


@njit(cache=True, inline="always")
def sc(s, a):
    return (s * a[0], s * a[1], s * a[2])


@njit(cache=True, inline="always")
def mvA(A, k, x):
    """A[k] @ x (x a tuple or 3-array)."""
    return (A[k, 0, 0] * x[0] + A[k, 0, 1] * x[1] + A[k, 0, 2] * x[2],
            A[k, 1, 0] * x[0] + A[k, 1, 1] * x[1] + A[k, 1, 2] * x[2],
            A[k, 2, 0] * x[0] + A[k, 2, 1] * x[1] + A[k, 2, 2] * x[2])


@njit(cache=True, inline="always")
def mtvA(A, k, x):
    """A[k]ᵀ @ x."""
    return (A[k, 0, 0] * x[0] + A[k, 1, 0] * x[1] + A[k, 2, 0] * x[2],
            A[k, 0, 1] * x[0] + A[k, 1, 1] * x[1] + A[k, 2, 1] * x[2],
            A[k, 0, 2] * x[0] + A[k, 1, 2] * x[1] + A[k, 2, 2] * x[2])


@njit(cache=True, inline="always")
def c3(cdat, c, o):
    return (cdat[c, o], cdat[c, o + 1], cdat[c, o + 2])


@njit(cache=True)
def _kin(y, nb):
    """Positions, rotations, velocities, body and inertial angular velocities; index nb = ground."""
    r = np.zeros((nb + 1, 3))
    A = np.zeros((nb + 1, 3, 3))
    v = np.zeros((nb + 1, 3))
    wl = np.zeros((nb + 1, 3))
    w = np.zeros((nb + 1, 3))
    A[nb, 0, 0] = 1.0
    A[nb, 1, 1] = 1.0
    A[nb, 2, 2] = 1.0
    o_p = 3 * nb
    o_v = 7 * nb
    o_w = 10 * nb
    for i in range(nb):
        e0 = y[o_p + 4 * i]
        e1 = y[o_p + 4 * i + 1]
        e2 = y[o_p + 4 * i + 2]
        e3 = y[o_p + 4 * i + 3]
        n = np.sqrt(e0 * e0 + e1 * e1 + e2 * e2 + e3 * e3)
        e0 /= n
        e1 /= n
        e2 /= n
        e3 /= n
        A[i, 0, 0] = e0 * e0 + e1 * e1 - e2 * e2 - e3 * e3
        A[i, 0, 1] = 2 * (e1 * e2 - e0 * e3)
        A[i, 0, 2] = 2 * (e1 * e3 + e0 * e2)
        A[i, 1, 0] = 2 * (e1 * e2 + e0 * e3)
        A[i, 1, 1] = e0 * e0 - e1 * e1 + e2 * e2 - e3 * e3
        A[i, 1, 2] = 2 * (e2 * e3 - e0 * e1)
        A[i, 2, 0] = 2 * (e1 * e3 - e0 * e2)
        A[i, 2, 1] = 2 * (e2 * e3 + e0 * e1)
        A[i, 2, 2] = e0 * e0 - e1 * e1 - e2 * e2 + e3 * e3
        for k in range(3):
            r[i, k] = y[3 * i + k]
            v[i, k] = y[o_v + 3 * i + k]
            wl[i, k] = y[o_w + 3 * i + k]
        for k in range(3):
            w[i, k] = A[i, k, 0] * wl[i, 0] + A[i, k, 1] * wl[i, 1] + A[i, k, 2] * wl[i, 2]
    return r, A, v, wl, w


@njit(cache=True, inline="always")
def _put(C, row, i, nb, cr_, cw, A):
    """C[row, link i] += [cr_ᵀ, cwᵀ A_i] (ω̇′ columns); ground (i = nb) has no columns."""
    if i >= nb:
        return
    C[row, 6 * i] += cr_[0]
    C[row, 6 * i + 1] += cr_[1]
    C[row, 6 * i + 2] += cr_[2]
    for k in range(3):
        C[row, 6 * i + 3 + k] += cw[0] * A[i, 0, k] + cw[1] * A[i, 1, k] + cw[2] * A[i, 2, k]


@njit(cache=True)
def _constraints(y, nb, cint, cdat, nrows, phi_dr, dphi_dr, ddphi_dr):
    """Jacobian C (rows × 6nb, columns [r̈_i, ω̇′_i]), γ, Φ and Φ̇ (eq. 3.6–3.20)."""
    r, A, v, wl, w = _kin(y, nb)
    C = np.zeros((nrows, 6 * nb))
    gam = np.zeros(nrows)
    Phi = np.zeros(nrows)
    dPhi = np.zeros(nrows)
    zero = (0.0, 0.0, 0.0)
    row = 0
    cph = np.cos(phi_dr)
    sph = np.sin(phi_dr)
    for c in range(cint.shape[0]):
        typ = cint[c, 0]
        i = cint[c, 1]
        j = cint[c, 2]
        if i < 0:
            i = nb
        if j < 0:
            j = nb
        ri = _v(r, i)
        rj = _v(r, j)
        vi = _v(v, i)
        vj = _v(v, j)
        wi = _v(w, i)
        wj = _v(w, j)
        if typ == 0:
            ui = mvA(A, i, c3(cdat, c, 0))
            uj = mvA(A, j, c3(cdat, c, 3))
            qq = sb(cr(wi, cr(wi, ui)), cr(wj, cr(wj, uj)))
            vp = sb(ad(vi, cr(wi, ui)), ad(vj, cr(wj, uj)))
            ph = sb(ad(ri, ui), ad(rj, uj))
            # d/dẇ of (ẇ×u)_k = (u×e_k)·ẇ
            _put(C, row, i, nb, (1.0, 0.0, 0.0), (0.0, ui[2], -ui[1]), A)
            _put(C, row + 1, i, nb, (0.0, 1.0, 0.0), (-ui[2], 0.0, ui[0]), A)
            _put(C, row + 2, i, nb, (0.0, 0.0, 1.0), (ui[1], -ui[0], 0.0), A)
            _put(C, row, j, nb, (-1.0, 0.0, 0.0), (0.0, -uj[2], uj[1]), A)
            _put(C, row + 1, j, nb, (0.0, -1.0, 0.0), (uj[2], 0.0, -uj[0]), A)
            _put(C, row + 2, j, nb, (0.0, 0.0, -1.0), (-uj[1], uj[0], 0.0), A)
            for k in range(3):
                gam[row + k] = -qq[k]
                Phi[row + k] = ph[k]
                dPhi[row + k] = vp[k]
            row += 3
        elif typ == 1 or typ == 3:
            aj = mvA(A, j, c3(cdat, c, 3))
            if typ == 1:
                ai = mvA(A, i, c3(cdat, c, 0))
                dai_loc = zero
                ddai_loc = zero
            else:
                gl = c3(cdat, c, 6)
                hl = c3(cdat, c, 9)
                cl = sb(sc(cph, hl), sc(sph, gl))
                dl = sb(sc(-sph, hl), sc(cph, gl))
                ai = mvA(A, i, cl)
                dai_loc = mvA(A, i, sc(dphi_dr, dl))
                ddai_loc = mvA(A, i, sb(sc(ddphi_dr, dl), sc(dphi_dr * dphi_dr, cl)))
            dai = ad(cr(wi, ai), dai_loc)
            daj = cr(wj, aj)
            _put(C, row, i, nb, zero, cr(ai, aj), A)
            _put(C, row, j, nb, zero, cr(aj, ai), A)
            known_i = ad(ad(cr(wi, cr(wi, ai)), sc(2.0, cr(wi, dai_loc))), ddai_loc)
            known_j = cr(wj, cr(wj, aj))
            gam[row] = -(dt(known_i, aj) + dt(ai, known_j) + 2.0 * dt(dai, daj))
            Phi[row] = dt(ai, aj)
            dPhi[row] = dt(dai, aj) + dt(ai, daj)
            row += 1
        elif typ == 2:
            ai = mvA(A, i, c3(cdat, c, 0))
            ui = mvA(A, i, c3(cdat, c, 3))
            uj = mvA(A, j, c3(cdat, c, 6))
            d = sb(ad(rj, uj), ad(ri, ui))
            dd = sb(ad(vj, cr(wj, uj)), ad(vi, cr(wi, ui)))
            dai = cr(wi, ai)
            _put(C, row, i, nb, sc(-1.0, ai), cr(ai, ad(d, ui)), A)
            _put(C, row, j, nb, ai, cr(uj, ai), A)
            known = (dt(cr(wi, dai), d) + 2.0 * dt(dai, dd)
                     + dt(ai, sb(cr(wj, cr(wj, uj)), cr(wi, cr(wi, ui)))))
            gam[row] = -known
            Phi[row] = dt(ai, d)
            dPhi[row] = dt(dai, d) + dt(ai, dd)
            row += 1
        else:  # typ == 4
            e = c3(cdat, c, 0)
            ui = mvA(A, i, c3(cdat, c, 3))
            _put(C, row, i, nb, e, cr(ui, e), A)
            gam[row] = -dt(e, cr(wi, cr(wi, ui)))
            Phi[row] = dt(e, ad(ri, ui)) - cdat[c, 6]
            dPhi[row] = dt(e, ad(vi, cr(wi, ui)))
            row += 1
    return C, gam, Phi, dPhi, r, A, v, wl, w


@njit(cache=True)
def _joint(A, w, i, j, R0, s):
    """Relative rotation (inner frame with rest offset R0[s]) of j in i, q, Q and ω_rel."""
    B = np.empty((3, 3))
    for a in range(3):
        for b in range(3):
            B[a, b] = A[i, a, 0] * R0[s, 0, b] + A[i, a, 1] * R0[s, 1, b] + A[i, a, 2] * R0[s, 2, b]
    R = np.empty((3, 3))
    for a in range(3):
        for b in range(3):
            R[a, b] = B[0, a] * A[j, 0, b] + B[1, a] * A[j, 1, b] + B[2, a] * A[j, 2, b]
    dw = (w[j, 0] - w[i, 0], w[j, 1] - w[i, 1], w[j, 2] - w[i, 2])
    wrel = (B[0, 0] * dw[0] + B[1, 0] * dw[1] + B[2, 0] * dw[2],
            B[0, 1] * dw[0] + B[1, 1] * dw[1] + B[2, 1] * dw[2],
            B[0, 2] * dw[0] + B[1, 2] * dw[1] + B[2, 2] * dw[2])
    return B, R, wrel


@njit(cache=True, inline="always")
def _spring_joint(A, w, nb, sint, sR0, s):
    """Spring joint s: inner link i (nb = ground), outer j, inner frame B, angles q, Jacobian Q, ω_rel."""
    i = sint[s, 0]
    j = sint[s, 1]
    if i < 0:
        i = nb
    B, R, wrel = _joint(A, w, i, j, sR0, s)
    q, Q = joint_angles_jac(R)
    return i, j, B, q, Q, wrel


@njit(cache=True, inline="always")
def _joint_torque(T, B, Q, Tq, i, j, nb):
    """τ = B (−Qᵀ T_q) on the outer link j, the reaction on the inner link i (not on the ground)."""
    tl = (-(Q[0, 0] * Tq[0] + Q[1, 0] * Tq[1] + Q[2, 0] * Tq[2]),
          -(Q[0, 1] * Tq[0] + Q[1, 1] * Tq[1] + Q[2, 1] * Tq[2]),
          -(Q[0, 2] * Tq[0] + Q[1, 2] * Tq[1] + Q[2, 2] * Tq[2]))
    for k in range(3):
        tau = B[k, 0] * tl[0] + B[k, 1] * tl[1] + B[k, 2] * tl[2]
        T[j, k] += tau
        if i < nb:
            T[i, k] -= tau


@njit(cache=True)
def _spring_loads(r, A, w, nb, sint, sK, sKa, sphisc, sqsc, sbeta, sR0, T):
    """Add CJ and 3R spring-damper torques (eq. 3.24–3.29) to the inertial torques T."""
    for s in range(sint.shape[0]):
        i, j, B, q, Q, wrel = _spring_joint(A, w, nb, sint, sR0, s)
        qd = np.empty(3)
        for a in range(3):
            qd[a] = Q[a, 0] * wrel[0] + Q[a, 1] * wrel[1] + Q[a, 2] * wrel[2]
        on = sphisc[s] != 0.0 and q[0] / sphisc[s] - 1.0 > 0.0
        Tq = np.empty(3)
        for a in range(3):
            acc = 0.0
            dmp = 0.0
            for b in range(3):
                kab = sK[s, a, b]
                acc += kab * q[b]
                if on:
                    acc += sKa[s, a, b] * (q[b] - sqsc[s, b])
                    kab += sKa[s, a, b]
                dmp += abs(kab) * qd[b]
            Tq[a] = acc + sbeta[s] * dmp
        _joint_torque(T, B, Q, Tq, i, j, nb)


@njit(cache=True)
def _term_loads(A, v, wl, w, nb, mass, J, sint, sR0, tdi, tdf, tqi, tqf, tga, jli, jld, jlk, dsi, dsd, F, T):
    """Add the compiled load terms (:class:`solvers.dsnm.model.KernelTerms`) to the inertial link
    forces F (nb×3) and torques T (nb+1×3): blade-element drag dF = −c|vn|vn at stations (tdi: link,
    tdf: arm′, axis′ in link axes, c = ½ρCd·area), Rayleigh mass damping −α(m v, A(J∘ω′)) (α =
    tga[0]) and torques at spring joints Tq = c0 + c1 q + c3 q³ + Tf tanh(q̇/v0) on the bending
    angle (tqi: spring, tqf: c0, c1, c3, Tf, v0), mapped like the springs' (τ = −B Qᵀ[Tq, 0, 0]);
    joint-law rows (jli, jld, jlk) and distributed per-direction forces (dsi, dsd), see
    :class:`solvers.dsnm.terms.KernelTerms`."""
    for n in range(tdi.shape[0]):
        k = tdi[n]
        arm = mvA(A, k, (tdf[n, 0], tdf[n, 1], tdf[n, 2]))
        e = mvA(A, k, (tdf[n, 3], tdf[n, 4], tdf[n, 5]))
        vel = ad((v[k, 0], v[k, 1], v[k, 2]), cr((w[k, 0], w[k, 1], w[k, 2]), arm))
        ve = dt(vel, e)
        vn = sb(vel, sc(ve, e))
        f = sc(-tdf[n, 6] * np.sqrt(dt(vn, vn)), vn)
        tq = cr(arm, f)
        for a in range(3):
            F[k, a] += f[a]
            T[k, a] += tq[a]
    al = tga[0]
    if al != 0.0:
        for i in range(nb):
            tw = mvA(A, i, (J[i, 0] * wl[i, 0], J[i, 1] * wl[i, 1], J[i, 2] * wl[i, 2]))
            for a in range(3):
                F[i, a] -= al * mass[i] * v[i, a]
                T[i, a] -= al * tw[a]
    for c in range(tqi.shape[0]):
        i, j, B, q, Q, wrel = _spring_joint(A, w, nb, sint, sR0, tqi[c])
        q0 = q[0]
        qd0 = Q[0, 0] * wrel[0] + Q[0, 1] * wrel[1] + Q[0, 2] * wrel[2]
        tq = tqf[c, 0] + tqf[c, 1] * q0 + tqf[c, 2] * q0 * q0 * q0
        if tqf[c, 3] != 0.0:
            tq += tqf[c, 3] * np.tanh(qd0 / tqf[c, 4])
        _joint_torque(T, B, Q, (tq, 0.0, 0.0), i, j, nb)
    for c in range(jli.shape[0]):
        # joint-law rows (terms/joint_law.py): gate · [poly(x) + pwl(x) + cv q̇ + Tf tanh(q̇/v0) + cq|q̇|q̇]
        i, j, B, q, Q, wrel = _spring_joint(A, w, nb, sint, sR0, jli[c, 0])
        ax = jli[c, 1]
        gate = jli[c, 2]
        x = q[ax] - jld[c, 1]
        if gate == 1 and not jld[c, 0] * x > 0.0:
            continue
        if gate == 2 and not q[0] / jld[c, 2] - 1.0 > 0.0:
            continue
        qda = Q[ax, 0] * wrel[0] + Q[ax, 1] * wrel[1] + Q[ax, 2] * wrel[2]
        tq = 0.0
        for k in range(8, 2, -1):           # Horner over c5 … c0 (columns 3–8)
            tq = tq * x + jld[c, k]
        nk = jli[c, 4]
        if nk > 0:
            o = jli[c, 3]
            m = 0
            while m < nk - 2 and x > jlk[o + m + 1]:
                m += 1
            x0k = jlk[o + m]
            tq += jlk[o + nk + m] + (jlk[o + nk + m + 1] - jlk[o + nk + m]) * (x - x0k) / (jlk[o + m + 1] - x0k)
        tq += jld[c, 9] * qda + jld[c, 12] * abs(qda) * qda
        if jld[c, 10] != 0.0:
            tq += jld[c, 10] * np.tanh(qda / jld[c, 11])
        if ax == 0:
            _joint_torque(T, B, Q, (tq, 0.0, 0.0), i, j, nb)
        elif ax == 1:
            _joint_torque(T, B, Q, (0.0, tq, 0.0), i, j, nb)
        else:
            _joint_torque(T, B, Q, (0.0, 0.0, tq), i, j, nb)
    for n in range(dsi.shape[0]):
        # distributed forces (terms/distributed.py): f_i = −Σ_j (L_ij u_j + Q_ij |u_j| u_j), link axes,
        # L = dsd[n, 3:12], Q = dsd[n, 12:21] row-major (diagonal: per direction; off-diagonal: a force
        # along one axis from the velocity along another, e.g. lift along x from the flapping velocity)
        k = dsi[n]
        arm = mvA(A, k, (dsd[n, 0], dsd[n, 1], dsd[n, 2]))
        vel = ad((v[k, 0], v[k, 1], v[k, 2]), cr((w[k, 0], w[k, 1], w[k, 2]), arm))
        u = mtvA(A, k, vel)
        f0 = 0.0
        f1 = 0.0
        f2 = 0.0
        for jj in range(3):
            uj = u[jj]
            qj = abs(uj) * uj
            f0 -= dsd[n, 3 + jj] * uj + dsd[n, 12 + jj] * qj
            f1 -= dsd[n, 6 + jj] * uj + dsd[n, 15 + jj] * qj
            f2 -= dsd[n, 9 + jj] * uj + dsd[n, 18 + jj] * qj
        f = mvA(A, k, (f0, f1, f2))
        tq3 = cr(arm, f)
        for a in range(3):
            F[k, a] += f[a]
            T[k, a] += tq3[a]


@njit(cache=True)
def _row_links(cint, nb, m):
    """(m, 2) link indices (−1 = ground/none) of each constraint row (rows in the order of cint)."""
    rl = np.full((m, 2), -1, dtype=np.int64)
    row = 0
    for c in range(cint.shape[0]):
        nr = 3 if cint[c, 0] == 0 else 1
        for k in range(nr):
            rl[row + k, 0] = cint[c, 1] if cint[c, 1] < nb else -1
            j = cint[c, 2] if cint[c, 2] < nb else -1
            rl[row + k, 1] = j if j != rl[row + k, 0] else -1
        row += nr
    return rl


@njit(cache=True)
def _ct_times(C, rl, lam, n):
    """Cᵀ λ using the row-link pattern."""
    u = np.zeros(n)
    for a in range(C.shape[0]):
        la = lam[a]
        if la == 0.0:
            continue
        for e in range(2):
            L = rl[a, e]
            if L < 0:
                continue
            for k in range(6 * L, 6 * L + 6):
                u[k] += C[a, k] * la
    return u


@njit(cache=True)
def _finish(y, nb, m, C, rl, f, minv, lam, wl, v):
    """Accelerations from the multipliers and the Euler-parameter rates (eq. 3.5)."""
    yd = np.empty(13 * nb)
    o_p = 3 * nb
    o_v = 7 * nb
    o_w = 10 * nb
    u = _ct_times(C, rl, lam, 6 * nb)
    for i in range(nb):
        for k in range(6):
            acc = minv[6 * i + k] * (f[6 * i + k] - u[6 * i + k])
            if k < 3:
                yd[o_v + 3 * i + k] = acc
            else:
                yd[o_w + 3 * i + k - 3] = acc
        e0 = y[o_p + 4 * i]
        e1 = y[o_p + 4 * i + 1]
        e2 = y[o_p + 4 * i + 2]
        e3 = y[o_p + 4 * i + 3]
        wx, wy, wz = wl[i, 0], wl[i, 1], wl[i, 2]
        kk = 10.0 * (e0 * e0 + e1 * e1 + e2 * e2 + e3 * e3 - 1.0)
        yd[o_p + 4 * i] = 0.5 * (-e1 * wx - e2 * wy - e3 * wz) - kk * e0
        yd[o_p + 4 * i + 1] = 0.5 * (e0 * wx + e2 * wz - e3 * wy) - kk * e1
        yd[o_p + 4 * i + 2] = 0.5 * (e0 * wy + e3 * wx - e1 * wz) - kk * e2
        yd[o_p + 4 * i + 3] = 0.5 * (e0 * wz + e1 * wy - e2 * wx) - kk * e3
        for k in range(3):
            yd[3 * i + k] = v[i, k]
    return yd


@njit(cache=True)
def _chol_solve(L, b):
    """x with L Lᵀ x = b (L lower triangular, the Cholesky factor of the Schur matrix S): backward
    stable, unlike a product with S⁻¹."""
    m = b.shape[0]
    x = b.copy()
    for i in range(m):
        acc = x[i]
        for k in range(i):
            acc -= L[i, k] * x[k]
        x[i] = acc / L[i, i]
    for i in range(m - 1, -1, -1):
        acc = x[i]
        for k in range(i + 1, m):
            acc -= L[k, i] * x[k]
        x[i] = acc / L[i, i]
    return x


@njit(cache=True, inline="always")
def _gravity_at(grav, t):
    """Gravity (g_x, g_y, g_z) [m/s²] at time t: ``grav[:3]``, plus, when ``grav`` is longer, a periodic
    part: ``grav[3]`` = ω (rad/s), then for each harmonic n = 1..H six coefficients (cos nωt: x, y, z;
    sin nωt: x, y, z), H = (len − 4) // 6."""
    g0, g1, g2 = grav[0], grav[1], grav[2]
    H = (grav.size - 4) // 6 if grav.size > 3 else 0
    for n in range(1, H + 1):
        c = np.cos(n * grav[3] * t)
        s = np.sin(n * grav[3] * t)
        b = 4 + 6 * (n - 1)
        g0 += grav[b] * c + grav[b + 3] * s
        g1 += grav[b + 1] * c + grav[b + 4] * s
        g2 += grav[b + 2] * c + grav[b + 5] * s
    return g0, g1, g2


@njit(cache=True)
def _rhs_impl(t, y, nb, mass, J, grav, cint, cdat, nrows, sint, sK, sKa, sphisc, sqsc, sbeta, sR0,
              Fext, Text, tdi, tdf, tqi, tqf, tga, jli, jld, jlk, dsi, dsd, phi_dr, dphi_dr, ddphi_dr, alpha, beta, Sinv, have_sinv, lam0=None):
    """ẏ, the Schur matrix S and the multipliers λ. With ``have_sinv`` the given Cholesky factor L
    (S = L Lᵀ) of a base state's S is used instead of a new factorisation (argument ``Sinv``): exact
    for velocity perturbations (S depends on positions and orientations only); with ``lam0`` (the
    base multipliers) one refinement step λ = λ0 + S⁻¹(b − C M⁻¹ Cᵀ λ0) is taken instead, exact to
    first order in the perturbation of S (so a finite-difference column with it equals the solved
    one to O(h²)). A factor, not S⁻¹: S is badly scaled (a 0.2 g driven root piece beside a 10 g
    spar: diagonal 2·10² … 3·10⁹, cond 10⁸), and S⁻¹b is not backward stable — its λ misses the
    acceleration constraints of the light link by ~cond·ε, which 1/J of that link (10⁹) and a
    difference step of 10⁻¹⁰ turned into Jacobian entries of 10⁴ 1/s where the true ones are 0."""
    C, gam, Phi, dPhi, r, A, v, wl, w = _constraints(y, nb, cint, cdat, nrows, phi_dr, dphi_dr, ddphi_dr)
    T = np.zeros((nb + 1, 3))
    F = np.empty((nb, 3))
    for i in range(nb):
        for k in range(3):
            T[i, k] = Text[i, k]
            F[i, k] = Fext[i, k]
    _spring_loads(r, A, w, nb, sint, sK, sKa, sphisc, sqsc, sbeta, sR0, T)
    _term_loads(A, v, wl, w, nb, mass, J, sint, sR0, tdi, tdf, tqi, tqf, tga, jli, jld, jlk, dsi, dsd, F, T)
    n = 6 * nb
    f = np.empty(n)
    minv = np.empty(n)
    g = _gravity_at(grav, t)
    for i in range(nb):
        Tl = mtvA(A, i, (T[i, 0], T[i, 1], T[i, 2]))
        wi = (wl[i, 0], wl[i, 1], wl[i, 2])
        gyro = cr(wi, (J[i, 0] * wi[0], J[i, 1] * wi[1], J[i, 2] * wi[2]))
        for k in range(3):
            f[6 * i + k] = mass[i] * g[k] + F[i, k]
            f[6 * i + 3 + k] = Tl[k] - gyro[k]
            minv[6 * i + k] = 1.0 / mass[i]
            minv[6 * i + 3 + k] = 1.0 / J[i, k]
    m = nrows
    # the (at most two) links each row touches: C has nonzeros only in their 6-column blocks
    rl = _row_links(cint, nb, m)
    # Schur complement S = C M⁻¹ Cᵀ and b = C M⁻¹ f − (γ − 2αΦ̇ − β²Φ), exploiting zeros of C
    b = np.empty(m)
    CM = np.zeros((m, n))
    for a in range(m):
        acc = 0.0
        for e in range(2):
            L = rl[a, e]
            if L < 0:
                continue
            for k in range(6 * L, 6 * L + 6):
                x = C[a, k] * minv[k]
                CM[a, k] = x
                acc += x * f[k]
        b[a] = acc - (gam[a] - 2.0 * alpha * dPhi[a] - beta * beta * Phi[a])
    if have_sinv:
        if lam0 is None:
            lam = _chol_solve(Sinv, b)
        else:
            # residual b − C M⁻¹ Cᵀ λ0 without forming S
            u = _ct_times(C, rl, lam0, n)
            res = b.copy()
            for a in range(m):
                acc = 0.0
                for e in range(2):
                    L = rl[a, e]
                    if L < 0:
                        continue
                    for k in range(6 * L, 6 * L + 6):
                        acc += CM[a, k] * u[k]
                res[a] -= acc
            lam = lam0 + _chol_solve(Sinv, res)
        return _finish(y, nb, m, C, rl, f, minv, lam, wl, v), np.zeros((1, 1)), lam
    S = np.zeros((m, m))
    for a in range(m):
        for c in range(a, m):
            acc = 0.0
            for e in range(2):
                L = rl[a, e]
                if L < 0 or (L != rl[c, 0] and L != rl[c, 1]):
                    continue
                for k in range(6 * L, 6 * L + 6):
                    acc += CM[a, k] * C[c, k]
            S[a, c] = acc
            S[c, a] = acc
    lam = np.linalg.solve(S, b)
    return _finish(y, nb, m, C, rl, f, minv, lam, wl, v), S, lam


@njit(cache=True)
def rhs(t, y, nb, mass, J, grav, cint, cdat, nrows, sint, sK, sKa, sphisc, sqsc, sbeta, sR0,
        Fext, Text, tdi, tdf, tqi, tqf, tga, jli, jld, jlk, dsi, dsd, phi_dr, dphi_dr, ddphi_dr, alpha, beta):
    """ẏ for the DSNM state y (see module docstring). Fext, Text: inertial extra loads (nb×3);
    tdi … tga: the compiled load terms (:func:`_term_loads`; empty arrays and α = 0 for none)."""
    yd, S, lam = _rhs_impl(t, y, nb, mass, J, grav, cint, cdat, nrows, sint, sK, sKa, sphisc, sqsc, sbeta, sR0,
                           Fext, Text, tdi, tdf, tqi, tqf, tga, jli, jld, jlk, dsi, dsd, phi_dr, dphi_dr, ddphi_dr, alpha, beta, np.zeros((1, 1)), False)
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
        i, j, B, q, Q, wrel = _spring_joint(A, w, nb, sint, sR0, s)
        for a in range(3):
            qa[s, a] = q[a]
            qda[s, a] = Q[a, 0] * wrel[0] + Q[a, 1] * wrel[1] + Q[a, 2] * wrel[2]
    return qa, qda


@njit(cache=True)
def fd_jacobian(t, y, f0, nb, mass, J, grav, cint, cdat, nrows, sint, sK, sKa, sphisc, sqsc, sbeta, sR0,
                Fext, Text, tdi, tdf, tqi, tqf, tga, jli, jld, jlk, dsi, dsd, phi_dr, dphi_dr, ddphi_dr, alpha, beta):
    """Forward-difference Jacobian ∂ẏ/∂y (n×n) of :func:`rhs` at (t, y), all compiled. No column
    factorises the Schur system again: velocity columns reuse the Cholesky factor of the base point's S (exact: S does not
    depend on velocities), position and orientation columns take one refinement step from the base
    multipliers (exact to first order, see :func:`_rhs_impl`)."""
    n = y.shape[0]
    Jm = np.empty((n, n))
    yy = y.copy()
    fb, S, lam0 = _rhs_impl(t, y, nb, mass, J, grav, cint, cdat, nrows, sint, sK, sKa, sphisc, sqsc, sbeta, sR0,
                            Fext, Text, tdi, tdf, tqi, tqf, tga, jli, jld, jlk, dsi, dsd, phi_dr, dphi_dr, ddphi_dr, alpha, beta, np.zeros((1, 1)), False)
    Sinv = np.linalg.cholesky(S)     # the factor L (S = L Lᵀ, SPD), see _rhs_impl
    # the base point of each column computed as its columns are (velocity columns: a solve with L;
    # position/orientation columns: the refinement from λ0), so their rounding cancels in the quotient
    fv, S2, l2 = _rhs_impl(t, y, nb, mass, J, grav, cint, cdat, nrows, sint, sK, sKa, sphisc, sqsc, sbeta, sR0,
                           Fext, Text, tdi, tdf, tqi, tqf, tga, jli, jld, jlk, dsi, dsd, phi_dr, dphi_dr, ddphi_dr,
                           alpha, beta, Sinv, True)
    fp, S2, l2 = _rhs_impl(t, y, nb, mass, J, grav, cint, cdat, nrows, sint, sK, sKa, sphisc, sqsc, sbeta, sR0,
                           Fext, Text, tdi, tdf, tqi, tqf, tga, jli, jld, jlk, dsi, dsd, phi_dr, dphi_dr, ddphi_dr,
                           alpha, beta, Sinv, True, lam0)
    for c in range(n):
        # difference step √ε·max(|y|, floor): floor 1e-2 m for positions, 1 for the Euler parameters
        # and the (angular) velocities in m/s, rad/s. A floor of 1e-2 for those gave steps of 1.5e-10
        # at rest, and the rounding of the constrained accelerations (~1e-7 rad/s² on a light driven
        # link) over such a step made entries of 10³ 1/s where the true ones are 0 — with them the BDF's
        # Newton iteration failed at every other step of a static run until it stalled. ẏ is linear
        # in the velocities but for the gyroscopic, γ and drag terms, so the larger step costs nothing.
        h = 1.49e-8 * max(abs(y[c]), 1e-2 if c < 3 * nb else 1.0)
        yy[c] = y[c] + h
        if c >= 7 * nb:
            fc, S2, l2 = _rhs_impl(t, yy, nb, mass, J, grav, cint, cdat, nrows, sint, sK, sKa, sphisc, sqsc, sbeta,
                                   sR0, Fext, Text, tdi, tdf, tqi, tqf, tga, jli, jld, jlk, dsi, dsd, phi_dr, dphi_dr, ddphi_dr, alpha, beta, Sinv, True)
        else:
            fc, S2, l2 = _rhs_impl(t, yy, nb, mass, J, grav, cint, cdat, nrows, sint, sK, sKa, sphisc, sqsc, sbeta,
                                   sR0, Fext, Text, tdi, tdf, tqi, tqf, tga, jli, jld, jlk, dsi, dsd, phi_dr, dphi_dr, ddphi_dr, alpha, beta, Sinv, True, lam0)
        if c >= 7 * nb:
            for r in range(n):
                Jm[r, c] = (fc[r] - fv[r]) / h
        else:
            for r in range(n):
                Jm[r, c] = (fc[r] - fp[r]) / h
        yy[c] = y[c]
    return Jm


@njit(cache=True)
def trajectory_checks(Y, nb, cint, cdat, nrows, sint, sR0, drvtab):
    """Over every sample k of a trajectory Y (n × 13·nb) with the driver's (φ, φ̇, φ̈) in drvtab (n × 3):
    max |Φ| and max |Φ̇| (eq. 3.19–3.20), the row of the worst |Φ|, and the spring joints' q, q̇
    (n × ns × 3) — :func:`constraint_residuals` and :func:`spring_state` at each sample, compiled."""
    n = Y.shape[0]
    ns = sint.shape[0]
    pe = np.empty(n)
    ve = np.empty(n)
    worst = np.empty(n, dtype=np.int64)
    qa = np.empty((n, ns, 3))
    qda = np.empty((n, ns, 3))
    for k in range(n):
        P, V = constraint_residuals(Y[k], nb, cint, cdat, nrows, drvtab[k, 0], drvtab[k, 1], drvtab[k, 2])
        bp = 0.0
        bi = 0
        for i in range(P.shape[0]):
            if abs(P[i]) > bp:
                bp = abs(P[i])
                bi = i
        bv = 0.0
        for i in range(V.shape[0]):
            if abs(V[i]) > bv:
                bv = abs(V[i])
        pe[k] = bp
        ve[k] = bv
        worst[k] = bi
        q, qd = spring_state(Y[k], nb, sint, sR0)
        qa[k] = q
        qda[k] = qd
    return pe, ve, worst, qa, qda
