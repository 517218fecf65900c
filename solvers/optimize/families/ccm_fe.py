"""Families (a) ``btscm_fe`` and (b) ``fscm_fe``: the CCM on the real FE model (solvers.fe).

Same inputs (deg, mm) and outputs as the stand-in families, so a study file switches
from ``fscm_standin`` to ``fscm_fe`` by its ``family`` alone. Chain:
``geometry.ccm.CCMDesign`` → ``geometry.mesh.mesh_ccm`` → ``solvers.fe.solver.solve_ccm``
(branch ``fe``; imported lazily, so studies on other families work without it).

params: ``case`` "upstroke" | "downstroke", ``moment_nm`` (0.635), ``sweep_moment_nm``
(0.1), ``n_steps`` (10), ``gap_mm`` (``geometry.ccm.DEFAULT_GAP_M``, 0.38 mm, the gap
fitted in issue 15), ``size_mm`` / ``hinge_size_mm`` /
``gap_size_mm`` (global, half-ring and gap-face mesh sizes; default the mesher's),
``backend`` ("native" | "calculix").
"""
from __future__ import annotations

import math
from typing import Any, Mapping

from ._ccm import CCM_OUT, CCM_VARS, CONSTRAINTS, FSCM_VARS, constant
from .base import Family, register_family

__all__ = ["evaluate", "design_of", "end_margin"]


def design_of(inputs: Mapping[str, float], params: Mapping[str, Any], kind: str):
    """The ``geometry.ccm.CCMDesign`` of a study's inputs (deg, mm) and family params (``gap_mm``)."""
    from geometry.ccm import DEFAULT_GAP_M, CCMDesign
    return CCMDesign(kind=kind, phi_c_rad=math.radians(float(inputs["phi_c_deg"])),
                     phi_j_rad=math.radians(float(inputs["phi_j_deg"])),
                     theta_a_rad=math.radians(float(inputs.get("theta_a_deg", 0.0))),
                     rc_m=float(inputs["rc_mm"]) * 1e-3, rt_m=float(inputs["rt_mm"]) * 1e-3,
                     gap_m=float(params.get("gap_mm", DEFAULT_GAP_M * 1e3)) * 1e-3)


def end_margin(kind: str):
    """The SPEC §3 end-face rule as a nonlinear study constraint g ≤ 0 (mm):
    END_MARGIN_M − (distance from the cuts to the nearer end face). A design the FE could not mesh for
    this reason is then infeasible (cv > 0, the GA steers away) instead of a failed evaluation."""
    def g(inputs: Mapping[str, float], params: Mapping[str, Any]) -> float:
        from geometry.ccm import END_MARGIN_M, end_margin_m
        d = design_of(inputs, params, kind)      # a value outside the design bounds raises, naming it
        try:
            margin = end_margin_m(d)
        except ValueError:                       # the cuts remove the whole block
            margin = 0.0
        return 1e3 * (END_MARGIN_M - margin)
    g.__name__ = f"end_margin_{kind}"
    return g


def evaluate(inputs: Mapping[str, float], params: Mapping[str, Any], kind: str) -> dict[str, float]:
    from geometry.mesh import mesh_ccm
    from solvers.fe.solver import solve_ccm, standard_cases
    d = design_of(inputs, params, kind)
    def mm(key):
        v = params.get(key)
        return None if v is None else float(v) * 1e-3
    mesh = mesh_ccm(d, size_m=mm("size_mm"), hinge_size_m=mm("hinge_size_mm"), gap_size_m=mm("gap_size_mm"))
    case = str(params.get("case", "upstroke"))
    cases = standard_cases(float(params.get("moment_nm", 0.635)), float(params.get("sweep_moment_nm", 0.1)),
                           int(params.get("n_steps", 10)), which=case)
    resp = solve_ccm(mesh, cases, backend=str(params.get("backend", "native")))
    c = resp.cases[case]
    if not c.converged:
        raise ArithmeticError(f"FE did not converge: {c.status}")
    phi, theta, psi = (math.degrees(float(v)) for v in c.tip_rad)
    s = float(c.peak_von_mises_pa)
    return {"phi_tip_deg": phi, "theta_tip_deg": theta, "psi_tip_deg": psi, "abs_phi_tip_deg": abs(phi),
            "abs_theta_tip_deg": abs(theta), "abs_psi_tip_deg": abs(psi), "peak_von_mises_pa": s,
            "stress_ratio": s / constant("YIELD_PA"), "mass_kg": float(resp.mass_kg),
            "mass_ratio": float(resp.mass_kg) / constant("M_BLOCK_KG"), "length_m": float(d.length_m),
            "dofs": float(resp.dofs)}


def _fe_version() -> str:
    """FESolver.VERSION plus a digest of the FE, geometry and meshing sources (any change to
    them, even a docstring, gives a new version: cached FE results are never stale)."""
    import hashlib
    from pathlib import Path
    from solvers.fe.solver import FESolver
    root = Path(__file__).resolve().parents[3]
    h = hashlib.sha256()
    for rel in sorted(["solvers/fe", "geometry"]):
        for f in sorted((root / rel).glob("*.py")):
            h.update(f.name.encode() + f.read_bytes())
    return f"fe{FESolver.VERSION}+{h.hexdigest()[:12]}"


def _btscm_fe(inputs, params):
    return evaluate(inputs, params, "btscm")


def _fscm_fe(inputs, params):
    return evaluate(inputs, params, "fscm")


register_family(Family("btscm_fe", _btscm_fe, CCM_OUT, CCM_VARS, {**CONSTRAINTS, "end_margin": end_margin("btscm")},
                       description="BTSCM (eq. 2.4-2.9) on the FE model (solvers.fe)", version=_fe_version))
register_family(Family("fscm_fe", _fscm_fe, CCM_OUT, FSCM_VARS, {**CONSTRAINTS, "end_margin": end_margin("fscm")},
                       description="FSCM (eq. 5.2-5.8) on the FE model (solvers.fe)", version=_fe_version))
