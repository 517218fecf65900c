"""Family (c) ``dsnm_cj``: CJ stiffness and placement in the wing (§4.3) on the DSNM
(``solvers.dsnm``, through ``solvers.optimize.dsnm_family``; Configurations 1–3)."""
from __future__ import annotations

from typing import Any, Mapping

from .base import Family, register_family


def _coupling_theta(inputs, params) -> float:
    """Eq. 4.3: |kθφ| − kθθ ≤ 0 for every CJ (N·m/rad); max over CJs."""
    vals = [abs(float(inputs[k])) - float(inputs[k.replace("k_thetaphi", "k_thetatheta")])
            for k in inputs if k.startswith("k_thetaphi")]
    return max(vals) if vals else -1.0


def _coupling_psi(inputs, params) -> float:
    """Eq. 4.3: |kψφ| − kψψ ≤ 0 for every CJ (N·m/rad); max over CJs."""
    vals = [abs(float(inputs[k])) - float(inputs[k.replace("k_psiphi", "k_psipsi")])
            for k in inputs if k.startswith("k_psiphi")]
    return max(vals) if vals else -1.0


def dsnm_cj(inputs: Mapping[str, float], params: Mapping[str, Any]) -> dict[str, float]:
    """Family (c): CJ stiffness and placement (§4.3) evaluated by the DSNM (``solvers.dsnm``)."""
    from .. import dsnm_family  # imported lazily: needs solvers.dsnm
    return dsnm_family.evaluate(inputs, params)


register_family(Family("dsnm_cj", dsnm_cj, ("phi_tip_deg", "theta_tip_deg", "x_tip_us_pct", "x_tip_ds_pct",
                                            "cycles_run", "steady", "max_constraint_error"),
                       None, {"coupling_theta": _coupling_theta, "coupling_psi": _coupling_psi},
                       description="CJ stiffness/placement in the wing on the DSNM (Configurations 1-3)"))
