"""Quasi-static nonlinear FE of a CCM with self-contact (SPEC §4; dissertation §2.3, §5.3).

Total Lagrangian quadratic tetrahedra (C3D10 node order), a hyperelastic law
from :mod:`solvers.fe.material`, clamped rigid root face, rigid tip face moved
by a reference point at the tip-face centroid with 6 DOFs (translation u0 and
rotation vector θ; tip node i sits at X0 + u0 + R(θ)(X_i − X0)), pure moments
M work-conjugate to θ (as a CalculiX *RIGID BODY rotation node), frictionless
penalty contact between the gap faces, Newton–Raphson with a backtracking
line search and automatic load-step cutback. A step that will not converge
ends its case with the last converged state and a status text; the caller
never sees an exception from the physics.

Tip rotations (φ, θ, ψ) are the components along x, y, z of the rotation
vector of the tip face's rigid rotation (rad).
"""
from __future__ import annotations

import math
from dataclasses import replace
import time
import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as spla
from scipy.linalg import solve_triangular as _solve_triangular

from geometry.validate import check_positive, check_range
from solvers.progress import Progress, report

from .contact import PenaltyContact
from ._assemble import csr_pattern, deformation_gradient, element_forces_tangent, green_lagrange
from .elements import geometry_at_qp
from .material import LinearElastic, MultilinearElastic, delrin
from .mesh import FEMesh, as_femesh
# the value types live in .results (re-exported here for compatibility)
from .results import CaseResult, CCMResponse, LoadCase, StepStatus, mass_properties, standard_cases

__all__ = ["LoadCase", "StepStatus", "CaseResult", "CCMResponse", "FESolver", "standard_cases",
           "rotvec_to_matrix", "solve_ccm"]


# --------------------------------------------------------------------------- rotations
def _skew(v):
    return np.array([[0, -v[2], v[1]], [v[2], 0, -v[0]], [-v[1], v[0], 0]])


def rotvec_to_matrix(th: np.ndarray) -> np.ndarray:
    """Rodrigues: rotation vector (rad) -> 3×3 rotation matrix."""
    th = np.asarray(th, dtype=float)
    t = math.sqrt(float(th @ th))
    K = _skew(th)
    if t < 1e-6:
        return np.eye(3) + K * (1 - t * t / 6) + K @ K * (0.5 - t * t / 24)
    return np.eye(3) + math.sin(t) / t * K + (1 - math.cos(t)) / t ** 2 * K @ K


def _rot_derivs(th: np.ndarray, h1: float = 1e-5, h: float = 1e-4):
    """dR/dθ_j (3,3,3) and d²R/dθ_j dθ_k (3,3,3,3) by central differences (error ~1e-10, ~1e-8)."""
    E1 = np.eye(3) * h1
    dR = np.stack([(rotvec_to_matrix(th + E1[j]) - rotvec_to_matrix(th - E1[j])) / (2 * h1) for j in range(3)])
    E = np.eye(3) * h
    d2 = np.empty((3, 3, 3, 3))
    for j in range(3):
        for k in range(3):
            d2[j, k] = (rotvec_to_matrix(th + E[j] + E[k]) - rotvec_to_matrix(th + E[j] - E[k])
                        - rotvec_to_matrix(th - E[j] + E[k]) + rotvec_to_matrix(th - E[j] - E[k])) / (4 * h * h)
    return dR, d2


# --------------------------------------------------------------------------- solver
try:                                       # CHOLMOD (SuiteSparse, LGPL) through scikit-sparse (BSD)
    from sksparse import cholmod as _cholmod
except ImportError:                        # pragma: no cover - optional fast path
    _cholmod = None

import os as _os
_DEBUG = bool(_os.environ.get("FE_DEBUG"))


class _Diverged(Exception):
    pass


class _LowRank:
    """Preconditioner (F + U C Uᵀ)⁻¹ by the Woodbury identity: F⁻¹y − Z (C⁻¹ + UᵀZ)⁻¹ Uᵀ F⁻¹y,
    Z = F⁻¹U, for a factor F (solve callable, also of n×m blocks) of a contact-free reduced
    tangent and the rank-one contact terms c_i u_i u_iᵀ (u_i = Pᵀ∂g_i, c_i = k·s' N/m).

    The columns z_i = F⁻¹u_i are cached by contact pair (slave node, master triangle) for the
    life of F and reused while ‖u_i − ũ_i‖ ≤ reuse·‖u_i‖ (ũ_i the vector they were computed for;
    the preconditioner then uses ũ_i, consistently); new or moved pairs are solved as one block."""

    def __init__(self, fac, reuse: float):
        self.fac = fac
        self.reuse = reuse
        self.cache: dict[int, tuple[np.ndarray, np.ndarray]] = {}

    def preconditioner(self, keys: np.ndarray, U: np.ndarray, c: np.ndarray):
        keep = c > 1e-12 * max(float(c.max()), 1e-300) if len(c) else np.zeros(0, bool)
        keys, U, c = keys[keep], U[:, keep], c[keep]
        m = len(keys)
        if m == 0:
            return self.fac
        new = []
        for j, k in enumerate(keys.tolist()):
            hit = self.cache.get(k)
            if hit is None or np.linalg.norm(U[:, j] - hit[0]) > self.reuse * np.linalg.norm(U[:, j]):
                new.append(j)
        if new:
            Zn = np.asarray(self.fac(np.ascontiguousarray(U[:, new]))).reshape(len(U), len(new))
            for i, j in enumerate(new):
                self.cache[int(keys[j])] = (U[:, j].copy(), Zn[:, i].copy())
        Ut = np.column_stack([self.cache[int(k)][0] for k in keys])
        Z = np.column_stack([self.cache[int(k)][1] for k in keys])
        S = np.diag(1.0 / c) + Ut.T @ Z
        S = 0.5 * (S + S.T)
        Si = np.linalg.inv(S)
        fac = self.fac

        def apply(y):
            x0 = fac(y)
            return x0 - Z @ (Si @ (Ut.T @ x0))
        return apply


class FESolver:
    """Prepared FE model of one mesh: call :meth:`run` with load cases.

    mesh: TetMesh-like (see :func:`solvers.fe.mesh.as_femesh`); material: a law
    of :mod:`solvers.fe.material`; contact_penalty: dimensionless penalty
    factor (k_N = factor·E·A/h); contact: None = automatic (on when the mesh
    has both gap groups), True requires them, False turns it off.
    """

    #: changes whenever a change of the solver can change its results (evaluation caches key on it)
    VERSION = "5"  # 5 (session 9): the Woodbury contact path and pairing hysteresis (fe19); the graded default mesh (mesh19); fe20 (session 10) changes the tips by ≤ 1e-11 relative only (rounding): not bumped

    def __init__(self, mesh, material: LinearElastic | MultilinearElastic | None = None,
                 contact: bool | None = None, contact_penalty: float = 10.0,
                 max_iter: int = 25, tol: float = 1e-6, linear_solver: str = "auto"):
        self.material = material or delrin()
        has_gap = hasattr(mesh, "face_groups") and {"gap_root_side", "gap_tip_side"} <= set(dict(mesh.face_groups))
        if contact is None:
            contact = has_gap
        req = ("root", "tip") + (("gap_root_side", "gap_tip_side") if contact else ())
        self.mesh: FEMesh = as_femesh(mesh, required=req)
        check_positive("contact_penalty", contact_penalty)
        self.max_iter = int(check_range("max_iter", max_iter, 2, 500))
        self.tol = check_positive("tol", tol)
        if linear_solver not in ("auto", "direct", "amg"):
            raise ValueError(f"linear_solver = {linear_solver!r} is not allowed; choose one of ['amg', 'auto', 'direct']")
        self.linear_solver = linear_solver
        m = self.mesh
        X, T = m.points_m, m.tets
        self.X = X
        self.nn = len(X)
        self.dN, self.wdet, _ = geometry_at_qp(X, T)             # mesh element order
        self.dN = np.ascontiguousarray(self.dN)
        self.wdet = np.ascontiguousarray(self.wdet)
        self.edofs = (3 * T[:, :, None] + np.arange(3)).reshape(len(T), 30)
        # the assembly loops visit the elements sorted by their lowest node number: gmsh numbers the
        # mid-edge nodes far from the vertices (median node-number span of an element 2/3 of the
        # node count on BTSCM456A), so in mesh order consecutive elements write rows all over the
        # 18 MB CSR data; sorted, with an int32 scatter index, the scatter is 2–3× faster (session 10)
        order = np.argsort(T.min(axis=1), kind="stable")
        Ta = np.ascontiguousarray(T[order], dtype=np.int64)
        self._tets64 = Ta
        self._dN_a = np.ascontiguousarray(self.dN[order])
        self._wdet_a = np.ascontiguousarray(self.wdet[order])
        self._edofs_a = self.edofs[order]
        # CSR pattern for element matrices (scatter index into the data array, assembly order)
        indptr, indices, scatter = csr_pattern(Ta, self.nn)
        A = sp.csr_matrix((np.ones(len(indices)), indices, indptr), shape=(3 * self.nn,) * 2)
        self._pattern = A
        self._scatter = scatter.astype(np.int32) if A.nnz < 2 ** 31 else scatter
        self._ndata = A.nnz
        # mass properties (eq. 2.3)
        mp = mass_properties(X, T, self.material.rho_kg_m3)
        self.volume_m3, self.mass_kg = mp.volume_m3, mp.mass_kg
        self.centroid_m, self.inertia_kg_m2 = mp.centroid_m, mp.inertia_kg_m2
        # boundary sets
        root, tip = m.nodes["root"], m.nodes["tip"]
        self.tip_nodes = tip
        self.X0 = X[tip].mean(axis=0)
        self.dtip = X[tip] - self.X0
        fixed = np.zeros(self.nn, bool)
        fixed[root] = True
        fixed[tip] = True
        self.free_nodes = np.where(~fixed)[0]
        self.free_dofs = (3 * self.free_nodes[:, None] + np.arange(3)).ravel()
        self.nfree = len(self.free_dofs)
        self.ndof = self.nfree + 6
        self.contact = None
        if contact:
            self.contact = PenaltyContact(X, m.faces["gap_tip_side"], m.faces["gap_root_side"],
                                          self.material.E_pa, contact_penalty)
        self.E_scale = self.material.E_pa
        self._preload_done = {}           # (preload, steps) -> converged preload states
        self._fac = None                  # solve callable of the last factorised tangent
        self._chol_symbolic = None        # (CHOLMOD symbolic factor, indices, indptr)
        #: CHOLMOD fill-reducing ordering: its nested dissection (METIS bisection + constrained
        #: minimum degree) gives a factor 2.5–5 % smaller than its default (METIS here) on the four
        #: reference CCMs' default meshes, AMD one 12–23 % larger (decisions.md, session 10)
        self.chol_ordering = "nesdis"
        self.gmres_restart = 40
        self.refactor_after = 12
        #: contact terms by a low-rank (Woodbury) update of the contact-free factor instead of a
        #: refactorisation (:meth:`_solve_lowrank`, session 9)
        self.lowrank_contact = True
        #: a pair's F⁻¹u is reused while its reduced ∂g moved by less than this (relative)
        self.lowrank_reuse = 1e-2
        self._lowrank = None
        self._K_el = None
        #: a factorisation costs about this many preconditioned GMRES iterations (0.85 s vs 0.02 s on
        #: BTSCM456A's 35 k DOF): the factor is renewed once the iterations beyond two a solve since it
        #: was made exceed this (ski-rental rule; see :meth:`_stale`)
        self.refactor_budget = 40.0
        self._excess = 0.0
        #: semi-smooth Newton: the contact set of the linearised step (see :meth:`_contact_step`);
        #: on BTSCM456A's downstroke 21 instead of 42 Newton iterations (decisions.md, session 7)
        self.predictive_contact = True
        #: the contact curvature term in the tangent once the contact set has settled (see
        #: _newton); off: it saved no iteration on BTSCM456A (the faceted master is only C0)
        self.contact_curvature = False
        self._amg_failed = False
        self._last_shifted = False
        self.n_shifted = 0                # steps with a shifted (indefinite) tangent
        self.n_factor = 0
        self.n_gmres_iter = 0
        self.n_iterative = 0

    # ---- kinematics of the reduced unknowns
    def _full_u(self, q: np.ndarray) -> np.ndarray:
        u = np.zeros((self.nn, 3))
        u.reshape(-1)[self.free_dofs] = q[:self.nfree]
        u0, th = q[self.nfree:self.nfree + 3], q[self.nfree + 3:]
        R = rotvec_to_matrix(th)
        u[self.tip_nodes] = u0 + self.dtip @ (R - np.eye(3)).T
        return u

    def _P(self, th: np.ndarray, dR: np.ndarray) -> sp.csr_matrix:
        """Map δq -> δu_full (3N × ndof)."""
        nt = len(self.tip_nodes)
        rows = [self.free_dofs]
        cols = [np.arange(self.nfree)]
        vals = [np.ones(self.nfree)]
        tdofs = 3 * self.tip_nodes[:, None] + np.arange(3)                   # (nt,3)
        # translation
        rows.append(tdofs.ravel()); cols.append(np.tile(self.nfree + np.arange(3), nt)); vals.append(np.ones(3 * nt))
        # rotation: d(R d)/dθ_j = dR[j] @ d
        Jt = np.einsum("jik,nk->nij", dR, self.dtip)                          # (nt,3 comp,3 θ)
        rows.append(np.repeat(tdofs.ravel(), 3))
        cols.append(np.tile(self.nfree + 3 + np.arange(3), 3 * nt))
        vals.append(Jt.ravel())
        return sp.csr_matrix((np.concatenate(vals), (np.concatenate(rows), np.concatenate(cols))),
                             shape=(3 * self.nn, self.ndof))

    # ---- element physics
    def _internal(self, u: np.ndarray, want_K: bool = True):
        """Internal nodal forces f (3N,) N and tangent K (3N×3N CSR) N/m at displacement
        u (N,3) m, by the compiled element loops of :mod:`solvers.fe._assemble`."""
        F = deformation_gradient(u, self._tets64, self._dN_a)
        Eg, detmin = green_lagrange(F)
        if not detmin > 0:
            raise _Diverged("an element inverted (det F <= 0)")
        ne, nq = Eg.shape[:2]
        S6, D = self.material.stress_tangent(Eg.reshape(-1, 3, 3))
        S6 = np.ascontiguousarray(S6.reshape(ne, nq, 6))
        D = np.ascontiguousarray(np.broadcast_to(D, (ne * nq, 6, 6)).reshape(ne, nq, 6, 6)) if want_K \
            else np.zeros((1, 1, 6, 6))
        fe, data = element_forces_tangent(F, S6, D, self._dN_a, self._wdet_a, self._scatter, self._ndata, want_K)
        f = np.bincount(self._edofs_a.ravel(), fe.ravel(), minlength=3 * self.nn)
        K = None
        if want_K:
            K = sp.csr_matrix((data, self._pattern.indices, self._pattern.indptr), shape=self._pattern.shape)
        return f, K

    def _internal_numpy(self, u: np.ndarray, want_K: bool = True):
        """Vectorised numpy reference of :meth:`_internal` (same f and K; kept for the test
        that checks the compiled loops against it; the elements in assembly order)."""
        ue = u[self._tets64]                                                 # (ne,10,3)
        H = np.einsum("eai,eqaj->eqij", ue, self._dN_a)                           # du_i/dX_j
        F = H + np.eye(3)
        detF = np.linalg.det(F)
        if not np.all(detF > 0):
            raise _Diverged("an element inverted (det F <= 0)")
        Eg = 0.5 * (np.einsum("eqki,eqkj->eqij", F, F) - np.eye(3))
        ne, nq = Eg.shape[:2]
        S6, D = self.material.stress_tangent(Eg.reshape(-1, 3, 3))
        S6 = S6.reshape(ne, nq, 6)
        # B (ne,nq,6,10,3): B[...,I, a, i]
        dN = self._dN_a
        B = np.empty((ne, nq, 6, 10, 3))
        for r_, (I, J) in enumerate(((0, 0), (1, 1), (2, 2), (1, 2), (0, 2), (0, 1))):
            if I == J:
                B[:, :, r_] = dN[..., I, None] * F[:, :, None, :, I]
            else:
                B[:, :, r_] = dN[..., I, None] * F[:, :, None, :, J] + dN[..., J, None] * F[:, :, None, :, I]
        B = B.reshape(ne, nq, 6, 30)
        w = self._wdet_a
        Bw = (B * w[:, :, None, None]).reshape(ne, nq * 6, 30).transpose(0, 2, 1)   # (ne,30,nq·6)
        fe = np.matmul(Bw, S6.reshape(ne, nq * 6, 1))[..., 0]
        f = np.bincount(self._edofs_a.ravel(), fe.ravel(), minlength=3 * self.nn)
        K = None
        if want_K:
            D = D.reshape(ne, nq, 6, 6)
            DB = np.matmul(D, B).reshape(ne, nq * 6, 30)
            Ke = np.matmul(Bw, DB)
            # geometric stiffness: (dN_a S dN_b) δ_ik
            S = np.empty((ne, nq, 3, 3))
            S[..., 0, 0], S[..., 1, 1], S[..., 2, 2] = S6[..., 0], S6[..., 1], S6[..., 2]
            S[..., 1, 2] = S[..., 2, 1] = S6[..., 3]
            S[..., 0, 2] = S[..., 2, 0] = S6[..., 4]
            S[..., 0, 1] = S[..., 1, 0] = S6[..., 5]
            G = np.matmul(np.matmul(dN, S) * w[:, :, None, None], dN.transpose(0, 1, 3, 2)).sum(axis=1)
            Ke = Ke.reshape(ne, 10, 3, 10, 3)
            Ke += G[:, :, None, :, None] * np.eye(3)[None, None, :, None, :]
            data = np.bincount(self._scatter, Ke.ravel(), minlength=self._ndata)
            K = sp.csr_matrix((data, self._pattern.indices, self._pattern.indptr), shape=self._pattern.shape)
        return f, K

    def _stress(self, u: np.ndarray):
        """Cauchy von Mises at quadrature points (ne,nq) Pa."""
        ue = u[self.mesh.tets]
        F = np.einsum("eai,eqaj->eqij", ue, self.dN) + np.eye(3)
        Eg = 0.5 * (np.einsum("eqki,eqkj->eqij", F, F) - np.eye(3))
        ne, nq = Eg.shape[:2]
        S6, _ = self.material.stress_tangent(Eg.reshape(-1, 3, 3))
        S6 = S6.reshape(ne, nq, 6)
        S = np.empty((ne, nq, 3, 3))
        S[..., 0, 0], S[..., 1, 1], S[..., 2, 2] = S6[..., 0], S6[..., 1], S6[..., 2]
        S[..., 1, 2] = S[..., 2, 1] = S6[..., 3]
        S[..., 0, 2] = S[..., 2, 0] = S6[..., 4]
        S[..., 0, 1] = S[..., 1, 0] = S6[..., 5]
        J = np.linalg.det(F)
        sig = np.einsum("eqiI,eqIJ,eqjJ->eqij", F, S, F) / J[..., None, None]
        dev = sig - np.trace(sig, axis1=2, axis2=3)[..., None, None] * np.eye(3) / 3
        return np.sqrt(1.5 * np.einsum("eqij,eqij->eq", dev, dev))

    # ---- residual and tangent in reduced unknowns
    def _system(self, q: np.ndarray, M: np.ndarray, want_K: bool = True):
        th = q[self.nfree + 3:]
        u = self._full_u(q)
        f, K = self._internal(u, want_K)
        nc = 0
        Kc = None
        if self.contact is not None:
            fi, fv, rr, cc, kv, st = self.contact.evaluate(self.X + u)
            nc = st.n_active
            f = f + np.bincount(fi, fv, minlength=3 * self.nn)
            if want_K and len(kv):
                Kc = sp.csr_matrix((kv, (rr, cc)), shape=K.shape)
        dR, d2R = _rot_derivs(th)
        P = self._P(th, dR)
        r = P.T @ f
        r[self.nfree + 3:] -= M
        self._P_last = P
        Kr = None
        if want_K:
            ft = f.reshape(-1, 3)[self.tip_nodes]                             # (nt,3)
            Gth = np.einsum("ni,jkil,nl->jk", ft, d2R, self.dtip)
            Kr = self._reduce(K, dR, Gth)
            self._K_el = Kr                          # the reduced tangent without the contact terms
            self._K_pd = None
            if Kc is not None:                       # contact couples nodes outside the element pattern
                Kr = Kr + (P.T @ (Kc @ P)).tocsr()
                kk = self.contact.last_curvature
                if kk is not None:
                    # the same tangent without the contact curvature part (positive definite
                    # where K is not): the preconditioner when K cannot be Cholesky-factorised
                    Kk = sp.csr_matrix((kk, (rr, cc)), shape=K.shape)
                    self._K_pd = (Kr, lambda Kr=Kr, Kk=Kk, P=P: (Kr - P.T @ (Kk @ P)).tocsr())
        return r, Kr, nc

    def _reduction_maps(self) -> None:
        """Index maps of PᵀKP for the fixed element pattern (built once): free–free block
        gathered from K's data, free–tip and tip–tip blocks through the tip's 3N×6 map T."""
        A = sp.csr_matrix((np.arange(1, self._ndata + 1, dtype=float), self._pattern.indices,
                           self._pattern.indptr), shape=self._pattern.shape)
        tdofs = (3 * self.tip_nodes[:, None] + np.arange(3)).ravel()
        fr = A[self.free_dofs]
        sub = {}
        for name, Mx in (("ff", fr[:, self.free_dofs]), ("ft", fr[:, tdofs]), ("tt", A[tdofs][:, tdofs])):
            Mx = Mx.tocsr()
            Mx.sort_indices()
            sub[name] = (Mx.data.astype(np.int64) - 1, Mx.indices.copy(), Mx.indptr.copy(), Mx.shape)
        nf = self.nfree
        idx_ff, ind_ff, ptr_ff, _ = sub["ff"]
        ptr_ft = sub["ft"][2]
        rows_ft = np.where(np.diff(ptr_ft) > 0)[0]                             # free rows touching the tip
        nrf = len(rows_ft)
        cnt = np.diff(ptr_ff)
        cnt_r = np.concatenate([cnt, np.full(6, nrf + 6)])
        cnt_r[rows_ft] += 6
        ptr = np.concatenate([[0], np.cumsum(cnt_r)]).astype(np.int64)
        row_of = np.repeat(np.arange(nf), cnt)
        pos_ff = ptr[row_of] + np.arange(len(idx_ff)) - ptr_ff[row_of]
        pos_ft = (ptr[rows_ft] + cnt[rows_ft])[:, None] + np.arange(6)             # (nrf,6)
        start = ptr[nf:nf + 6]
        pos_tf = start[:, None] + np.arange(nrf)                                   # (6,nrf)
        pos_tt = (start + nrf)[:, None] + np.arange(6)                             # (6,6)
        ind = np.empty(ptr[-1], dtype=np.int32)
        ind[pos_ff] = ind_ff
        ind[pos_ft] = nf + np.arange(6)
        ind[pos_tf] = rows_ft
        ind[pos_tt] = nf + np.arange(6)
        self._red = dict(sub=sub, rows_ft=rows_ft, ptr=ptr, ind=ind, pos_ff=pos_ff, pos_ft=pos_ft,
                         pos_tf=pos_tf, pos_tt=pos_tt)

    def _reduce(self, K: sp.csr_matrix, dR: np.ndarray, Gth: np.ndarray) -> sp.csr_matrix:
        """Reduced tangent PᵀKP + Gθ (ndof×ndof CSR) of a full tangent K on the element
        pattern; equal to the sparse triple product, without it (K is symmetric)."""
        if getattr(self, "_red", None) is None:
            self._reduction_maps()
        m = self._red
        sub = m["sub"]
        nt = len(self.tip_nodes)
        T = np.zeros((nt, 3, 6))
        T[:, :, :3] = np.eye(3)
        T[:, :, 3:] = np.einsum("jik,nk->nij", dR, self.dtip)
        T = T.reshape(3 * nt, 6)
        idx, ind, ptr, shp = sub["ft"]
        C = sp.csr_matrix((K.data[idx], ind, ptr), shape=shp) @ T                  # (nfree,6)
        idx, ind, ptr, shp = sub["tt"]
        Ctt = T.T @ (sp.csr_matrix((K.data[idx], ind, ptr), shape=shp) @ T)
        Ctt[3:, 3:] += Gth
        data = np.empty(len(m["ind"]))
        data[m["pos_ff"]] = K.data[sub["ff"][0]]
        Cr = C[m["rows_ft"]]
        data[m["pos_ft"]] = Cr
        data[m["pos_tf"]] = Cr.T
        data[m["pos_tt"]] = Ctt
        return sp.csr_matrix((data, m["ind"], m["ptr"]), shape=(self.ndof, self.ndof))

    def _solve(self, K: sp.csr_matrix, r: np.ndarray, rtol: float = 1e-9, lowrank=None) -> np.ndarray:
        """Solve K x = r to ‖Kx − r‖ ≤ rtol·‖r‖: GMRES right-preconditioned by the last
        sparse LU factor of a (recent) tangent, refactorising when one restart cycle
        (``gmres_restart`` iterations) does not reach the tolerance.

        lowrank: None, or the contact part of K as (keys, dofs (m,12), ∂g (m,12), c (m,)) with
        K = K_el + Σ c·(Pᵀ∂g)(Pᵀ∂g)ᵀ, K_el the reduced tangent of the last :meth:`_system`: then
        only K_el is ever factorised (its pattern never changes, so neither does the symbolic
        analysis) and the contact terms enter the preconditioner by the Woodbury identity
        (:class:`_LowRank`) instead of a refactorisation (session 9)."""
        if lowrank is not None and _cholmod is not None and getattr(self, "_K_el", None) is not None:
            x = self._solve_lowrank(K, r, rtol, lowrank)
            if x is not None:
                return x
            if len(lowrank[0]) == 0 and K is self._K_el:
                # the contact-free tangent is K itself and CHOLMOD just refused it: the shifted
                # descent step directly (the full path would try the same factorisation again)
                x = self._shifted_step(K, r)
                if x is not None:
                    return x
        # "auto" takes AMG only without CHOLMOD: smoothed-aggregation CG never converged on these
        # tangents (the 6 tip unknowns; indefinite ones abort CG), and in the 40 x 10 study it
        # cost the > 60 000-DOF thin-hinge designs ~2 min each before falling back (session 8)
        self._last_shifted = False
        use_amg = self.linear_solver == "amg" or (self.linear_solver == "auto" and self.ndof > 60000
                                                   and _cholmod is None)
        if use_amg and not self._amg_failed:
            import pyamg
            ml = pyamg.smoothed_aggregation_solver(K, B=self._rigid_modes(), symmetry="symmetric",
                                                   max_coarse=500)
            x = ml.solve(r, tol=min(rtol, 1e-10), accel="cg", maxiter=500)
            if np.all(np.isfinite(x)) and np.linalg.norm(K @ x - r) <= rtol * np.linalg.norm(r):
                return x
            self._amg_failed = True
            # CG did not reach the tolerance (the 6 rigid tip unknowns sit badly in the
            # aggregation): fall through to the direct path rather than return a poor step
        if self._fac is not None:
            x = self._gmres(K, r, rtol, self._fac)
            if x is not None:
                return x
        self._lowrank = None                         # a factor of the full K: not an elastic one
        return self._factorise(K, r, rtol)

    def _solve_lowrank(self, K: sp.csr_matrix, r: np.ndarray, rtol: float, lowrank) -> np.ndarray | None:
        """GMRES on K x = r preconditioned by (F + U C Uᵀ)⁻¹, F the factor of a recent
        contact-free reduced tangent (refactorised from the current one when GMRES is slow),
        U C Uᵀ the rank-one contact terms of ``lowrank`` (see :meth:`_solve`). None when the
        contact-free tangent cannot be Cholesky-factorised (the caller then takes the full path)."""
        keys, dofs, dg, c = lowrank
        P = self._P_last
        m = len(keys)
        if m:
            E = sp.csr_matrix((dg.ravel(), (dofs.ravel(), np.repeat(np.arange(m), 12))), shape=(3 * self.nn, m))
            U = (P.T @ E).toarray()
        else:
            U = np.zeros((self.ndof, 0))
        for attempt in range(2):
            lr = self._lowrank
            if lr is None:
                Kel = self._K_el
                self.n_factor += 1
                self._excess = 0.0
                if _DEBUG:
                    print("    factorise (contact-free tangent)", flush=True)
                try:
                    F = self._cholesky(Kel)
                except _cholmod.CholmodError:
                    self._chol_symbolic = None
                    return None
                self._fac = None
                self._lowrank = lr = _LowRank(F, self.lowrank_reuse)
            prec = lr.preconditioner(keys, U, c)
            x, its = self._gmres(K, r, rtol, prec, drop=False, with_count=True)
            if x is not None:
                if self._stale(its):
                    self._lowrank = None             # slow convergence: refactorise next time
                return x
            self._lowrank = None                     # no convergence in one cycle: refactorise now
        return None

    def _gmres(self, K: sp.csr_matrix, r: np.ndarray, rtol: float, fac, drop: bool = True,
               with_count: bool = False):
        """One restart cycle (≤ ``gmres_restart`` iterations) of GMRES on K x = r, right-
        preconditioned by the factor ``fac`` (K·F⁻¹ y = r, x = F⁻¹ y: GMRES then minimises the
        true residual; left preconditioning stopped on a tiny preconditioned residual whose true
        residual was 1e-7). None when the true residual does not reach rtol·‖r‖; more than
        ``refactor_after`` iterations drop the factor (refactorised at the next solve).

        Flexible form (Saad 1993): the preconditioned basis z_j = F⁻¹v_j is kept and
        x = Σ y_j z_j, so a solve of k iterations applies F⁻¹ k times (scipy's gmres applied it
        k + 2 times: once more for its closing residual and once for x = F⁻¹y; session 10).
        Arnoldi by classical Gram–Schmidt with one reorthogonalisation (CGS2), Givens rotations
        for the least-squares problem min ‖β e₁ − H̄ y‖."""
        rn = float(np.linalg.norm(r))
        n, mx = len(r), max(int(self.gmres_restart), 1)
        if rn == 0.0:
            x = np.zeros(n)
            return (x, 0) if with_count else x
        V = np.empty((mx + 1, n))
        Z = np.empty((mx, n))
        H = np.zeros((mx + 1, mx))
        cs, sn = np.zeros(mx), np.zeros(mx)
        g = np.zeros(mx + 1)
        g[0] = rn
        V[0] = r / rn
        k = 0
        for j in range(mx):
            Z[j] = fac(V[j])
            w = K @ Z[j]
            h = V[:j + 1] @ w
            w -= h @ V[:j + 1]
            h2 = V[:j + 1] @ w                        # CGS2: the second pass
            w -= h2 @ V[:j + 1]
            h += h2
            hn = float(np.linalg.norm(w))
            for i in range(j):                        # the earlier rotations on the new column
                h[i], h[i + 1] = cs[i] * h[i] + sn[i] * h[i + 1], -sn[i] * h[i] + cs[i] * h[i + 1]
            d = math.hypot(float(h[j]), hn)
            cs[j], sn[j] = (h[j] / d, hn / d) if d > 0 else (1.0, 0.0)
            H[:j, j] = h[:j]
            H[j, j] = d
            g[j + 1] = -sn[j] * g[j]
            g[j] = cs[j] * g[j]
            k = j + 1
            if abs(g[j + 1]) <= rtol * rn or hn <= 1e-14 * d or not np.isfinite(hn):
                break
            V[j + 1] = w / hn
        self.n_gmres_iter += k
        y = np.zeros(k)
        if np.all(np.isfinite(H[:k, :k])) and np.all(np.diag(H[:k, :k]) != 0):
            y = _solve_triangular(H[:k, :k], g[:k])
        x = y @ Z[:k]
        if _DEBUG:
            print(f"    gmres {k} its rtol {rtol:.1e} -> {np.linalg.norm(K @ x - r) / max(rn, 1e-300):.1e}", flush=True)
        if np.all(np.isfinite(x)) and np.linalg.norm(K @ x - r) <= rtol * rn:
            self.n_iterative += 1
            if drop and self._stale(k):
                self._fac = None                     # slow convergence: refactorise next time
            return (x, k) if with_count else x
        return (None, k) if with_count else None

    def _stale(self, its: int) -> bool:
        """Whether the factor should be renewed after a solve that took ``its`` GMRES iterations:
        more than ``refactor_after`` in this solve, or more than ``refactor_budget`` iterations
        beyond two a solve summed since the factor was made (then the iterations a fresher factor
        would have saved have paid for a factorisation; session 9)."""
        self._excess += max(its - 2, 0)
        if its > self.refactor_after or self._excess > self.refactor_budget:
            self._excess = 0.0
            return True
        return False

    def _cholesky(self, K: sp.csr_matrix):
        """CHOLMOD factor of the symmetric K (supernodal, ``chol_ordering``), reusing the symbolic analysis
        while K's sparsity pattern is unchanged. Raises ``CholmodError`` when K is not positive definite."""
        # K is symmetric, so its CSR arrays are the CSC arrays of K (no copy)
        Kc = sp.csc_matrix((K.data, K.indices, K.indptr), shape=K.shape)
        sym = self._chol_symbolic
        if sym is None or not (len(sym[1]) == len(K.indices) and np.array_equal(sym[1], K.indices)
                               and np.array_equal(sym[2], K.indptr)):
            F = _cholmod.analyze(Kc, mode="supernodal", ordering_method=self.chol_ordering)
            self._chol_symbolic = sym = (F, K.indices.copy(), K.indptr.copy())
        F = sym[0]
        F.cholesky_inplace(Kc)
        return F

    def _factorise(self, K: sp.csr_matrix, r: np.ndarray, rtol: float) -> np.ndarray:
        """Factorise K (kept as the preconditioner of later solves) and solve K x = r.

        CHOLMOD's supernodal Cholesky (scikit-sparse) when it is installed: its symbolic
        analysis (fill-reducing ordering) is kept while K's pattern stays the same, so a
        refactorisation is numeric only; a K that is not positive definite gets the shifted
        descent step of :meth:`_shifted_step` (session 8); without scikit-sparse (or when no
        shift works) SuperLU in symmetric mode (diagonal pivots, minimum degree on K + Kᵀ),
        then SuperLU with partial pivoting."""
        self.n_factor += 1
        self._excess = 0.0
        if _DEBUG:
            print("    factorise", flush=True)
        if _cholmod is not None:
            refused = False
            try:
                F = self._cholesky(K)
                x = F(r)
                if np.all(np.isfinite(x)) and np.linalg.norm(K @ x - r) <= max(rtol, 1e-8) * np.linalg.norm(r):
                    self._fac = F
                    return x
            except _cholmod.CholmodError:                      # not positive definite
                self._chol_symbolic = None
                refused = True
            pd = getattr(self, "_K_pd", None)
            if pd is not None and pd[0] is K:
                # indefinite only through the contact curvature term: factorise the tangent
                # without it and solve the full K by GMRES preconditioned with that factor
                Kp = pd[1]()
                try:
                    F = self._cholesky(Kp)
                    self._fac = F
                    x = self._gmres(K, r, rtol, F)
                    if x is not None:
                        return x
                except _cholmod.CholmodError:
                    self._chol_symbolic = None
            x = self._shifted_step(K, r) if refused else None
            if x is not None:
                return x
            if _DEBUG:
                print("  CHOLMOD refused: SuperLU", flush=True)
        Kc = K.tocsc()
        try:
            lu = spla.splu(Kc, permc_spec="MMD_AT_PLUS_A", diag_pivot_thresh=0.0,
                           options=dict(SymmetricMode=True))
            x = lu.solve(r)
            if np.all(np.isfinite(x)) and np.linalg.norm(K @ x - r) <= max(rtol, 1e-8) * np.linalg.norm(r):
                self._fac = lu.solve
                return x
        except RuntimeError:                                  # exactly singular pivot
            pass
        lu = spla.splu(Kc, permc_spec="MMD_AT_PLUS_A")
        self._fac = lu.solve
        return lu.solve(r)

    def _shifted_step(self, K: sp.csr_matrix, r: np.ndarray) -> np.ndarray | None:
        """Solution of (K + τ·|diag K|) x = r for the smallest τ = 1e-4·10ᵏ (k ≤ 6) that CHOLMOD
        accepts: the step for a tangent that is not positive definite (issue 17, session 8).

        Far from equilibrium (a predictor that overshoots, a thin hinge at 20–30° of bending
        with its tip-rotation term Gθ) the reduced tangent can be indefinite; its Newton step
        heads for a saddle and SuperLU (the old fallback) cost ~10× a Cholesky on these meshes.
        The shifted matrix is positive definite, so the step descends the potential energy;
        near a stable equilibrium the tangent is positive definite again and the plain Newton
        step returns (the converged state is decided by the residual alone). The factor is
        not kept (the next solve factorises the true tangent). None when no τ works."""
        d = np.abs(K.diagonal())
        d = np.where(d > 0, d, d.max())
        tau = 1e-4
        for _ in range(7):
            Ks = (K + sp.diags(tau * d)).tocsc()
            try:
                F = _cholmod.analyze(Ks, mode="supernodal", ordering_method=self.chol_ordering)
                F.cholesky_inplace(Ks)
                x = F(r)
            except _cholmod.CholmodError:
                tau *= 10.0
                continue
            if not np.all(np.isfinite(x)):
                return None
            self.n_shifted += 1
            self._fac = None
            self._last_shifted = True
            if _DEBUG:
                print(f"  indefinite tangent: shifted by {tau:.0e}·|diag K|", flush=True)
            return x
        return None

    def _contact_step(self, K, r, rtol: float = 1e-9):
        """Newton correction with the contact set of the linearised step (semi-smooth Newton).

        The penalty force of a slave node is k·⟨−g⟩ (zero once separated); K and r hold it
        linearised at the current gaps for the nodes in contact now. The step is solved, every
        candidate node's linearised gap g + ∂g·δu evaluated, and the model's contact set made
        to agree with it: a node in contact now whose linearised gap opens has its terms taken
        out (its penalty would otherwise pull it back like glue, releasing one node per Newton
        iteration), a separated node near the master that the step pushes through gets
        k·∂g⊗∂g and the force k·g·∂g. Re-solved until the set is stable (≤ 8 passes; the
        intermediate passes only decide the set, so they are solved to 1e-3). With
        ``predictive_contact`` off, the plain Newton step."""
        if self.contact is None:
            return self._solve(K, -r, rtol)
        dofs_n, dg_n, g_n, k_n = self.contact.candidates
        dofs_a, dg_a, g_a, Ke_a, f_a = self.contact.active_terms
        low = self.lowrank_contact and not self.contact.curvature
        keys_a, c_a = self.contact.active_keys, self.contact.active_coef
        keys_n = self.contact.candidate_keys

        def lowrank(in_a, in_n):
            # the contact part of the model tangent as Σ c·(Pᵀ∂g)(Pᵀ∂g)ᵀ (see :class:`_LowRank`)
            if not low:
                return None
            return (np.concatenate([keys_a[in_a], keys_n[in_n]]),
                    np.concatenate([dofs_a[in_a], dofs_n[in_n]]),
                    np.concatenate([dg_a[in_a], dg_n[in_n]]),
                    np.concatenate([c_a[in_a], k_n[in_n]]))
        in_a = np.ones(len(g_a), bool)                    # model set among the active pairs
        in_n = np.zeros(len(g_n), bool)                   # model set among the near candidates
        if not self.predictive_contact or len(g_n) + len(g_a) == 0:
            return self._solve(K, -r, rtol, lowrank(in_a, in_n))
        P = self._P_last
        Km, rm = K, r
        loose = max(rtol, 1e-3)
        dq = self._solve(Km, -rm, loose, lowrank(in_a, in_n))
        rn = float(np.linalg.norm(rm))
        for _ in range(8):
            du = P @ dq
            new_a = g_a + np.einsum("ij,ij->i", dg_a, du[dofs_a]) < self.contact.delta
            new_n = g_n + np.einsum("ij,ij->i", dg_n, du[dofs_n]) < 0
            if np.array_equal(new_a, in_a) and np.array_equal(new_n, in_n):
                break
            in_a, in_n = new_a, new_n
            out, add = np.where(~in_a)[0], np.where(in_n)[0]
            dofs = np.concatenate([dofs_a[out], dofs_n[add]])
            blocks = np.concatenate([-Ke_a[out], k_n[add, None, None] * dg_n[add, :, None] * dg_n[add, None, :]])
            df = np.concatenate([-f_a[out], (k_n[add] * g_n[add])[:, None] * dg_n[add]])
            C = sp.csr_matrix((blocks.ravel(), (np.repeat(dofs, 12, axis=1).ravel(), np.tile(dofs, (1, 12)).ravel())),
                              shape=(3 * self.nn,) * 2)
            fc = np.bincount(dofs.ravel(), df.ravel(), minlength=3 * self.nn)
            Km, rm = (K + P.T @ C @ P).tocsr(), r + P.T @ fc
            rn = float(np.linalg.norm(rm))
            dq = self._solve_from(Km, -rm, dq, loose * rn, lowrank(in_a, in_n))
        if loose > rtol:
            dq = self._solve_from(Km, -rm, dq, rtol * rn, lowrank(in_a, in_n))
        return dq

    def _solve_from(self, K: sp.csr_matrix, b: np.ndarray, x0: np.ndarray, atol: float,
                    lowrank=None) -> np.ndarray:
        """Solve K x = b to ‖Kx − b‖ ≤ atol starting from x0 (a correction K e = b − K x0; the
        set passes of :meth:`_contact_step` change K by a few contact terms, so x0 is close)."""
        res = b - K @ x0
        rr = float(np.linalg.norm(res))
        if rr <= atol or self._last_shifted:        # a shifted (descent) step is not refined
            return x0
        return x0 + self._solve(K, res, min(0.5, atol / rr), lowrank)

    def _rigid_modes(self) -> np.ndarray:
        Xf = self.X[self.free_nodes] - self.X0
        B = np.zeros((self.ndof, 6))
        for i in range(3):
            B[np.arange(i, self.nfree, 3), i] = 1.0
            B[self.nfree + i, i] = 1.0
        for j, (a, b) in enumerate(((1, 2), (2, 0), (0, 1))):
            B[np.arange(a, self.nfree, 3), 3 + j] = -Xf[:, b]
            B[np.arange(b, self.nfree, 3), 3 + j] = Xf[:, a]
            B[self.nfree + 3 + (3 - a - b), 3 + j] = 1.0
        return B

    def _newton(self, q: np.ndarray, M: np.ndarray, ref: float):
        """Newton with backtracking line search. Returns (q, iterations, residual, converged, contact)."""
        if self.contact is not None:
            self.contact.curvature = False
        r, K, nc = self._system(q, M)
        nc_prev = nc
        if _DEBUG:
            print(f"  start |r| {np.linalg.norm(r):.3e}", flush=True)
        for it in range(1, self.max_iter + 1):
            # inexact Newton: the linear residual need only be a tenth of the Newton
            # tolerance in absolute terms (it then cannot decide convergence), and at
            # most half of ‖r‖ (a descent step). Eisenstat–Walker forcing, looser on early
            # iterations, was tried: the inexact first step cost an extra Newton
            # iteration more often than it saved (again in session 9 on the Woodbury path:
            # same Newton counts on BTSCM456A, 247 instead of 223 GMRES iterations).
            rn = float(np.linalg.norm(r))
            eta = float(np.clip(0.1 * self.tol * ref / max(rn, 1e-300), 1e-9, 0.5))
            dq = self._contact_step(K, r, eta)
            if not np.all(np.isfinite(dq)):
                return q, it, np.inf, False, nc
            # full Newton steps; halve when an element inverts; a backtracking guard on the
            # energy slope G(α) = δq·r(q + α δq) when the full step makes it worse by 10×
            # Trial points are evaluated without the tangent; it is assembled only at the
            # accepted point when another iteration follows.
            G0 = float(dq @ r)
            alpha, rnt, q_ok = 1.0, np.inf, None
            for trial in range(6):
                qt = q + alpha * dq
                try:
                    rt, _, nct = self._system(qt, M, want_K=False)
                except _Diverged:
                    alpha *= 0.5
                    continue
                q_ok, rnt = qt, float(np.linalg.norm(rt))
                G1 = float(dq @ rt)
                if abs(G1) <= 10 * abs(G0) or G0 >= 0 or trial >= 3:
                    break
                alpha *= 0.5
            if q_ok is None or not np.isfinite(rnt):
                return q, it, np.inf, False, nc
            q, nc = q_ok, nct
            if _DEBUG:
                print(f"  it {it} alpha {alpha:.3g} |r| {rnt:.3e} ref {ref:.3e} contact {nc}", flush=True)
            if rnt <= self.tol * ref:
                return q, it, rnt, True, nc
            if self.contact is not None:
                # the contact curvature term −k·s·∂²g (exact tangent, quadratic convergence) once
                # the contact set has settled: near equilibrium with the set of the last step;
                # far from it the term is indefinite and the Gauss–Newton part converges better
                self.contact.curvature = self.contact_curvature and rnt < 1e-2 * ref and nct == nc_prev
            nc_prev = nct
            r, K, nc = self._system(q, M)
        return q, self.max_iter, float(np.linalg.norm(r)), False, nc

    @staticmethod
    def _predict(hist: list, lam: float) -> np.ndarray:
        """Start of the Newton iteration at load fraction λ: the Lagrange polynomial through
        the last (up to three) converged states of the phase, extrapolated to λ. Quadratic
        extrapolation carries the second-order part of the tip's rigid rotation (the
        linear one leaves an O(Δθ²·d) mismatch between the tip face and the free nodes
        next to it, whose residual then costs a Newton iteration per increment)."""
        if len(hist) == 1:
            return hist[0][1].copy()
        lams = [h[0] for h in hist]
        q = np.zeros_like(hist[0][1])
        for i, (li, qi) in enumerate(hist):
            c = 1.0
            for j, lj in enumerate(lams):
                if j != i:
                    c *= (lam - lj) / (li - lj)
            q += c * qi
        return q

    def run_case(self, case: LoadCase, progress: Progress | None = None, frac0: float = 0.0,
                 frac1: float = 1.0) -> CaseResult:
        """Solve one load case; never raises for non-convergence (see CaseResult.status)."""
        q = np.zeros(self.ndof)
        if self.contact is not None:
            self.contact.reset_pairing()
        pre = np.asarray(case.preload_nm, float)
        ramp = np.asarray(case.moment_nm, float)
        # reference force for convergence: internal-force scale of the load
        Lc = max(np.abs(self.dtip).max(), 1e-6)
        ref = max(np.linalg.norm(pre) + np.linalg.norm(ramp), 1e-9) / Lc
        moments = [np.zeros(3)]
        rots = [np.zeros(3)]
        steps: list[StepStatus] = []
        status = "converged"
        ok_all = True
        phases = []
        if np.any(pre):
            phases.append(("preload", pre, np.zeros(3), case.preload_steps))
        phases.append(("ramp", ramp, pre, case.n_steps))
        curve = []
        ramp_start = 0
        ncon = 0
        total_steps = sum(p[3] for p in phases)
        done_steps = 0
        limit = case.stop_von_mises_pa
        curve_vm: list[float] = []
        stopped = False
        for pname, target, base, nsteps in phases:
            if pname == "ramp":
                curve.append([0.0, *q[self.nfree + 3:]])
                if limit is not None:
                    curve_vm.append(float(self._stress(self._full_u(q)).max()))
            key = (tuple(target), nsteps)
            if pname == "preload" and key in self._preload_done:
                # the same preload path on the same model was solved by an earlier case
                # (upstroke and downstroke share their +Mz preload): reuse its states
                q, pm, pr, ps, ncon = self._preload_done[key]
                q = q.copy()
                moments += [m.copy() for m in pm]
                rots += [x.copy() for x in pr]
                steps += [replace(st, note="preload reused from an earlier case") for st in ps]
                done_steps += nsteps
                continue
            n_moments, n_steps0 = len(moments), len(steps)
            lam, dlam = 0.0, 1.0 / nsteps
            hist = [(0.0, q.copy())]                 # converged (λ, q) of this phase
            min_dlam = 1.0 / nsteps / 64
            while lam < 1.0 - 1e-12:
                dl = min(dlam, 1.0 - lam)
                M = base + (lam + dl) * target
                q_start = self._predict(hist, lam + dl)
                try:
                    qn, its, res, ok, nc = self._newton(q_start, M, ref)
                except _Diverged:                    # the predictor inverted an element
                    ok = False
                if not ok and len(hist) > 1:         # retry from the last converged state
                    qn, its, res, ok, nc = self._newton(q.copy(), M, ref)
                if ok and pname == "ramp" and limit is not None:
                    vm_new = float(self._stress(self._full_u(qn)).max())
                    if vm_new > limit:               # past the limit: discard this state and stop
                        stopped = True
                        steps.append(StepStatus(float(lam + dl), its, True, float(res), int(nc),
                                                "past the stress limit: discarded"))
                        status = (f"stopped: peak von Mises {vm_new / 1e6:.1f} MPa would pass the "
                                  f"{limit / 1e6:.1f} MPa limit at {100 * (lam + dl):.1f}% of the ramp; "
                                  f"kept the state at {100 * lam:.1f}%")
                        break
                if ok:
                    lam += dl
                    q = qn
                    hist = (hist + [(lam, q.copy())])[-4:]
                    ncon = nc
                    moments.append(M.copy())
                    rots.append(q[self.nfree + 3:].copy())
                    if pname == "ramp":
                        curve.append([lam * target[case.curve_axis], *q[self.nfree + 3:]])
                        if limit is not None:
                            curve_vm.append(vm_new)
                    steps.append(StepStatus(float(lam), its, True, float(res), int(nc)))
                    done_steps = done_steps + dl * nsteps
                    report(progress, frac0 + (frac1 - frac0) * done_steps / total_steps,
                           f"{case.name}: {pname} {100 * lam:.0f}%")
                    if its <= 4:
                        dlam = min(dlam * 1.5, 1.0 / nsteps)
                else:
                    steps.append(StepStatus(float(lam + dl), its, False, float(res), int(nc), "cut back"))
                    dlam = dl / 2
                    if dlam < min_dlam:
                        status = (f"{pname} step did not converge at {100 * (lam + dl):.1f}% of the load "
                                  f"(increment cut back to {100 * dl:.2g}%); kept the last converged state "
                                  f"at {100 * lam:.1f}%")
                        ok_all = False
                        break
            if not ok_all:
                break
            if pname == "preload":
                self._preload_done[key] = (q.copy(), moments[n_moments:], rots[n_moments:],
                                           tuple(steps[n_steps0:]), ncon)
        u = self._full_u(q)
        vm = self._stress(u)
        nodal = np.zeros(self.nn)
        cnt = np.zeros(self.nn)
        np.add.at(nodal, self.mesh.tets.ravel(), np.repeat(vm.mean(axis=1), 10))
        np.add.at(cnt, self.mesh.tets.ravel(), 1)
        curve_a = np.array(curve) if curve else np.zeros((0, 4))
        return CaseResult(case.name, np.array(moments), np.array(rots), curve_a, q[self.nfree + 3:].copy(),
                          float(vm.max()), vm.max(axis=1), nodal / np.maximum(cnt, 1), u, ok_all, status,
                          tuple(steps), ncon, np.array(curve_vm) if limit is not None else None, stopped)

    def run(self, cases: list[LoadCase], progress: Progress | None = None) -> CCMResponse:
        """Run the cases in order; a case that does not converge keeps its last state."""
        t0 = time.perf_counter()
        out = {}
        for i, c in enumerate(cases):
            out[c.name] = self.run_case(c, progress, i / len(cases), (i + 1) / len(cases))
        report(progress, 1.0, "FE done")
        return CCMResponse(out, self.mass_kg, self.volume_m3, self.centroid_m, self.inertia_kg_m2,
                           self.ndof, time.perf_counter() - t0, "skfem-tl", self.X, self.mesh.tets)


def solve_ccm(mesh, cases: list[LoadCase] | None = None, material=None, backend: str = "native",
              progress: Progress | None = None, **kw) -> CCMResponse:
    """Convenience: FE response of a meshed CCM (backend "native" or "calculix")."""
    cases = standard_cases() if cases is None else cases
    if backend == "native":
        return FESolver(mesh, material, **kw).run(cases, progress)
    if backend == "calculix":
        from .calculix import run_calculix
        return run_calculix(mesh, cases, material, progress=progress, **kw)
    raise ValueError(f"backend = {backend!r} is not allowed; choose one of ['calculix', 'native']")
