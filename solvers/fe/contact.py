"""Frictionless penalty contact across the angled contact gap (dissertation §2.3).

Node-to-surface: every node of the slave faces ("gap_tip_side") is kept out of
the master surface ("gap_root_side"), whose quadratic triangles are split into
four flat sub-triangles through their midside nodes (exact for the planar gap
faces of the CCM). In the current configuration each slave node is projected
onto its nearest master sub-triangle; the signed gap is g = n·(x_s − x_m(ξ)),
with n the sub-triangle's outward normal (pointing toward the slave side). A
penetrating node (g < 0) stores energy ½ k_N g²; k_N = penalty·E·A_s/h, with
A_s the slave node's tributary area and h the mean slave-face size (so the
penetration stays ≈ h/penalty·σ/E). The penalty is C1-regularised over a
band δ = 2e-4·h: pressure k·s(−g) with s(x) = 0 for x ≤ −δ, (x + δ)²/(4δ) for
|x| < δ, x for x ≥ δ (a contact force of at most kδ/4 acts just before touch;
this removes the active-set chatter of a plain penalty). A slave node may project
up to ``edge_tol`` (barycentric) beyond its master triangle: the plane is extended
there, and the barycentrics λ of the projection are used unclipped, so the force
−k·s(−g)·∂g, ∂g = (n, −λ_a n, −λ_b n, −λ_c n), is the exact gradient of the penalty
energy (clipped λ made it non-conservative and the tangent 9–49 % off finite
differences along the Newton step for the edge nodes of BTSCM456A, which all project
outside by 0.1–0.25: Newton converged linearly). Tangent: k·s'·∂g⊗∂g, plus with
``curvature`` the exact −k·s·∂²g (∂²g by central differences of the exact gradient).
Pairing is refreshed every evaluation, with hysteresis: a slave node
keeps the master triangle it met last while that one is within ``pair_margin`` (barycentric)
of the best (without it a node at a kink or the border of the faceted master flipped between
two triangles every Newton iteration and the FSCM474A upstroke 2-cycled; session 9).
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.spatial import cKDTree

__all__ = ["PenaltyContact"]

_SUB = ((0, 3, 5), (1, 4, 3), (2, 5, 4), (3, 4, 5))


def _barycentric(a: np.ndarray, b: np.ndarray, c: np.ndarray, p: np.ndarray) -> np.ndarray:
    """Barycentric coordinates (λa, λb, λc) of points p in the planes of triangles (a, b, c), unclipped;
    any leading shape (..., 3) → (..., 3)."""
    v0, v1, v2 = b - a, c - a, p - a
    d00 = (v0 * v0).sum(-1); d01 = (v0 * v1).sum(-1); d11 = (v1 * v1).sum(-1)
    d20 = (v2 * v0).sum(-1); d21 = (v2 * v1).sum(-1)
    den = d00 * d11 - d01 * d01
    l1 = (d11 * d20 - d01 * d21) / den
    l2 = (d00 * d21 - d01 * d20) / den
    return np.stack([1 - l1 - l2, l1, l2], axis=-1)


def _gap_gradient(P: np.ndarray, sign: np.ndarray) -> np.ndarray:
    """∂g/∂(x_s, a, b, c) (m,4,3) of the signed distance g = n·(x_s − a) of slave x_s = P[:,0]
    from the plane of triangle (a, b, c) = P[:,1:4] (m,4,3) m, n = sign·(b−a)×(c−a)/|·|:
    (n, −λ_a n, −λ_b n, −λ_c n) with λ the barycentrics of the projection (unclipped)."""
    xs, a, b, c = P[:, 0], P[:, 1], P[:, 2], P[:, 3]
    m = np.cross(b - a, c - a)
    n = m / np.linalg.norm(m, axis=1, keepdims=True) * sign[:, None]
    g = np.einsum("ij,ij->i", xs - a, n)
    p = xs - g[:, None] * n
    lam = _barycentric(a, b, c, p)
    return np.concatenate([n[:, None], -lam[:, :, None] * n[:, None]], axis=1)


def _gap_derivatives(P: np.ndarray, sign: np.ndarray):
    """Gradient (m,12) and Hessian (m,12,12) of the plane distance of :func:`_gap_gradient`;
    the Hessian by central differences of the exact gradient (step 1e-6 of the triangle size:
    relative error ~1e-10), symmetrised."""
    m = len(P)
    G = _gap_gradient(P, sign).reshape(m, 12)
    if m == 0:
        return G, np.zeros((0, 12, 12))
    L = np.linalg.norm(P[:, 2] - P[:, 1], axis=1) + np.linalg.norm(P[:, 3] - P[:, 1], axis=1)
    eps = 1e-6 * L                                                      # (m,)
    E = np.eye(12).reshape(12, 4, 3)
    Pp = P[:, None] + eps[:, None, None, None] * E[None]                # (m,12,4,3)
    Pm = P[:, None] - eps[:, None, None, None] * E[None]
    s12 = np.repeat(sign, 12)
    Gp = _gap_gradient(Pp.reshape(-1, 4, 3), s12).reshape(m, 12, 12)
    Gm = _gap_gradient(Pm.reshape(-1, 4, 3), s12).reshape(m, 12, 12)
    H = (Gp - Gm) / (2 * eps[:, None, None])                            # H[:, j, :] = ∂G/∂x_j
    return G, 0.5 * (H + H.transpose(0, 2, 1))


def _tri_area(x: np.ndarray) -> np.ndarray:
    return 0.5 * np.linalg.norm(np.cross(x[:, 1] - x[:, 0], x[:, 2] - x[:, 0]), axis=1)


@dataclass
class ContactState:
    n_active: int
    max_penetration_m: float
    energy_j: float


class PenaltyContact:
    """Penalty contact between slave faces (m,6) and master faces (k,6)."""

    def __init__(self, X: np.ndarray, slave_faces: np.ndarray, master_faces: np.ndarray,
                 E_pa: float, penalty: float = 10.0):
        self.master = np.concatenate([master_faces[:, list(s)] for s in _SUB])   # (4k,3)
        self.slave = np.unique(slave_faces)
        sub_s = np.concatenate([slave_faces[:, list(s)] for s in _SUB])
        area = _tri_area(X[sub_s])
        trib = np.zeros(len(X))
        np.add.at(trib, sub_s.ravel(), np.repeat(area / 3, 3))
        h = np.sqrt(_tri_area(X[slave_faces[:, :3]]).mean())
        self.k = penalty * E_pa * trib[self.slave] / h
        self.h = h
        self.delta = 2e-4 * h
        # a slave node may project up to this (barycentric) distance beyond a master
        # triangle's edge and still meet it (the master surface is extended at its
        # border, so a corner sliding over the edge of the gap keeps its contact)
        self.edge_tol = 0.25
        #: curvature part −k·s·∂²g of the contact tangent (the exact second derivative)
        self.curvature = False
        #: pairing hysteresis (see :meth:`evaluate`): the master triangle each slave node met at the
        #: last evaluation (−1: none), None = off; :meth:`reset_pairing` clears it
        self.pair_memory = np.full(len(self.slave), -1, dtype=np.int64)
        self.pair_margin = 0.05
        self.exact_candidates = True
        # outward sense: the master normal must point from master toward the slave side
        xs, xm = X[self.slave].mean(axis=0), X[self.master].mean(axis=(0, 1))
        n = self._normals(X)
        self.sign = np.where(np.einsum("ij,j->i", n, xs - xm) >= 0, 1.0, -1.0)

    def _normals(self, x: np.ndarray) -> np.ndarray:
        t = x[self.master]
        n = np.cross(t[:, 1] - t[:, 0], t[:, 2] - t[:, 0])
        return n / np.linalg.norm(n, axis=1, keepdims=True)

    def reset_pairing(self) -> None:
        """Forget the pairing of the last evaluation (a new load case starts from scratch)."""
        if self.pair_memory is not None:
            self.pair_memory[:] = -1

    def evaluate(self, x: np.ndarray, n_near: int = 8):
        """Current positions x (n,3) -> (f_idx, f_val, K_rows, K_cols, K_vals, state).

        f is the contact force on nodes as an internal force (gradient of the
        penalty energy); indices are full DOF numbers 3·node + i.
        """
        t = x[self.master]                                   # (m,3,3)
        n = self._normals(x) * self.sign[:, None]
        self._cur_normals = n
        cent = t.mean(axis=1)
        xs = x[self.slave]
        tree = cKDTree(cent)
        kq = min(n_near, len(cent))
        _, cand = tree.query(xs, k=kq)
        cand = np.atleast_2d(cand).reshape(len(xs), kq)
        # project each slave onto each candidate plane; barycentric in-triangle test
        a, b, c = t[cand, 0], t[cand, 1], t[cand, 2]           # (ns,kq,3)
        nn = n[cand]
        g = np.einsum("skj,skj->sk", xs[:, None] - a, nn)
        p = xs[:, None] - g[..., None] * nn
        lam = _barycentric(a, b, c, p)
        outside = np.clip(-lam, 0, None).sum(-1)
        # prefer inside candidates, then smallest |g|; clip barycentrics to the triangle
        score = outside * 1e3 + np.abs(g) / max(self.h, 1e-30) * 1e-3
        best = np.argmin(score, axis=1)
        r = np.arange(len(xs))
        if self.pair_memory is not None:
            # pairing hysteresis: keep the master triangle of the last evaluation while it is still
            # acceptable and not worse than the best by more than ``pair_margin`` (barycentric);
            # a node at the kink or the border of the faceted master otherwise flips between two
            # triangles every Newton iteration, and Newton 2-cycles (FSCM474A upstroke, session 9)
            hit = cand == self.pair_memory[:, None]
            has = hit.any(axis=1)
            jp = np.argmax(hit, axis=1)
            keep = has & (outside[r, jp] < self.edge_tol) & (score[r, jp] <= score[r, best] + self.pair_margin * 1e3)
            best = np.where(keep, jp, best)
        gb, lb, tb = g[r, best], lam[r, best], cand[r, best]
        d = self.delta
        ok = (outside[r, best] < self.edge_tol) & (gb < d) & (gb > -1.0 * self.h)
        lu = lb.copy()                                # unclipped: the extended plane's ∂g
        lb = np.clip(lb, 0, 1)
        lb /= lb.sum(axis=1, keepdims=True)
        self.last_pairing = (gb, lb, tb, outside[r, best] < self.edge_tol)
        if self.pair_memory is not None:
            self.pair_memory = np.where(outside[r, best] < self.edge_tol, tb, -1)
        near = np.where((outside[r, best] < self.edge_tol) & (gb >= d) & (gb < self.h))[0]
        self.candidates = self._linear_terms(near, gb, lu if self.exact_candidates else lb, tb, n)
        nt = len(self.master)
        #: pair keys (slave index · n_master_triangles + triangle) of the near candidates
        self.candidate_keys = near * nt + tb[near]
        act = np.where(ok)[0]
        ga, ka = gb[act], self.k[act]
        nodes = np.column_stack([self.slave[act], self.master[tb[act]]])          # (na,4)
        dofs = (3 * nodes[:, :, None] + np.arange(3)).reshape(len(act), 12)
        # exact gradient and Hessian of the plane distance g(x_s, a, b, c) of each active pair
        # (unclipped barycentrics: the extended master plane, so the force is the gradient
        # of the penalty energy and the tangent below is its exact second derivative)
        dgv, H = _gap_derivatives(x[nodes], self.sign[tb[act]])
        x = -ga
        smooth = x < d
        sv = np.where(smooth, (x + d) ** 2 / (4 * d), x)         # s(−g)
        sp_ = np.where(smooth, (x + d) / (2 * d), 1.0)            # s'(−g)
        en = np.where(smooth, (x + d) ** 3 / (12 * d), 0.5 * x ** 2 + d * d / 6)
        fval = (-ka * sv)[:, None] * dgv
        Ke = (ka * sp_)[:, None, None] * dgv[:, :, None] * dgv[:, None, :]
        self.last_curvature = None
        if self.curvature and len(act):
            Kk = -(ka * sv)[:, None, None] * H
            Ke = Ke + Kk
            self.last_curvature = Kk.ravel()
        #: per active pair: (dofs (m,12), ∂g (m,12), g (m,), tangent (m,12,12), force (m,12))
        self.active_terms = (dofs, dgv, ga, Ke, fval)
        #: per active pair: its key (as candidate_keys) and the Gauss–Newton stiffness k·s'(−g) (N/m):
        #: without the curvature term its tangent block is k·s'·∂g⊗∂g (rank one)
        self.active_keys = act * nt + tb[act]
        self.active_coef = ka * sp_
        rows = np.repeat(dofs, 12, axis=1).ravel()
        cols = np.tile(dofs, (1, 12)).ravel()
        st = ContactState(len(act), float(max(0.0, -ga.min())) if len(act) else 0.0,
                          float((ka * en).sum()))
        return dofs.ravel(), fval.ravel(), rows, cols, Ke.ravel(), st

    def _linear_terms(self, idx, gb, lb, tb, n):
        """(dofs (m,12), dg (m,12), g (m,), k (m,)) of separated slave nodes near the master."""
        nodes = np.column_stack([self.slave[idx], self.master[tb[idx]]])
        coef = np.column_stack([np.ones(len(idx)), -lb[idx]])
        dg = (coef[:, :, None] * n[tb[idx]][:, None, :]).reshape(len(idx), 12)
        dofs = (3 * nodes[:, :, None] + np.arange(3)).reshape(len(idx), 12)
        return dofs, dg, gb[idx], self.k[idx]
