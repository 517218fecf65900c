"""CCM designs: GUI units (deg, mm) ↔ ``geometry.ccm.CCMDesign`` (SI), presets, the live solid and its export."""
from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Optional

import numpy as np

from .common import DEFAULT_DESIGN_PRESET, ccm_module

#: GUI parameters of a design, in GUI units, with the CCMDesign field each maps to.
#: (label, key, unit, lo, hi, step) — bounds from SPEC §3 (Table 5.1).
_SLIDER_DEFS = (
    ("φc contact angle", "phi_c_deg", "°", "phi_c", 0.1),
    ("φj joint angle", "phi_j_deg", "°", "phi_j", 0.1),
    ("ϑa axial rotation", "theta_a_deg", "°", "theta_a", 0.5),
    ("Rc hinge radius", "rc_mm", "mm", "rc", 0.05),
    ("Rt hinge thickness", "rt_mm", "mm", "rt", 0.05),
    ("g contact gap", "gap_mm", "mm", "gap", 0.05),
    ("c pocket clearance", "clearance_mm", "mm", "clearance", 0.05),
)


_FALLBACK_BOUNDS = {"phi_c": (35.0, 145.0), "phi_j": (35.0, 145.0), "theta_a": (90.0, 180.0), "rc": (2.5, 4.0),
                    "rt": (2.5, 4.0), "gap": (0.1, 2.0), "clearance": (0.1, 2.0)}


def _design_sliders() -> tuple:
    m = ccm_module()
    bounds = getattr(m, "BOUNDS_DEG_MM", _FALLBACK_BOUNDS) if m is not None else _FALLBACK_BOUNDS
    return tuple((label, key, unit, float(bounds[b][0]), float(bounds[b][1]), step)
                 for label, key, unit, b, step in _SLIDER_DEFS)


#: (label, key, unit, lo, hi, step): the designer's sliders, bounds from geometry.ccm.BOUNDS_DEG_MM.
DESIGN_SLIDERS = _design_sliders()


def design_presets() -> tuple[str, ...]:
    m = ccm_module()
    return tuple(sorted(m.DESIGN_PRESETS)) if m is not None else ()


def design_from_ui(kind: str, values: dict[str, float]):
    """Build a validated ``CCMDesign`` from GUI values (deg, mm). Raises ValueError with the reason."""
    m = ccm_module()
    if m is None:
        raise ValueError("the CCM geometry module (geometry.ccm) is not available in this build")
    v = dict(values)
    return m.CCMDesign.from_deg_mm(kind=kind, phi_c_deg=v["phi_c_deg"], phi_j_deg=v["phi_j_deg"],
                                   theta_a_deg=v["theta_a_deg"] if kind == "fscm" else None,
                                   rc_mm=v["rc_mm"], rt_mm=v["rt_mm"], gap_mm=v["gap_mm"],
                                   clearance_mm=v.get("clearance_mm"))


def design_to_ui(design_dict: dict) -> tuple[str, dict[str, float]]:
    """(kind, GUI values in deg/mm) of a CCMDesign dict."""
    m = ccm_module()
    d = m.CCMDesign.from_dict(design_dict)
    return d.kind, {"phi_c_deg": math.degrees(d.phi_c_rad), "phi_j_deg": math.degrees(d.phi_j_rad),
                    "theta_a_deg": math.degrees(d.theta_a_rad), "rc_mm": d.rc_m * 1e3,
                    "rt_mm": d.rt_m * 1e3, "gap_mm": d.gap_m * 1e3, "clearance_mm": d.clearance_m * 1e3}


def design_dict(design) -> dict:
    return design.to_dict()


def default_design_dict() -> Optional[dict]:
    m = ccm_module()
    if m is None:
        return None
    return m.design_preset(DEFAULT_DESIGN_PRESET).to_dict()


def design_preset_dict(name: str) -> dict:
    m = ccm_module()
    return m.design_preset(name).to_dict()


@dataclass(frozen=True)
class SolidView:
    """What the designer shows of a built solid: mesh (m, CCM frame) and its numbers (SI)."""

    vertices_m: np.ndarray
    faces: np.ndarray
    length_m: float
    mass_kg: float
    volume_m3: float
    watertight: bool
    components: int
    design: Any = None


def build_view(design) -> SolidView:
    """Build the design's solid (manifold3d via geometry.ccm) and return its mesh and numbers."""
    m = ccm_module()
    solid = m.build_solid(design)
    return SolidView(np.asarray(solid.vertices_m, dtype=np.float32), np.asarray(solid.faces, dtype=np.uint32),
                     float(solid.length_m), float(solid.mass_kg), float(solid.volume_m3),
                     bool(solid.watertight), int(solid.bodies), design)


def export_design(design, path: str | Path) -> Path:
    m = ccm_module()
    return m.build_solid(design).export(path)


def cj_digest(joint: dict) -> str:
    """Key of a CompliantJoint dict in the session's ``ui.cj_designs`` (SHA-256 of its canonical JSON)."""
    import hashlib
    import json
    return hashlib.sha256(json.dumps(joint, sort_keys=True, separators=(",", ":")).encode()).hexdigest()[:32]


def cj_designs(wing: Optional[dict], recorded: Optional[dict]) -> dict:
    """{placement index: CCMDesign dict} of the wing's CJs that come from a design: the design
    recorded when "make compliant joint" made that CJ (``recorded``: ui.cj_designs, by
    :func:`cj_digest`), else the design preset whose name is the CJ's (FSCM474A …)."""
    m = ccm_module()
    if m is None or not wing:
        return {}
    recorded = recorded or {}
    out = {}
    for k, p in enumerate(wing.get("placements") or []):
        cj = p.get("cj") or {}
        d = recorded.get(cj_digest(cj))
        if d is None and str(cj.get("name") or "").lower() in m.DESIGN_PRESETS:
            d = m.DESIGN_PRESETS[str(cj["name"]).lower()].to_dict()
        if d is not None:
            out[k] = d
    return out


_SOLID_CACHE: dict = {}


def solid_mesh(design: dict) -> tuple:
    """(vertices (V, 3) float32 m, faces (F, 3) uint32) of a design's solid in the CCM frame (y
    along the spar), built once per design (manifold3d via geometry.ccm)."""
    import json
    key = json.dumps(design, sort_keys=True)
    if key not in _SOLID_CACHE:
        v = build_view(ccm_module().CCMDesign.from_dict(design))
        _SOLID_CACHE[key] = (v.vertices_m, v.faces)
    return _SOLID_CACHE[key]


def cj_solids(wing: Optional[dict], recorded: Optional[dict]) -> dict:
    """{placement index: (vertices, faces)} of the CCM solids of the wing's CJs that come from a design
    (a design that no longer builds is drawn as a labelled joint instead)."""
    out = {}
    for k, d in cj_designs(wing, recorded).items():
        try:
            out[k] = solid_mesh(d)
        except ValueError:
            continue
    return out


def cj_stresses(wing: Optional[dict], recorded: Optional[dict], results: Optional[dict]) -> dict:
    """{placement index: peak von Mises stress (Pa)} of the wing's CJs whose CCM design has an FE
    result in the session: ``results["fe"]`` of kind "fe-study" (a design picked in an FE study,
    ``bridges.study.fe_result_of_record``) whose design is the one that CJ came from (:func:`cj_designs`)."""
    ref = (results or {}).get("fe") or {}
    sm = ref.get("summary") or {}
    if ref.get("kind") != "fe-study" or sm.get("design") is None or sm.get("peak_von_mises_pa") is None:
        return {}
    return {k: float(sm["peak_von_mises_pa"]) for k, d in cj_designs(wing, recorded).items() if d == sm["design"]}
