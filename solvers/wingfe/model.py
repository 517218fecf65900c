"""Assembled wing structure: nodes, co-rotational beams, joints, masses, supports.

Unknowns per node: u (3, m, global) and ψ (3, rad, global rotation vector).
Two nodes of a CCM joint share u. Supports: clamped nodes, pinned nodes (zero
displacement, free rotation: the DS root, §6.3.1), and nodes carried rigidly by
the shoulder, whose prescribed rotation about a fixed axis through the
wing-root pivot is the driver angle φDr(t) (§6.3.1: rigid shoulder, zero
displacement at the root, prescribed rotation). A collar (:meth:`add_collar`)
ties an LES node to a DS node the way the DSNM's LES–DS collar does (eq.
3.6–3.7), by penalty. Gravity acts on every mass (+z down, SPEC §1).
"""
from __future__ import annotations

from dataclasses import dataclass, field
from typing import Callable, Sequence

import numpy as np

from .beam import BeamSection, element_forces, element_kl, element_tangent, local_deformation
from .joint import joint_generalised
from .rotation import expm, left_jacobian, logm

__all__ = ["Structure", "frame_along"]

#: driver(t) -> (φ, φ̇, φ̈) in rad, rad/s, rad/s²
DriverFn = Callable[[float], tuple[float, float, float]]


def frame_along(axis: Sequence[float], up: Sequence[float] = (0.0, 0.0, 1.0)) -> np.ndarray:
    """Element reference frame E0 (columns [axis, n2, n3]) with n3 as close to ``up`` as possible."""
    a = np.asarray(axis, float)
    a = a / np.linalg.norm(a)
    u = np.asarray(up, float)
    if abs(a @ u) > 0.99:
        u = np.array([1.0, 0.0, 0.0])
    n2 = np.cross(u, a)
    n2 /= np.linalg.norm(n2)
    n3 = np.cross(a, n2)
    return np.column_stack([a, n2, n3])


@dataclass
class _Joint:
    a: int
    b: int
    law: object
    S: np.ndarray


@dataclass
class _Collar:
    """LES–DS collar (penalty form of the DSNM's eq. 3.6–3.7 collar).

    les, ds: node indices; d0, n0: DS axis and DS z (wing-plane normal) at the
    DS node in the reference pose; a1, a2: LES-node-fixed copies of the DS x and y
    axes in the reference pose; k_t (N/m) on the interface point's distance from the
    DS node's tangent line (sliding along the DS is free), k_r (N·m/rad) on
    n·R_L·a1 and n·R_L·a2 (the DS z stays normal to two LES-fixed vectors);
    beta (s): stiffness-proportional damping of the gap rates.
    """

    les: int
    ds: int
    d0: np.ndarray
    n0: np.ndarray
    a1: np.ndarray
    a2: np.ndarray
    k_t: float
    k_r: float
    beta: float


def collar_gap(q12: np.ndarray, X_les: np.ndarray, X_ds: np.ndarray, c: _Collar) -> np.ndarray:
    """Gaps (…, 5) of a collar: the LES point's offset normal to the DS tangent (3, m) and
    n·R_L·a1, n·R_L·a2 (2, rad). q12 = [u_L, ψ_L, u_D, ψ_D] (…, 12)."""
    xl = X_les + q12[..., 0:3]
    xd = X_ds + q12[..., 6:9]
    RL = expm(q12[..., 3:6])
    RD = expm(q12[..., 9:12])
    t = RD @ c.d0
    n = RD @ c.n0
    r = xl - xd
    gt = r - np.einsum("...i,...i->...", r, t)[..., None] * t
    g1 = np.einsum("...i,...i->...", n, RL @ c.a1)
    g2 = np.einsum("...i,...i->...", n, RL @ c.a2)
    return np.concatenate([gt, g1[..., None], g2[..., None]], -1)


def collar_generalised(q12: np.ndarray, X_les, X_ds, c: _Collar, h: float = 1e-7):
    """Gap g (5,) and J = ∂g/∂q12 (5×12) by central differences."""
    P = np.concatenate([q12 + h * np.eye(12), q12 - h * np.eye(12), q12[None]], 0)
    G = collar_gap(P, X_les, X_ds, c)
    return G[24], (G[:12] - G[12:24]).T / (2 * h)


class Structure:
    """Builder and evaluator of the wing FE model (SI units throughout).

    Build with :meth:`add_node`, :meth:`add_beam`, :meth:`add_mass`,
    :meth:`add_joint`, :meth:`clamp`, :meth:`carry`, then :meth:`finalize`.
    """

    def __init__(self, gravity: Sequence[float] = (0.0, 0.0, 9.81), lumped: bool = True):
        self.gravity = np.asarray(gravity, float)
        self.lumped = bool(lumped)
        self._X: list[np.ndarray] = []
        self._share: dict[int, int] = {}
        self._beams: list[tuple[int, int, BeamSection, np.ndarray]] = []
        self._masses: list[tuple[int, float, float]] = []
        self.joints: list[_Joint] = []
        self.collars: list[_Collar] = []
        self._clamped: set[int] = set()
        self._pinned: set[int] = set()
        self._carried: set[int] = set()
        #: nodes not moved with the shoulder by the initial field and the predictor (the DS)
        self.grounded: set[int] = set()
        #: optional hook(q, v, t) -> (q, v) adjusting the initial rigid field (e.g. the DS)
        self.initial_hook = None
        self.pivot = np.zeros(3)
        self.axis = np.array([1.0, 0.0, 0.0])
        self.driver: DriverFn | None = None
        self.final = False

    # ---- building -------------------------------------------------------
    def add_node(self, X: Sequence[float], share_translation_with: int | None = None) -> int:
        """New node at reference position X (m); optionally sharing u with another node."""
        self._X.append(np.asarray(X, float))
        i = len(self._X) - 1
        if share_translation_with is not None:
            self._share[i] = int(share_translation_with)
        return i

    def add_beam(self, n1: int, n2: int, sec: BeamSection, up: Sequence[float] = (0, 0, 1)) -> int:
        E0 = frame_along(self._X[n2] - self._X[n1], up)
        self._beams.append((n1, n2, sec, E0))
        return len(self._beams) - 1

    def add_mass(self, node: int, mass_kg: float, rot_inertia_kgm2: float = 0.0) -> None:
        """Point mass (and isotropic rotary inertia) at a node."""
        self._masses.append((node, float(mass_kg), float(rot_inertia_kgm2)))

    def add_joint(self, a: int, b: int, law, spar_frame: np.ndarray) -> None:
        """CCM super-element between coincident nodes a (inner) and b (outer)."""
        if self._share.get(b) != a:
            raise ValueError("add_joint: node b must be created with share_translation_with=a")
        self.joints.append(_Joint(a, b, law, np.asarray(spar_frame, float)))

    def clamp(self, node: int) -> None:
        self._clamped.add(node)

    def pin(self, node: int) -> None:
        """Zero displacement, free rotation (a spherical joint to the ground)."""
        self._pinned.add(node)

    def add_collar(self, les_node: int, ds_node: int, ds_axis, ds_normal, k_t: float, k_r: float,
                   beta: float = 0.0) -> None:
        """LES–DS collar between two nodes at (nearly) the same point (see :class:`_Collar`).

        ds_axis, ds_normal: DS axis and DS z in the reference pose (unit, orthogonal).
        The LES node's reference rotation is the identity, so a1 = DS x, a2 = DS y there.
        """
        d = np.asarray(ds_axis, float) / np.linalg.norm(ds_axis)
        n = np.asarray(ds_normal, float) / np.linalg.norm(ds_normal)
        x = np.cross(d, n)
        self.collars.append(_Collar(int(les_node), int(ds_node), d, n, x, d, float(k_t), float(k_r), float(beta)))

    def carry(self, node: int) -> None:
        """Node rigidly attached to the shoulder (moves with the driver)."""
        self._carried.add(node)

    def set_driver(self, driver: DriverFn, pivot=(0.0, 0.0, 0.0), axis=(1.0, 0.0, 0.0)) -> None:
        self.driver = driver
        self.pivot = np.asarray(pivot, float)
        a = np.asarray(axis, float)
        self.axis = a / np.linalg.norm(a)

    # ---- finalize -------------------------------------------------------
    def finalize(self) -> "Structure":
        nn = len(self._X)
        self.X = np.array(self._X)
        dof = -np.ones((nn, 6), int)
        k = 0
        for i in range(nn):
            if i in self._share:
                dof[i, :3] = dof[self._share[i], :3]
            else:
                dof[i, :3] = np.arange(k, k + 3)
                k += 3
            dof[i, 3:] = np.arange(k, k + 3)
            k += 3
        self.ndof = k
        self.dof = dof
        Xd = np.zeros(k)
        for i in range(nn):
            Xd[dof[i, :3]] = self.X[i]
        self.Xdof = Xd
        self.is_rot = np.zeros(k, bool)
        self.is_rot[dof[:, 3:].ravel()] = True
        pres = set()
        for i in self._clamped | self._carried:
            pres.update(dof[i].tolist())
        for i in self._pinned:
            pres.update(dof[i, :3].tolist())
        self.presc = np.array(sorted(pres), int)
        self.free = np.setdiff1d(np.arange(k), self.presc)
        self.carried = sorted(self._carried)
        self.clamped = sorted(self._clamped)
        self.pinned = sorted(self._pinned)
        self.grounded = set(self.grounded) | self._pinned
        if self._carried and self.driver is None:
            raise ValueError("carried nodes need a driver (set_driver)")
        # elements
        ne = len(self._beams)
        self.conn = np.array([[b[0], b[1]] for b in self._beams], int).reshape(ne, 2)
        self.E0 = np.array([b[3] for b in self._beams]).reshape(ne, 3, 3)
        self.X1 = self.X[self.conn[:, 0]]
        self.X2 = self.X[self.conn[:, 1]]
        self.l0 = np.linalg.norm(self.X2 - self.X1, axis=1)
        if np.any(self.l0 <= 0):
            raise ValueError("a beam element has zero length")
        self.Kl = np.array([element_kl(b[2], L) for b, L in zip(self._beams, self.l0)]).reshape(ne, 7, 7)
        self.beta = np.array([b[2].beta_s for b in self._beams])
        self.edof = np.concatenate([dof[self.conn[:, 0]], dof[self.conn[:, 1]]], 1)
        # mass
        M = np.zeros((k, k))
        for (n1, n2, sec, _), L in zip(self._beams, self.l0):
            m = sec.mass_per_m * L
            J = sec.rot_inertia_per_m * L / 2.0
            t1, t2 = dof[n1, :3], dof[n2, :3]
            if self.lumped:
                M[t1, t1] += m / 2
                M[t2, t2] += m / 2
            else:  # linear-interpolation translational consistent mass (frame invariant)
                M[t1, t1] += m / 3
                M[t2, t2] += m / 3
                M[t1, t2] += m / 6
                M[t2, t1] += m / 6
            for n in (n1, n2):
                r = dof[n, 3:]
                M[r, r] += J
        for node, m, J in self._masses:
            t, r = dof[node, :3], dof[node, 3:]
            M[t, t] += m
            M[r, r] += J
        self.M = M
        trans = ~self.is_rot
        self.f_grav = np.zeros(k)
        g = np.zeros(k)
        for i in range(nn):
            g[dof[i, :3]] = self.gravity
        self.f_grav = M @ (g * trans)
        self.mass_total = float(np.trace(M[np.ix_(trans, trans)]) / 3.0)
        self.final = True
        return self

    # ---- prescribed motion ---------------------------------------------
    def prescribed(self, t: float):
        """(q, v, a) of the prescribed DOFs at time t (full-length vectors, zeros elsewhere)."""
        q = np.zeros(self.ndof)
        v = np.zeros(self.ndof)
        a = np.zeros(self.ndof)
        if self.carried:
            phi, phid, phidd = self.driver(t)
            ax = self.axis
            R = expm(phi * ax)
            for i in self.carried:
                r0 = self.X[i] - self.pivot
                r = R @ r0
                td, rd = self.dof[i, :3], self.dof[i, 3:]
                q[td] = r - r0
                w = phid * ax
                v[td] = np.cross(w, r)
                a[td] = np.cross(phidd * ax, r) + np.cross(w, np.cross(w, r))
                q[rd] = phi * ax
                v[rd] = phid * ax
                a[rd] = phidd * ax
        return q, v, a

    # ---- evaluation -----------------------------------------------------
    def forces(self, q: np.ndarray, v: np.ndarray, want_tangent=False):
        """Internal resisting force f(q, v) (elastic + damping + joints), minus gravity.

        want_tangent: False → f only; True → (f, K, C) with K = ∂f/∂q (beams:
        elastic and damping by differences; joints: Jᵀ·K·J, J's own variation
        neglected) and C = ∂f/∂v; "material" → the same but the beams' K is the
        cheap material part Bᵀ·K_l·B (no geometric terms).
        """
        qe = q[self.edof]
        ve = v[self.edof]
        fe, fd, Ce, _, Km = element_forces(qe, ve, self.X1, self.X2, self.E0, self.l0, self.Kl, self.beta)
        n = self.ndof
        f = np.bincount(self.edof.ravel(), weights=(fe + fd).ravel(), minlength=n)
        K = C = None
        if want_tangent:
            if want_tangent == "material":
                Ke = Km
            else:
                Ke = element_tangent(qe, self.X1, self.X2, self.E0, self.l0, self.Kl, ve=ve, beta=self.beta)
            flat = (self.edof[:, :, None] * n + self.edof[:, None, :]).ravel()
            K = np.bincount(flat, weights=Ke.ravel(), minlength=n * n).reshape(n, n)
            C = np.bincount(flat, weights=Ce.ravel(), minlength=n * n).reshape(n, n)
        for jt in self.joints:
            ra, rb = self.dof[jt.a, 3:], self.dof[jt.b, 3:]
            idx = np.concatenate([ra, rb])
            qj, J = joint_generalised(q[ra], q[rb], jt.S)
            qdj = J @ v[idx]
            T, Kj, Cj = jt.law.torque(qj, qdj)
            f[idx] += J.T @ T
            if want_tangent:
                ix = np.ix_(idx, idx)
                K[ix] += J.T @ Kj @ J
                C[ix] += J.T @ Cj @ J
        for c in self.collars:
            idx = np.concatenate([self.dof[c.les], self.dof[c.ds]])
            g, J = collar_generalised(q[idx], self.X[c.les], self.X[c.ds], c)
            kd = np.array([c.k_t] * 3 + [c.k_r] * 2)
            gd = J @ v[idx]
            f[idx] += J.T @ (kd * (g + c.beta * gd))
            if want_tangent:
                ix = np.ix_(idx, idx)
                Kc = J.T @ (kd[:, None] * J)   # Gauss–Newton (g ≈ 0 at the constraint)
                K[ix] += Kc
                C[ix] += c.beta * Kc
        f -= self.f_grav
        if want_tangent:
            return f, K, C
        return f

    def collar_gaps(self, q: np.ndarray) -> np.ndarray:
        """(ncollar, 5) gaps of every collar (m, m, m, rad, rad) for a state q (ndof,)."""
        out = []
        for c in self.collars:
            idx = np.concatenate([self.dof[c.les], self.dof[c.ds]])
            out.append(collar_gap(q[idx], self.X[c.les], self.X[c.ds], c))
        return np.array(out).reshape(len(self.collars), 5)

    def strain_energy(self, q: np.ndarray) -> float:
        """Elastic energy of the beams ½Σ dᵀK_l d (J); joints excluded (non-conservative law)."""
        from . import beam
        if beam.USE_NUMBA:
            d = beam._k.deform_batch(np.ascontiguousarray(q[self.edof]), self.X1, self.X2, self.E0, self.l0)
        else:
            d = local_deformation(q[self.edof], self.X1, self.X2, self.E0, self.l0)
        return float(0.5 * np.einsum("ei,eij,ej->", d, self.Kl, d))

    def node_pose(self, q: np.ndarray, node: int):
        """Current position (m) and rotation matrix of a node."""
        x = self.X[node] + q[self.dof[node, :3]]
        return x, expm(q[self.dof[node, 3:]])

    def moment_load(self, q: np.ndarray, node: int, moment: np.ndarray) -> np.ndarray:
        """Generalised force of a spatial (fixed-direction) moment at a node: T(ψ)ᵀ·m."""
        f = np.zeros(self.ndof)
        r = self.dof[node, 3:]
        f[r] = left_jacobian(q[r]).T @ np.asarray(moment, float)
        return f

    def point_on_element(self, q: np.ndarray, e: int, xi: float) -> np.ndarray:
        """Position (m) of the beam axis at ξ ∈ [0, 1] of element e (cubic Hermite in the
        co-rotated frame). q may be (ndof,) or a history (nt, ndof) → (3,) or (nt, 3)."""
        qe = np.asarray(q)[..., self.edof[e]]
        x1 = self.X1[e] + qe[..., 0:3]
        dx = (self.X2[e] - self.X1[e]) + (qe[..., 6:9] - qe[..., 0:3])
        Q1 = expm(qe[..., 3:6]) @ self.E0[e]
        Q2 = expm(qe[..., 9:12]) @ self.E0[e]
        ln = np.linalg.norm(dx, axis=-1)[..., None]
        r1 = dx / ln
        qv = 0.5 * (Q1[..., :, 1] + Q2[..., :, 1])
        r3 = np.cross(r1, qv)
        r3 /= np.linalg.norm(r3, axis=-1)[..., None]
        r2 = np.cross(r3, r1)
        RrT = np.stack([r1, r2, r3], -2)
        t1 = logm(RrT @ Q1)
        t2 = logm(RrT @ Q2)
        n1 = xi - 2 * xi ** 2 + xi ** 3
        n2 = xi ** 3 - xi ** 2
        vloc = ln * (n1 * t1[..., 2:3] + n2 * t2[..., 2:3])
        wloc = -ln * (n1 * t1[..., 1:2] + n2 * t2[..., 1:2])
        return x1 + xi * dx + vloc * r2 + wloc * r3
