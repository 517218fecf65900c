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

__all__ = ["deformation_gradient", "green_lagrange", "element_forces_tangent", "csr_pattern"]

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
def green_lagrange(F):
    """Green–Lagrange strain E = ½(FᵀF − I) (ne, nq, 3, 3) and the smallest det F of F (ne, nq, 3, 3)."""
    ne, nq = F.shape[0], F.shape[1]
    E = np.empty((ne, nq, 3, 3))
    dmin = np.inf
    for e in range(ne):
        for q in range(nq):
            f = F[e, q]
            d = (f[0, 0] * (f[1, 1] * f[2, 2] - f[1, 2] * f[2, 1])
                 - f[0, 1] * (f[1, 0] * f[2, 2] - f[1, 2] * f[2, 0])
                 + f[0, 2] * (f[1, 0] * f[2, 1] - f[1, 1] * f[2, 0]))
            if d < dmin:
                dmin = d
            for i in range(3):
                for j in range(i, 3):
                    s = f[0, i] * f[0, j] + f[1, i] * f[1, j] + f[2, i] * f[2, j]
                    if i == j:
                        s -= 1.0
                    E[e, q, i, j] = 0.5 * s
                    E[e, q, j, i] = 0.5 * s
    return E, dmin


@njit(cache=True)
def csr_pattern(tets, nn):
    """Sparsity pattern of the 3-DOF-per-node stiffness of a mesh and the scatter map.

    tets (ne, 10) node ids, nn nodes. Returns (indptr (3nn+1,), indices (nnz,), scatter
    (ne·900,)): rows and columns sorted as scipy's canonical CSR; scatter[e·900 + 30m + n]
    is the data slot of element entry (m, n), m = 3a + i for local node a, direction i.
    """
    ne, nen = tets.shape
    # node -> elements
    eptr = np.zeros(nn + 1, np.int64)
    for e in range(ne):
        for a in range(nen):
            eptr[tets[e, a] + 1] += 1
    for n in range(nn):
        eptr[n + 1] += eptr[n]
    elist = np.empty(eptr[nn], np.int64)
    fill = eptr[:-1].copy()
    for e in range(ne):
        for a in range(nen):
            n = tets[e, a]
            elist[fill[n]] = e
            fill[n] += 1
    # node adjacency (sorted, unique)
    mark = np.full(nn, -1, np.int64)
    deg = np.zeros(nn, np.int64)
    for n in range(nn):
        for k in range(eptr[n], eptr[n + 1]):
            e = elist[k]
            for a in range(nen):
                m = tets[e, a]
                if mark[m] != n:
                    mark[m] = n
                    deg[n] += 1
    nptr = np.zeros(nn + 1, np.int64)
    for n in range(nn):
        nptr[n + 1] = nptr[n] + deg[n]
    nbr = np.empty(nptr[nn], np.int64)
    mark[:] = -1
    for n in range(nn):
        c = nptr[n]
        for k in range(eptr[n], eptr[n + 1]):
            e = elist[k]
            for a in range(nen):
                m = tets[e, a]
                if mark[m] != n:
                    mark[m] = n
                    nbr[c] = m
                    c += 1
        nbr[nptr[n]:nptr[n + 1]] = np.sort(nbr[nptr[n]:nptr[n + 1]])
    # DOF rows: row 3n + i holds columns 3m + j for m in nbr(n), j = 0, 1, 2
    indptr = np.zeros(3 * nn + 1, np.int64)
    for n in range(nn):
        for i in range(3):
            indptr[3 * n + i + 1] = 9 * nptr[n] + 3 * deg[n] * (i + 1)
    indices = np.empty(indptr[3 * nn], np.int32)
    for n in range(nn):
        for i in range(3):
            s0 = indptr[3 * n + i]
            for k in range(deg[n]):
                for j in range(3):
                    indices[s0 + 3 * k + j] = 3 * nbr[nptr[n] + k] + j
    scatter = np.empty(ne * 900, np.int64)
    for e in range(ne):
        for a in range(nen):
            na = tets[e, a]
            lo0 = nptr[na]
            for b in range(nen):
                nb = tets[e, b]
                lo, hi = lo0, nptr[na + 1] - 1
                while lo < hi:                       # binary search of nb in nbr(na)
                    mid = (lo + hi) // 2
                    if nbr[mid] < nb:
                        lo = mid + 1
                    else:
                        hi = mid
                k = lo - lo0
                for i in range(3):
                    s0 = indptr[3 * na + i] + 3 * k
                    for j in range(3):
                        scatter[e * 900 + 30 * (3 * a + i) + 3 * b + j] = s0 + j
    return indptr, indices, scatter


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
