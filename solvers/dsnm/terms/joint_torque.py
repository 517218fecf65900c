"""An extra bending torque at one compliant joint: cubic stiffness, Coulomb friction, spring zero
(SPEC §11 effects "stiffness_nonlinearity", "joint_friction", "contact_angle_offset").

Tq = c0 + c1·q + c3·q³ + Tf·tanh(q̇ / v0) on the bending angle q (eq. 3.26's φ row), with the
kernel's sign convention (positive Tq restores a positive q like the spring's ks·q), applied as the
kernel applies its spring torques: τ = B(−Qᵀ[Tq, 0, 0]) on the outer link, −τ on the inner one.
Compiled rows: ``KernelTerms.spring_index/spring_data``. The general form (any axis, polynomial,
piecewise-linear, one-sided, damping laws) is :mod:`.joint_law`.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, replace

import numpy as np

from geometry.validate import check_positive

from .base import KernelTerms, ccm_spring_index, joint_torque_reference

__all__ = ["CJTorqueTerm"]


@dataclass
class CJTorqueTerm:
    """Tq = c0 + c1·q + c3·q³ + Tf·tanh(q̇/v0) [N·m; q rad, q̇ rad/s] at spring joint ``spring``
    (``Model.springs`` index; ``inner``/``outer`` its links, ``R0`` its rest rotation). The DSNM
    evaluates it compiled (:meth:`kernel_terms`); calling it is the numpy reference."""

    spring: int
    inner: int
    outer: int
    R0: np.ndarray
    c0: float = 0.0
    c1: float = 0.0
    c3: float = 0.0
    tf: float = 0.0
    v0: float = 0.2

    def __post_init__(self) -> None:
        for nm in ("c0", "c1", "c3", "tf"):
            if not math.isfinite(getattr(self, nm)):
                raise ValueError(f"CJTorqueTerm {nm} = {getattr(self, nm)!r} must be finite")
        check_positive("v0", self.v0, "rad/s")

    @classmethod
    def at_ccm(cls, model, **coef: float) -> "CJTorqueTerm":
        """The term at the CCM's joint (layout placement 0); ``coef``: c0, c1, c3, tf, v0."""
        return cls.at_spring(model, ccm_spring_index(model), **coef)

    @classmethod
    def at_spring(cls, model, spring: int, **coef: float) -> "CJTorqueTerm":
        """The term at spring joint ``spring`` (``Model.springs`` index)."""
        from .base import check_spring

        s = check_spring(model, spring)
        sp = model.springs[s]
        return cls(s, int(sp.inner), int(sp.outer), np.asarray(model.sR0[s], float), **coef)

    def law(self, q: float, qd: float) -> float:
        return self.c0 + self.c1 * q + self.c3 * q ** 3 + self.tf * math.tanh(qd / self.v0)

    def kernel_terms(self) -> KernelTerms:
        """The same law for the compiled kernel (:class:`KernelTerms`)."""
        return replace(KernelTerms.empty(), spring_index=np.array([self.spring], dtype=np.int64),
                       spring_data=np.array([[self.c0, self.c1, self.c3, self.tf, self.v0]]))

    def __call__(self, t, r, A, v, w, q, qd):
        tq = float(self.law(float(q[self.spring, 0]), float(qd[self.spring, 0])))
        if tq == 0.0:
            return None
        return None, joint_torque_reference(A, self.inner, self.outer, self.R0, np.array([tq, 0.0, 0.0]))
