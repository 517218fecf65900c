"""Problem families: evaluators looked up by name, so a study file (JSON) fully
describes a study and any worker (process pool, Dask) can rebuild the
evaluator from ``(family, params)`` without pickling user closures.

Families
--------
``zdt1``            Zitzler–Deb–Thiele ZDT1 (2 objectives, analytic front f2 = 1 − √f1);
                    the test problem for convergence and parallel identity.
``btscm_standin``   (a) BTSCM, **cheap analytic stand-in for the FE model** (see below).
``fscm_standin``    (b) FSCM, the same stand-in with the axial rotation ϑa.
``btscm_fe`` / ``fscm_fe``  (a)/(b) on the real FE (``solvers.fe``) when that package is present.
``dsnm_cj``         (c) CJ stiffness and placement in the wing (DSNM, §4.3, Configurations 1–3).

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
import time
from dataclasses import dataclass, field
from typing import Any, Callable, Mapping

import numpy as np

__all__ = ["Family", "FAMILIES", "get_family", "evaluate_design", "register_family"]

Evaluate = Callable[[Mapping[str, float], Mapping[str, Any]], dict[str, float]]
Constraint = Callable[[Mapping[str, float], Mapping[str, Any]], float]


@dataclass(frozen=True)
class Family:
    """A named problem family: ``evaluate(inputs, params) -> outputs`` (pure, picklable by name).

    ``constraints`` maps a name to a cheap g(inputs, params) ≤ 0 evaluated before the
    expensive model (nonlinear constraints of the study file). ``variables`` lists the
    allowed input names (None: any). ``standin`` marks a cheap stand-in for a real model.
    """

    name: str
    evaluate: Evaluate
    outputs: tuple[str, ...]
    variables: tuple[str, ...] | None = None
    constraints: dict[str, Constraint] = field(default_factory=dict)
    standin: bool = False
    description: str = ""


FAMILIES: dict[str, Family] = {}


def register_family(family: Family) -> Family:
    FAMILIES[family.name] = family
    return family


def get_family(name: str) -> Family:
    if name not in FAMILIES:
        raise ValueError(f"family = {name!r} is not known; choose one of {sorted(FAMILIES)}")
    return FAMILIES[name]


def evaluate_design(family: str, params: Mapping[str, Any], inputs: Mapping[str, float]) -> dict[str, Any]:
    """Evaluate one design; never raises for a model failure.

    Returns ``{"status": "ok"|"failed", "outputs": dict|None, "error": str|None,
    "time_s": float}``. Module-level so process pools and Dask workers can call it.
    """
    t0 = time.perf_counter()
    try:
        fam = get_family(family)
        out = fam.evaluate(inputs, params)
        clean = {}
        for k, v in out.items():
            v = float(v)
            if not math.isfinite(v):
                raise ArithmeticError(f"output {k} = {v} is not finite")
            clean[k] = v
        return {"status": "ok", "outputs": clean, "error": None, "time_s": time.perf_counter() - t0}
    except Exception as e:  # a failed evaluation is recorded, never fatal
        return {"status": "failed", "outputs": None, "error": f"{type(e).__name__}: {e}",
                "time_s": time.perf_counter() - t0}


# --------------------------------------------------------------------------- ZDT1
def _zdt1(inputs: Mapping[str, float], params: Mapping[str, Any]) -> dict[str, float]:
    """ZDT1 on x1..xn ∈ [0, 1]: f1 = x1, g = 1 + 9·mean(x2..xn), f2 = g(1 − √(f1/g)).

    Test-only params: ``delay_s`` (sleep per evaluation), ``busy_s`` (CPU time burnt per
    evaluation), ``fail_x1_between`` [a, b]
    (raise for a ≤ x1 ≤ b, to exercise failure handling), ``noise_free``.
    """
    delay = float(params.get("delay_s", 0.0))
    if delay > 0:
        time.sleep(delay)
    busy = float(params.get("busy_s", 0.0))
    if busy > 0:                       # CPU-bound stand-in for an expensive model (benchmarks)
        t_end = time.process_time() + busy
        while time.process_time() < t_end:
            pass
    xs = [float(inputs[k]) for k in sorted(inputs, key=lambda s: int(s[1:]))]
    fb = params.get("fail_x1_between")
    if fb is not None and fb[0] <= xs[0] <= fb[1]:
        raise RuntimeError(f"injected failure: x1 = {xs[0]:.6g} in {list(fb)}")
    f1 = xs[0]
    g = 1.0 + 9.0 * (sum(xs[1:]) / (len(xs) - 1)) if len(xs) > 1 else 1.0
    f2 = g * (1.0 - math.sqrt(f1 / g))
    return {"f1": f1, "f2": f2}


register_family(Family("zdt1", _zdt1, ("f1", "f2"), None, {},
                       description="ZDT1 benchmark (analytic Pareto front f2 = 1 - sqrt(f1))"))


# --------------------------------------------------------------- CCM stand-in
LW_M = 12.7e-3          # sleeve section side (SPEC §3)
LH_M = 6.0e-3           # rectangular part height
E_DELRIN_PA = 1.4e9
RHO_DELRIN = 1420.0
YIELD_PA = 45e6
#: calibration of the stand-in to FSCM474A (SPEC §3, §5): as a CJ kφφ = 7.4 N·m/rad,
#: φsc = 1.9°, 7.4 g as made.  COMPLIANCE_FACTOR scales the curved-beam compliance,
#: GAP_LEVER_MM sets the hinge rotation g/(lever·sin φc) that closes the gap,
#: MASS_FACTOR the solid-Delrin mass to the printed part's.
COMPLIANCE_FACTOR = 2.2
GAP_LEVER_MM = 24.8
MASS_FACTOR = 0.708
#: block of Delrin 63.5 mm long in the sleeve section (Table 2.2 κ5 = 1/0.0145 kg)
M_BLOCK_KG = RHO_DELRIN * LW_M * LW_M * 63.5e-3


def ccm_length_m(phi_c: float, phi_j: float, rc: float, rt: float) -> float:
    """Eq. 2.1/5.1 (SPEC §3): L = 2(Rc + Rt/2) sin φj + lh|cos φc| + lw|cos φj| + 31.75 mm (rad, m)."""
    return 2 * (rc + rt / 2) * math.sin(phi_j) + LH_M * abs(math.cos(phi_c)) + LW_M * abs(math.cos(phi_j)) + 31.75e-3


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


def _ri_min(inputs, params) -> float:
    """Eq. 2.5/5.3 as a nonlinear-form check: 1 mm − (Rc − Rt/2) ≤ 0 (mm)."""
    return 1.0 - (float(inputs["rc_mm"]) - float(inputs["rt_mm"]) / 2)


def _ro_max(inputs, params) -> float:
    """Eq. 2.5/5.3: (Rc + Rt/2) − 6 mm ≤ 0 (mm)."""
    return float(inputs["rc_mm"]) + float(inputs["rt_mm"]) / 2 - 6.0


_CCM_OUT = ("phi_tip_deg", "theta_tip_deg", "psi_tip_deg", "abs_phi_tip_deg", "abs_theta_tip_deg",
            "abs_psi_tip_deg", "peak_von_mises_pa", "stress_ratio", "mass_kg", "mass_ratio", "length_m")
register_family(Family("btscm_standin", ccm_standin, _CCM_OUT,
                       ("phi_c_deg", "phi_j_deg", "rc_mm", "rt_mm"),
                       {"inner_radius_min": _ri_min, "outer_radius_max": _ro_max}, standin=True,
                       description="BTSCM (eq. 2.4-2.9) on a cheap analytic stand-in for the FE model"))
register_family(Family("fscm_standin", ccm_standin, _CCM_OUT,
                       ("phi_c_deg", "phi_j_deg", "theta_a_deg", "rc_mm", "rt_mm"),
                       {"inner_radius_min": _ri_min, "outer_radius_max": _ro_max}, standin=True,
                       description="FSCM (eq. 5.2-5.8) on a cheap analytic stand-in for the FE model"))


def _btscm_fe(inputs, params):
    from . import fe_family
    return fe_family.evaluate(inputs, params, "btscm")


def _fscm_fe(inputs, params):
    from . import fe_family
    return fe_family.evaluate(inputs, params, "fscm")


register_family(Family("btscm_fe", _btscm_fe, _CCM_OUT, ("phi_c_deg", "phi_j_deg", "rc_mm", "rt_mm"),
                       {"inner_radius_min": _ri_min, "outer_radius_max": _ro_max},
                       description="BTSCM (eq. 2.4-2.9) on the FE model (solvers.fe)"))
register_family(Family("fscm_fe", _fscm_fe, _CCM_OUT, ("phi_c_deg", "phi_j_deg", "theta_a_deg", "rc_mm", "rt_mm"),
                       {"inner_radius_min": _ri_min, "outer_radius_max": _ro_max},
                       description="FSCM (eq. 5.2-5.8) on the FE model (solvers.fe)"))


# ----------------------------------------------------------------------- DSNM (c)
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
    from . import dsnm_family  # imported lazily: needs solvers.dsnm
    return dsnm_family.evaluate(inputs, params)


register_family(Family("dsnm_cj", dsnm_cj, ("phi_tip_deg", "theta_tip_deg", "x_tip_us_pct", "x_tip_ds_pct",
                                            "cycles_run", "steady", "max_constraint_error"),
                       None, {"coupling_theta": _coupling_theta, "coupling_psi": _coupling_psi},
                       description="CJ stiffness/placement in the wing on the DSNM (Configurations 1-3)"))
