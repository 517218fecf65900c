"""Co-rotational 3D Euler–Bernoulli beam element (dissertation §6.3.1; Crisfield/Battini).

Each element has two nodes with unknowns (u, ψ): displacement (m, global) and
total rotation vector (rad, global). The element's rigid motion is removed by a
co-rotated frame: axis r1 along the current chord, r2/r3 from the mean of the
nodes' second axes. In that frame the 7 local deformations

    d = [l − l0, θ̄1 (3), θ̄2 (3)],   θ̄i = log(Rrᵀ·Ri·E0)

carry the linear cubic-Hermite Euler–Bernoulli energy ½·dᵀ·K_l·d (axial EA/l0,
torsion GJ/l0, bending EI/l0·[[4, 2], [2, 4]] in both planes). The internal force
is f = Bᵀ·K_l·d with B = ∂d/∂q computed by central differences, and the tangent
by central differences of f, so the element is exactly conservative in (u, ψ)
and needs no hand-derived spin algebra. Stiffness-proportional Rayleigh damping
acts on the deformation rates only: f_d = β·Bᵀ·K_l·B·q̇ (objective; a rigid
motion is not damped).
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from geometry.validate import check_positive, check_range
from .rotation import expm, logm

try:  # compiled kernels (same maths); the numpy code below is the reference
    from . import _kernels as _k
    USE_NUMBA = True
except Exception:  # pragma: no cover - numba missing
    USE_NUMBA = False

__all__ = ["BeamSection", "circular_section", "local_deformation", "element_kl",
           "element_forces", "element_tangent"]


@dataclass(frozen=True)
class BeamSection:
    """Cross-section and material of a beam, SI.

    ea_n: axial stiffness E·A (N); gj_nm2: torsional G·J (N·m²);
    ei2_nm2, ei3_nm2: bending stiffness about the element's local axes 2 and 3 (N·m²);
    mass_per_m: ρ·A (kg/m); rot_inertia_per_m: ρ·I_polar (kg·m), used for the
    (small) rotary inertia; beta_s: stiffness-proportional Rayleigh coefficient (s).
    """

    ea_n: float
    gj_nm2: float
    ei2_nm2: float
    ei3_nm2: float
    mass_per_m: float
    rot_inertia_per_m: float = 0.0
    beta_s: float = 0.0

    def __post_init__(self) -> None:
        for f in ("ea_n", "gj_nm2", "ei2_nm2", "ei3_nm2"):
            check_positive(f, getattr(self, f), "SI")
        check_positive("mass_per_m", self.mass_per_m, "kg/m", allow_zero=True)
        check_positive("rot_inertia_per_m", self.rot_inertia_per_m, "kg·m", allow_zero=True)
        check_positive("beta_s", self.beta_s, "s", allow_zero=True)


def circular_section(diameter_m: float, modulus_pa: float, density_kg_m3: float,
                     poisson: float = 0.3, beta_s: float = 0.0,
                     stiffness_scale: float = 1.0) -> BeamSection:
    """Solid round rod (SPEC §2 spars): A = πd²/4, I = πd⁴/64, J = 2I, G = E/(2(1+ν)).

    ``stiffness_scale`` multiplies E only (used for the near-rigid CCM bricks).
    """
    d = check_positive("diameter_m", diameter_m, "m")
    E = check_positive("modulus_pa", modulus_pa, "Pa") * stiffness_scale
    rho = check_positive("density_kg_m3", density_kg_m3, "kg/m³", allow_zero=True)
    nu = check_range("poisson", poisson, 0.0, 0.5, "")
    A = np.pi * d * d / 4.0
    I = np.pi * d ** 4 / 64.0
    G = E / (2.0 * (1.0 + nu))
    return BeamSection(ea_n=E * A, gj_nm2=G * 2 * I, ei2_nm2=E * I, ei3_nm2=E * I,
                       mass_per_m=rho * A, rot_inertia_per_m=rho * 2 * I, beta_s=beta_s)


def element_kl(sec: BeamSection, l0: float) -> np.ndarray:
    """Local 7×7 stiffness of d = [Δl, θ̄1x, θ̄1y, θ̄1z, θ̄2x, θ̄2y, θ̄2z] (x = element axis)."""
    K = np.zeros((7, 7))
    K[0, 0] = sec.ea_n / l0
    t = sec.gj_nm2 / l0
    K[np.ix_([1, 4], [1, 4])] = [[t, -t], [-t, t]]
    for idx, ei in (([2, 5], sec.ei2_nm2), ([3, 6], sec.ei3_nm2)):
        b = ei / l0
        K[np.ix_(idx, idx)] = [[4 * b, 2 * b], [2 * b, 4 * b]]
    return K


def local_deformation(qe: np.ndarray, X1: np.ndarray, X2: np.ndarray, E0: np.ndarray,
                      l0: np.ndarray) -> np.ndarray:
    """d (..., 7) of elements with unknowns qe (..., 12) = [u1, ψ1, u2, ψ2].

    X1, X2: reference node positions (..., 3) (m); E0: reference element frame
    (..., 3, 3), columns [axis, n2, n3]; l0: reference length (...).
    """
    Q1 = expm(qe[..., 3:6]) @ E0
    Q2 = expm(qe[..., 9:12]) @ E0
    dX = X2 - X1
    du = qe[..., 6:9] - qe[..., 0:3]
    dx = dX + du
    ln = np.sqrt(np.einsum("...i,...i->...", dx, dx))
    # l − l0 without cancellation (EA is large): (2·dX·du + du·du)/(l + l0)
    dl = (2.0 * np.einsum("...i,...i->...", dX, du) + np.einsum("...i,...i->...", du, du)) / (ln + l0)
    r1 = dx / ln[..., None]
    qv = 0.5 * (Q1[..., :, 1] + Q2[..., :, 1])
    r3 = np.cross(r1, qv)
    r3 /= np.sqrt(np.einsum("...i,...i->...", r3, r3))[..., None]
    r2 = np.cross(r3, r1)
    RrT = np.stack([r1, r2, r3], -2)  # rows = frame axes: Rrᵀ
    th1 = logm(RrT @ Q1)
    th2 = logm(RrT @ Q2)
    return np.concatenate([dl[..., None], th1, th2], -1)


def _steps(l0: np.ndarray, h: float) -> np.ndarray:
    """Per-DOF difference steps (..., 12): h·l0 for translations, h for rotations."""
    s = np.ones(l0.shape + (12,)) * h
    s[..., 0:3] *= l0[..., None]
    s[..., 6:9] *= l0[..., None]
    return s


def _b_matrix(qe, X1, X2, E0, l0, h=5e-6):
    """d and B = ∂d/∂qe (..., 7, 12) by central differences."""
    steps = _steps(l0, h)  # (...,12)
    eye = np.eye(12)
    pert = eye * steps[..., None, :]  # (...,12,12) row j = step on dof j
    qp = np.concatenate([qe[..., None, :] + pert, qe[..., None, :] - pert, qe[..., None, :]], -2)
    ex = (Ellipsis, None)
    dd = local_deformation(qp, X1[ex + (slice(None),)], X2[ex + (slice(None),)],
                           E0[(Ellipsis, None, slice(None), slice(None))], l0[ex])
    d0 = dd[..., 24, :]
    B = (dd[..., 0:12, :] - dd[..., 12:24, :]) / (2.0 * steps[..., :, None])  # (...,12,7)
    B = np.swapaxes(B, -1, -2)
    # axial row analytically (EA is large: finite-difference noise would dominate)
    dx = (X2 - X1) + (qe[..., 6:9] - qe[..., 0:3])
    r1 = dx / np.sqrt(np.einsum("...i,...i->...", dx, dx))[..., None]
    B[..., 0, :] = 0.0
    B[..., 0, 0:3] = -r1
    B[..., 0, 6:9] = r1
    return d0, B


def element_forces(qe, ve, X1, X2, E0, l0, Kl, beta):
    """Elastic and damping nodal forces (..., 12), damping matrix and material stiffness.

    Kl: (..., 7, 7) local stiffness; beta: (...) Rayleigh coefficients (s).
    Returns (f_elastic, f_damping, C, d, Km) with Km = Bᵀ·K_l·B (the tangent
    without geometric terms) and C = β·Km.
    """
    beta = np.asarray(beta, float)
    if USE_NUMBA and qe.ndim == 2:
        fe, fd, Km, d = _k.forces_batch_fast(np.ascontiguousarray(qe), np.ascontiguousarray(ve), X1, X2,
                                        np.ascontiguousarray(E0), l0, Kl, beta, 5e-6)
        return fe, fd, beta[:, None, None] * Km, d, Km
    d, B = _b_matrix(qe, X1, X2, E0, l0)
    fl = np.einsum("...ij,...j->...i", Kl, d)
    fe = np.einsum("...ji,...j->...i", B, fl)
    Km = np.einsum("...ji,...jk->...ik", B, Kl @ B)
    C = beta[..., None, None] * Km
    fd = np.einsum("...ij,...j->...i", C, ve)
    return fe, fd, C, d, Km


def element_tangent(qe, X1, X2, E0, l0, Kl, h=1e-4, ve=None, beta=None):
    """Tangent ∂f/∂qe (..., 12, 12) of the elastic force (symmetrised) plus, when
    ``ve`` and ``beta`` are given, of the damping force β·Bᵀ·K_l·B(q)·v; central differences."""
    if ve is None or beta is None:
        ve = np.zeros_like(qe)
        beta = np.zeros(qe.shape[:-1])
    if USE_NUMBA and qe.ndim == 2:
        return _k.tangent_batch(np.ascontiguousarray(qe), np.ascontiguousarray(ve), X1, X2,
                                np.ascontiguousarray(E0), l0, Kl, np.asarray(beta, float), 5e-6, h)
    steps = _steps(l0, h)
    pert = np.eye(12) * steps[..., None, :]
    qp = np.concatenate([qe[..., None, :] + pert, qe[..., None, :] - pert], -2)  # (...,24,12)
    ex = (Ellipsis, None)
    d, B = _b_matrix(qp, X1[ex + (slice(None),)], X2[ex + (slice(None),)],
                     E0[(Ellipsis, None, slice(None), slice(None))], l0[ex])
    Klx = Kl[(Ellipsis, None, slice(None), slice(None))]
    fl = np.einsum("...ij,...j->...i", Klx, d)
    f = np.einsum("...ji,...j->...i", B, fl)  # (...,24,12)
    Bv = np.einsum("...ij,...j->...i", B, ve[..., None, :])
    fd = beta[..., None, None] * np.einsum("...ji,...j->...i", B, np.einsum("...ij,...j->...i", Klx, Bv))
    K = (f[..., 0:12, :] - f[..., 12:24, :]) / (2.0 * steps[..., :, None])  # row j: ∂f/∂q_j
    Kd = (fd[..., 0:12, :] - fd[..., 12:24, :]) / (2.0 * steps[..., :, None])
    K = np.swapaxes(K, -1, -2)
    return 0.5 * (K + np.swapaxes(K, -1, -2)) + np.swapaxes(Kd, -1, -2)
