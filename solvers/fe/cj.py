"""From the CCM FE to a compliant joint (SPEC §5; dissertation §3.3.2, §3.6.2, eq. 3.26–3.29, 5.9).

The bending moment–angle points of the upstroke and downstroke cases are
fitted together by the continuous bilinear law of eq. 3.26 restricted to φ::

    M(φ) = kφφ·φ + u(φ/φsc − 1)·ka·kφφ·(φ − φsc)

(least squares; for a fixed φsc the law is linear in kφφ and ka·kφφ, and φsc
is found by a bounded 1-D search in every interval between data angles on
both sides of 0, so a noise-free bilinear curve is recovered exactly). R² is
reported. Twist and sweep stiffnesses kθθ, kψψ are the pre-contact slopes of the same
bilinear fit on the independent ±My and ±Mz cases (an FSCM's gap also closes in sweep,
§5.6.1's "asymmetry in sweep of 115 %"; their ka is reported, the CJ law keeps ka,φφ
only, Chapter 4), or secants of single +My / +Mz cases; the couplings follow
eq. 5.9, kθφ = kθθ·θ/φ and kψφ = kψψ·ψ/φ, with θ/φ and ψ/φ the least-squares
slopes of the pure bending case on its pre-contact (flexible) side. Mass and
inertia come from the meshed solid (∫ρ dV). A ramp stopped at the yield stress
(``LoadCase.stop_von_mises_pa``, §3.6.2: "from zero until the yield stress of the material was
reached") contributes its states up to the limit (the solver discards the state past it).
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy.optimize import minimize_scalar

from geometry.joint import CompliantJoint, ks_matrix

__all__ = ["BilinearFit", "fit_bilinear", "cj_from_response", "CJExtraction"]


@dataclass(frozen=True)
class BilinearFit:
    """k_nm_per_rad (pre-contact), ka_rel (relative extra stiffness after contact),
    phi_sc_rad (contact angle), r2, sse."""

    k_nm_per_rad: float
    ka_rel: float
    phi_sc_rad: float
    r2: float
    sse: float

    def moment(self, phi: np.ndarray) -> np.ndarray:
        phi = np.asarray(phi, float)
        on = (phi / self.phi_sc_rad - 1) > 0
        return self.k_nm_per_rad * phi + on * self.ka_rel * self.k_nm_per_rad * (phi - self.phi_sc_rad)


def _lsq(phi, m, phi_sc):
    hinge = np.where((phi / phi_sc - 1) > 0, phi - phi_sc, 0.0)
    A = np.column_stack([phi, hinge])
    coef, *_ = np.linalg.lstsq(A, m, rcond=None)
    res = m - A @ coef
    return coef, float(res @ res)


def fit_bilinear(phi_rad, moment_nm) -> BilinearFit:
    """Fit M = kφ + u(φ/φsc − 1)·ka·k·(φ − φsc) through the origin (see module doc)."""
    phi = np.asarray(phi_rad, float).ravel()
    m = np.asarray(moment_nm, float).ravel()
    if phi.shape != m.shape or len(phi) < 4:
        raise ValueError(f"fit_bilinear needs >= 4 (angle, moment) pairs of equal length, got {len(phi)}, {len(m)}")
    if not (np.all(np.isfinite(phi)) and np.all(np.isfinite(m))):
        raise ValueError("fit_bilinear: angles and moments must be finite")
    keep = np.abs(phi) > 1e-12 * np.abs(phi).max()
    phi, m = phi[keep], m[keep]
    sst = float(((m - m.mean()) ** 2).sum()) if len(m) > 1 else 0.0
    best = None
    for side in (-1.0, 1.0):
        p = np.sort(phi[np.sign(phi) == side] * side)        # magnitudes on this side
        if len(p) < 2:
            continue
        edges = np.concatenate([[0.0], p])
        for a, b in zip(edges[:-2], edges[1:-1]):           # kink strictly before the last point
            if b - a <= 0:
                continue
            f = lambda s: _lsq(phi, m, side * s)[1]
            lo, hi = max(a, 1e-12 * p[-1]), b
            if hi <= lo:
                continue
            r = minimize_scalar(f, bounds=(lo, hi), method="bounded", options={"xatol": 1e-14 * max(p[-1], 1e-30)})
            for s in (r.x, lo, hi):
                coef, sse = _lsq(phi, m, side * s)
                if best is None or sse < best[0] - 1e-30:
                    best = (sse, coef, side * s)
    if best is None:
        raise ValueError("fit_bilinear: angles on one side of 0 need at least 2 points to place a kink")
    sse, (k, kak), phi_sc = best
    if k <= 0:
        raise ValueError(f"fit_bilinear: fitted pre-contact stiffness {k:.3g} N·m/rad is not positive")
    r2 = 1 - sse / sst if sst > 0 else 1.0
    return BilinearFit(float(k), float(kak / k), float(phi_sc), float(r2), float(sse))


@dataclass(frozen=True)
class CJExtraction:
    """The CJ and the evidence: bilinear fit, inertia about the centroid (kg·m²), ratios."""

    joint: CompliantJoint
    fit: BilinearFit
    inertia_kg_m2: np.ndarray
    theta_per_phi: float
    psi_per_phi: float
    response: object = None  # the solvers.fe.results.CCMResponse the CJ came from
    fits: dict = None        # bilinear fits by axis ("phi", and "twist"/"sweep" when both signs ran)

    def to_json(self) -> dict:
        j = self.joint
        K = j.ks_nm_per_rad
        # Table 5.4's names: the diagonal and the couplings kθφ, kψφ (SPEC Ks holds −kθφ, −kψφ)
        table = {"phi_phi": float(K[0, 0]), "theta_theta": float(K[1, 1]), "theta_phi": float(-K[1, 0]),
                 "psi_psi": float(K[2, 2]), "psi_phi": float(-K[2, 0]), "ka_phi_phi_pct": 100 * float(j.ka_rel[0, 0])}
        for axis in ("twist", "sweep"):   # asymmetry of twist / sweep (evidence; the CJ law keeps ka,φφ only)
            if self.fits and axis in self.fits:
                table[f"ka_{axis}_pct"] = 100 * self.fits[axis].ka_rel
        ramps = {}
        for name, c in (getattr(self.response, "cases", None) or {}).items():
            used = c.curve                    # the states the fit saw (§3.6.2: up to the yield stress)
            ramps[name] = {"points": int(len(used) - 1), "max_moment_nm": float(used[-1, 0]) if len(used) else 0.0,
                           "stopped_at_yield": bool(getattr(c, "stopped_at_limit", False))}
        return {"ks_nm_per_rad": j.ks_nm_per_rad.tolist(), "ka_rel": j.ka_rel.tolist(), "table_5_4": table,
                "ramps": ramps,
                "phi_sc_deg": math.degrees(j.phi_sc_rad), "beta": j.beta_s, "mass_g": 1000 * j.mass_kg,
                "r2": self.fit.r2, "length_mm": 1000 * j.length_m,
                "inertia_kg_m2": self.inertia_kg_m2.tolist()}


def _secant(case, axis):
    m = case.moments_nm[-1, axis]
    a = case.rotations_rad[-1, axis]
    if a == 0 or m == 0:
        raise ValueError(f"case {case.name!r} has no rotation about axis {axis}")
    return float(m / a)


def cj_from_response(resp, length_m: float = 0.0, beta_s: float = 0.0014, name: str = "") -> CJExtraction:
    """CJ from a CCMResponse with cases bend_pos, bend_neg and twist_pos/_neg, sweep_pos/_neg
    (``solvers.fe.results.cj_cases``) or single twist, sweep cases (``standard_cases(which="all")``);
    upstroke/downstroke stand in for bend_pos/bend_neg."""
    cases = resp.cases
    pos = cases.get("bend_pos", cases.get("upstroke"))
    neg = cases.get("bend_neg", cases.get("downstroke"))
    if pos is None or neg is None:
        raise ValueError(f"CJ extraction needs positive and negative bending cases; got {sorted(cases)}")
    pc, nc = pos.curve, neg.curve
    phi = np.concatenate([pc[1:, 1], nc[1:, 1]])
    mom = np.concatenate([pc[1:, 0], nc[1:, 0]])
    if "bend_pos" not in cases:      # subtract the rotation the constant sweep preload caused
        phi = np.concatenate([pc[1:, 1] - pc[0, 1], nc[1:, 1] - nc[0, 1]])
    fit = fit_bilinear(phi, mom)
    c = nc if fit.phi_sc_rad > 0 else pc               # the side without contact
    dphi = c[:, 1] - c[0, 1]
    tpp = float(np.dot(dphi, c[:, 2] - c[0, 2]) / np.dot(dphi, dphi))
    ppp = float(np.dot(dphi, c[:, 3] - c[0, 3]) / np.dot(dphi, dphi))
    fits = {"phi": fit}
    ktt, kpsi = fit.k_nm_per_rad, fit.k_nm_per_rad
    for axis, name in ((1, "twist"), (2, "sweep")):
        if f"{name}_pos" in cases and f"{name}_neg" in cases:     # pre-contact slope of both signs
            a, b = cases[f"{name}_pos"].curve, cases[f"{name}_neg"].curve
            f = fit_bilinear(np.concatenate([a[1:, 1 + axis], b[1:, 1 + axis]]), np.concatenate([a[1:, 0], b[1:, 0]]))
            fits[name] = f
            k = f.k_nm_per_rad
        elif name in cases:
            k = _secant(cases[name], axis)
        else:
            continue
        if axis == 1:
            ktt = k
        else:
            kpsi = k
    ks = ks_matrix(fit.k_nm_per_rad, ktt, kpsi, k_thetaphi=ktt * tpp, k_psiphi=kpsi * ppp)
    ka = np.zeros((3, 3))
    ka[0, 0] = max(fit.ka_rel, -0.999)
    phi_sc = fit.phi_sc_rad if abs(fit.phi_sc_rad) > 1e-9 else math.copysign(1e-9, fit.phi_sc_rad)
    joint = CompliantJoint(ks, ka, phi_sc_rad=phi_sc, beta_s=beta_s, mass_kg=resp.mass_kg,
                           length_m=length_m, q_sc_rad=(tpp * phi_sc, ppp * phi_sc), name=name)
    return CJExtraction(joint, fit, np.asarray(resp.inertia_kg_m2), tpp, ppp, resp, fits)
