"""Rig description files, schema ``rig/1`` (SPEC §10).

A rig says what was recorded: benchtop (body clamped, leading-edge spar only)
or free flight; the spar (length, diameter, modulus, density, SI); an optional
CCM with its nominal compliant joint; where each marker sits along the spar
(distance from the wing root, m); gravity; the sample rate. Nominal values are
starting points for calibration, not truth.

``read_rig(path)`` / ``parse_rig(dict)`` validate against :data:`RIG_SCHEMA`
(jsonschema) and then physical ranges, raising ``ValueError`` that names the
file, the field path and what is allowed. :meth:`Rig.to_dict` gives back the
JSON form (the dict ``geometry.wing`` builders accept).
"""
from __future__ import annotations

import math
import re
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Mapping

from geometry.validate import check_positive, check_range
from solvers.io import atomic_write_json, read_json

__all__ = ["Rig", "RigCCM", "RIG_SCHEMA", "read_rig", "parse_rig", "write_rig", "spar_marker_distance"]

_NUM = {"type": "number"}
RIG_SCHEMA: dict[str, Any] = {
    "$schema": "https://json-schema.org/draft/2020-12/schema",
    "title": "rig/1",
    "type": "object",
    "required": ["schema", "kind", "spar", "markers"],
    "additionalProperties": False,
    "properties": {
        "schema": {"const": "rig/1"},
        "kind": {"enum": ["benchtop", "free_flight"]},
        "name": {"type": "string"},
        "spar": {
            "type": "object",
            "required": ["length_m", "diameter_m", "modulus_pa", "density_kg_m3"],
            "additionalProperties": False,
            "properties": {"length_m": _NUM, "diameter_m": _NUM, "modulus_pa": _NUM,
                           "density_kg_m3": _NUM, "beta_s": _NUM, "shear_modulus_pa": _NUM},
        },
        "ccm": {
            "oneOf": [
                {"type": "null"},
                {
                    "type": "object",
                    "required": ["center_frac", "length_m", "mass_kg", "cj"],
                    "additionalProperties": False,
                    "properties": {
                        "center_frac": _NUM, "length_m": _NUM, "mass_kg": _NUM, "name": {"type": "string"},
                        "cj": {
                            "type": "object",
                            "required": ["ks_nm_per_rad", "ka_rel", "phi_sc_deg", "beta"],
                            "additionalProperties": False,
                            "properties": {
                                "ks_nm_per_rad": {"oneOf": [_NUM, {"type": "array", "minItems": 3, "maxItems": 3,
                                                                   "items": {"type": "array", "minItems": 3,
                                                                             "maxItems": 3, "items": _NUM}}]},
                                "ka_rel": {"oneOf": [_NUM, {"type": "array", "minItems": 3, "maxItems": 3,
                                                            "items": {"type": "array", "minItems": 3,
                                                                      "maxItems": 3, "items": _NUM}}]},
                                "phi_sc_deg": _NUM,
                                "beta": _NUM,
                            },
                        },
                    },
                },
            ]
        },
        "markers": {"type": "object", "minProperties": 1, "additionalProperties": _NUM},
        "label_map": {"type": "object", "additionalProperties": {"type": "string"}},
        "gravity": {"type": "array", "minItems": 3, "maxItems": 3, "items": _NUM},
        "sample_rate_hz": _NUM,
        "driver_markers": {"type": "array", "minItems": 2, "maxItems": 2, "items": {"type": "string"}},
        "tether_length_m": _NUM,
        "half_span_m": _NUM,
        "body_markers": {"type": "object", "additionalProperties": {
            "type": "array", "minItems": 3, "maxItems": 3, "items": _NUM}},
    },
}

_SPAR_LABEL = re.compile(r"^S(\d{3,4})$")


def spar_marker_distance(label: str) -> float | None:
    """Reference distance [m] of a spar marker ``S<mm>`` (``S020`` → 0.020); None otherwise."""
    m = _SPAR_LABEL.match(label)
    return int(m.group(1)) * 1e-3 if m else None


@dataclass(frozen=True)
class RigCCM:
    """A CCM in the spar: centre (fraction of spar length from the root), length [m],
    mass [kg], and its nominal compliant joint (ks N·m/rad, ka relative, φsc rad, β s)."""

    center_frac: float
    length_m: float
    mass_kg: float
    ks_nm_per_rad: Any
    ka_rel: Any
    phi_sc_rad: float
    beta: float
    name: str = "ccm"

    def cj_dict(self) -> dict:
        return {"ks_nm_per_rad": self.ks_nm_per_rad, "ka_rel": self.ka_rel,
                "phi_sc_deg": math.degrees(self.phi_sc_rad), "beta": self.beta}


@dataclass(frozen=True)
class Rig:
    """A parsed ``rig/1`` description (SI units; see module docstring).

    ``markers`` maps each recorded label to its distance along the spar from
    the wing root [m] (``WR`` is 0). ``driver_markers`` are the two labels
    whose line gives the driver angle (default: ``WR`` and the spar marker
    closest to the root). ``label_map`` renames recording labels to rig labels.
    """

    kind: str
    spar_length_m: float
    spar_diameter_m: float
    spar_modulus_pa: float
    spar_density_kg_m3: float
    markers: dict[str, float]
    ccm: RigCCM | None = None
    gravity_m_s2: tuple[float, float, float] = (0.0, 0.0, 9.81)
    sample_rate_hz: float | None = None
    label_map: dict[str, str] = field(default_factory=dict)
    driver_markers: tuple[str, str] | None = None
    spar_beta_s: float | None = None
    tether_length_m: float | None = None
    half_span_m: float | None = None
    name: str = ""
    #: free flight: body-frame position [m] of each body marker relative to the reference CM
    body_markers: dict[str, tuple[float, float, float]] = field(default_factory=dict)

    @property
    def reference_length_m(self) -> float:
        """Length that RMSE percentages refer to: ``half_span_m`` if given, else the spar length."""
        return self.half_span_m if self.half_span_m is not None else self.spar_length_m

    def spar_markers(self) -> list[tuple[str, float]]:
        """Spar markers (label, distance m) sorted root to tip, excluding the wing root marker."""
        return sorted(((k, v) for k, v in self.markers.items() if v > 0), key=lambda kv: kv[1])

    def driver_pair(self) -> tuple[str, str]:
        if self.driver_markers is not None:
            return self.driver_markers
        root = min(self.markers.items(), key=lambda kv: kv[1])[0]
        sm = self.spar_markers()
        if not sm:
            raise ValueError("rig markers: no spar marker (distance > 0) to define the driver angle")
        return (root, sm[0][0])

    def to_dict(self) -> dict:
        d: dict[str, Any] = {
            "schema": "rig/1", "kind": self.kind,
            "spar": {"length_m": self.spar_length_m, "diameter_m": self.spar_diameter_m,
                     "modulus_pa": self.spar_modulus_pa, "density_kg_m3": self.spar_density_kg_m3},
            "ccm": None if self.ccm is None else {
                "center_frac": self.ccm.center_frac, "length_m": self.ccm.length_m,
                "mass_kg": self.ccm.mass_kg, "name": self.ccm.name, "cj": self.ccm.cj_dict()},
            "markers": dict(self.markers),
            "gravity": list(self.gravity_m_s2),
        }
        if self.spar_beta_s is not None:
            d["spar"]["beta_s"] = self.spar_beta_s
        if self.sample_rate_hz is not None:
            d["sample_rate_hz"] = self.sample_rate_hz
        if self.label_map:
            d["label_map"] = dict(self.label_map)
        if self.driver_markers is not None:
            d["driver_markers"] = list(self.driver_markers)
        if self.tether_length_m is not None:
            d["tether_length_m"] = self.tether_length_m
        if self.half_span_m is not None:
            d["half_span_m"] = self.half_span_m
        if self.name:
            d["name"] = self.name
        if self.body_markers:
            d["body_markers"] = {k: list(v) for k, v in self.body_markers.items()}
        return d


def _path(err) -> str:
    p = "".join(f"[{x}]" if isinstance(x, int) else f".{x}" for x in err.absolute_path)
    return p.lstrip(".") or "(top level)"


def parse_rig(data: Mapping[str, Any], source: str = "rig") -> Rig:
    """Validate a rig dict (schema ``rig/1`` then physical ranges) and return a :class:`Rig`."""
    import jsonschema

    if not isinstance(data, Mapping):
        raise ValueError(f"{source}: a rig must be a JSON object, not {type(data).__name__}")
    if data.get("schema") != "rig/1":
        raise ValueError(f"{source}: field 'schema' = {data.get('schema')!r}; expected 'rig/1'")
    v = jsonschema.Draft202012Validator(RIG_SCHEMA)
    errors = sorted(v.iter_errors(dict(data)), key=lambda e: list(e.absolute_path))
    if errors:
        e = errors[0]
        raise ValueError(f"{source}: field {_path(e)}: {e.message}")
    sp = data["spar"]
    f = lambda k: f"{source}: spar.{k}"  # noqa: E731
    L = check_range(f("length_m"), sp["length_m"], 0.05, 2.0, "m")
    D = check_range(f("diameter_m"), sp["diameter_m"], 1e-4, 0.05, "m")
    E = check_range(f("modulus_pa"), sp["modulus_pa"], 1e8, 1e12, "Pa")
    rho = check_range(f("density_kg_m3"), sp["density_kg_m3"], 10.0, 20000.0, "kg/m^3")
    beta_s = None
    if "beta_s" in sp:
        beta_s = check_positive(f("beta_s"), sp["beta_s"], "s", allow_zero=True)
    markers = {}
    for lab, dist in data["markers"].items():
        markers[str(lab)] = check_range(f"{source}: markers.{lab}", dist, 0.0, L * 1.05, "m")
    ccm = None
    if data.get("ccm") is not None:
        c = data["ccm"]
        g = lambda k: f"{source}: ccm.{k}"  # noqa: E731
        cf = check_range(g("center_frac"), c["center_frac"], 0.0, 1.0)
        cl = check_range(g("length_m"), c["length_m"], 1e-3, L, "m")
        if cf * L - cl / 2 < 0 or cf * L + cl / 2 > L:
            raise ValueError(f"{g('center_frac')} = {cf:g} with length {cl:g} m puts the CCM off the "
                             f"{L:g} m spar; it must lie within [0, {L:g}] m")
        cm = check_positive(g("mass_kg"), c["mass_kg"], "kg")
        cj = c["cj"]
        ks = cj["ks_nm_per_rad"]
        for k, val in (("ks_nm_per_rad", ks),):
            if isinstance(val, (int, float)):
                check_positive(g(f"cj.{k}"), val, "N·m/rad")
        ka = cj["ka_rel"]
        if isinstance(ka, (int, float)):
            check_positive(g("cj.ka_rel"), ka, allow_zero=True)
        phi = check_range(g("cj.phi_sc_deg"), cj["phi_sc_deg"], -90.0, 90.0, "deg")
        if phi == 0:
            raise ValueError(f"{g('cj.phi_sc_deg')} = 0 is not allowed; its sign says on which side contact occurs")
        beta = check_positive(g("cj.beta"), cj["beta"], "s", allow_zero=True)
        ccm = RigCCM(cf, cl, cm, ks, ka, math.radians(phi), beta, str(c.get("name", "ccm")))
    grav = tuple(float(x) for x in data.get("gravity", (0.0, 0.0, 9.81)))
    for i, x in enumerate(grav):
        check_range(f"{source}: gravity[{i}]", x, -100.0, 100.0, "m/s^2")
    rate = None
    if "sample_rate_hz" in data:
        rate = check_range(f"{source}: sample_rate_hz", data["sample_rate_hz"], 1.0, 1e5, "Hz")
    dm = tuple(data["driver_markers"]) if "driver_markers" in data else None
    if dm is not None:
        for lab in dm:
            if lab not in markers:
                raise ValueError(f"{source}: driver_markers names {lab!r}, which is not in markers {sorted(markers)}")
    tether = None
    if "tether_length_m" in data:
        tether = check_positive(f"{source}: tether_length_m", data["tether_length_m"], "m")
    half = None
    if "half_span_m" in data:
        half = check_range(f"{source}: half_span_m", data["half_span_m"], 0.01, 5.0, "m")
    body = {}
    for lab, xyz in data.get("body_markers", {}).items():
        body[str(lab)] = tuple(check_range(f"{source}: body_markers.{lab}[{i}]", v, -2.0, 2.0, "m")
                               for i, v in enumerate(xyz))
    rig = Rig(kind=data["kind"], spar_length_m=L, spar_diameter_m=D, spar_modulus_pa=E,
              spar_density_kg_m3=rho, markers=markers, ccm=ccm, gravity_m_s2=grav,  # type: ignore[arg-type]
              sample_rate_hz=rate, label_map=dict(data.get("label_map", {})), driver_markers=dm,  # type: ignore[arg-type]
              spar_beta_s=beta_s, tether_length_m=tether, half_span_m=half, name=str(data.get("name", "")),
              body_markers=body)  # type: ignore[arg-type]
    if rig.kind == "benchtop":
        rig.driver_pair()
    return rig


def read_rig(path: str | Path) -> Rig:
    """Read and validate a ``rig/1`` JSON file; errors name the file and the field."""
    return parse_rig(read_json(path), source=f"rig {Path(path).name!r}")


def write_rig(rig: Rig, path: str | Path) -> Path:
    return atomic_write_json(path, rig.to_dict())
