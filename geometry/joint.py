"""The compliant joint (CJ): a CCM seen by the wing models (SPEC §5, eq. 3.26–3.29, 5.9).

A CJ is a spherical joint whose angles q = (φ, θ, ψ) (bending about x, twist
about y, sweep about z, outer link relative to inner link, eq. 3.25) are
resisted by a bilinear, coupled, asymmetric torsional spring and a
stiffness-proportional damper::

    T_K = Ks·q + u(φ/φsc − 1)·(Ka ∘ Ks)·(q − q_sc)
    T_C = β·|Ks + u(φ/φsc − 1)·(Ka ∘ Ks)|·q̇

with u the unit step (contact on when φ is past φsc on the far side from 0).
The CCM's mass is split half to each adjacent link by the wing models.
This module holds the value only; the torque law is evaluated by the solvers.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from .validate import check_finite, check_positive, check_range

__all__ = ["CompliantJoint", "ks_matrix", "CJ_PRESETS", "cj_preset"]


def ks_matrix(k_phiphi: float, k_thetatheta: float, k_psipsi: float,
              k_thetaphi: float = 0.0, k_psiphi: float = 0.0,
              k_phitheta: float = 0.0, k_phipsi: float = 0.0,
              k_thetapsi: float = 0.0, k_psitheta: float = 0.0) -> np.ndarray:
    """Ks of eq. 3.27 in N·m/rad: diagonal positive, off-diagonal terms entered negated.

    ``Ks = [[kφφ, −kφθ, −kφψ], [−kθφ, kθθ, −kθψ], [−kψφ, −kψθ, kψψ]]`` (not symmetric).
    """
    return np.array([[k_phiphi, -k_phitheta, -k_phipsi],
                     [-k_thetaphi, k_thetatheta, -k_thetapsi],
                     [-k_psiphi, -k_psitheta, k_psipsi]], dtype=float)


@dataclass(frozen=True)
class CompliantJoint:
    """A compliant joint's constitutive values, SI units.

    ks_nm_per_rad: 3×3 Ks of eq. 3.27 (row = torque component φ, θ, ψ).
    ka_rel: 3×3 relative extra stiffness after contact (Ka of eq. 3.26; 3.93
        means post-contact kφφ is 4.93·kφφ). A scalar is taken as ka,φφ only.
    phi_sc_rad: bending angle at which the contact gap closes (nonzero; its sign
        says on which side contact happens).
    beta_s: stiffness-proportional damping coefficient β (s), eq. 3.29.
    mass_kg, length_m: the CCM's mass and length along the spar.
    q_sc_rad: optional (θ, ψ) at contact; None means the solver takes θ, ψ at
        the instant φ crosses φsc from the static coupling (documented there).
    name: label for reports.
    """

    ks_nm_per_rad: np.ndarray
    ka_rel: np.ndarray = field(default_factory=lambda: np.zeros((3, 3)))
    phi_sc_rad: float = math.radians(-5.0)
    beta_s: float = 0.0014
    mass_kg: float = 0.0
    length_m: float = 0.0
    q_sc_rad: tuple[float, float] | None = None
    name: str = ""

    def __post_init__(self) -> None:
        ks = np.asarray(self.ks_nm_per_rad, dtype=float)
        if ks.shape == (3,):
            ks = np.diag(ks)
        if ks.shape != (3, 3):
            raise ValueError(f"ks_nm_per_rad has shape {ks.shape}; a 3x3 matrix (or 3 diagonal values) is required")
        if not np.all(np.isfinite(ks)):
            raise ValueError("ks_nm_per_rad contains NaN or infinite values; finite N·m/rad are required")
        for i, axis in enumerate("phi theta psi".split()):
            check_positive(f"ks_nm_per_rad[{axis},{axis}]", ks[i, i], "N·m/rad")
        ka = np.asarray(self.ka_rel, dtype=float)
        if ka.ndim == 0:
            k = ka
            ka = np.zeros((3, 3))
            ka[0, 0] = k
        if ka.shape != (3, 3) or not np.all(np.isfinite(ka)):
            raise ValueError(f"ka_rel = {self.ka_rel!r} must be a finite scalar or 3x3 matrix")
        if np.any(ka < -1.0 + 1e-12):
            raise ValueError(f"ka_rel has a value below -1 ({ka.min():.3g}); post-contact stiffness would be negative")
        phi_sc = check_range("phi_sc_rad", self.phi_sc_rad, -math.pi / 2, math.pi / 2, "rad")
        if phi_sc == 0.0:
            raise ValueError("phi_sc_rad = 0 is not allowed: its sign says on which side contact happens")
        check_positive("beta_s", self.beta_s, "s", allow_zero=True)
        check_positive("mass_kg", self.mass_kg, "kg", allow_zero=True)
        check_positive("length_m", self.length_m, "m", allow_zero=True)
        if self.q_sc_rad is not None:
            q = tuple(check_finite(f"q_sc_rad[{i}]", v) for i, v in enumerate(self.q_sc_rad))
            if len(q) != 2:
                raise ValueError(f"q_sc_rad = {self.q_sc_rad!r} must hold (theta, psi) at contact")
            object.__setattr__(self, "q_sc_rad", q)
        ks.setflags(write=False)
        ka.setflags(write=False)
        object.__setattr__(self, "ks_nm_per_rad", ks)
        object.__setattr__(self, "ka_rel", ka)
        object.__setattr__(self, "phi_sc_rad", phi_sc)

    # Named views of the Chapter-4 parameters (N·m/rad).
    @property
    def k_phiphi(self) -> float:
        return float(self.ks_nm_per_rad[0, 0])

    @property
    def k_thetatheta(self) -> float:
        return float(self.ks_nm_per_rad[1, 1])

    @property
    def k_psipsi(self) -> float:
        return float(self.ks_nm_per_rad[2, 2])

    @property
    def k_thetaphi(self) -> float:
        return float(-self.ks_nm_per_rad[1, 0])

    @property
    def k_psiphi(self) -> float:
        return float(-self.ks_nm_per_rad[2, 0])

    @property
    def ka_phiphi(self) -> float:
        return float(self.ka_rel[0, 0])

    def to_dict(self) -> dict:
        """JSON-ready dict (SI units; schema used by session and rig files)."""
        return {
            "ks_nm_per_rad": self.ks_nm_per_rad.tolist(),
            "ka_rel": self.ka_rel.tolist(),
            "phi_sc_rad": self.phi_sc_rad,
            "beta_s": self.beta_s,
            "mass_kg": self.mass_kg,
            "length_m": self.length_m,
            "q_sc_rad": None if self.q_sc_rad is None else list(self.q_sc_rad),
            "name": self.name,
        }

    @classmethod
    def from_dict(cls, d: dict) -> "CompliantJoint":
        """Inverse of :meth:`to_dict`; unknown keys are refused by name."""
        allowed = {"ks_nm_per_rad", "ka_rel", "phi_sc_rad", "beta_s", "mass_kg", "length_m", "q_sc_rad", "name"}
        extra = set(d) - allowed
        if extra:
            raise ValueError(f"compliant joint has unknown field(s) {sorted(extra)}; allowed: {sorted(allowed)}")
        if "ks_nm_per_rad" not in d:
            raise ValueError("compliant joint is missing the field 'ks_nm_per_rad'")
        return cls(**d)


def _preset(name, kpp, ktt, kss, ktp, ksp, ka, phi_sc_deg, mass_g=0.0, length_mm=0.0, beta=0.0014):
    return CompliantJoint(ks_matrix(kpp, ktt, kss, k_thetaphi=ktp, k_psiphi=ksp), ka_rel=ka,
                          phi_sc_rad=math.radians(phi_sc_deg), beta_s=beta, mass_kg=mass_g / 1000,
                          length_m=length_mm / 1000, name=name)


#: Reference CJs of SPEC §5 (N·m/rad, ka relative). Masses and lengths are
#: filled where the dissertation gives them; see docs/decisions.md.
CJ_PRESETS: dict[str, CompliantJoint] = {
    # Table 4.5 (GA10-41) with Table 4.3's Configuration-1 CJ length 114 mm and mass 12.8 g.
    "ga10-41": _preset("GA10-41", 4.3, 5.4, 2.7, 1.2, 2.5, 3.93, 0.05, mass_g=12.8, length_mm=114.0),
    "fscm474a": _preset("FSCM474A", 7.4, 5.9, 3.8, 1.1, 2.9, 1.33, 1.9, mass_g=7.4),
    # Benchtop compliant spines, §3.6.2 / Table 3.3: kφφ 1.7 N·m/rad; a planar spine is far
    # stiffer out of its plane, taken as 10·kφφ in twist and sweep (docs/decisions.md).
    "csa": _preset("CSA", 1.7, 17.0, 17.0, 0.0, 0.0, 3.88, -14.0, mass_g=14.2, length_mm=114.3),
    "csb": _preset("CSB", 1.7, 17.0, 17.0, 0.0, 0.0, 5.88, -12.0, mass_g=9.5, length_mm=76.2),
    # Tables 4.6–4.7 (stiffness columns); Configurations 2 & 3 fix φsc 2.4°, ka,φφ 400 %,
    # CJ length 50.8 mm and mass 7 g (Table 4.3).
    "ga20-15-l1": _preset("GA20-15 CJ1", 4.7, 5.3, 6.1, -1.7, 2.6, 4.0, 2.4, mass_g=7.0, length_mm=50.8),
    "ga20-15-l2": _preset("GA20-15 CJ2", 3.7, 6.1, 4.1, -1.5, 0.76, 4.0, 2.4, mass_g=7.0, length_mm=50.8),
    "ga21-42-l1": _preset("GA21-42 CJL1", 4.6, 5.3, 4.2, -3.1, 1.5, 4.0, 2.4, mass_g=7.0, length_mm=50.8),
    "ga21-42-l2": _preset("GA21-42 CJL2", 3.4, 5.9, 4.3, 0.5, 1.9, 4.0, 2.4, mass_g=7.0, length_mm=50.8),
    "ga21-42-d1": _preset("GA21-42 CJD1", 6.3, 4.1, 4.0, -3.8, 1.3, 4.0, 2.4, mass_g=7.0, length_mm=50.8),
}


def cj_preset(name: str) -> CompliantJoint:
    """Return a reference CJ by preset name (case-insensitive)."""
    key = name.lower()
    if key not in CJ_PRESETS:
        raise ValueError(f"CJ preset {name!r} is unknown; choose one of {sorted(CJ_PRESETS)}")
    return CJ_PRESETS[key]
