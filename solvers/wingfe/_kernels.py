"""Numba kernels of the co-rotational beam (same maths as beam.py's numpy reference).

Compiled once (cache=True). ``beam.element_forces``/``element_tangent`` call these
for (ne, 12) inputs; tests check both implementations agree.
"""
from __future__ import annotations

import numpy as np
from numba import njit


@njit(cache=True)
def _mm(A, B):
    C = np.empty((A.shape[0], B.shape[1]))
    for i in range(A.shape[0]):
        for j in range(B.shape[1]):
            acc = 0.0
            for k in range(A.shape[1]):
                acc += A[i, k] * B[k, j]
            C[i, j] = acc
    return C


@njit(cache=True)
def _mv(A, x):
    y = np.empty(A.shape[0])
    for i in range(A.shape[0]):
        acc = 0.0
        for k in range(A.shape[1]):
            acc += A[i, k] * x[k]
        y[i] = acc
    return y


@njit(cache=True)
def _mtv(A, x):
    y = np.empty(A.shape[1])
    for i in range(A.shape[1]):
        acc = 0.0
        for k in range(A.shape[0]):
            acc += A[k, i] * x[k]
        y[i] = acc
    return y


@njit(cache=True)
def _expm(v):
    th2 = v[0] * v[0] + v[1] * v[1] + v[2] * v[2]
    if th2 < 1e-8:
        a = 1.0 - th2 / 6.0 + th2 * th2 / 120.0
        b = 0.5 - th2 / 24.0 + th2 * th2 / 720.0
    else:
        th = np.sqrt(th2)
        a = np.sin(th) / th
        b = (1.0 - np.cos(th)) / th2
    x, y, z = v[0], v[1], v[2]
    R = np.empty((3, 3))
    R[0, 0] = 1.0 - b * (y * y + z * z)
    R[1, 1] = 1.0 - b * (x * x + z * z)
    R[2, 2] = 1.0 - b * (x * x + y * y)
    R[0, 1] = -a * z + b * x * y
    R[1, 0] = a * z + b * x * y
    R[0, 2] = a * y + b * x * z
    R[2, 0] = -a * y + b * x * z
    R[1, 2] = -a * x + b * y * z
    R[2, 1] = a * x + b * y * z
    return R


@njit(cache=True)
def _logm(R):
    tr = R[0, 0] + R[1, 1] + R[2, 2]
    w = 0.5 * np.sqrt(max(1.0 + tr, 0.0))
    ws = max(w, 1e-12)
    vx = (R[2, 1] - R[1, 2]) / (4.0 * ws)
    vy = (R[0, 2] - R[2, 0]) / (4.0 * ws)
    vz = (R[1, 0] - R[0, 1]) / (4.0 * ws)
    s = np.sqrt(vx * vx + vy * vy + vz * vz)
    if s < 1e-12:
        fac = 2.0 / ws
    else:
        fac = 2.0 * np.arctan2(s, w) / s
    out = np.empty(3)
    out[0] = vx * fac; out[1] = vy * fac; out[2] = vz * fac
    return out


@njit(cache=True)
def _cross(a, b):
    c = np.empty(3)
    c[0] = a[1] * b[2] - a[2] * b[1]
    c[1] = a[2] * b[0] - a[0] * b[2]
    c[2] = a[0] * b[1] - a[1] * b[0]
    return c


@njit(cache=True)
def _deform(qe, X1, X2, E0, l0):
    Q1 = _mm(_expm(qe[3:6]), E0)
    Q2 = _mm(_expm(qe[9:12]), E0)
    dX = X2 - X1
    du = qe[6:9] - qe[0:3]
    dx = dX + du
    ln = np.sqrt(dx[0] ** 2 + dx[1] ** 2 + dx[2] ** 2)
    dl = (2.0 * (dX[0] * du[0] + dX[1] * du[1] + dX[2] * du[2]) + (du[0] ** 2 + du[1] ** 2 + du[2] ** 2)) / (ln + l0)
    r1 = dx / ln
    qv = 0.5 * (Q1[:, 1] + Q2[:, 1])
    r3 = _cross(r1, qv)
    r3 = r3 / np.sqrt(r3[0] ** 2 + r3[1] ** 2 + r3[2] ** 2)
    r2 = _cross(r3, r1)
    RrT = np.empty((3, 3))
    RrT[0] = r1; RrT[1] = r2; RrT[2] = r3
    d = np.empty(7)
    d[0] = dl
    d[1:4] = _logm(_mm(RrT, Q1))
    d[4:7] = _logm(_mm(RrT, Q2))
    return d


@njit(cache=True)
def _bmat(qe, X1, X2, E0, l0, h):
    d0 = _deform(qe, X1, X2, E0, l0)
    B = np.zeros((7, 12))
    for j in range(12):
        st = h * l0 if (j < 3 or (6 <= j < 9)) else h
        qp = qe.copy(); qp[j] += st
        qm = qe.copy(); qm[j] -= st
        B[:, j] = (_deform(qp, X1, X2, E0, l0) - _deform(qm, X1, X2, E0, l0)) / (2.0 * st)
    dx = (X2 - X1) + (qe[6:9] - qe[0:3])
    r1 = dx / np.sqrt(dx[0] ** 2 + dx[1] ** 2 + dx[2] ** 2)
    B[0, :] = 0.0
    B[0, 0:3] = -r1
    B[0, 6:9] = r1
    return d0, B


@njit(cache=True)
def tangent_batch(qe, ve, X1, X2, E0, l0, Kl, beta, hb, ht):
    """∂(f_elastic + f_damping)/∂qe by central differences.

    The elastic part is symmetrised; the damping part β·Bᵀ·K_l·B(q)·v is not
    (its q-dependence matters: a fast rigid rotation times the axial EA).
    Central, not forward, differences: forward ones are too poor under large axial force.
    """
    ne = qe.shape[0]
    K = np.zeros((ne, 12, 12))
    for e in range(ne):
        Kd = np.zeros((12, 12))
        for j in range(12):
            st = ht * l0[e] if (j < 3 or (6 <= j < 9)) else ht
            qp = qe[e].copy(); qp[j] += st
            qm = qe[e].copy(); qm[j] -= st
            dp, Bp = _bmat(qp, X1[e], X2[e], E0[e], l0[e], hb)
            dm, Bm = _bmat(qm, X1[e], X2[e], E0[e], l0[e], hb)
            K[e, :, j] = (_mtv(Bp, _mv(Kl[e], dp)) - _mtv(Bm, _mv(Kl[e], dm))) / (2.0 * st)
            if beta[e] != 0.0:
                fp = _mtv(Bp, _mv(Kl[e], _mv(Bp, ve[e])))
                fm = _mtv(Bm, _mv(Kl[e], _mv(Bm, ve[e])))
                Kd[:, j] = beta[e] * (fp - fm) / (2.0 * st)
        K[e] = 0.5 * (K[e] + K[e].T) + Kd
    return K


@njit(cache=True)
def deform_batch(qe, X1, X2, E0, l0):
    ne = qe.shape[0]
    D = np.zeros((ne, 7))
    for e in range(ne):
        D[e] = _deform(qe[e], X1[e], X2[e], E0[e], l0[e])
    return D


# ---- allocation-free variants (same maths; used by the batch kernels) ----------------------

@njit(cache=True)
def _expm_into(v0, v1, v2, R):
    th2 = v0 * v0 + v1 * v1 + v2 * v2
    if th2 < 1e-8:
        a = 1.0 - th2 / 6.0 + th2 * th2 / 120.0
        b = 0.5 - th2 / 24.0 + th2 * th2 / 720.0
    else:
        th = np.sqrt(th2)
        a = np.sin(th) / th
        b = (1.0 - np.cos(th)) / th2
    R[0, 0] = 1.0 - b * (v1 * v1 + v2 * v2)
    R[1, 1] = 1.0 - b * (v0 * v0 + v2 * v2)
    R[2, 2] = 1.0 - b * (v0 * v0 + v1 * v1)
    R[0, 1] = -a * v2 + b * v0 * v1
    R[1, 0] = a * v2 + b * v0 * v1
    R[0, 2] = a * v1 + b * v0 * v2
    R[2, 0] = -a * v1 + b * v0 * v2
    R[1, 2] = -a * v0 + b * v1 * v2
    R[2, 1] = a * v0 + b * v1 * v2


@njit(cache=True)
def _mm_into(A, B, C):
    for i in range(3):
        for j in range(3):
            C[i, j] = A[i, 0] * B[0, j] + A[i, 1] * B[1, j] + A[i, 2] * B[2, j]


@njit(cache=True)
def _logm_into(R, out, k):
    tr = R[0, 0] + R[1, 1] + R[2, 2]
    w = 0.5 * np.sqrt(max(1.0 + tr, 0.0))
    ws = max(w, 1e-12)
    vx = (R[2, 1] - R[1, 2]) / (4.0 * ws)
    vy = (R[0, 2] - R[2, 0]) / (4.0 * ws)
    vz = (R[1, 0] - R[0, 1]) / (4.0 * ws)
    s = np.sqrt(vx * vx + vy * vy + vz * vz)
    if s < 1e-12:
        fac = 2.0 / ws
    else:
        fac = 2.0 * np.arctan2(s, w) / s
    out[k] = vx * fac
    out[k + 1] = vy * fac
    out[k + 2] = vz * fac


@njit(cache=True)
def _deform_into(qe, X1, X2, E0, l0, out, W):
    """d of one element into out[0:7]; W: (6, 3, 3) work buffer."""
    _expm_into(qe[3], qe[4], qe[5], W[0])
    _expm_into(qe[9], qe[10], qe[11], W[1])
    _mm_into(W[0], E0, W[2])
    _mm_into(W[1], E0, W[3])
    d0 = X2[0] - X1[0]; d1 = X2[1] - X1[1]; d2 = X2[2] - X1[2]
    u0 = qe[6] - qe[0]; u1 = qe[7] - qe[1]; u2 = qe[8] - qe[2]
    x0 = d0 + u0; x1 = d1 + u1; x2 = d2 + u2
    ln = np.sqrt(x0 * x0 + x1 * x1 + x2 * x2)
    out[0] = (2.0 * (d0 * u0 + d1 * u1 + d2 * u2) + (u0 * u0 + u1 * u1 + u2 * u2)) / (ln + l0)
    a0 = x0 / ln; a1 = x1 / ln; a2 = x2 / ln
    q0 = 0.5 * (W[2, 0, 1] + W[3, 0, 1]); q1 = 0.5 * (W[2, 1, 1] + W[3, 1, 1]); q2 = 0.5 * (W[2, 2, 1] + W[3, 2, 1])
    c0 = a1 * q2 - a2 * q1; c1 = a2 * q0 - a0 * q2; c2 = a0 * q1 - a1 * q0
    cn = np.sqrt(c0 * c0 + c1 * c1 + c2 * c2)
    c0 /= cn; c1 /= cn; c2 /= cn
    b0 = c1 * a2 - c2 * a1; b1 = c2 * a0 - c0 * a2; b2 = c0 * a1 - c1 * a0
    T = W[4]
    T[0, 0] = a0; T[0, 1] = a1; T[0, 2] = a2
    T[1, 0] = b0; T[1, 1] = b1; T[1, 2] = b2
    T[2, 0] = c0; T[2, 1] = c1; T[2, 2] = c2
    _mm_into(T, W[2], W[5])
    _logm_into(W[5], out, 1)
    _mm_into(T, W[3], W[5])
    _logm_into(W[5], out, 4)


@njit(cache=True)
def _bmat_fast(qe, X1, X2, E0, l0, h, d0, B, qw, dp, dm, W):
    """d (into d0) and B (into B, 7×12) by central differences; axial row analytic."""
    _deform_into(qe, X1, X2, E0, l0, d0, W)
    for k in range(12):
        qw[k] = qe[k]
    for j in range(12):
        st = h * l0 if (j < 3 or (6 <= j < 9)) else h
        qw[j] = qe[j] + st
        _deform_into(qw, X1, X2, E0, l0, dp, W)
        qw[j] = qe[j] - st
        _deform_into(qw, X1, X2, E0, l0, dm, W)
        qw[j] = qe[j]
        for i in range(1, 7):
            B[i, j] = (dp[i] - dm[i]) / (2.0 * st)
    x0 = (X2[0] - X1[0]) + (qe[6] - qe[0])
    x1 = (X2[1] - X1[1]) + (qe[7] - qe[1])
    x2 = (X2[2] - X1[2]) + (qe[8] - qe[2])
    ln = np.sqrt(x0 * x0 + x1 * x1 + x2 * x2)
    for j in range(12):
        B[0, j] = 0.0
    B[0, 0] = -x0 / ln; B[0, 1] = -x1 / ln; B[0, 2] = -x2 / ln
    B[0, 6] = x0 / ln; B[0, 7] = x1 / ln; B[0, 8] = x2 / ln


@njit(cache=True)
def forces_batch_fast(qe, ve, X1, X2, E0, l0, Kl, beta, h):
    ne = qe.shape[0]
    fe = np.zeros((ne, 12)); fd = np.zeros((ne, 12)); Km = np.zeros((ne, 12, 12)); D = np.zeros((ne, 7))
    d = np.empty(7); B = np.empty((7, 12)); qw = np.empty(12); dp = np.empty(7); dm = np.empty(7)
    W = np.empty((6, 3, 3)); KB = np.empty((7, 12)); fl = np.empty(7)
    for e in range(ne):
        _bmat_fast(qe[e], X1[e], X2[e], E0[e], l0[e], h, d, B, qw, dp, dm, W)
        K = Kl[e]
        for i in range(7):
            acc = 0.0
            for k in range(7):
                acc += K[i, k] * d[k]
            fl[i] = acc
            for j in range(12):
                acc2 = 0.0
                for k in range(7):
                    acc2 += K[i, k] * B[k, j]
                KB[i, j] = acc2
        for j in range(12):
            acc = 0.0
            for i in range(7):
                acc += B[i, j] * fl[i]
            fe[e, j] = acc
            for m in range(12):
                acc2 = 0.0
                for i in range(7):
                    acc2 += B[i, j] * KB[i, m]
                Km[e, j, m] = acc2
        for j in range(12):
            acc = 0.0
            for m in range(12):
                acc += Km[e, j, m] * ve[e, m]
            fd[e, j] = beta[e] * acc
        for i in range(7):
            D[e, i] = d[i]
    return fe, fd, Km, D
