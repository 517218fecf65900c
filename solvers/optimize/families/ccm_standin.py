"""Families (a) ``btscm_standin`` and (b) ``fscm_standin``: a cheap analytic stand-in for the
FE model.

The stand-in (declared as such in every output: ``standin = 1``) is NOT FE. It is a
rotational-spring model of the half-ring hinge calibrated to the FSCM: curved-beam
compliance c_b = π·Rc/(E·I), I = lw·Rt³/12 about the hinge axis a; the hinge axis lies
in the x–y plane at φj from y and is turned about y by ϑa (SPEC §3); compliance about
the two other axes is c_b/ρ_t; the ACG closes after a hinge rotation
g/(lh·sin φc) and then the hinge is ``contact_factor`` times stiffer. Peak stress is the
curved-beam bending stress M·(Rt/2)/I·(1 + Rt/(4Rc)); mass is Delrin of the block of
length eq. 2.1 minus the hole, the hinge pocket and the gap slot. It reproduces the
trends SPEC §4 lists (thin Rt: larger angles and stress; φj > 90° negative twist in
upstroke; ϑa couples bending to sweep; the gap closes in upstroke for ϑa ∈ [90°,180°]).
"""
from __future__ import annotations

import math
from typing import Any, Mapping

import numpy as np

from ._ccm import CCM_OUT, CCM_VARS, CONSTRAINTS, FSCM_VARS, ccm_length_m, constant
from .base import Family, register_family

#: calibration of the stand-in to FSCM474A (SPEC §3, §5): as a CJ kφφ = 7.4 N·m/rad,
#: φsc = 1.9°, 7.4 g as made.  COMPLIANCE_FACTOR scales the curved-beam compliance,
#: GAP_LEVER_MM sets the hinge rotation g/(lever·sin φc) that closes the gap,
#: MASS_FACTOR the solid-Delrin mass to the printed part's.
COMPLIANCE_FACTOR = 2.2
GAP_LEVER_MM = 24.8
MASS_FACTOR = 0.708


def _rot_y(a: float) -> np.ndarray:
    c, s = math.cos(a), math.sin(a)
    return np.array([[c, 0, s], [0, 1, 0], [-s, 0, c]])


def ccm_standin(inputs: Mapping[str, float], params: Mapping[str, Any]) -> dict[str, float]:
    """Stand-in CCM response (NOT FE; see module docstring). Inputs in deg and mm.

    params: ``case`` "upstroke" (+Mx) or "downstroke" (−Mx), ``moment_nm`` (0.635),
    ``sweep_moment_nm`` (+Mz, 0.1), ``gap_mm`` (0.75), ``stiff_ratio`` ρ_t (4),
    ``contact_factor`` (5). Outputs: signed and absolute tip angles (deg), peak von
    Mises stress (Pa) and its ratio to yield, mass (kg) and its ratio to the 63.5 mm block.
    """
    phi_c = math.radians(float(inputs["phi_c_deg"]))
    phi_j = math.radians(float(inputs["phi_j_deg"]))
    th_a = math.radians(float(inputs.get("theta_a_deg", 0.0)))
    rc = float(inputs["rc_mm"]) * 1e-3
    rt = float(inputs["rt_mm"]) * 1e-3
    gap = float(params.get("gap_mm", 0.75)) * 1e-3
    ri, ro = rc - rt / 2, rc + rt / 2
    if ri <= 0.2e-3:
        raise ValueError(f"inner radius Rc - Rt/2 = {ri * 1e3:.3g} mm leaves no hole; the hinge cannot be built")
    case = params.get("case", "upstroke")
    mx = float(params.get("moment_nm", 0.635)) * (1.0 if case == "upstroke" else -1.0)
    mz = float(params.get("sweep_moment_nm", 0.1))
    rho_t = float(params.get("stiff_ratio", 4.0))
    kc = float(params.get("contact_factor", 5.0))
    lever = float(params.get("gap_lever_mm", GAP_LEVER_MM)) * 1e-3
    comp = float(params.get("compliance_factor", COMPLIANCE_FACTOR))

    LW_M, LH_M, RHO_DELRIN, YIELD_PA, M_BLOCK_KG = (constant(k) for k in (
        "LW_M", "LH_M", "RHO_DELRIN", "YIELD_PA", "M_BLOCK_KG"))
    E_DELRIN_PA = constant("E_DELRIN_PA")
    inertia = LW_M * rt ** 3 / 12.0
    c_b = comp * math.pi * rc / (E_DELRIN_PA * inertia)       # rad/(N·m) about the hinge axis
    a = _rot_y(th_a) @ np.array([math.sin(phi_j), math.cos(phi_j), 0.0])
    m = np.array([mx, 0.0, mz])
    m_a = float(a @ m)
    m_perp = m - m_a * a
    # hinge rotation with the gap closing at -phi_gap (bilinear, SPEC §5)
    phi_gap = gap / (lever * max(abs(math.sin(phi_c)), 0.2))
    alpha = c_b * m_a
    m_hinge = m_a
    if alpha < -phi_gap:
        alpha = -phi_gap + (alpha + phi_gap) / (1.0 + kc)
        m_hinge = alpha / c_b
    r = alpha * a + (c_b / rho_t) * m_perp
    k_curv = 1.0 + rt / (4.0 * rc)
    sigma = abs(m_hinge) * (rt / 2) / inertia * k_curv + float(np.linalg.norm(m_perp)) * (LW_M / 2) / (rt * LW_M ** 3 / 12)
    length = ccm_length_m(phi_c, phi_j, rc, rt)
    v_block = LW_M * LW_M * length
    clearance = gap
    v_cut = (math.pi * ri ** 2 * LW_M
             + 0.5 * math.pi * ((ro + clearance) ** 2 - ro ** 2) * LW_M
             + gap * (LH_M / max(abs(math.sin(phi_c)), 0.2)) * LW_M)
    mass = MASS_FACTOR * RHO_DELRIN * (v_block - v_cut)
    phi, theta, psi = (math.degrees(v) for v in r)
    return {"phi_tip_deg": phi, "theta_tip_deg": theta, "psi_tip_deg": psi,
            "abs_phi_tip_deg": abs(phi), "abs_theta_tip_deg": abs(theta), "abs_psi_tip_deg": abs(psi),
            "peak_von_mises_pa": sigma, "stress_ratio": sigma / YIELD_PA,
            "mass_kg": mass, "mass_ratio": mass / M_BLOCK_KG, "length_m": length, "standin": 1.0}


register_family(Family("btscm_standin", ccm_standin, CCM_OUT, CCM_VARS, dict(CONSTRAINTS), standin=True,
                       description="BTSCM (eq. 2.4-2.9) on a cheap analytic stand-in for the FE model"))
register_family(Family("fscm_standin", ccm_standin, CCM_OUT, FSCM_VARS, dict(CONSTRAINTS), standin=True,
                       description="FSCM (eq. 5.2-5.8) on a cheap analytic stand-in for the FE model"))
