"""The CCM as a nonlinear joint super-element (dissertation §6.3.1; SPEC §5, eq. 3.26–3.29).

Two coincident nodes (inner A, outer B) share their translations; their
rotations differ by the joint angles q = (φ, θ, ψ) of eq. 3.25, measured in the
spar frame S of the inner side (x forward, y along the spar, z down). A law
maps q and q̇ to the resistive torque T (conjugate to q); the super-element
applies f = Jᵀ·T to the nodal rotation vectors with J = ∂q/∂(ψA, ψB).

Laws:
- :class:`BilinearLaw` — the CJ law of eq. 3.26 (bilinear, coupled, asymmetric)
  with the stiffness-proportional damping of eq. 3.29.
- :class:`CurveLaw` — bending moment from a tabulated FE moment–angle curve
  (both strokes, so contact asymmetry is whatever the FE found), twist and sweep
  coupled through the FE's θ(φ), ψ(φ) paths: T_θ = kθθ(θ − θ_FE(φ)),
  T_ψ = kψψ(ψ − ψ_FE(φ)) (eq. 5.9 generalised to curves).
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from geometry.joint import CompliantJoint
from geometry.validate import check_positive
from .rotation import expm, joint_angles

__all__ = ["BilinearLaw", "CurveLaw", "joint_q", "joint_generalised"]


@dataclass(frozen=True)
class BilinearLaw:
    """Eq. 3.26/3.29 for one CompliantJoint. ``q_sc`` = (φsc, θsc, ψsc) in rad.

    When the CJ gives no (θ, ψ) at contact, they are taken on the static path of
    a pure bending moment (q = Ks⁻¹·(Mx, 0, 0) at φ = φsc), which keeps the
    torque continuous across contact for quasi-static bending.

    The unit step u(φ/φsc − 1) is smoothed over ``band_rad`` of bending past φsc
    (a C¹ ramp centred on φsc): with it the torque, and the damping that jumps with
    |K|, stay continuous so Newton converges through the contact switch. The
    band (default 1e-3 rad ≈ 0.06°) is far below the joint's swing.
    """

    cj: CompliantJoint
    band_rad: float = 1e-3

    @property
    def q_sc(self) -> np.ndarray:
        cj = self.cj
        if cj.q_sc_rad is not None:
            return np.array([cj.phi_sc_rad, *cj.q_sc_rad])
        c = np.linalg.solve(cj.ks_nm_per_rad, [1.0, 0.0, 0.0])
        return cj.phi_sc_rad * c / c[0]

    def contact(self, q: np.ndarray) -> bool:
        """u(φ/φsc − 1): contact when φ is past φsc on the far side from 0."""
        return bool(q[0] / self.cj.phi_sc_rad - 1.0 > 0.0)

    def step(self, phi: float) -> tuple[float, float]:
        """Smoothed u and du/dφ."""
        sgn = 1.0 if self.cj.phi_sc_rad > 0 else -1.0
        z = sgn * (phi - self.cj.phi_sc_rad) / self.band_rad + 0.5
        if z <= 0.0:
            return 0.0, 0.0
        if z >= 1.0:
            return 1.0, 0.0
        return z * z * (3.0 - 2.0 * z), 6.0 * z * (1.0 - z) * sgn / self.band_rad

    def torque(self, q: np.ndarray, qd: np.ndarray):
        """(T, K_eff, C_eff): torque (N·m, resistive), ∂T/∂q, ∂T/∂q̇ (3×3)."""
        ks = self.cj.ks_nm_per_rad
        u, du = self.step(float(q[0]))
        kak = self.cj.ka_rel * ks
        Keff = ks + u * kak
        extra = kak @ (q - self.q_sc)
        T = ks @ q + u * extra
        C = self.cj.beta_s * np.abs(Keff)
        K = Keff.copy()
        K[:, 0] += du * extra + du * self.cj.beta_s * (np.abs(kak) @ qd)
        return T + C @ qd, K, C


@dataclass(frozen=True)
class CurveLaw:
    """Moment–angle curve law from CCM FE output.

    phi_rad: increasing bending angles (rad) covering both strokes;
    mx_nm: bending moment at those angles (N·m), through (0, 0);
    theta_rad, psi_rad: FE twist and sweep along that path (rad);
    k_thetatheta, k_psipsi: twist and sweep stiffness (N·m/rad); beta_s: damping (s).
    Beyond the table the end slopes continue linearly.
    """

    phi_rad: np.ndarray
    mx_nm: np.ndarray
    theta_rad: np.ndarray
    psi_rad: np.ndarray
    k_thetatheta: float
    k_psipsi: float
    beta_s: float = 0.0

    def __post_init__(self) -> None:
        arrs = [np.asarray(a, float) for a in (self.phi_rad, self.mx_nm, self.theta_rad, self.psi_rad)]
        n = arrs[0].size
        if n < 2 or any(a.shape != (n,) for a in arrs) or not all(np.all(np.isfinite(a)) for a in arrs):
            raise ValueError("CurveLaw: phi_rad, mx_nm, theta_rad, psi_rad must be finite 1-D arrays of equal length ≥ 2")
        if np.any(np.diff(arrs[0]) <= 0):
            raise ValueError("CurveLaw: phi_rad must be strictly increasing")
        if np.any(np.diff(arrs[1]) <= 0):
            raise ValueError("CurveLaw: mx_nm must increase with phi_rad (a stable joint)")
        check_positive("k_thetatheta", self.k_thetatheta, "N·m/rad")
        check_positive("k_psipsi", self.k_psipsi, "N·m/rad")
        check_positive("beta_s", self.beta_s, "s", allow_zero=True)
        for name, a in zip(("phi_rad", "mx_nm", "theta_rad", "psi_rad"), arrs):
            a.setflags(write=False)
            object.__setattr__(self, name, a)

    @classmethod
    def from_curves(cls, upstroke, downstroke, k_thetatheta: float, k_psipsi: float,
                    beta_s: float = 0.0) -> "CurveLaw":
        """From FE curves [[moment_nm, phi, theta, psi], ...] (rad) of both load cases.

        Rows with |moment| of the other sign are dropped; (0, 0, 0, 0) is added.
        Upstroke is +Mx (+φ); downstroke −Mx.
        """
        rows = [np.zeros(4)]
        for c in (upstroke, downstroke):
            for r in np.asarray(c, float).reshape(-1, 4):
                if r[0] != 0.0:
                    rows.append(r)
        a = np.array(rows)
        a = a[np.argsort(a[:, 1])]
        return cls(a[:, 1], a[:, 0], a[:, 2], a[:, 3], k_thetatheta, k_psipsi, beta_s)

    @classmethod
    def from_response(cls, response, k_thetatheta: float, k_psipsi: float, beta_s: float = 0.0) -> "CurveLaw":
        """From a CCM FE response (solvers.fe CCMResponse: ``cases[name].curve`` rows
        [moment_nm, φ, θ, ψ] in rad, row 0 = the state before the bending ramp).

        Uses cases "bend_pos"/"bend_neg" or "upstroke"/"downstroke"; each path is
        taken relative to its row 0 (removing the constant sweep preload's rotation)
        and the moment sign follows φ (upstroke +Mx, downstroke −Mx).
        """
        cases = response.cases
        pos = cases.get("bend_pos", cases.get("upstroke"))
        neg = cases.get("bend_neg", cases.get("downstroke"))
        if pos is None or neg is None:
            raise ValueError(f"CurveLaw.from_response needs both bending cases; got {sorted(cases)}")
        paths = []
        for c, sign in ((pos, 1.0), (neg, -1.0)):
            a = np.asarray(c.curve, float)
            rel = a - a[0]
            rel[:, 0] = sign * np.abs(a[:, 0] - a[0, 0])
            paths.append(rel[1:])
        return cls.from_curves(paths[0], paths[1], k_thetatheta, k_psipsi, beta_s)

    def _interp(self, y, phi):
        x = self.phi_rad
        if phi <= x[0]:
            s = (y[1] - y[0]) / (x[1] - x[0])
            return y[0] + s * (phi - x[0]), s
        if phi >= x[-1]:
            s = (y[-1] - y[-2]) / (x[-1] - x[-2])
            return y[-1] + s * (phi - x[-1]), s
        i = int(np.searchsorted(x, phi)) - 1
        s = (y[i + 1] - y[i]) / (x[i + 1] - x[i])
        return y[i] + s * (phi - x[i]), s

    def torque(self, q: np.ndarray, qd: np.ndarray):
        mx, kx = self._interp(self.mx_nm, q[0])
        th, dth = self._interp(self.theta_rad, q[0])
        ps, dps = self._interp(self.psi_rad, q[0])
        T = np.array([mx, self.k_thetatheta * (q[1] - th), self.k_psipsi * (q[2] - ps)])
        K = np.array([[kx, 0.0, 0.0],
                      [-self.k_thetatheta * dth, self.k_thetatheta, 0.0],
                      [-self.k_psipsi * dps, 0.0, self.k_psipsi]])
        C = self.beta_s * np.abs(K)
        return T + C @ qd, K, C


def joint_q(psi_a: np.ndarray, psi_b: np.ndarray, S: np.ndarray) -> np.ndarray:
    """Joint angles (…, 3) from nodal rotation vectors; S: spar frame (columns x, y, z)."""
    Ra = expm(psi_a) @ S
    Rb = expm(psi_b) @ S
    return joint_angles(np.swapaxes(Ra, -1, -2) @ Rb)


def joint_generalised(psi_a, psi_b, S, h: float = 1e-7):
    """q (3,) and J = ∂q/∂(ψA, ψB) (3×6) by central differences."""
    base = np.concatenate([psi_a, psi_b])
    P = np.concatenate([base + h * np.eye(6), base - h * np.eye(6), base[None]], 0)
    qs = joint_q(P[:, :3], P[:, 3:], S)
    J = (qs[:6] - qs[6:12]).T / (2 * h)
    return qs[12], J
