"""Family (c): CJ stiffness and placement in the wing, evaluated by the DSNM (§4.3).

Variables (names carry units; a CJ index 1.. may follow, e.g. ``k_phiphi_2``, for
Configurations 2–3): ``l_L1_pct`` [and ``l_L2_pct``, ``l_D1_pct``] — CJ centre stations
(% of R from the body for the LES, Table 4.3; % of the DS from its tip for the DS);
per CJ ``k_phiphi``, ``k_thetatheta``, ``k_psipsi``, ``k_thetaphi``, ``k_psiphi`` (N·m/rad),
``ka_phiphi_pct`` (%), ``phi_sc_deg`` (deg); the last two may instead be fixed for every CJ
by ``family_params`` of the same name (Configurations 2–3, §4.4.2: φsc = 2.4°, ka = 400 %),
else they come from the CJ preset. CJs are numbered LES first, then DS. Outputs f1–f4 of eq. 4.5 from
``solvers.dsnm`` (``Trajectory.objectives``).

params: ``cycles`` (fixed cycle count; None = steady-state rule eq. 3.31),
``rtol``/``atol``/``samples_per_cycle``/``spar_flex`` for ``solvers.dsnm.simulate``,
``cj_preset`` (mass, length and damping of the CJ; default "ga10-41": 12.8 g, 114 mm,
Table 4.3 Configuration 1), ``wall_time_s`` cap per evaluation.
φsc = 0 is not a valid contact angle (its sign says where contact is, SPEC §5); a value
within 0.01° of 0 is moved to +0.01° (decision recorded).
"""
from __future__ import annotations

import math
import re
from dataclasses import replace
from typing import Any, Mapping

from geometry.joint import cj_preset, ks_matrix

__all__ = ["evaluate", "layout_for"]

_K = ("k_phiphi", "k_thetatheta", "k_psipsi", "k_thetaphi", "k_psiphi", "ka_phiphi_pct", "phi_sc_deg")


#: CJ values that Configurations 2–3 fix instead of designing (§4.4.2): taken from the study's
#: family_params, else from the CJ preset
_FIXABLE = ("ka_phiphi_pct", "phi_sc_deg")


def _cj_fields(inputs: Mapping[str, float], idx: int, params: Mapping[str, Any] | None = None,
               base=None) -> dict[str, float]:
    suf = "" if idx == 1 else f"_{idx}"
    params = params or {}
    out = {}
    for k in _K:
        key = k + suf
        if key not in inputs and idx == 1 and k + "_1" in inputs:
            key = k + "_1"
        if key in inputs:
            out[k] = float(inputs[key])
        elif k in _FIXABLE and k in params:
            out[k] = float(params[k])
        elif k in _FIXABLE and base is not None:
            out[k] = 100.0 * float(base.ka_rel[0][0]) if k == "ka_phiphi_pct" else math.degrees(base.phi_sc_rad)
        else:
            raise ValueError(f"variable {k + suf!r} is missing for CJ {idx}; inputs are {sorted(inputs)}")
    return out


def layout_for(inputs: Mapping[str, float], params: Mapping[str, Any]):
    """The WingLayout of a design (full wing, clamped body, 4.3 Hz driver)."""
    from geometry.wing import CJPlacement, layout_preset, les_frac_from_half_span_pct, ds_frac_from_tip_pct
    base = cj_preset(str(params.get("cj_preset", "ga10-41")))
    places = []
    # CJ numbering: LES CJs first (L1, L2, …), then DS CJs (§4.4.3 calls the DS CJ of
    # Configuration 3 "CJ 3", variables with suffix _3)
    stations = sorted((k for k in inputs if re.fullmatch(r"l_[LD]\d+_pct", k)),
                      key=lambda s: (s[2] != "L", int(s[3:-4])))
    if not stations:
        raise ValueError("a DSNM CJ study needs at least one station variable l_L1_pct")
    for n, key in enumerate(stations, start=1):
        f = _cj_fields(inputs, n, params, base)
        phi_sc = f["phi_sc_deg"]
        if abs(phi_sc) < 0.01:
            phi_sc = 0.01
        cj = replace(base, ks_nm_per_rad=ks_matrix(f["k_phiphi"], f["k_thetatheta"], f["k_psipsi"],
                                                    f["k_thetaphi"], f["k_psiphi"]),
                     ka_rel=[[f["ka_phiphi_pct"] / 100.0, 0, 0], [0, 0, 0], [0, 0, 0]],
                     phi_sc_rad=math.radians(phi_sc), name=f"cj{n}")
        spar = "les" if key[2] == "L" else "ds"
        pct = float(inputs[key])
        frac = les_frac_from_half_span_pct(pct) if spar == "les" else ds_frac_from_tip_pct(pct)
        places.append(CJPlacement(spar, frac, cj))
    return replace(layout_preset("solid"), placements=tuple(places), name="dsnm-study")


def evaluate(inputs: Mapping[str, float], params: Mapping[str, Any]) -> dict[str, float]:
    """Run the DSNM on the design; return f1–f4 (deg, deg, %R, %R) and run facts."""
    from solvers.dsnm.simulate import simulate
    layout = layout_for(inputs, params)
    kw = {k: params[k] for k in ("rtol", "atol", "samples_per_cycle", "spar_flex", "wall_time_s") if k in params}
    tr = simulate(layout, cycles=params.get("cycles", None), **kw)
    obj = tr.objectives()
    return {**{k: float(v) for k, v in obj.items()}, "cycles_run": float(tr.cycles_run),
            "steady": float(bool(tr.steady)), "max_constraint_error": float(tr.max_constraint_error)}
