"""Design sensitivity by backward difference, eq. 6.1 (Tables 6.5–6.8).

    ∂y/∂x |x_opt ≈ (y(x_pert) − y(x_opt)) / |x_pert − x_opt|

with x_pert on the side that "intuitively increases the response" (§6.5), so a
positive rate means the chosen perturbation increases that objective, as the
dissertation's tables read (e.g. Rt 3.6 → 3.1 mm: +4.3 °/mm bending).

A study is a base parameter dict, a maker ``params -> WingLayout`` and a list of
:class:`Perturbation`; the model run per design is the wing FE by default or any
``objectives_of(layout, params)`` (the DSNM for Table 6.6). :func:`fscm_maker`
builds the Ch. 6 FSCM474A wing with one CCM whose CJ comes from a
``cj_for(params)`` callable: :class:`CJCache` (the chain CCMDesign → CCM FE →
``solvers.fe.cj.cj_from_response``, kept per design in a JSON file) or a CJ
given directly (stiffness perturbations, Table 6.5 style).
:func:`fscm474a_table68` is Table 6.8 through that chain (Table 6.7 designs).
Table 6.8 prints y(x_pert)/|Δx| rather than the rate (docs/decisions.md, "Wing FE
readings (issue 15)"); :meth:`SensitivityRow.as_printed` gives that quantity.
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
           "fe_cj_for", "FSCM474A_DESIGN", "CJCache", "ccm_design", "cj_command", "fscm474a_table68", "TABLE_6_7",
           "TABLE_6_8", "TABLE_6_4_FEA", "MESH_SIZES_M"]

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
    """One eq. 6.1 row: ``rates`` = (y(x_pert) − y(x_opt))/|Δx| per display unit;
    ``objectives`` = y(x_pert). :meth:`as_printed` = y(x_pert)/|Δx|, the quantity Table 6.8
    prints (docs/decisions.md, "Wing FE readings (issue 15)")."""

    label: str
    optimal: float
    perturbed: float
    deviation: float
    unit: str
    rates: dict          # objective -> rate per display unit
    objectives: dict     # objectives at the perturbed design

    def as_printed(self) -> dict:
        """y(x_pert)/|Δx| per objective (Table 6.8's reading; not a derivative)."""
        return {k: v / self.deviation for k, v in self.objectives.items()}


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
                progress: Progress | None = None,
                objectives_of: Callable[[WingLayout, Mapping], dict] | None = None) -> SensitivityTable:
    """Eq. 6.1 for each perturbation (one model run each, plus the base).

    objectives_of(layout, params) -> f1–f4 dict: the model to run (default: the wing FE,
    ``simulate(layout, cycles, options).objectives``); e.g. the DSNM for Table 6.6.
    """
    if objectives_of is None:
        def objectives_of(lay, prm):
            return simulate(lay, cycles=cycles, options=options).objectives
    for p in perturbations:
        if p.name not in base:
            raise ValueError(f"perturbation of {p.name!r}: not a base parameter; have {sorted(base)}")
        if p.value == base[p.name]:
            raise ValueError(f"perturbation of {p.name!r}: value equals the optimal value {p.value!r}")
    n = len(perturbations) + 1
    report(progress, 0.0, "base design")
    y0 = objectives_of(make_layout(dict(base)), dict(base))
    rows = []
    for i, p in enumerate(perturbations):
        report(progress, (i + 1) / n, f"{p.label or p.name} → {p.value:g}")
        prm = dict(base)
        prm[p.name] = p.value
        y = objectives_of(make_layout(prm), prm)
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


#: CCM FE mesh presets (size, hinge, gap) in m; None = the FE room's converged defaults.
MESH_SIZES_M = {"coarse": (4.0e-3, 2.0e-3, 2.0e-3), "default": None}


def ccm_design(prm: Mapping):
    """CCMDesign of an FSCM from FSCM474A_DESIGN keys (missing keys take FSCM474A's values)."""
    from geometry.ccm import CCMDesign
    d = {**FSCM474A_DESIGN, **{k: v for k, v in prm.items() if k in FSCM474A_DESIGN}}
    return CCMDesign.from_deg_mm("fscm", d["phi_c_deg"], d["phi_j_deg"], d["rc_mm"], d["rt_mm"],
                                 theta_a_deg=d["theta_a_deg"])


def cj_command(prm: Mapping, mesh: str = "default", n_steps: int = 10) -> str:
    """The `workbench cj` command that computes the same CJ as :func:`fe_cj_for`."""
    d = {**FSCM474A_DESIGN, **{k: v for k, v in prm.items() if k in FSCM474A_DESIGN}}
    return (f"workbench cj fscm --phi-c {d['phi_c_deg']:g} --phi-j {d['phi_j_deg']:g} --theta-a {d['theta_a_deg']:g}"
            f" --rc {d['rc_mm']:g} --rt {d['rt_mm']:g} --mesh {mesh} --steps {n_steps} --json")


def fe_cj_for(prm: Mapping, progress: Progress | None = None, mesh_sizes_m: tuple | None = None,
              n_steps: int = 10) -> CompliantJoint:
    """CJ of an FSCM from the CCM FE, through :func:`solvers.fe.joint_from_design` (geometry.ccm →
    mesh → the CJ load cases → FE → eq. 3.26–3.29, 5.9 fit; the same route as `workbench cj`).

    prm holds FSCM474A_DESIGN keys (missing ones take FSCM474A's values); mesh_sizes_m =
    (size, hinge, gap) in m or None for the FE room's converged defaults.
    """
    from solvers.fe import joint_from_design
    design = ccm_design(prm)
    mesh = "default" if mesh_sizes_m is None else dict(zip(("size_m", "hinge_size_m", "gap_size_m"), mesh_sizes_m))
    d = {**FSCM474A_DESIGN, **{k: v for k, v in prm.items() if k in FSCM474A_DESIGN}}
    ex = joint_from_design(design, mesh=mesh, steps=n_steps, progress=progress)
    return replace(ex.joint, name=f"FSCM Rt {d['rt_mm']:g} mm, phi_j {d['phi_j_deg']:g} deg")


def _design_key(prm: Mapping) -> tuple:
    d = {**FSCM474A_DESIGN, **{k: v for k, v in prm.items() if k in FSCM474A_DESIGN}}
    return tuple(round(float(d[k]), 6) for k in sorted(FSCM474A_DESIGN))


class CJCache:
    """CJs from the CCM FE kept per (design, mesh, steps), optionally backed by a JSON file
    (schema ``wingfe-cj-cache/1``: entries of design (deg, mm), mesh, steps, command, cj
    as :meth:`CompliantJoint.to_dict`). ``offline=True`` refuses to run the FE on a miss
    (CI uses the committed file; the entry's command regenerates it)."""

    SCHEMA = "wingfe-cj-cache/1"

    def __init__(self, path=None, mesh: str = "default", n_steps: int = 10, offline: bool = False):
        if mesh not in MESH_SIZES_M:
            raise ValueError(f"mesh = {mesh!r} is not allowed; choose one of {sorted(MESH_SIZES_M)}")
        self.path, self.mesh, self.n_steps, self.offline = path, mesh, int(n_steps), bool(offline)
        self.entries: dict = {}
        self.computed = 0
        if path is not None:
            from pathlib import Path
            if Path(path).exists():
                import json
                data = json.loads(Path(path).read_text())
                if data.get("schema") != self.SCHEMA:
                    raise ValueError(f"CJ cache {path}: schema {data.get('schema')!r}, expected {self.SCHEMA!r}")
                for e in data["entries"]:
                    key = (_design_key(e["design"]), e["mesh"], int(e["steps"]))
                    self.entries[key] = (e, CompliantJoint.from_dict(e["cj"]))

    def __call__(self, prm: Mapping) -> CompliantJoint:
        key = (_design_key(prm), self.mesh, self.n_steps)
        if key not in self.entries:
            if self.offline:
                raise ValueError(f"CJ cache {self.path}: no entry for design {dict(zip(sorted(FSCM474A_DESIGN), key[0]))}"
                                 f", mesh {self.mesh}, {self.n_steps} steps; run {cj_command(prm, self.mesh, self.n_steps)}"
                                 " or regenerate the cache (see its 'regenerate' field)")
            cj = fe_cj_for(prm, mesh_sizes_m=MESH_SIZES_M[self.mesh], n_steps=self.n_steps)
            d = dict(zip(sorted(FSCM474A_DESIGN), key[0]))
            self.entries[key] = ({"design": d, "mesh": self.mesh, "steps": self.n_steps,
                                  "command": cj_command(d, self.mesh, self.n_steps), "cj": cj.to_dict()}, cj)
            self.computed += 1
        return self.entries[key][1]

    def save(self, path=None, regenerate: str = "") -> None:
        import json
        from pathlib import Path
        out = {"schema": self.SCHEMA, "what": "CJs from the CCM FE (solvers.fe → solvers.fe.cj.cj_from_response) "
               "for the Table 6.7 designs", "regenerate": regenerate,
               "entries": [e for e, _ in self.entries.values()]}
        Path(path or self.path).write_text(json.dumps(out, indent=1) + "\n")


#: Table 6.7 (FEA model sensitivity around FSCM474A): φj 105 → 115°, Rt 3.6 → 3.1 mm,
#: lL 42 → 40 % of R (1.04 cm).
TABLE_6_7 = (Perturbation("phi_j_deg", 115.0, "°", 1.0, "Joint angle φj"),
             Perturbation("rt_mm", 3.1, "mm", 1.0, "Joint radial thickness Rt"),
             Perturbation("ll_pct", 40.0, "cm", 0.518, "Location lL"))
#: Table 6.8 as printed (°/unit for bending and twist, %/unit for the sweeps).
TABLE_6_8 = {"phi_j_deg": (0.19, 0.01, 0.05, 0.10), "rt_mm": (4.3, 0.3, 1.4, 3.0), "ll_pct": (1.8, 0.1, 0.5, 0.7)}
#: Table 6.4, FEA FSCM474A (the base of Table 6.8): 1.96°, 0.12°, 0.52 %, 1.1 %.
TABLE_6_4_FEA = (1.96, 0.12, 0.52, 1.1)


def fscm474a_table68(cj_for: Callable[[Mapping], CompliantJoint], cycles: int = 6,
                     options: WingFEOptions | None = None, progress: Progress | None = None,
                     objectives_of: Callable[[WingLayout, Mapping], dict] | None = None) -> SensitivityTable:
    """Table 6.8 through the chain: each Table 6.7 design → CCMDesign → CCM FE → CJ
    (``cj_for``, e.g. a :class:`CJCache`) → the §6.4.2 wing (FSCM474A at lL) → wing FE → eq. 6.1.
    objectives_of: as :func:`sensitivity` (e.g. a memo of wing FE runs shared with Table 6.4)."""
    base = {"ll_pct": 42.0, **FSCM474A_DESIGN}
    return sensitivity(fscm_maker(cj_for), base, TABLE_6_7, cycles=cycles, options=options, progress=progress,
                       objectives_of=objectives_of)
