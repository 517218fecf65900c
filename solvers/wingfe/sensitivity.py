"""Design sensitivity by backward difference, eq. 6.1 (Tables 6.5–6.8).

    ∂y/∂x |x_opt ≈ (y(x_pert) − y(x_opt)) / |x_pert − x_opt|

with x_pert on the side that "intuitively increases the response" (§6.5), so a
positive rate means the chosen perturbation increases that objective, as the
dissertation's tables read (e.g. Rt 3.6 → 3.1 mm: +4.3 °/mm bending).

A study is a base parameter dict, a maker ``params -> WingLayout`` and a list of
:class:`Perturbation`. :func:`fscm_maker` builds the Ch. 6 FSCM474A wing: the
LES with one CCM whose CJ comes from a ``cj_for(params)`` callable — by default
the CCM FE route (solvers.fe) when that room provides it, otherwise a CJ given
directly (e.g. stiffness perturbations of the FSCM474A CJ, Table 6.5 style).
"""
from __future__ import annotations

import math
from dataclasses import dataclass, replace
from typing import Callable, Mapping, Sequence

from geometry.joint import CompliantJoint, cj_preset
from geometry.wing import CJPlacement, WingLayout, les_frac_from_half_span_pct
from solvers.progress import Progress, report
from .wing import WingFEOptions, simulate

__all__ = ["Perturbation", "SensitivityRow", "SensitivityTable", "sensitivity", "fscm_maker", "OBJECTIVE_UNITS",
           "fe_cj_for", "FSCM474A_DESIGN"]

#: FSCM474A design (SPEC §3): φc, φj, ϑa in degrees, Rc, Rt in mm.
FSCM474A_DESIGN = {"phi_c_deg": 66.0, "phi_j_deg": 105.0, "theta_a_deg": 120.0, "rc_mm": 3.6, "rt_mm": 3.6}

#: FSCM474A length by eq. 5.1: 2(Rc + Rt/2)·sin φj + lh·|cos φc| + lw·|cos φj| + 31.75 mm
#: with φc 66°, φj 105°, Rc 3.6, Rt 3.6, lh 6, lw 12.7 mm (SPEC §3) = 47.9 mm.
FSCM474A_LENGTH_M = (2 * (3.6 + 1.8) * math.sin(math.radians(105)) + 6 * abs(math.cos(math.radians(66)))
                     + 12.7 * abs(math.cos(math.radians(105))) + 31.75) / 1000

OBJECTIVE_UNITS = {"phi_tip_deg": "°", "theta_tip_deg": "°", "x_tip_us_pct": "%", "x_tip_ds_pct": "%"}


@dataclass(frozen=True)
class Perturbation:
    """One row of Table 6.7: parameter ``name`` moved to ``value``.

    unit / scale: display unit of the parameter and the factor from the parameter's
    own value to that unit (e.g. lL in % of R → cm: scale = R·100/100).
    """

    name: str
    value: float
    unit: str = ""
    scale: float = 1.0
    label: str = ""


@dataclass(frozen=True)
class SensitivityRow:
    label: str
    optimal: float
    perturbed: float
    deviation: float
    unit: str
    rates: dict          # objective -> rate per display unit
    objectives: dict     # objectives at the perturbed design


@dataclass(frozen=True)
class SensitivityTable:
    base_objectives: dict
    rows: tuple

    def to_dict(self) -> dict:
        return {"base_objectives": self.base_objectives,
                "rows": [{"parameter": r.label, "optimal": r.optimal, "perturbed": r.perturbed,
                          "deviation": r.deviation, "unit": r.unit, "rates": r.rates,
                          "objectives": r.objectives} for r in self.rows]}

    def markdown(self) -> str:
        """Table 6.8-like text table."""
        keys = list(OBJECTIVE_UNITS)
        head = "| Parameter | Optimal | Perturbed | Bending | Twist | Upstroke sweep | Downstroke sweep |"
        lines = [head, "|" + "---|" * 7]
        for r in self.rows:
            cells = [f"{r.rates[k]:.3g} {OBJECTIVE_UNITS[k]}/{r.unit}" for k in keys]
            lines.append(f"| {r.label} | {r.optimal:g} {r.unit} | {r.perturbed:g} {r.unit} | " + " | ".join(cells) + " |")
        return "\n".join(lines)


def sensitivity(make_layout: Callable[[Mapping], WingLayout], base: Mapping, perturbations: Sequence[Perturbation],
                cycles: int = 6, options: WingFEOptions | None = None,
                progress: Progress | None = None) -> SensitivityTable:
    """Eq. 6.1 for each perturbation (one wing-FE run each, plus the base)."""
    for p in perturbations:
        if p.name not in base:
            raise ValueError(f"perturbation of {p.name!r}: not a base parameter; have {sorted(base)}")
        if p.value == base[p.name]:
            raise ValueError(f"perturbation of {p.name!r}: value equals the optimal value {p.value!r}")
    n = len(perturbations) + 1
    report(progress, 0.0, "base design")
    y0 = simulate(make_layout(dict(base)), cycles=cycles, options=options).objectives
    rows = []
    for i, p in enumerate(perturbations):
        report(progress, (i + 1) / n, f"{p.label or p.name} → {p.value:g}")
        prm = dict(base)
        prm[p.name] = p.value
        y = simulate(make_layout(prm), cycles=cycles, options=options).objectives
        dx = abs(p.value - base[p.name]) * p.scale
        rows.append(SensitivityRow(p.label or p.name, base[p.name] * p.scale, p.value * p.scale, dx, p.unit,
                                   {k: (y[k] - y0[k]) / dx for k in y0}, dict(y)))
    report(progress, 1.0, "done")
    return SensitivityTable(dict(y0), tuple(rows))


def fscm_maker(cj_for: Callable[[Mapping], CompliantJoint] | None = None) -> Callable[[Mapping], WingLayout]:
    """Maker of the §6.4.2 wing: LES (Table 6.1) with one CCM at lL (% of R, key ``ll_pct``).

    ``cj_for(params)`` gives the CCM's CJ; default: the FSCM474A CJ preset with
    the stiffness keys ``k_phiphi``, ``k_psiphi``, ``k_thetaphi``, ... applied if present.
    """
    def default_cj(prm: Mapping) -> CompliantJoint:
        cj = cj_preset("fscm474a")
        ks = cj.ks_nm_per_rad.copy()
        for key, (i, j, sgn) in {"k_phiphi": (0, 0, 1), "k_thetatheta": (1, 1, 1), "k_psipsi": (2, 2, 1),
                                 "k_thetaphi": (1, 0, -1), "k_psiphi": (2, 0, -1)}.items():
            if key in prm:
                ks[i, j] = sgn * prm[key]
        return replace(cj, ks_nm_per_rad=ks,
                       length_m=prm.get("length_m", cj.length_m or FSCM474A_LENGTH_M))

    get_cj = cj_for or default_cj

    def make(prm: Mapping) -> WingLayout:
        cj = get_cj(prm)
        frac = les_frac_from_half_span_pct(float(prm.get("ll_pct", 42.0)))
        return WingLayout(kind="full", name="fscm-wing",
                          placements=(CJPlacement("les", frac, cj),),
                          markers=(("WR", 0.0), ("TIP", 0.512)))
    return make


def fe_cj_for(prm: Mapping, progress: Progress | None = None, mesh_sizes_m: tuple | None = None,
              n_steps: int = 10) -> CompliantJoint:
    """CJ of an FSCM from the CCM FE: geometry.ccm → geometry.mesh.mesh_ccm →
    solvers.fe FESolver (cases bend_pos, bend_neg, twist, sweep) → solvers.fe.cj.cj_from_response
    (the same route as `workbench cj`).

    prm holds FSCM474A_DESIGN keys (missing ones take FSCM474A's values); mesh_sizes_m =
    (size, hinge, gap) in m or None for the FE room's converged defaults. Raises
    NotImplementedError naming what is missing when the FE route is not in this build.
    """
    d = {**FSCM474A_DESIGN, **{k: v for k, v in prm.items() if k in FSCM474A_DESIGN}}
    try:
        from geometry.ccm import CCMDesign
        from geometry.mesh import mesh_ccm
        from solvers.fe.cj import cj_from_response
        from solvers.fe.material import delrin
        from solvers.fe.solver import FESolver, standard_cases
    except ImportError as e:  # the FE room's route is not in this build
        raise NotImplementedError(f"CCM FE → CJ route unavailable ({e}); pass cj_for=... with a CompliantJoint") from None
    design = CCMDesign.from_deg_mm("fscm", d["phi_c_deg"], d["phi_j_deg"], d["rc_mm"], d["rt_mm"],
                                   theta_a_deg=d["theta_a_deg"])
    kw = {}
    if mesh_sizes_m is not None:
        kw = dict(zip(("size_m", "hinge_size_m", "gap_size_m"), mesh_sizes_m))
    mesh = mesh_ccm(design, **kw)
    cases = [c for c in standard_cases(n_steps=n_steps, which="all") if c.name in ("bend_pos", "bend_neg", "twist", "sweep")]
    resp = FESolver(mesh, delrin()).run(cases, progress)
    cj = cj_from_response(resp, length_m=design.length_m,
                          name=f"FSCM Rt {d['rt_mm']} mm, phi_j {d['phi_j_deg']} deg").joint
    return cj
