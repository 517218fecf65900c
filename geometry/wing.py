"""The ornithopter wing layout (SPEC §2; dissertation §3.2.2, §3.6.3, Tables 3.3, 4.2–4.7, 6.1–6.2).

A :class:`WingLayout` is the value the wing models (``solvers.dsnm``,
``solvers.wingfe``) are built from: the body, the shoulder, the leading-edge
spar (LES), optionally the diagonal spar (DS) and the LES–DS interface, the
compliant joints placed along either spar, the markers and the flapping driver.

Frames and stations (SPEC §1): body frame x forward, y toward the right tip,
z down, origin at the body centre of mass. At driver angle 0 the LES lies along
+y from the wing root (WR). A *station* ``s`` (m) on the LES is the distance
from the wing root along the spar axis: the shoulder occupies
``0 ≤ s < shoulder_length_m`` and the spar rod ``shoulder_length_m ≤ s ≤
les_reach_m``. On the DS, ``s`` runs from the DS root (a spherical joint on the
body) along the straight line toward the LES–DS interface point.

A CJ placement's ``center_frac`` is the CJ centre's station divided by the
spar's reach (LES: wing root → LES tip; DS: DS root → DS tip). The
dissertation's lL (% of the half span R from the body) converts with
:func:`les_frac_from_half_span_pct`; its lD (measured from the DS tip) with
:func:`ds_frac_from_tip_pct`. See docs/decisions.md, "Wing layout".
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field, replace
from typing import Any, Callable, Mapping

import numpy as np

from .joint import CompliantJoint, CJ_PRESETS, cj_preset, ks_matrix
from .validate import check_choice, check_finite, check_positive, check_range

__all__ = [
    "Spar", "Driver", "CJPlacement", "WingLayout", "LAYOUT_PRESETS", "layout_preset",
    "layout_from_rig", "les_frac_from_half_span_pct", "ds_frac_from_tip_pct",
    "benchtop_markers", "CJ_SLEEVE_WIDTH_M", "HALF_SPAN_M", "SPAR_MODULUS_NOMINAL_PA", "SPAR_MODULUS_TUNED_PA",
]

#: Half wingspan R (m): body centre of mass to the LES tip, Table 6.1.
HALF_SPAN_M = 0.518
#: Square section side of a CJ / CCM sleeve (m), SPEC §3 (lw = 12.7 mm).
CJ_SLEEVE_WIDTH_M = 0.0127
#: Wing root to LES tip (m), Table 6.1 (l_LTWR).
WING_ROOT_TO_TIP_M = 0.512
#: Nominal spar modulus (Pa), SPEC §2 (maker's value; Table 6.2's 1.34 GPa read as 134 GPa).
SPAR_MODULUS_NOMINAL_PA = 134e9
#: The spar modulus the benchtop GA tuned (Table 3.4: Es 80 % of nominal, with βs 6.8e-4 s): the
#: Chapter-4 wing presets carry it, as they carry the tuned βs (docs/decisions.md, "DSNM readings").
SPAR_MODULUS_TUNED_PA = 0.8 * SPAR_MODULUS_NOMINAL_PA


def _vec3(name: str, v: Any) -> tuple[float, float, float]:
    try:
        seq = list(v)
    except TypeError:
        raise ValueError(f"{name} = {v!r} must be a 3-vector") from None
    if len(seq) != 3:
        raise ValueError(f"{name} = {v!r} must have 3 components, has {len(seq)}")
    return tuple(check_finite(f"{name}[{i}]", x) for i, x in enumerate(seq))  # type: ignore[return-value]


@dataclass(frozen=True)
class Spar:
    """A round solid spar rod (SI units).

    length_m: rod length; diameter_m: rod diameter; modulus_pa: Young's modulus
    E; shear_modulus_pa: G for torsion; density_kg_m3: ρ.
    Derived: area (m²), second moment I = πd⁴/64 (m⁴), polar J = 2I (m⁴),
    EI and GJ (N·m²), mass per length (kg/m).
    """

    length_m: float
    diameter_m: float
    modulus_pa: float = 134e9
    density_kg_m3: float = 1600.0
    shear_modulus_pa: float = 5.0e9

    def __post_init__(self) -> None:
        check_range("spar.length_m", self.length_m, 0.01, 5.0, "m")
        check_range("spar.diameter_m", self.diameter_m, 1e-4, 0.05, "m")
        check_range("spar.modulus_pa", self.modulus_pa, 1e8, 1e12, "Pa")
        check_range("spar.density_kg_m3", self.density_kg_m3, 10.0, 30000.0, "kg/m^3")
        check_range("spar.shear_modulus_pa", self.shear_modulus_pa, 1e7, 1e12, "Pa")

    @property
    def area_m2(self) -> float:
        return math.pi * self.diameter_m ** 2 / 4

    @property
    def second_moment_m4(self) -> float:
        return math.pi * self.diameter_m ** 4 / 64

    @property
    def polar_moment_m4(self) -> float:
        return 2 * self.second_moment_m4

    @property
    def ei_nm2(self) -> float:
        return self.modulus_pa * self.second_moment_m4

    @property
    def gj_nm2(self) -> float:
        return self.shear_modulus_pa * self.polar_moment_m4

    @property
    def mass_per_length_kg_m(self) -> float:
        return self.density_kg_m3 * self.area_m2

    @property
    def mass_kg(self) -> float:
        return self.mass_per_length_kg_m * self.length_m

    def to_dict(self) -> dict:
        return {"length_m": self.length_m, "diameter_m": self.diameter_m, "modulus_pa": self.modulus_pa,
                "density_kg_m3": self.density_kg_m3, "shear_modulus_pa": self.shear_modulus_pa}

    @classmethod
    def from_dict(cls, d: Mapping) -> "Spar":
        _no_extra("spar", d, {"length_m", "diameter_m", "modulus_pa", "density_kg_m3", "shear_modulus_pa"})
        return cls(**d)


@dataclass(frozen=True)
class Driver:
    """Sinusoidal wing-root flapping angle φDr(t) (rad) about the body x axis.

    ``φDr(t) = center_rad − amplitude_rad·sin(2π f t + ϕ0)`` with ϕ0 = asin(center/amplitude)
    so that t = 0 is phase A (mid upstroke: φDr crosses 0 moving up, −z, i.e.
    decreasing). Positive φ moves the wing down (+z). A negative centre means the
    stroke is centred above the body horizontal plane (§3.5.1).
    """

    frequency_hz: float = 4.3
    amplitude_rad: float = math.radians(28.0)
    center_rad: float = math.radians(-10.0)

    def __post_init__(self) -> None:
        check_range("driver.frequency_hz", self.frequency_hz, 0.1, 100.0, "Hz")
        check_range("driver.amplitude_rad", self.amplitude_rad, 0.0, math.radians(80), "rad")
        check_range("driver.center_rad", self.center_rad, -math.radians(60), math.radians(60), "rad")
        if abs(self.center_rad) >= self.amplitude_rad:
            raise ValueError(f"driver.center_rad = {self.center_rad:.4g} rad must be smaller in magnitude than "
                             f"driver.amplitude_rad = {self.amplitude_rad:.4g} rad (the driver must cross 0 at phase A)")

    @property
    def period_s(self) -> float:
        return 1.0 / self.frequency_hz

    @property
    def phase0_rad(self) -> float:
        return math.asin(self.center_rad / self.amplitude_rad)

    def __call__(self, t):
        """Return (φ, φ̇, φ̈) at time(s) t (s); rad, rad/s, rad/s²."""
        w = 2 * math.pi * self.frequency_hz
        if isinstance(t, (float, int)):          # scalar fast path (the integrator's inner loop)
            arg = w * t + self.phase0_rad
            s, c = math.sin(arg), math.cos(arg)
        else:
            arg = w * np.asarray(t, dtype=float) + self.phase0_rad
            s, c = np.sin(arg), np.cos(arg)
        return (self.center_rad - self.amplitude_rad * s, -self.amplitude_rad * w * c,
                self.amplitude_rad * w * w * s)

    def to_dict(self) -> dict:
        return {"frequency_hz": self.frequency_hz, "amplitude_rad": self.amplitude_rad, "center_rad": self.center_rad}

    @classmethod
    def from_dict(cls, d: Mapping) -> "Driver":
        _no_extra("driver", d, {"frequency_hz", "amplitude_rad", "center_rad"})
        return cls(**d)


@dataclass(frozen=True)
class CJPlacement:
    """A compliant joint placed on a spar.

    spar: "les" or "ds"; center_frac: CJ centre station / spar reach (see module
    docstring), in (0, 1); cj: the joint (its length_m and mass_kg are used;
    length 0 is allowed for an idealised massless point joint); kind: "cj" (a CCM) or
    "root" (a compliance where the spar is held, e.g. a clamp: the spar inboard of it is rigid
    and the flexible spar of the 3R model begins after it; it must lie inboard of every "cj").
    """

    spar: str
    center_frac: float
    cj: CompliantJoint
    kind: str = "cj"

    def __post_init__(self) -> None:
        check_choice("placement.spar", self.spar, ("les", "ds"))
        check_range("placement.center_frac", self.center_frac, 0.0, 1.0)
        check_choice("placement.kind", self.kind, ("cj", "root"))
        if not isinstance(self.cj, CompliantJoint):
            raise ValueError(f"placement.cj = {self.cj!r} must be a CompliantJoint")

    def to_dict(self) -> dict:
        d = {"spar": self.spar, "center_frac": self.center_frac, "cj": self.cj.to_dict()}
        if self.kind != "cj":
            d["kind"] = self.kind
        return d

    @classmethod
    def from_dict(cls, d: Mapping) -> "CJPlacement":
        _no_extra("placement", d, {"spar", "center_frac", "cj", "kind"})
        for k in ("spar", "center_frac", "cj"):
            if k not in d:
                raise ValueError(f"placement is missing the field {k!r}")
        return cls(d["spar"], d["center_frac"], CompliantJoint.from_dict(d["cj"]), d.get("kind", "cj"))


def _no_extra(what: str, d: Mapping, allowed: set) -> None:
    if not isinstance(d, Mapping):
        raise ValueError(f"{what} must be a JSON object, got {type(d).__name__}")
    extra = set(d) - allowed
    if extra:
        raise ValueError(f"{what} has unknown field(s) {sorted(extra)}; allowed: {sorted(allowed)}")


@dataclass(frozen=True)
class WingLayout:
    """One wing (right side) of the ornithopter, or the benchtop rig (SPEC §2).

    kind: "full" (LES + DS + LES–DS interface) or "benchtop" (LES only, §3.6).
    body_mode: "clamped" (benchtop and Ch. 4 models, Table 4.2 counts) or
        "free" (symmetric flight: body translates in x–z and pitches).
    les, ds: the spars (ds None for the benchtop).
    placements: CJs on either spar.
    driver: the wing-root flapping angle φDr(t).
    shoulder_length_m: wing root to LES root along the span (m); Table 6.1 gives
        512 mm wing root → LES tip for a 503 mm LES, hence 9 mm.
    shoulder_mass_kg, body_mass_kg, tail_mass_kg (kg); body_inertia_kg_m2
        principal (roll, pitch, yaw) about the body CM (kg·m²).
    wing_root_m: wing root from the body CM, body frame (m).
    ds_root_from_wing_root_m: DS root from the wing root, body frame (m).
    interface_station_m: LES station of the LES–DS interface (m from wing root).
    half_span_m: R used to express tip motion in % of the half span.
    markers: (label, LES station m) pairs.
    gravity_m_s2: gravity in the body/inertial frame (z down: +z).
    point_masses: (spar "les"/"ds", station m, mass kg) point masses on a spar's axis (a tip mass, a
        marker cluster, glue); the DSNM adds each to the link holding its station (a station on a
        joint goes to the outer link, the tip to the last link).
    """

    kind: str = "full"
    les: Spar = field(default_factory=lambda: Spar(0.503, 0.00396))
    ds: Spar | None = field(default_factory=lambda: Spar(0.510, 0.00180))
    placements: tuple[CJPlacement, ...] = ()
    driver: Driver = field(default_factory=Driver)
    body_mode: str = "clamped"
    shoulder_length_m: float = WING_ROOT_TO_TIP_M - 0.503
    shoulder_mass_kg: float = 0.0043
    body_mass_kg: float = 0.3852
    tail_mass_kg: float = 0.0108
    body_inertia_kg_m2: tuple[float, float, float] = (1.45e-3, 2.32e-3, 2.48e-3)
    wing_root_m: tuple[float, float, float] = (0.102, 0.0094, -0.030)
    ds_root_from_wing_root_m: tuple[float, float, float] = (-0.168, -0.004, -0.030)
    interface_station_m: float = 0.433
    half_span_m: float = HALF_SPAN_M
    markers: tuple[tuple[str, float], ...] = ()
    gravity_m_s2: tuple[float, float, float] = (0.0, 0.0, 9.81)
    name: str = ""
    point_masses: tuple[tuple[str, float, float], ...] = ()

    def __post_init__(self) -> None:
        check_choice("kind", self.kind, ("full", "benchtop"))
        check_choice("body_mode", self.body_mode, ("clamped", "free"))
        if not isinstance(self.les, Spar):
            raise ValueError("les must be a Spar")
        if self.kind == "benchtop":
            if self.ds is not None:
                raise ValueError("a benchtop layout has no diagonal spar: ds must be None")
        elif not isinstance(self.ds, Spar):
            raise ValueError("a full wing layout needs a diagonal spar (ds)")
        check_range("shoulder_length_m", self.shoulder_length_m, 0.0, 0.2, "m")
        for n in ("shoulder_mass_kg", "body_mass_kg", "tail_mass_kg"):
            check_positive(n, getattr(self, n), "kg", allow_zero=True)
        bi = _vec3("body_inertia_kg_m2", self.body_inertia_kg_m2)
        for i, v in enumerate(bi):
            check_positive(f"body_inertia_kg_m2[{i}]", v, "kg·m^2")
        object.__setattr__(self, "body_inertia_kg_m2", bi)
        object.__setattr__(self, "wing_root_m", _vec3("wing_root_m", self.wing_root_m))
        object.__setattr__(self, "ds_root_from_wing_root_m", _vec3("ds_root_from_wing_root_m", self.ds_root_from_wing_root_m))
        object.__setattr__(self, "gravity_m_s2", _vec3("gravity_m_s2", self.gravity_m_s2))
        check_range("half_span_m", self.half_span_m, 0.01, 10.0, "m")
        if not isinstance(self.driver, Driver):
            raise ValueError("driver must be a Driver")
        if self.kind == "full":
            check_range("interface_station_m", self.interface_station_m, self.shoulder_length_m, self.les_reach_m, "m")
        # placements
        pl = tuple(self.placements)
        for i, p in enumerate(pl):
            if not isinstance(p, CJPlacement):
                raise ValueError(f"placements[{i}] must be a CJPlacement")
            if p.spar == "ds" and self.kind == "benchtop":
                raise ValueError(f"placements[{i}] is on the diagonal spar, but a benchtop layout has none")
        object.__setattr__(self, "placements", pl)
        for spar in ("les", "ds"):
            self._check_spar_placements(spar)
        mk = []
        for i, item in enumerate(self.markers):
            try:
                label, s = item
            except (TypeError, ValueError):
                raise ValueError(f"markers[{i}] = {item!r} must be a (label, station_m) pair") from None
            if not isinstance(label, str) or not label:
                raise ValueError(f"markers[{i}] label {label!r} must be a non-empty string")
            mk.append((label, check_range(f"marker {label} station_m", s, 0.0, self.les_reach_m, "m")))
        if len({m[0] for m in mk}) != len(mk):
            raise ValueError("marker labels must be unique")
        object.__setattr__(self, "markers", tuple(mk))
        pm = []
        for i, item in enumerate(self.point_masses):
            try:
                spar, st, m = item
            except (TypeError, ValueError):
                raise ValueError(f"point_masses[{i}] = {item!r} must be a (spar, station_m, mass_kg) triple") from None
            check_choice(f"point_masses[{i}] spar", spar, ("les", "ds") if self.kind == "full" else ("les",))
            pm.append((spar, check_range(f"point_masses[{i}] station_m", st, 0.0, self.reach_m(spar), "m"),
                       check_positive(f"point_masses[{i}] mass_kg", m, "kg", allow_zero=True)))
        object.__setattr__(self, "point_masses", tuple(pm))

    # ---- geometry -------------------------------------------------------------------------
    @property
    def les_reach_m(self) -> float:
        """Wing root to LES tip along the spar (m)."""
        return self.shoulder_length_m + self.les.length_m

    @property
    def ds_reach_m(self) -> float:
        """DS root to DS tip (m); 0 without a DS."""
        return 0.0 if self.ds is None else self.ds.length_m

    def reach_m(self, spar: str) -> float:
        return self.les_reach_m if spar == "les" else self.ds_reach_m

    def spar_rod_start_m(self, spar: str) -> float:
        """Station where the rod material starts (LES: after the shoulder; DS: 0)."""
        return self.shoulder_length_m if spar == "les" else 0.0

    @property
    def wing_root(self) -> np.ndarray:
        return np.array(self.wing_root_m)

    @property
    def les_direction(self) -> np.ndarray:
        """Unit LES axis at driver angle 0 (body frame)."""
        return np.array([0.0, 1.0, 0.0])

    def les_point(self, station_m: float) -> np.ndarray:
        """Body-frame point (m) on the LES axis at driver angle 0."""
        return self.wing_root + station_m * self.les_direction

    @property
    def interface_point(self) -> np.ndarray:
        return self.les_point(self.interface_station_m)

    @property
    def ds_root(self) -> np.ndarray:
        return self.wing_root + np.array(self.ds_root_from_wing_root_m)

    @property
    def ds_direction(self) -> np.ndarray:
        """Unit DS axis: from the DS root toward the LES–DS interface point."""
        d = self.interface_point - self.ds_root
        return d / np.linalg.norm(d)

    def ds_point(self, station_m: float) -> np.ndarray:
        return self.ds_root + station_m * self.ds_direction

    def cj_intervals(self, spar: str) -> list[tuple[float, float, float, CJPlacement]]:
        """Sorted (start, centre, end) stations (m) of the CJs on a spar, with the placement."""
        reach = self.reach_m(spar)
        out = []
        for p in self.placements:
            if p.spar == spar:
                c = p.center_frac * reach
                h = p.cj.length_m / 2
                out.append((c - h, c, c + h, p))
        return sorted(out, key=lambda x: x[1])

    def _check_spar_placements(self, spar: str) -> None:
        reach = self.reach_m(spar)
        rod0 = self.spar_rod_start_m(spar)
        iv = self.cj_intervals(spar)
        for a, c, b, p in iv:
            name = p.cj.name or "CJ"
            if a < rod0 - 1e-12 or b > reach + 1e-12:
                raise ValueError(
                    f"{name} on the {spar.upper()} at center_frac = {p.center_frac:.4g} spans stations "
                    f"[{a * 1e3:.1f}, {b * 1e3:.1f}] mm, which is off the spar rod [{rod0 * 1e3:.1f}, {reach * 1e3:.1f}] mm")
            if c - rod0 < 1e-3 or reach - c < 1e-3:
                raise ValueError(f"{name} centre at {c * 1e3:.1f} mm is within 1 mm of the {spar.upper()} ends; "
                                 f"allowed centres lie in [{(rod0 + 1e-3) * 1e3:.1f}, {(reach - 1e-3) * 1e3:.1f}] mm")
        for (a1, c1, b1, p1), (a2, c2, b2, p2) in zip(iv, iv[1:]):
            need = (p1.cj.length_m + p2.cj.length_m) / 2
            if c2 - c1 < need - 1e-12 or c2 - c1 < 1e-3:
                raise ValueError(
                    f"compliant joints overlap on the {spar.upper()} (eq. 4.2): centres at {c1 * 1e3:.1f} mm and "
                    f"{c2 * 1e3:.1f} mm are {(c2 - c1) * 1e3:.1f} mm apart but must be at least "
                    f"{max(need, 1e-3) * 1e3:.1f} mm apart (half the sum of their lengths)")

    @property
    def cj_mass_kg(self) -> float:
        return sum(p.cj.mass_kg for p in self.placements)

    def with_placements(self, placements) -> "WingLayout":
        return replace(self, placements=tuple(placements))

    # ---- serialisation -------------------------------------------------------------------
    def to_dict(self) -> dict:
        """JSON-ready dict (schema "wing/1", SI units)."""
        return {
            "schema": "wing/1", "name": self.name, "kind": self.kind, "body_mode": self.body_mode,
            "les": self.les.to_dict(), "ds": None if self.ds is None else self.ds.to_dict(),
            "placements": [p.to_dict() for p in self.placements], "driver": self.driver.to_dict(),
            "shoulder_length_m": self.shoulder_length_m, "shoulder_mass_kg": self.shoulder_mass_kg,
            "body_mass_kg": self.body_mass_kg, "tail_mass_kg": self.tail_mass_kg,
            "body_inertia_kg_m2": list(self.body_inertia_kg_m2), "wing_root_m": list(self.wing_root_m),
            "ds_root_from_wing_root_m": list(self.ds_root_from_wing_root_m),
            "interface_station_m": self.interface_station_m, "half_span_m": self.half_span_m,
            "markers": {k: v for k, v in self.markers}, "gravity_m_s2": list(self.gravity_m_s2),
            **({"point_masses": [list(p) for p in self.point_masses]} if self.point_masses else {}),
        }

    @classmethod
    def from_dict(cls, d: Mapping) -> "WingLayout":
        """Inverse of :meth:`to_dict`; unknown fields and a wrong schema are refused by name."""
        if not isinstance(d, Mapping):
            raise ValueError(f"wing layout must be a JSON object, got {type(d).__name__}")
        if d.get("schema", "wing/1") != "wing/1":
            raise ValueError(f"wing layout schema = {d.get('schema')!r}; only 'wing/1' is supported")
        allowed = {"schema", "name", "kind", "body_mode", "les", "ds", "placements", "driver", "shoulder_length_m",
                   "shoulder_mass_kg", "body_mass_kg", "tail_mass_kg", "body_inertia_kg_m2", "wing_root_m",
                   "ds_root_from_wing_root_m", "interface_station_m", "half_span_m", "markers", "gravity_m_s2",
                   "point_masses"}
        _no_extra("wing layout", d, allowed)
        kw = {k: v for k, v in d.items() if k != "schema"}
        if "les" in kw:
            kw["les"] = Spar.from_dict(kw["les"])
        if "ds" in kw:
            kw["ds"] = None if kw["ds"] is None else Spar.from_dict(kw["ds"])
        if "placements" in kw:
            if not isinstance(kw["placements"], list):
                raise ValueError("placements must be a list")
            kw["placements"] = tuple(CJPlacement.from_dict(p) for p in kw["placements"])
        if "driver" in kw:
            kw["driver"] = Driver.from_dict(kw["driver"])
        if "markers" in kw:
            m = kw["markers"]
            if not isinstance(m, Mapping):
                raise ValueError("markers must be an object {label: station_m}")
            kw["markers"] = tuple(m.items())
        for k in ("body_inertia_kg_m2", "wing_root_m", "ds_root_from_wing_root_m", "gravity_m_s2"):
            if k in kw:
                kw[k] = tuple(kw[k]) if isinstance(kw[k], list) else kw[k]
        if "point_masses" in kw:
            kw["point_masses"] = tuple(tuple(p) for p in kw["point_masses"])
        return cls(**kw)


# ---- conversions ---------------------------------------------------------------------------

def les_frac_from_half_span_pct(pct: float, layout_reach_m: float = WING_ROOT_TO_TIP_M,
                                half_span_m: float = HALF_SPAN_M) -> float:
    """Dissertation lL (% of the body-CM → LES-tip distance R) → ``center_frac`` on the LES.

    The station from the wing root is ``lL·R − (R − reach)``: the body-to-wing-root
    part of R (6 mm, Table 6.1: 518 − 512) is taken off the inboard end.
    """
    check_range("lL_pct", pct, 0.0, 100.0, "%")
    return (pct / 100 * half_span_m - (half_span_m - layout_reach_m)) / layout_reach_m


def ds_frac_from_tip_pct(pct: float) -> float:
    """Dissertation lD (% of the DS length measured from the DS tip, §3.5.4) → ``center_frac``."""
    check_range("lD_pct", pct, 0.0, 100.0, "%")
    return 1.0 - pct / 100


def benchtop_markers(reach_m: float, ccm: tuple[float, float] | None) -> tuple[tuple[str, float], ...]:
    """Marker stations of the benchtop rig, §3.6.3 (labels ``S<mm>``; plus ``WR`` at 0).

    Solid spar: 23 markers 20 mm apart starting from the tip. With a CCM
    (centre, length m): 25 mm apart from the tip inboard to the CCM, and 20 mm
    apart inboard from the CCM root face; a marker is kept only if it lies on
    spar rod at least 5 mm clear of the CCM faces and 20 mm from the wing root.
    """
    out: list[tuple[str, float]] = [("WR", 0.0)]
    if ccm is None:
        st = [reach_m - 0.020 * k for k in range(23)]
    else:
        c, L = ccm
        a, b = c - L / 2, c + L / 2
        st = [reach_m - 0.025 * k for k in range(40) if reach_m - 0.025 * k >= b + 0.005]
        st += [a - 0.020 * k for k in range(1, 40) if a - 0.020 * k >= 0.020]
    for s in sorted(x for x in st if x >= 0.020 - 1e-12):
        out.append((f"S{int(round(s * 1000)):03d}", round(s, 6)))
    return tuple(out)


# ---- presets -------------------------------------------------------------------------------

def _cj(name: str) -> CompliantJoint:
    return cj_preset(name)


def _benchtop(name: str, frequency_hz: float, cj_name: str | None, frac: float | None) -> WingLayout:
    les = Spar(0.500, 0.004)
    placements: tuple[CJPlacement, ...] = ()
    ccm = None
    if cj_name is not None:
        cj = _cj(cj_name)
        placements = (CJPlacement("les", frac, cj),)
        ccm = (frac * les.length_m, cj.length_m)
    return WingLayout(kind="benchtop", les=les, ds=None, placements=placements,
                      driver=Driver(frequency_hz=frequency_hz), shoulder_length_m=0.0, shoulder_mass_kg=0.0,
                      markers=benchtop_markers(les.length_m, ccm), name=name)


def _full(name: str, placements: tuple[tuple[str, float, str], ...]) -> WingLayout:
    pl = []
    for spar, pct, cjn in placements:
        frac = les_frac_from_half_span_pct(pct) if spar == "les" else ds_frac_from_tip_pct(pct)
        pl.append(CJPlacement(spar, frac, _cj(cjn)))
    return WingLayout(kind="full", placements=tuple(pl), name=name,
                      les=Spar(0.503, 0.00396, modulus_pa=SPAR_MODULUS_TUNED_PA),
                      ds=Spar(0.510, 0.00180, modulus_pa=SPAR_MODULUS_TUNED_PA),
                      markers=(("WR", 0.0), ("TIP", WING_ROOT_TO_TIP_M)))


def _make_presets() -> dict[str, Callable[[], WingLayout]]:
    return {
        "solid": lambda: _full("solid", ()),
        "ga10-41": lambda: _full("ga10-41", (("les", 42.0, "ga10-41"),)),
        "ga20-15": lambda: _full("ga20-15", (("les", 40.0, "ga20-15-l1"), ("les", 53.0, "ga20-15-l2"))),
        "ga21-42": lambda: _full("ga21-42", (("les", 49.0, "ga21-42-l1"), ("les", 60.0, "ga21-42-l2"),
                                             ("ds", 55.0, "ga21-42-d1"))),
        "configuration-1": lambda: replace(_full("ga10-41", (("les", 42.0, "ga10-41"),)), name="configuration-1"),
        "configuration-2": lambda: replace(_full("ga20-15", (("les", 40.0, "ga20-15-l1"), ("les", 53.0, "ga20-15-l2"))),
                                           name="configuration-2"),
        "configuration-3": lambda: replace(_full("ga21-42", (("les", 49.0, "ga21-42-l1"), ("les", 60.0, "ga21-42-l2"),
                                                             ("ds", 55.0, "ga21-42-d1"))), name="configuration-3"),
        "benchtop-solid": lambda: _benchtop("benchtop-solid", 5.3, None, None),
        "csa-40": lambda: _benchtop("csa-40", 4.2, "csa", 0.40),
        "csa-35": lambda: _benchtop("csa-35", 4.1, "csa", 0.35),
        "csb-40": lambda: _benchtop("csb-40", 4.5, "csb", 0.40),
    }


_PRESET_MAKERS = _make_presets()
#: Names accepted by :func:`layout_preset`.
LAYOUT_PRESETS: tuple[str, ...] = tuple(_PRESET_MAKERS)


def layout_preset(name: str) -> WingLayout:
    """A reference wing layout by name (case-insensitive); see ``LAYOUT_PRESETS``.

    solid / configuration-1..3 / ga10-41 / ga20-15 / ga21-42: the full wing (LES + DS,
    clamped body, 4.3 Hz driver) of Ch. 4 with the chosen designs of Tables 4.5–4.7
    (configuration-N is the chosen design of Configuration N); spars at the Table 3.4 tuned
    modulus (80 % of nominal, :data:`SPAR_MODULUS_TUNED_PA`). csa-40, csa-35, csb-40,
    benchtop-solid: the benchtop rig of §3.6 (Table 3.3 frequencies, §3.6.3 markers).
    """
    key = str(name).lower()
    if key not in _PRESET_MAKERS:
        raise ValueError(f"wing layout preset {name!r} is unknown; choose one of {sorted(_PRESET_MAKERS)}")
    return _PRESET_MAKERS[key]()


def layout_from_rig(rig: Mapping, driver: Driver | None = None) -> WingLayout:
    """Build a layout from an already-parsed rig dict (SPEC §10 schema "rig/1").

    The kinematics room reads and validates rig files; this accepts the parsed
    dict (and re-checks what it uses). kind "benchtop" → clamped LES-only rig;
    "free_flight" → the full wing with the rig's LES and a free (symmetric-flight)
    body. ``ccm.center_frac`` is the CCM centre's fraction of the wing-root → tip
    distance; ``markers`` maps labels to stations (m from the wing root).
    ``ccm.cj.ks_nm_per_rad`` may be a scalar (bending; twist and sweep then get
    10× as for a planar spine, see decisions.md), 3 diagonal values or 3×3.
    """
    if not isinstance(rig, Mapping):
        raise ValueError(f"rig must be a parsed JSON object, got {type(rig).__name__}")
    if rig.get("schema") != "rig/1":
        raise ValueError(f"rig schema = {rig.get('schema')!r}; 'rig/1' is required")
    kind = check_choice("rig.kind", rig.get("kind"), ("benchtop", "free_flight"))
    sp = rig.get("spar")
    if not isinstance(sp, Mapping):
        raise ValueError("rig.spar must be an object with length_m, diameter_m, modulus_pa, density_kg_m3")
    for k in ("length_m", "diameter_m", "modulus_pa", "density_kg_m3"):
        if k not in sp:
            raise ValueError(f"rig.spar is missing {k!r}")
    les = Spar(sp["length_m"], sp["diameter_m"], sp["modulus_pa"], sp["density_kg_m3"],
               sp.get("shear_modulus_pa", 5.0e9))
    placements: tuple[CJPlacement, ...] = ()
    ccm = rig.get("ccm")
    if ccm is not None:
        if not isinstance(ccm, Mapping):
            raise ValueError("rig.ccm must be null or an object")
        for k in ("center_frac", "length_m", "mass_kg", "cj"):
            if k not in ccm:
                raise ValueError(f"rig.ccm is missing {k!r}")
        c = ccm["cj"]
        if not isinstance(c, Mapping) or "ks_nm_per_rad" not in c:
            raise ValueError("rig.ccm.cj must be an object with ks_nm_per_rad")
        ks = np.asarray(c["ks_nm_per_rad"], dtype=float)
        if ks.ndim == 0:
            k0 = check_positive("rig.ccm.cj.ks_nm_per_rad", float(ks), "N·m/rad")
            ks = ks_matrix(k0, 10 * k0, 10 * k0)
        cj = CompliantJoint(ks, ka_rel=c.get("ka_rel", 0.0),
                            phi_sc_rad=math.radians(check_finite("rig.ccm.cj.phi_sc_deg", c.get("phi_sc_deg", -5.0))),
                            beta_s=c.get("beta", 0.0014), mass_kg=ccm["mass_kg"], length_m=ccm["length_m"],
                            name=str(c.get("name", "CCM")))
        placements = (CJPlacement("les", ccm["center_frac"], cj),)
    mk = rig.get("markers", {})
    if not isinstance(mk, Mapping):
        raise ValueError("rig.markers must be an object {label: distance_m}")
    g = rig.get("gravity", [0.0, 0.0, 9.81])
    drv = driver if driver is not None else Driver()
    if kind == "benchtop":
        return WingLayout(kind="benchtop", les=les, ds=None, placements=placements, shoulder_length_m=0.0,
                          shoulder_mass_kg=0.0, markers=tuple(mk.items()), gravity_m_s2=tuple(g), name="rig",
                          driver=drv)
    return WingLayout(kind="full", les=les, placements=placements, body_mode="free", driver=drv,
                      shoulder_length_m=max(0.0, WING_ROOT_TO_TIP_M - les.length_m),
                      interface_station_m=min(0.433, 0.9 * (les.length_m + max(0.0, WING_ROOT_TO_TIP_M - les.length_m))),
                      markers=tuple(mk.items()), gravity_m_s2=tuple(g), name="rig")
