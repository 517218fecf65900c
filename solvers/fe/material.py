"""Hyperelastic laws for the CCM FE (SPEC §3 App. C Delrin; dissertation §2.3).

Both laws are written in the Green–Lagrange strain E (total Lagrangian) and
return the second Piola–Kirchhoff stress S (Pa) and the material tangent
dS/dE in Voigt form (order 11, 22, 33, 23, 13, 12; engineering shear strains).

``LinearElastic`` is St Venant–Kirchhoff: S = λ tr(E) I + 2μ E (the law
CalculiX uses for *ELASTIC with NLGEOM, so the two engines solve one model).

``MultilinearElastic`` is the 3D generalisation of the Delrin uniaxial curve
(a "nonlinear elastic", deformation-theory law, as COMSOL's nonlinear elastic
material): linear bulk response p = K tr(E) with the small-strain bulk modulus
K = E0/(3(1−2ν)), and a deviatoric strain energy W_d(ε_eq) = ∫ F, where
ε_eq = sqrt(2/3 e:e), e = dev E, so that the von Mises stress of S equals
F(ε_eq). F is the uniaxial curve re-expressed in equivalent strain: a curve
point (ε_k, σ_k) maps to ε_eq,k = ε_k − (1 − 2ν) σ_k / (3 E0) (the part of the
axial strain that is deviatoric under uniaxial stress with linear bulk), so a
uniaxial test reproduces the curve exactly at small strain. F is piecewise
linear between the points and continues past the last point with a slope of
1e-3·E0 (keeps the tangent positive definite). Compression mirrors tension
because the law depends on |e| only. Decision recorded in docs/decisions.md.

Volume barrier (issue 17, session 8): the bulk term K·tr(E) is measured in Green–Lagrange
strain, which does not see volume loss when one stretch shrinks while another grows
(tr E ≈ 0 at stretches 0.18 / 1.0 / 1.39, J = 0.25): under uniaxial strain its nominal
stress λ·S11 has a minimum at λ ≈ 0.59 and the law is unstable below it. Thin hinges of the
BTSCM study crushed single corner elements that way (J → 0.25, Cauchy von Mises 166 MPa) and
their Newton iterations stalled at 95–99 % of the load. ``MultilinearElastic`` therefore adds
a barrier energy U(x) = K·x³/(6w) on x = ln(j_barrier/J) > 0 (J = det F; j_barrier 0.9,
w 0.1): zero with its first two derivatives at J = j_barrier, so a state with J ≥ 0.9 at
every quadrature point (BTSCM456A, BTSCM354B, FSCM474A: min J ≥ 0.968, coarse mesh) is unchanged,
and it stiffens to the bulk modulus K at J ≈ 0.81. S gains −U'(x)·C⁻¹ and the tangent
U''·C⁻¹⊗C⁻¹ + 2U'·𝕀(C⁻¹), 𝕀_IJKL = ½(C⁻¹_IK C⁻¹_JL + C⁻¹_IL C⁻¹_JK).
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from geometry.validate import check_positive, check_range

__all__ = ["LinearElastic", "MultilinearElastic", "DELRIN_CURVE", "delrin", "delrin_linear"]

#: App. C Delrin uniaxial curve: (strain %, stress MPa).
DELRIN_CURVE = ((0, 0), (1, 14), (2, 22), (4, 31), (6, 36), (8, 39), (10, 41),
                (14, 43), (20, 44.5), (30, 45), (40, 45))

_I6 = np.array([1.0, 1, 1, 0, 0, 0])
_VI = np.array([0, 1, 2, 1, 0, 0])         # Voigt index a -> tensor (I, J)
_VJ = np.array([0, 1, 2, 2, 2, 1])
_PDEV = np.diag([1.0, 1, 1, 0.5, 0.5, 0.5]) - np.outer(_I6, _I6) / 3.0


def _voigt(T: np.ndarray) -> np.ndarray:
    """(n,3,3) symmetric tensor -> (n,6) tensor components (not engineering)."""
    return np.stack([T[:, 0, 0], T[:, 1, 1], T[:, 2, 2], T[:, 1, 2], T[:, 0, 2], T[:, 0, 1]], axis=1)


@dataclass(frozen=True)
class LinearElastic:
    """St Venant–Kirchhoff: Young's modulus E_pa, Poisson ratio nu, density rho_kg_m3."""

    E_pa: float
    nu: float
    rho_kg_m3: float = 1420.0
    yield_pa: float = 45e6
    name: str = "linear"

    def __post_init__(self) -> None:
        check_positive("E_pa", self.E_pa, "Pa")
        check_range("nu", self.nu, -0.99, 0.499)
        check_positive("rho_kg_m3", self.rho_kg_m3, "kg/m^3")

    @property
    def lam(self) -> float:
        return self.E_pa * self.nu / ((1 + self.nu) * (1 - 2 * self.nu))

    @property
    def mu(self) -> float:
        return self.E_pa / (2 * (1 + self.nu))

    def stress_tangent(self, E: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """E (n,3,3) -> S (n,6) Pa, D (n,6,6) Pa."""
        Ev = _voigt(E)
        tr = Ev[:, :3].sum(axis=1)
        S = self.lam * tr[:, None] * _I6 + 2 * self.mu * Ev
        D = self.lam * np.outer(_I6, _I6) + 2 * self.mu * np.diag([1.0, 1, 1, 0.5, 0.5, 0.5])
        return S, np.broadcast_to(D, (len(E), 6, 6))


@dataclass(frozen=True)
class MultilinearElastic:
    """Deformation-theory nonlinear elastic law following a uniaxial curve.

    E_pa, nu: small-strain modulus and Poisson ratio; curve: ((strain, stress Pa), ...)
    with strain as a fraction, starting at (0, 0), slope at 0 equal to E_pa.
    """

    E_pa: float
    nu: float
    curve: tuple = field(default=())
    rho_kg_m3: float = 1420.0
    yield_pa: float = 45e6
    name: str = "delrin"
    #: volume ratio J below which the barrier energy acts (see the module docstring); 0: off
    j_barrier: float = 0.9
    #: the barrier reaches the bulk modulus K at x = ln(j_barrier/J) = barrier_width
    barrier_width: float = 0.1

    def __post_init__(self) -> None:
        check_positive("E_pa", self.E_pa, "Pa")
        check_range("nu", self.nu, -0.99, 0.499)
        check_positive("rho_kg_m3", self.rho_kg_m3, "kg/m^3")
        c = np.asarray(self.curve, dtype=float)
        if c.ndim != 2 or c.shape[1] != 2 or len(c) < 2 or not np.all(np.isfinite(c)):
            raise ValueError(f"curve must be a list of >= 2 finite (strain, stress) pairs, got shape {c.shape}")
        if c[0, 0] != 0 or c[0, 1] != 0 or np.any(np.diff(c[:, 0]) <= 0) or np.any(np.diff(c[:, 1]) < 0):
            raise ValueError("curve must start at (0, 0) with increasing strain and non-decreasing stress")
        eq = c[:, 0] - (1 - 2 * self.nu) * c[:, 1] / (3 * self.E_pa)
        if np.any(np.diff(eq) <= 0):
            raise ValueError("curve is steeper than E_pa somewhere; the equivalent-strain map is not monotone")
        check_range("j_barrier", self.j_barrier, 0.0, 0.999)
        check_positive("barrier_width", self.barrier_width)
        object.__setattr__(self, "_eq", eq)
        object.__setattr__(self, "_sig", c[:, 1].copy())

    @property
    def K(self) -> float:
        return self.E_pa / (3 * (1 - 2 * self.nu))

    @property
    def G(self) -> float:
        return self.E_pa / (2 * (1 + self.nu))

    def equivalent_stress(self, eps_eq: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """F(ε_eq) in Pa and its slope F' (Pa), piecewise linear."""
        x, y = self._eq, self._sig
        slopes = np.append(np.diff(y) / np.diff(x), 1e-3 * self.E_pa)
        i = np.clip(np.searchsorted(x, eps_eq, side="right") - 1, 0, len(x) - 1)
        Fp = slopes[i]
        F = y[i] + Fp * (eps_eq - x[i])
        return F, Fp

    def stress_tangent(self, E: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """E (n,3,3) -> S (n,6) Pa, D (n,6,6) Pa (consistent tangent)."""
        Ev = _voigt(E)
        tr = Ev[:, :3].sum(axis=1)
        ev = Ev - tr[:, None] * _I6 / 3.0
        ee = ev[:, :3] ** 2 + 2 * (ev[:, 3:] ** 2)
        eq = np.sqrt(np.maximum(2.0 / 3.0 * ee.sum(axis=1), 0.0))
        F, Fp = self.equivalent_stress(eq)
        small = eq < 1e-12
        eqs = np.where(small, 1.0, eq)
        phi = np.where(small, 2.0 * self.G, (2.0 / 3.0) * F / eqs)
        # c2 = (4/9)(F' ε − F)/ε³; exactly 0 on the first (linear through 0) segment
        c2 = np.where(small, 0.0, (4.0 / 9.0) * (Fp * eqs - F) / eqs ** 3)
        S = self.K * tr[:, None] * _I6 + phi[:, None] * ev
        D = (self.K * np.outer(_I6, _I6)[None] + phi[:, None, None] * _PDEV[None]
             + c2[:, None, None] * ev[:, :, None] * ev[:, None, :])
        if self.j_barrier > 0:
            C = 2.0 * E + np.eye(3)
            detC = np.linalg.det(C)
            sel = np.flatnonzero(detC < self.j_barrier ** 2)
            if len(sel):                       # the volume barrier (module docstring)
                Ci = np.linalg.inv(C[sel])
                x = math.log(self.j_barrier) - 0.5 * np.log(detC[sel])
                U1 = self.K * x * x / (2.0 * self.barrier_width)         # dU/dx
                U2 = self.K * x / self.barrier_width                     # d²U/dx²
                Civ = _voigt(Ci)
                A = 0.5 * (Ci[:, _VI[:, None], _VI[None, :]] * Ci[:, _VJ[:, None], _VJ[None, :]]
                           + Ci[:, _VI[:, None], _VJ[None, :]] * Ci[:, _VJ[:, None], _VI[None, :]])
                S[sel] -= U1[:, None] * Civ
                D[sel] += U2[:, None, None] * Civ[:, :, None] * Civ[:, None, :] + 2.0 * U1[:, None, None] * A
        return S, D


def delrin() -> MultilinearElastic:
    """Delrin of App. C: E0 1.4 GPa, ν 0.3, ρ 1420 kg/m³, multilinear curve."""
    return MultilinearElastic(1.4e9, 0.3, tuple((e / 100, s * 1e6) for e, s in DELRIN_CURVE))


def delrin_linear() -> LinearElastic:
    """Delrin's small-strain constants as a St Venant–Kirchhoff law."""
    return LinearElastic(1.4e9, 0.3, 1420.0, name="delrin_linear")
