"""Compiled (numba) element loops of the total-Lagrangian C3D10 assembly.

The same algebra as the vectorised reference in :meth:`FESolver._internal_numpy`
(kept for the tests that compare the two): F = I + ∂u/∂X at each quadrature point,
then per element f_e = Σ_q w_q Bᵀ S and K_e = Σ_q w_q (Bᵀ D B + ∂Nᵀ S ∂N ⊗ I),
B the 6×30 Green–Lagrange strain–displacement matrix (Voigt 11, 22, 33, 23, 13, 12,
engineering shears). K_e is scattered straight into the data array of the fixed
CSR pattern (``scatter`` maps element entry e·900 + 30m + n to its data slot), so
no COO triplets are built. Serial loops (one thread each; the machine is shared).
"""
from __future__ import annotations

import numpy as np
from numba import njit

__all__ = ["deformation_gradient", "element_forces_tangent"]

_PAIRS = np.array([[0, 0], [1, 1], [2, 2], [1, 2], [0, 2], [0, 1]], dtype=np.int64)


@njit(cache=True)
def deformation_gradient(u, tets, dN):
    """F (ne, nq, 3, 3) from nodal displacements u (n, 3) m and dN/dX (ne, nq, 10, 3) 1/m."""
    ne, nq = dN.shape[0], dN.shape[1]
    F = np.zeros((ne, nq, 3, 3))
    for e in range(ne):
        for q in range(nq):
            for i in range(3):
                F[e, q, i, i] = 1.0
            for a in range(10):
                n = tets[e, a]
                for i in range(3):
                    ui = u[n, i]
                    for j in range(3):
                        F[e, q, i, j] += ui * dN[e, q, a, j]
    return F


@njit(cache=True)
def element_forces_tangent(F, S6, D, dN, w, scatter, ndata, want_K):
    """Element internal forces fe (ne, 30) N and the tangent's CSR data (ndata,) N/m.

    F (ne,nq,3,3); S6 (ne,nq,6) second Piola–Kirchhoff stress Pa; D (ne,nq,6,6) Pa;
    dN (ne,nq,10,3); w (ne,nq) m³ (detJ·weight); scatter (ne·900,) int.
    """
    ne, nq = w.shape
    fe = np.zeros((ne, 30))
    data = np.zeros(ndata if want_K else 0)
    B = np.empty((6, 30))
    DB = np.empty((6, 30))
    Ke = np.empty((30, 30))
    G = np.empty((10, 10))
    S = np.empty((3, 3))
    t = np.empty(3)
    for e in range(ne):
        if want_K:
            Ke[:, :] = 0.0
            G[:, :] = 0.0
        for q in range(nq):
            wq = w[e, q]
            for r in range(6):
                I = _PAIRS[r, 0]
                J = _PAIRS[r, 1]
                for a in range(10):
                    dI = dN[e, q, a, I]
                    dJ = dN[e, q, a, J]
                    for i in range(3):
                        if I == J:
                            B[r, 3 * a + i] = dI * F[e, q, i, I]
                        else:
                            B[r, 3 * a + i] = dI * F[e, q, i, J] + dJ * F[e, q, i, I]
            for m in range(30):
                s = 0.0
                for r in range(6):
                    s += B[r, m] * S6[e, q, r]
                fe[e, m] += wq * s
            if want_K:
                for r in range(6):
                    for m in range(30):
                        s = 0.0
                        for c in range(6):
                            s += D[e, q, r, c] * B[c, m]
                        DB[r, m] = s
                for m in range(30):
                    for n in range(m, 30):
                        s = 0.0
                        for r in range(6):
                            s += B[r, m] * DB[r, n]
                        Ke[m, n] += wq * s
                S[0, 0] = S6[e, q, 0]
                S[1, 1] = S6[e, q, 1]
                S[2, 2] = S6[e, q, 2]
                S[1, 2] = S6[e, q, 3]
                S[2, 1] = S6[e, q, 3]
                S[0, 2] = S6[e, q, 4]
                S[2, 0] = S6[e, q, 4]
                S[0, 1] = S6[e, q, 5]
                S[1, 0] = S6[e, q, 5]
                for a in range(10):
                    for i in range(3):
                        t[i] = (S[i, 0] * dN[e, q, a, 0] + S[i, 1] * dN[e, q, a, 1]
                                + S[i, 2] * dN[e, q, a, 2])
                    for b in range(a, 10):
                        G[a, b] += wq * (t[0] * dN[e, q, b, 0] + t[1] * dN[e, q, b, 1]
                                         + t[2] * dN[e, q, b, 2])
        if want_K:
            for a in range(10):
                for b in range(a, 10):          # upper triangle: 3a + i <= 3b + i
                    for i in range(3):
                        Ke[3 * a + i, 3 * b + i] += G[a, b]
            base = e * 900
            for m in range(30):
                for n in range(m, 30):
                    v = Ke[m, n]
                    data[scatter[base + 30 * m + n]] += v
                    if n != m:
                        data[scatter[base + 30 * n + m]] += v
    return fe, data
