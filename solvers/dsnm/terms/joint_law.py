"""Corrections to a joint law: any axis of any spring joint (the mount/clamp joint, 3R spar joints,
each CJ), polynomial or piecewise-linear in the angle, symmetric or one-sided, damping laws, and
contact-law changes (issue 16 item 3).

One row is a generalised torque on one joint angle q_a (a = 0 bending φ, 1 twist θ, 2 sweep ψ;
eq. 3.25), with the kernel's sign convention (positive Tq restores a positive q like Ks·q)::

    Tq = gate · [Σ_k c_k x^k + pwl(x) + cv q̇ + Tf tanh(q̇/v0) + cq |q̇| q̇],   x = q − x0

gate: always; one-sided (side·x > 0, side = ±1); or in contact (q_φ/φsc − 1 > 0 with the row's
own φsc, the kernel's contact test of eq. 3.26). pwl: the piecewise-linear law through (knots,
values), its end segments extended. The torque maps to the links as the springs' does
(τ = B(−Qᵀ Tq)). Compiled rows: ``KernelTerms.joint_int/joint_data/joint_knots``. Units: q rad,
q̇ rad/s, c_k N·m/rad^k, cv N·m·s/rad, Tf N·m, v0 rad/s, cq N·m·s²/rad².
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field, replace
from typing import Sequence

import numpy as np

from geometry.validate import check_positive

from .base import JL_COLS, KernelTerms, check_axis, check_spring, joint_torque_reference

__all__ = ["JointLawTerm", "ContactLawTerm", "GATES"]

#: gate names → kernel codes
GATES = {"always": 0, "one-sided": 1, "contact": 2}
MAX_DEGREE = 5


def pwl(x: float, knots: np.ndarray, values: np.ndarray) -> float:
    """Piecewise-linear interpolation with the end segments extended (the kernel's ``_pwl``)."""
    n = len(knots)
    k = 0
    while k < n - 2 and x > knots[k + 1]:
        k += 1
    return float(values[k] + (values[k + 1] - values[k]) * (x - knots[k]) / (knots[k + 1] - knots[k]))


@dataclass
class JointLawTerm:
    """One joint-law correction row (module docstring). Build with :meth:`polynomial`,
    :meth:`piecewise_linear` or :meth:`damping`; the DSNM evaluates :meth:`kernel_terms`, calling
    it is the numpy reference."""

    spring: int
    axis: int
    inner: int
    outer: int
    R0: np.ndarray
    gate: str = "always"
    side: float = 1.0
    x0: float = 0.0
    phi_sc: float = 0.0
    coeffs: tuple = ()
    knots: tuple = ()
    values: tuple = ()
    cv: float = 0.0
    tf: float = 0.0
    v0: float = 0.2
    cq: float = 0.0

    def __post_init__(self) -> None:
        if self.gate not in GATES:
            raise ValueError(f"gate = {self.gate!r} must be one of {sorted(GATES)}")
        check_axis(self.axis)
        if self.gate == "one-sided" and self.side not in (1.0, -1.0, 1, -1):
            raise ValueError(f"side = {self.side!r} must be +1 or -1 for a one-sided law")
        if self.gate == "contact" and (self.phi_sc == 0.0 or not math.isfinite(self.phi_sc)):
            raise ValueError(f"phi_sc = {self.phi_sc!r} must be a nonzero finite angle (rad) for a contact gate")
        self.coeffs = tuple(float(c) for c in self.coeffs)
        if len(self.coeffs) > MAX_DEGREE + 1:
            raise ValueError(f"coeffs has {len(self.coeffs)} entries; at most {MAX_DEGREE + 1} (degree ≤ {MAX_DEGREE})")
        self.knots = tuple(float(k) for k in self.knots)
        self.values = tuple(float(v) for v in self.values)
        if len(self.knots) != len(self.values):
            raise ValueError(f"knots ({len(self.knots)}) and values ({len(self.values)}) must have equal length")
        if self.knots and (len(self.knots) < 2 or np.any(np.diff(self.knots) <= 0)):
            raise ValueError(f"knots = {self.knots!r} must be ≥ 2 strictly increasing angles (rad)")
        for nm in ("x0", "cv", "tf", "cq", "side"):
            if not math.isfinite(getattr(self, nm)):
                raise ValueError(f"JointLawTerm {nm} = {getattr(self, nm)!r} must be finite")
        if not all(math.isfinite(c) for c in self.coeffs + self.values):
            raise ValueError("JointLawTerm coeffs and values must be finite")
        check_positive("v0", self.v0, "rad/s")

    # ---- constructors
    @classmethod
    def _at(cls, model, spring: int, axis: int, **kw) -> "JointLawTerm":
        s = check_spring(model, spring)
        sp = model.springs[s]
        return cls(s, check_axis(axis), int(sp.inner), int(sp.outer), np.asarray(model.sR0[s], float), **kw)

    @classmethod
    def polynomial(cls, model, spring: int, axis: int, coeffs: Sequence[float], *, x0: float = 0.0,
                   one_sided: int = 0) -> "JointLawTerm":
        """Tq = Σ c_k (q − x0)^k; one_sided = +1/−1 acts only where ±(q − x0) > 0 (0: both sides)."""
        return cls._at(model, spring, axis, coeffs=tuple(coeffs), x0=x0, **_side(one_sided))

    @classmethod
    def piecewise_linear(cls, model, spring: int, axis: int, knots: Sequence[float], values: Sequence[float], *,
                         x0: float = 0.0, one_sided: int = 0) -> "JointLawTerm":
        """Tq = the piecewise-linear law through (knots, values) of x = q − x0 (N·m at rad)."""
        return cls._at(model, spring, axis, knots=tuple(knots), values=tuple(values), x0=x0, **_side(one_sided))

    @classmethod
    def damping(cls, model, spring: int, axis: int, *, viscous: float = 0.0, coulomb: float = 0.0, v0: float = 0.2,
                quadratic: float = 0.0) -> "JointLawTerm":
        """Tq = cv q̇ + Tf tanh(q̇/v0) + cq |q̇| q̇ (viscous, Coulomb, quadratic)."""
        return cls._at(model, spring, axis, cv=viscous, tf=coulomb, v0=v0, cq=quadratic)

    # ---- law
    def active(self, q: np.ndarray) -> bool:
        """The gate at the joint angles q (3,) of this spring."""
        x = float(q[self.axis]) - self.x0
        if self.gate == "one-sided":
            return self.side * x > 0.0
        if self.gate == "contact":
            return float(q[0]) / self.phi_sc - 1.0 > 0.0
        return True

    def law(self, q: np.ndarray, qd: np.ndarray) -> float:
        """Tq (N·m) at this spring's angles q (3,) and rates qd (3,)."""
        if not self.active(q):
            return 0.0
        x = float(q[self.axis]) - self.x0
        v = float(qd[self.axis])
        tq = sum(c * x ** k for k, c in enumerate(self.coeffs))
        if self.knots:
            tq += pwl(x, np.array(self.knots), np.array(self.values))
        tq += self.cv * v + self.cq * abs(v) * v
        if self.tf != 0.0:
            tq += self.tf * math.tanh(v / self.v0)
        return tq

    def row(self) -> np.ndarray:
        c = np.zeros(MAX_DEGREE + 1)
        c[:len(self.coeffs)] = self.coeffs
        d = {"side": self.side, "x0": self.x0, "phi_sc": self.phi_sc, "cv": self.cv, "tf": self.tf, "v0": self.v0,
             "cq": self.cq, **{f"c{k}": c[k] for k in range(MAX_DEGREE + 1)}}
        return np.array([d[k] for k in JL_COLS], float)

    def kernel_terms(self) -> KernelTerms:
        """The same law for the compiled kernel (:class:`KernelTerms`)."""
        n = len(self.knots)
        return replace(KernelTerms.empty(),
                       joint_int=np.array([[self.spring, self.axis, GATES[self.gate], 0, n]], dtype=np.int64),
                       joint_data=self.row()[None, :], joint_knots=np.array(self.knots + self.values, float))

    def __call__(self, t, r, A, v, w, q, qd):
        tq = self.law(np.asarray(q[self.spring], float), np.asarray(qd[self.spring], float))
        if tq == 0.0:
            return None
        Tq = np.zeros(3)
        Tq[self.axis] = tq
        return None, joint_torque_reference(A, self.inner, self.outer, self.R0, Tq)


def _side(one_sided: int) -> dict:
    if one_sided not in (0, 1, -1):
        raise ValueError(f"one_sided = {one_sided!r} must be 0 (both sides), +1 or -1")
    return {"gate": "one-sided", "side": float(one_sided)} if one_sided else {}


@dataclass
class ContactLawTerm:
    """A change of a CJ's contact law (eq. 3.26) on the bending row: the contact angle moved by
    ``phi_sc_shift`` (rad), extra contact stiffness ``stiffness`` (N·m/rad, on q − φsc) and extra
    contact damping ``damping`` (N·m·s/rad), all acting while in contact. The shift removes the
    kernel's own φ-row contact torque Ka_φφ(q − φsc) + β(|Ks+Ka|_φφ − |Ks|_φφ) q̇ at φsc and adds it at
    φsc + shift (exact for a diagonal Ka; coupling entries of Ka keep the original contact angle).
    Build with :meth:`for_model`; a sum of :class:`JointLawTerm` rows."""

    rows: list = field(default_factory=list)

    @classmethod
    def for_model(cls, model, spring: int, *, phi_sc_shift: float = 0.0, stiffness: float = 0.0,
                  damping: float = 0.0) -> "ContactLawTerm":
        s = check_spring(model, spring)
        psc = float(model.sphisc[s])
        if psc == 0.0:
            raise ValueError(f"spring {model.springs[s].name!r} has no contact law (φsc = 0); "
                             "contact-law changes need a CJ with contact")
        for nm, x in (("phi_sc_shift", phi_sc_shift), ("stiffness", stiffness), ("damping", damping)):
            if not math.isfinite(x):
                raise ValueError(f"ContactLawTerm {nm} = {x!r} must be finite")
        new = psc + phi_sc_shift
        if new == 0.0 or math.copysign(1.0, new) != math.copysign(1.0, psc):
            raise ValueError(f"phi_sc_shift = {phi_sc_shift!r} rad moves φsc = {psc:.4g} rad to {new:.4g} rad; "
                             "the contact angle must keep its sign")
        ka = float(model.sKa[s, 0, 0])
        k = float(model.sK[s, 0, 0])
        cvc = float(model.sbeta[s]) * (abs(k + ka) - abs(k))
        qsc = float(model.sqsc[s, 0])
        rows = []
        if phi_sc_shift != 0.0 and (ka != 0.0 or cvc != 0.0):
            rows.append(JointLawTerm._at(model, s, 0, gate="contact", phi_sc=psc, x0=qsc, coeffs=(0.0, -ka), cv=-cvc))
            rows.append(JointLawTerm._at(model, s, 0, gate="contact", phi_sc=new, x0=qsc + phi_sc_shift,
                                         coeffs=(0.0, ka), cv=cvc))
        if stiffness != 0.0 or damping != 0.0:
            rows.append(JointLawTerm._at(model, s, 0, gate="contact", phi_sc=new, x0=qsc + phi_sc_shift,
                                         coeffs=(0.0, float(stiffness)), cv=float(damping)))
        return cls(rows)

    def kernel_terms(self) -> KernelTerms:
        kt = KernelTerms.empty()
        for r in self.rows:
            kt = kt.merged(r.kernel_terms())
        return kt

    def __call__(self, t, r, A, v, w, q, qd):
        T = None
        for row in self.rows:
            out = row(t, r, A, v, w, q, qd)
            if out is not None:
                T = out[1] if T is None else T + out[1]
        return None if T is None else (None, T)
