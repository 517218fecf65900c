"""Rayleigh mass-proportional damping on absolute velocities (SPEC §11 effect "mass_damping").

F = −α m v, T = −α I ω (I the link's inertia tensor in inertial axes, ω inertial), i.e. the
generalised force −α M u̇ on every link (α in 1/s). Compiled row: ``KernelTerms.mass_damping``.
"""
from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

from geometry.validate import check_range

from .base import KernelTerms

__all__ = ["MassDampingTerm"]


@dataclass
class MassDampingTerm:
    """Rayleigh mass damping −α M u̇ on every link (α in 1/s). Build with :meth:`for_model`."""

    alpha_1_s: float
    mass_kg: np.ndarray      # (nb,)
    inertia_kg_m2: np.ndarray  # (nb, 3) principal, link axes

    @classmethod
    def for_model(cls, model, alpha_1_s: float) -> "MassDampingTerm":
        check_range("mass_damping_1_s", alpha_1_s, 0.0, 200.0, "1/s")
        return cls(float(alpha_1_s), np.asarray(model.mass, float), np.asarray(model.inertia, float))

    def kernel_terms(self) -> KernelTerms:
        """The same law for the compiled kernel (:class:`KernelTerms`)."""
        return replace(KernelTerms.empty(), mass_damping=np.array([self.alpha_1_s]))

    def __call__(self, t, r, A, v, w, q, qd):
        """The reference (numpy) evaluation; the DSNM uses :meth:`kernel_terms`."""
        if self.alpha_1_s == 0.0:
            return None
        F = -self.alpha_1_s * self.mass_kg[:, None] * v
        wl = np.einsum("nji,nj->ni", A, w)            # body-axis ω
        T = -self.alpha_1_s * np.einsum("nij,nj->ni", A, self.inertia_kg_m2 * wl)
        return F, T
