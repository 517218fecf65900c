"""Quadratic tetrahedra (10 nodes, skfem / CalculiX C3D10 node order).

Local nodes: 4 vertices, then edge midpoints (0,1), (1,2), (0,2), (0,3), (1,3), (2,3).
Shape functions in barycentric coordinates L: vertices L_i(2L_i − 1), edges
4 L_i L_j; integration by the 4-point degree-2 rule (as CalculiX C3D10).
"""
from __future__ import annotations

import numpy as np

__all__ = ["EDGES", "QP", "QW", "shape", "shape_grad_ref", "geometry_at_qp"]

EDGES = ((0, 1), (1, 2), (0, 2), (0, 3), (1, 3), (2, 3))
_a, _b = 0.5854101966249685, 0.1381966011250105
#: barycentric coordinates (L1, L2, L3) of the quadrature points; L0 = 1 − ΣL
QP = np.array([[_b, _b, _b], [_a, _b, _b], [_b, _a, _b], [_b, _b, _a]])
QW = np.full(4, 1.0 / 24.0)
_DL = np.array([[-1.0, -1, -1], [1, 0, 0], [0, 1, 0], [0, 0, 1]])


def _bary(xi: np.ndarray) -> np.ndarray:
    xi = np.atleast_2d(xi)
    return np.column_stack([1 - xi.sum(axis=1), xi])


def shape(xi: np.ndarray) -> np.ndarray:
    """Shape function values (npts, 10) at reference points xi (npts, 3)."""
    L = _bary(xi)
    N = np.empty((len(L), 10))
    N[:, :4] = L * (2 * L - 1)
    for k, (i, j) in enumerate(EDGES):
        N[:, 4 + k] = 4 * L[:, i] * L[:, j]
    return N


def shape_grad_ref(xi: np.ndarray) -> np.ndarray:
    """Reference gradients (npts, 10, 3)."""
    L = _bary(xi)
    G = np.empty((len(L), 10, 3))
    for i in range(4):
        G[:, i] = (4 * L[:, i] - 1)[:, None] * _DL[i]
    for k, (i, j) in enumerate(EDGES):
        G[:, 4 + k] = 4 * (L[:, j][:, None] * _DL[i] + L[:, i][:, None] * _DL[j])
    return G


def geometry_at_qp(X: np.ndarray, tets: np.ndarray, xi: np.ndarray = QP, w: np.ndarray = QW
                   ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Physical gradients dN/dX (ne, nq, 10, 3), weights detJ·w (ne, nq), detJ (ne, nq)."""
    Gr = shape_grad_ref(xi)                        # (nq,10,3)
    Xe = X[tets]                                   # (ne,10,3)
    J = np.einsum("eai,qaj->eqij", Xe, Gr)         # dX_i/dxi_j
    det = np.linalg.det(J)
    Jinv = np.linalg.inv(np.where(np.abs(det)[..., None, None] > 0, J, np.eye(3)))
    dN = np.einsum("qaj,eqji->eqai", Gr, Jinv)
    return dN, det * w[None, :], det
