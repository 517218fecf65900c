"""Shared pieces of the CCM families: constants taken from ``geometry.ccm`` (sleeve section
lw, rectangular part lh, eq. 2.1 length constant, eq. 2.5/5.3 radii) and
``solvers.fe.material`` (Delrin E0, ρ, yield), the eq. 2.1/5.1 length, the eq. 2.5/5.3
constraint functions and the output names. The constants are read lazily (first use),
so importing the family registry does not import the geometry kernel."""
from __future__ import annotations

import math
from functools import lru_cache

__all__ = ["CONSTANTS", "constant", "ccm_length_m", "ri_min", "ro_max", "CCM_OUT", "CCM_VARS", "FSCM_VARS"]

CONSTANTS = ("LW_M", "LH_M", "E_DELRIN_PA", "RHO_DELRIN", "YIELD_PA", "M_BLOCK_KG", "LENGTH_CONSTANT_M")


@lru_cache(maxsize=None)
def _constants() -> dict:
    from geometry.ccm import INNER_RADIUS_MIN_MM, LENGTH_CONSTANT_M, OUTER_RADIUS_MAX_MM, CCMDesign
    from solvers.fe.material import delrin
    fields = CCMDesign.__dataclass_fields__
    mat = delrin()
    lw = float(fields["lw_m"].default)
    c = {"LW_M": lw, "LH_M": float(fields["lh_m"].default), "E_DELRIN_PA": float(mat.E_pa),
         "RHO_DELRIN": float(mat.rho_kg_m3), "YIELD_PA": float(mat.yield_pa),
         "LENGTH_CONSTANT_M": float(LENGTH_CONSTANT_M), "RI_MIN_MM": float(INNER_RADIUS_MIN_MM),
         "RO_MAX_MM": float(OUTER_RADIUS_MAX_MM)}
    #: block of Delrin 63.5 mm long in the sleeve section (Table 2.2 κ5 = 1/0.0145 kg)
    c["M_BLOCK_KG"] = c["RHO_DELRIN"] * lw * lw * 63.5e-3
    return c


def constant(name: str) -> float:
    return _constants()[name]


def ccm_length_m(phi_c: float, phi_j: float, rc: float, rt: float) -> float:
    """Eq. 2.1/5.1 (SPEC §3): L = 2(Rc + Rt/2) sin φj + lh|cos φc| + lw|cos φj| + 31.75 mm (rad, m)."""
    c = _constants()
    return (2 * (rc + rt / 2) * math.sin(phi_j) + c["LH_M"] * abs(math.cos(phi_c))
            + c["LW_M"] * abs(math.cos(phi_j)) + c["LENGTH_CONSTANT_M"])


def ri_min(inputs, params) -> float:
    """Eq. 2.5/5.3 as a nonlinear-form check: 1 mm − (Rc − Rt/2) ≤ 0 (mm)."""
    return constant("RI_MIN_MM") - (float(inputs["rc_mm"]) - float(inputs["rt_mm"]) / 2)


def ro_max(inputs, params) -> float:
    """Eq. 2.5/5.3: (Rc + Rt/2) − 6 mm ≤ 0 (mm)."""
    return float(inputs["rc_mm"]) + float(inputs["rt_mm"]) / 2 - constant("RO_MAX_MM")


CCM_OUT = ("phi_tip_deg", "theta_tip_deg", "psi_tip_deg", "abs_phi_tip_deg", "abs_theta_tip_deg",
           "abs_psi_tip_deg", "peak_von_mises_pa", "stress_ratio", "mass_kg", "mass_ratio", "length_m")
CCM_VARS = ("phi_c_deg", "phi_j_deg", "rc_mm", "rt_mm")
FSCM_VARS = ("phi_c_deg", "phi_j_deg", "theta_a_deg", "rc_mm", "rt_mm")
CONSTRAINTS = {"inner_radius_min": ri_min, "outer_radius_max": ro_max}
