"""What every DSNM load term shares: the compiled-term container and the joint-torque mapping.

:class:`KernelTerms` holds the arrays the compiled kernel (``kernel._term_loads``) evaluates, so a
model with such terms keeps the compiled right-hand side, Jacobian and BDF integrator (a Python
:class:`~solvers.dsnm.model.LoadTerm` makes every evaluation a Python call). Each term module of
this package builds its rows (``term.kernel_terms()``) and keeps a numpy reference evaluation
(``term(t, r, A, v, w, q, qd) -> (F, T)``) that the tests compare the kernel with. SI units; inertial
frame = the DSNM's body frame (x forward, y along the spar at φD = 0, z down).
"""
from __future__ import annotations

import math
from dataclasses import dataclass, fields

import numpy as np

__all__ = ["KernelTerms", "ccm_spring_index", "joint_torque_reference", "JL_COLS", "DIST_COLS"]

#: columns of ``KernelTerms.joint_data`` (one row of a joint law, see :class:`KernelTerms`)
JL_COLS = ("side", "x0", "phi_sc", "c0", "c1", "c2", "c3", "c4", "c5", "cv", "tf", "v0", "cq")
#: columns of ``KernelTerms.dist_data`` (one station of a distributed force)
#: (lin_ij / quad_ij: the force along link axis i from the velocity along axis j, row-major)
DIST_COLS = ("arm_x", "arm_y", "arm_z") + tuple(f"{f}_{i}{j}" for f in ("lin", "quad") for i in "xyz" for j in "xyz")


_INDEX_FIELDS = ("drag_link", "spring_index", "joint_int", "dist_link")


def _i64(n: int, w: int | None = None) -> np.ndarray:
    return np.zeros(n if w is None else (n, w), dtype=np.int64)


@dataclass(frozen=True)
class KernelTerms:
    """Load terms evaluated inside the compiled kernel (``kernel._term_loads``). All SI.

    * drag_link (nd,) link of each blade-element station; drag_data (nd, 7): arm (3) from the link CM
      and spar axis (3), both in link axes, and c = ½ ρ Cd · area (kg/m) — dF = −c |vn| vn with vn the
      velocity normal to the axis (:mod:`.drag`).
    * spring_index (nq,) spring joint (``Model.springs`` order) and spring_data (nq, 5): c0 (N·m),
      c1 (N·m/rad), c3 (N·m/rad³), Tf (N·m), v0 (rad/s) of an extra bending torque
      Tq = c0 + c1 q + c3 q³ + Tf tanh(q̇/v0) (sign of the spring's ks·q; :mod:`.joint_torque`).
    * mass_damping (1,): α (1/s) of the Rayleigh term −α(m v, I ω) (:mod:`.mass_damping`).
    * joint_int (nj, 5): spring, axis (0 φ, 1 θ, 2 ψ), gate (0 always, 1 one-sided: side·x > 0,
      2 in contact: q_φ/φsc − 1 > 0 with the row's own φsc), start and count of its knots in
      joint_knots; joint_data (nj, 13) = :data:`JL_COLS`: a generalised torque on that axis
      Tq = gate · [Σ c_k x^k (k ≤ 5) + pwl(x) + cv q̇ + Tf tanh(q̇/v0) + cq |q̇| q̇], x = q − x0,
      pwl the piecewise-linear law through (knots, values) with its end segments extended;
      joint_knots: for each row its knots then their values (:mod:`.joint_law`).
    * dist_link (ns,) link of each station; dist_data (ns, 21) = :data:`DIST_COLS`: arm from the link
      CM (link axes) and the 3×3 matrices L, Q (row-major) of the force f_i = −Σ_j (L_ij u_j +
      Q_ij |u_j| u_j) (N), u the station's velocity in link axes (:mod:`.distributed`).
    """

    drag_link: np.ndarray
    drag_data: np.ndarray
    spring_index: np.ndarray
    spring_data: np.ndarray
    mass_damping: np.ndarray
    joint_int: np.ndarray = None
    joint_data: np.ndarray = None
    joint_knots: np.ndarray = None
    dist_link: np.ndarray = None
    dist_data: np.ndarray = None

    def __post_init__(self) -> None:
        defaults = {"joint_int": _i64(0, 5), "joint_data": np.zeros((0, len(JL_COLS))), "joint_knots": np.zeros(0),
                    "dist_link": _i64(0), "dist_data": np.zeros((0, len(DIST_COLS)))}
        for k, v in defaults.items():
            if getattr(self, k) is None:
                object.__setattr__(self, k, v)

    @classmethod
    def empty(cls) -> "KernelTerms":
        return cls(_i64(0), np.zeros((0, 7)), _i64(0), np.zeros((0, 5)), np.zeros(1))

    def merged(self, o: "KernelTerms") -> "KernelTerms":
        """Both sets of terms (mass-damping coefficients add; knot offsets of ``o`` shift)."""
        ji = np.asarray(o.joint_int, dtype=np.int64).reshape(-1, 5).copy()
        ji[:, 3] += len(self.joint_knots)
        return KernelTerms(np.concatenate([self.drag_link, o.drag_link]).astype(np.int64),
                           np.concatenate([self.drag_data, o.drag_data]).reshape(-1, 7),
                           np.concatenate([self.spring_index, o.spring_index]).astype(np.int64),
                           np.concatenate([self.spring_data, o.spring_data]).reshape(-1, 5),
                           self.mass_damping + o.mass_damping,
                           np.concatenate([np.asarray(self.joint_int).reshape(-1, 5), ji]).astype(np.int64),
                           np.concatenate([self.joint_data, o.joint_data]).reshape(-1, len(JL_COLS)),
                           np.concatenate([self.joint_knots, o.joint_knots]).astype(float),
                           np.concatenate([self.dist_link, o.dist_link]).astype(np.int64),
                           np.concatenate([self.dist_data, o.dist_data]).reshape(-1, len(DIST_COLS)))

    def arrays(self) -> tuple:
        """The kernel's argument tuple (tdi, tdf, tqi, tqf, tga, jli, jld, jlk, dsi, dsd)."""
        return tuple(np.ascontiguousarray(getattr(self, f.name), dtype=np.int64 if f.name in _INDEX_FIELDS else float)
                     for f in fields(self))

    @property
    def count(self) -> int:
        """Number of compiled rows (stations, joint rows, and 1 for a nonzero mass damping)."""
        return (len(self.drag_link) + len(self.spring_index) + len(self.joint_int) + len(self.dist_link)
                + int(float(self.mass_damping[0]) != 0.0))


def ccm_spring_index(model) -> int:
    """Index in ``model.springs`` of the CCM's compliant joint (layout placement 0)."""
    lay = model.layout
    if not lay.placements:
        raise ValueError("the layout has no CCM (placements is empty); this effect acts at the CCM's joint")
    pl = lay.placements[0]
    st = pl.center_frac * lay.reach_m(pl.spar) if hasattr(lay, "reach_m") else pl.center_frac * lay.les_reach_m
    best, bd = None, math.inf
    for k, s in enumerate(model.springs):
        if s.kind == "cj" and s.spar == pl.spar and abs(s.station_m - st) < bd:
            best, bd = k, abs(s.station_m - st)
    if best is None:
        raise ValueError("the model has no compliant joint for the CCM")
    return best


def joint_torque_reference(A: np.ndarray, inner: int, outer: int, R0: np.ndarray, Tq: np.ndarray) -> np.ndarray:
    """Numpy reference of the kernel's joint-torque mapping: link torques (nb, 3) of a generalised
    torque Tq (3,) on the joint angles q (eq. 3.25) of ``outer`` relative to ``inner`` (−1 = ground)
    with rest offset R0: τ = B(−Qᵀ Tq) on the outer link, −τ on the inner (B = A_inner R0)."""
    from solvers.dsnm.kernel import joint_angles_jac

    Ai = A[inner] if inner >= 0 else np.eye(3)
    B = Ai @ R0
    R = B.T @ A[outer]
    _q, Q = joint_angles_jac(np.ascontiguousarray(R))
    tau = B @ (-(Q.T @ np.asarray(Tq, float)))
    T = np.zeros((A.shape[0], 3))
    T[outer] += tau
    if inner >= 0:
        T[inner] -= tau
    return T


def check_spring(model, spring: int) -> int:
    """``spring`` as a valid index into ``model.springs`` (ValueError naming it otherwise)."""
    n = len(model.springs)
    if int(spring) != spring or not 0 <= spring < n:
        raise ValueError(f"spring = {spring!r} must be an index of model.springs in [0, {n - 1}]")
    return int(spring)


def check_axis(axis: int) -> int:
    if axis not in (0, 1, 2):
        raise ValueError(f"axis = {axis!r} must be 0 (bending φ), 1 (twist θ) or 2 (sweep ψ)")
    return int(axis)
