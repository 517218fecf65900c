"""Parametric CCM solids: the BTSCM (§2.2) and the FSCM (§5.2), per SPEC §3.

Frames (SI, metres, radians). Block frame B: x forward, y along the spar toward
the tip, z down; the block is x ∈ [−lw/2, lw/2], y ∈ [0, L], z ∈ [−lw/2, lw/2];
root face y = 0, tip face y = L. The features are defined in a feature frame F,
which is B rotated about the block's y axis by the axial rotation ϑa (right-hand
rule about +y, so at ϑa = 90° F's "down" +z points forward, +x; ϑa = 0 is the
BTSCM). Inside F a joint frame J has its origin at C = (0, L/2, z0),
z0 = −lw/2 + lh (the underside of the "rectangular part"), and axes

    e_a = (sin φj, cos φj, 0)   the ring (hinge) axis, at φj from the y axis,
    e_p = (−cos φj, sin φj, 0)  in-plane, across the hinge (≈ +y at φj = 90°),
    e_z = (0, 0, 1)             down.

Named features (:class:`Features`). Every cut is a prism along e_a, kept as its 2D
profile in the J (p, z) plane and extruded once; the tools reach past the section's
circumscribed circle, radius lw/√2, so the topology holds at every ϑa:

* ``block``   the lw × lw × L sleeve block (never rotated);
* ``hole``    cylinder of radius Ri = Rc − Rt/2 about the axis (C, e_a);
* ``hinge``   the angled compliant joint: the lower half (J-z ≥ 0) of the ring
  Ri ≤ r ≤ Ro = Rc + Rt/2 about the same axis;
* ``pocket``  the window |J-y| ≤ Ro + c, J-z ≥ 0, through to the bottom, minus the
  disc r < Ro: it frees the hinge, so root and tip meet only through it;
* ``gap``     the angled contact gap: a slab of width g whose mid-plane contains
  the hinge axis and the direction d = cos φc·e_p − sin φc·e_z (inclined at φc
  to the spar in the plane across the hinge; at φj = 90° that is the y–z plane),
  running from the hole's axis up through the top of the section.

solid = block − (hole ∪ gap ∪ pocket). Length is eq. 2.1/5.1 with |cos|.
Validity rule (ValueError with the reason): no cut may come within 2 mm of the
root or tip face, the solid must be one body, and removing the hinge must leave
exactly two bodies, one holding the root face and one the tip face.
"""
from __future__ import annotations

import math
import os
from dataclasses import dataclass
from functools import cached_property
from pathlib import Path
from typing import Optional

import numpy as np

from .fileio import atomic_write_bytes
from .validate import check_choice, check_finite

__all__ = ["DEFAULT_GAP_M", "CCMDesign", "Solid", "GapFace", "JointFrame", "DELRIN_DENSITY_KG_M3", "DESIGN_PRESETS",
           "design_preset", "build_solid", "ccm_length_m", "joint_frame", "gap_faces", "build_features",
           "hinge_solid", "split_without_hinge", "end_regions_m", "end_margin_m", "plain", "AS_MADE_BORE_MM", "AS_MADE_END_SIDE_MM", "BOUNDS_DEG_MM", "END_MARGIN_M", "EXPORT_FORMATS"]

DELRIN_DENSITY_KG_M3 = 1420.0  # App. C
END_MARGIN_M = 2.0e-3  # features must stay this far from the root and tip faces (SPEC §3)
#: contact gap g of the FE model (m). The text prints 0.75 mm (§2.2, §5.3.1) and 0.25 mm (§2.3.3.1);
#: fitted ONCE to Table 5.4's self-contact angle φsc = 1.9° of FSCM474A (coarse mesh: 0.30 mm →
#: 1.52°, 0.45 mm → 2.27°, linear → 0.376 mm); everything else is predicted with it
#: (docs/decisions.md "CCM readings (issue 15)")
DEFAULT_GAP_M = 0.38e-3
LENGTH_CONSTANT_M = 0.03175  # eq. 2.1/5.1
CIRCLE_SEGMENTS = 64  # polygon sides of the hole/ring cylinders (area error 0.16 %)
EXPORT_FORMATS = (".stl", ".3mf", ".glb")

#: design bounds at the edge units (deg, mm): Table 5.1 and SPEC §3
BOUNDS_DEG_MM = {
    "phi_c": (35.0, 145.0),
    "phi_j": (35.0, 145.0),
    "theta_a": (90.0, 180.0),  # FSCM only; the BTSCM has ϑa = 0
    "rc": (2.5, 4.0),
    "rt": (2.5, 4.0),
    "gap": (0.1, 2.0),
    "clearance": (0.1, 2.0),
    "lw": (8.0, 30.0),
    "lh": (2.0, None),  # and lh ≤ lw − Ro − 0.5 mm (the half ring must fit under it)
}
INNER_RADIUS_MIN_MM = 1.0  # eq. 2.5/5.3: Rc − Rt/2 ≥ 1 mm
OUTER_RADIUS_MAX_MM = 6.0  # eq. 2.5/5.3: Rc + Rt/2 ≤ 6 mm
_EPS = 1e-9


def _bound(name: str, value: float, unit: str, lo: Optional[float], hi: Optional[float]) -> None:
    """Raise ValueError naming field, value (edge units) and the bound."""
    if (lo is not None and value < lo - _EPS) or (hi is not None and value > hi + _EPS):
        lo_s = "-inf" if lo is None else f"{lo:.6g}"
        hi_s = "inf" if hi is None else f"{hi:.6g}"
        raise ValueError(f"{name} = {value:.6g} {unit} is outside the allowed range [{lo_s}, {hi_s}] {unit}")


@dataclass(frozen=True)
class CCMDesign:
    """One CCM design, SI units (m, rad). Build with :meth:`from_deg_mm` at the edges.

    kind: "btscm" or "fscm". phi_c_rad: contact angle φc; phi_j_rad: joint angle φj;
    theta_a_rad: axial rotation ϑa (0 for a BTSCM, [90°, 180°] for an FSCM);
    rc_m, rt_m: ring centreline radius Rc and radial thickness Rt; gap_m: contact
    gap width g; clearance_m: pocket clearance c around the hinge (None → g);
    lw_m: block width/height (sleeve); lh_m: height of the rectangular part.
    As made (§5.6.1, FSCM474A): bore_diameter_m > 0 drills a spar bore of that
    diameter on the block axis into the root and the tip face, as deep as the end
    region allows (:func:`end_regions_m`); end_side_m tapers the block over the same
    end regions from lw at their inner end to an end face end_side_m square
    (None: no taper). Both leave the hinge, gap and pocket as they are.
    Bounds: Table 5.1 / SPEC §3; constraints eq. 2.5/5.3 (Rc − Rt/2 ≥ 1 mm,
    Rc + Rt/2 ≤ 6 mm). NaN and infinities are refused.
    """

    kind: str
    phi_c_rad: float
    phi_j_rad: float
    rc_m: float
    rt_m: float
    theta_a_rad: float = 0.0
    gap_m: float = DEFAULT_GAP_M
    clearance_m: Optional[float] = None
    lw_m: float = 12.7e-3
    lh_m: float = 6.0e-3
    name: str = ""
    bore_diameter_m: float = 0.0
    end_side_m: Optional[float] = None

    def __post_init__(self) -> None:
        check_choice("kind", self.kind, ("btscm", "fscm"))
        vals = {}
        for f in ("phi_c_rad", "phi_j_rad", "theta_a_rad", "rc_m", "rt_m", "gap_m", "lw_m", "lh_m"):
            vals[f] = check_finite(f, getattr(self, f))
            object.__setattr__(self, f, vals[f])
        if self.clearance_m is None:
            object.__setattr__(self, "clearance_m", vals["gap_m"])
        else:
            object.__setattr__(self, "clearance_m", check_finite("clearance_m", self.clearance_m))
        deg, mm = math.degrees, 1e3
        _bound("phi_c", deg(self.phi_c_rad), "deg", *BOUNDS_DEG_MM["phi_c"])
        _bound("phi_j", deg(self.phi_j_rad), "deg", *BOUNDS_DEG_MM["phi_j"])
        if self.kind == "fscm":
            _bound("theta_a", deg(self.theta_a_rad), "deg", *BOUNDS_DEG_MM["theta_a"])
        elif abs(self.theta_a_rad) > _EPS:
            raise ValueError(f"theta_a = {deg(self.theta_a_rad):.6g} deg is not allowed for a btscm "
                             "(its axial rotation is 0); use kind 'fscm' for ϑa in [90, 180] deg")
        _bound("rc", self.rc_m * mm, "mm", *BOUNDS_DEG_MM["rc"])
        _bound("rt", self.rt_m * mm, "mm", *BOUNDS_DEG_MM["rt"])
        _bound("gap", self.gap_m * mm, "mm", *BOUNDS_DEG_MM["gap"])
        _bound("clearance", self.clearance_m * mm, "mm", *BOUNDS_DEG_MM["clearance"])
        _bound("lw", self.lw_m * mm, "mm", *BOUNDS_DEG_MM["lw"])
        ri, ro = self.inner_radius_m * mm, self.outer_radius_m * mm
        if ri < INNER_RADIUS_MIN_MM - _EPS:
            raise ValueError(f"rc - rt/2 = {ri:.6g} mm (inner radius, rc = {self.rc_m * mm:.6g} mm, "
                             f"rt = {self.rt_m * mm:.6g} mm) is below the bound {INNER_RADIUS_MIN_MM:g} mm "
                             "(linear constraint eq. 2.5/5.3: rc - rt/2 >= 1 mm)")
        if ro > OUTER_RADIUS_MAX_MM + _EPS:
            raise ValueError(f"rc + rt/2 = {ro:.6g} mm (outer radius, rc = {self.rc_m * mm:.6g} mm, "
                             f"rt = {self.rt_m * mm:.6g} mm) is above the bound {OUTER_RADIUS_MAX_MM:g} mm "
                             "(linear constraint eq. 2.5/5.3: rc + rt/2 <= 6 mm)")
        _bound("lh", self.lh_m * mm, "mm", BOUNDS_DEG_MM["lh"][0], (self.lw_m - self.outer_radius_m) * mm - 0.5)
        object.__setattr__(self, "bore_diameter_m", check_finite("bore_diameter_m", self.bore_diameter_m))
        if self.bore_diameter_m != 0.0:
            _bound("bore_diameter", self.bore_diameter_m * mm, "mm", 1.0, self.lw_m * mm - 4.0)
        if self.end_side_m is not None:
            object.__setattr__(self, "end_side_m", check_finite("end_side_m", self.end_side_m))
            _bound("end_side", self.end_side_m * mm, "mm", self.bore_diameter_m * mm + 2.0, self.lw_m * mm)

    @property
    def as_made(self) -> bool:
        """True when spar bores or an end taper are modelled (§5.6.1)."""
        return self.bore_diameter_m > 0.0 or self.end_side_m is not None

    # --- constructors and views at the edges ---------------------------
    @classmethod
    def from_deg_mm(cls, kind: str, phi_c_deg: float, phi_j_deg: float, rc_mm: float, rt_mm: float,
                    theta_a_deg: Optional[float] = None, gap_mm: float = DEFAULT_GAP_M * 1e3, clearance_mm: Optional[float] = None,
                    lw_mm: float = 12.7, lh_mm: float = 6.0, name: str = "", bore_mm: float = 0.0,
                    end_side_mm: Optional[float] = None) -> "CCMDesign":
        """Design from degrees and millimetres (GUI/CLI edge). ϑa defaults to 0 (BTSCM)."""
        def num(n, v):
            return check_finite(n, v)
        ta = 0.0 if theta_a_deg is None else num("theta_a", theta_a_deg)
        if kind == "fscm" and theta_a_deg is None:
            raise ValueError("theta_a is required for an fscm (allowed range [90, 180] deg)")
        return cls(kind=kind, phi_c_rad=math.radians(num("phi_c", phi_c_deg)),
                   phi_j_rad=math.radians(num("phi_j", phi_j_deg)), rc_m=num("rc", rc_mm) * 1e-3,
                   rt_m=num("rt", rt_mm) * 1e-3, theta_a_rad=math.radians(ta), gap_m=num("gap", gap_mm) * 1e-3,
                   clearance_m=None if clearance_mm is None else num("clearance", clearance_mm) * 1e-3,
                   lw_m=num("lw", lw_mm) * 1e-3, lh_m=num("lh", lh_mm) * 1e-3, name=name,
                   bore_diameter_m=num("bore", bore_mm) * 1e-3,
                   end_side_m=None if end_side_mm is None else num("end_side", end_side_mm) * 1e-3)

    def to_deg_mm(self) -> dict:
        """Parameters in degrees and millimetres (the CLI's ``params``)."""
        d = dict(kind=self.kind, phi_c_deg=math.degrees(self.phi_c_rad), phi_j_deg=math.degrees(self.phi_j_rad),
                 theta_a_deg=math.degrees(self.theta_a_rad), rc_mm=self.rc_m * 1e3, rt_mm=self.rt_m * 1e3,
                 gap_mm=self.gap_m * 1e3, clearance_mm=self.clearance_m * 1e3, lw_mm=self.lw_m * 1e3,
                 lh_mm=self.lh_m * 1e3)
        if self.as_made:
            d.update(bore_mm=self.bore_diameter_m * 1e3,
                     end_side_mm=None if self.end_side_m is None else self.end_side_m * 1e3)
        return {k: (round(v, 9) if isinstance(v, float) else v) for k, v in d.items()}

    def to_dict(self) -> dict:
        """JSON-ready dict in SI units (session files)."""
        d = dict(kind=self.kind, phi_c_rad=self.phi_c_rad, phi_j_rad=self.phi_j_rad, rc_m=self.rc_m,
                 rt_m=self.rt_m, theta_a_rad=self.theta_a_rad, gap_m=self.gap_m, clearance_m=self.clearance_m,
                 lw_m=self.lw_m, lh_m=self.lh_m, name=self.name)
        if self.as_made:
            d.update(bore_diameter_m=self.bore_diameter_m, end_side_m=self.end_side_m)
        return d

    @classmethod
    def from_dict(cls, d: dict) -> "CCMDesign":
        if not isinstance(d, dict):
            raise ValueError(f"a CCM design must be a JSON object, got {type(d).__name__}")
        allowed = {f for f in cls.__dataclass_fields__}
        extra = set(d) - allowed
        if extra:
            raise ValueError(f"unknown CCM design fields {sorted(extra)}; allowed: {sorted(allowed)}")
        missing = {"kind", "phi_c_rad", "phi_j_rad", "rc_m", "rt_m"} - set(d)
        if missing:
            raise ValueError(f"CCM design is missing fields {sorted(missing)}")
        return cls(**d)

    # --- derived quantities ---------------------------------------------
    @property
    def inner_radius_m(self) -> float:
        """Ri = Rc − Rt/2, m."""
        return self.rc_m - 0.5 * self.rt_m

    @property
    def outer_radius_m(self) -> float:
        """Ro = Rc + Rt/2, m."""
        return self.rc_m + 0.5 * self.rt_m

    @property
    def length_m(self) -> float:
        """Block length L, eq. 2.1/5.1 with |cos|, m."""
        return ccm_length_m(self)

    @property
    def z0_m(self) -> float:
        """Underside of the rectangular part in the feature frame, z0 = −lw/2 + lh (m)."""
        return -0.5 * self.lw_m + self.lh_m


def ccm_length_m(d: CCMDesign) -> float:
    """Eq. 2.1/5.1: L = 2(Rc + Rt/2) sin φj + lh |cos φc| + lw |cos φj| + 31.75 mm (metres)."""
    return (2.0 * d.outer_radius_m * math.sin(d.phi_j_rad) + d.lh_m * abs(math.cos(d.phi_c_rad))
            + d.lw_m * abs(math.cos(d.phi_j_rad)) + LENGTH_CONSTANT_M)


# --- frames and faces ----------------------------------------------------------

def _rot_y(angle: float) -> np.ndarray:
    """Right-hand rotation about +y (z toward x)."""
    c, s = math.cos(angle), math.sin(angle)
    return np.array([[c, 0.0, s], [0.0, 1.0, 0.0], [-s, 0.0, c]])


@dataclass(frozen=True)
class JointFrame:
    """The joint frame J in block coordinates (m): origin C on the hinge axis at
    mid-length, unit vectors axis e_a, across e_p and down e_z (all rotated by ϑa),
    and the gap's rising direction d = cos φc·e_p − sin φc·e_z."""

    origin_m: np.ndarray
    axis: np.ndarray
    across: np.ndarray
    down: np.ndarray
    gap_dir: np.ndarray
    gap_normal: np.ndarray  # mid-plane normal, pointing from the root side to the tip side (+y component)

    def to_local(self, points_m: np.ndarray) -> np.ndarray:
        """Block-frame points (N,3) → J coordinates (a, p, z) in metres."""
        r = np.asarray(points_m, float) - self.origin_m
        return np.stack([r @ self.axis, r @ self.across, r @ self.down], axis=-1)


def joint_frame(d: CCMDesign) -> JointFrame:
    """The joint frame of a design in block coordinates (see module docstring)."""
    rf = _rot_y(d.theta_a_rad)
    sj, cj = math.sin(d.phi_j_rad), math.cos(d.phi_j_rad)
    ea = rf @ np.array([sj, cj, 0.0])
    ep = rf @ np.array([-cj, sj, 0.0])
    ez = rf @ np.array([0.0, 0.0, 1.0])
    c = rf @ np.array([0.0, 0.5 * d.length_m, d.z0_m])
    dd = math.cos(d.phi_c_rad) * ep - math.sin(d.phi_c_rad) * ez
    n = math.sin(d.phi_c_rad) * ep + math.cos(d.phi_c_rad) * ez  # = e_a × d
    return JointFrame(origin_m=c, axis=ea, across=ep, down=ez, gap_dir=dd, gap_normal=n)


@dataclass(frozen=True)
class GapFace:
    """One face of the angled contact gap: a plane through ``point_m`` with the unit
    ``normal`` pointing out of the material (into the gap). Block frame, metres."""

    side: str  # "root" or "tip"
    point_m: np.ndarray
    normal: np.ndarray

    def distance_m(self, points_m: np.ndarray) -> np.ndarray:
        """Signed distance of points from the plane along ``normal`` (m)."""
        return (np.asarray(points_m, float) - self.point_m) @ self.normal


def gap_faces(d: CCMDesign) -> tuple[GapFace, GapFace]:
    """The two planar faces of the gap, (root side, tip side); parallel, g apart."""
    jf = joint_frame(d)
    h = 0.5 * d.gap_m
    return (GapFace("root", jf.origin_m - h * jf.gap_normal, jf.gap_normal.copy()),
            GapFace("tip", jf.origin_m + h * jf.gap_normal, -jf.gap_normal))


# --- features (manifold3d, built in millimetres, scaled to metres at the end) --------

def _manifold():
    import manifold3d
    return manifold3d


def _frame_matrix_mm(d: CCMDesign) -> np.ndarray:
    """3×4 affine map J (mm) → B (mm)."""
    jf = joint_frame(d)
    m = np.zeros((3, 4))
    m[:, 0], m[:, 1], m[:, 2] = jf.axis, jf.across, jf.down
    m[:, 3] = jf.origin_m * 1e3
    return m


def _tool_extents_mm(d: CCMDesign) -> tuple[float, float, float]:
    """Half-length along the axis, depth below z0 and rise of the gap (mm) that reach
    past the circumscribed circle of the section (radius lw/√2) plus 1 mm."""
    rcirc = d.lw_m * 1e3 / math.sqrt(2.0) + 1.0
    z0 = d.z0_m * 1e3
    depth = rcirc - z0
    rise = (rcirc + z0) / math.sin(d.phi_c_rad)
    # the tools reach this far across the axis (e_p); e_p has an x part cos φj, so the
    # ends of a tool at ±half_axis must clear the circle for every such offset
    across = max(rise * abs(math.cos(d.phi_c_rad)) + d.gap_m * 1e3,
                 (d.outer_radius_m + d.clearance_m) * 1e3 + 1.0)
    half_axis = (rcirc + across * abs(math.cos(d.phi_j_rad))) / math.sin(d.phi_j_rad) + 1.0
    return half_axis, depth, rise


@dataclass(frozen=True, eq=False)
class Features:
    """The named features of a design, in millimetres.

    Every cutting feature is a prism along the hinge axis e_a, so each is held as
    its 2D profile (manifold3d ``CrossSection``) in the J (p, z) plane — e_p to the
    right, e_z (down) up the page — and turned into a 3D solid in the block frame
    by :meth:`prism`. ``block`` is the 3D sleeve block.
    """

    design: CCMDesign
    block: object
    hole: object
    hinge: object
    pocket: object
    gap: object
    half_axis_mm: float

    def prism(self, section):
        """Extrude a (p, z) profile along the hinge axis over ±half_axis and place it
        in the block frame (mm): (u, v, w) → J (a, p, z) = (w − half_axis, u, v) → B."""
        T = _frame_matrix_mm(self.design)
        P = np.array([[0.0, 0.0, 1.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]])
        q = np.array([-self.half_axis_mm, 0.0, 0.0])
        A = np.zeros((3, 4))
        A[:, :3] = T[:, :3] @ P
        A[:, 3] = T[:, :3] @ q + T[:, 3]
        return section.extrude(2.0 * self.half_axis_mm).transform(A)

    def cutter(self):
        """All cuts (hole ∪ gap ∪ pocket) as one 3D prism, mm."""
        return self.prism(self.hole + self.gap + self.pocket)


def build_features(d: CCMDesign, segments: int = CIRCLE_SEGMENTS, hinge_grow_m: float = 0.0) -> Features:
    """Build the named features (see module docstring) with manifold3d, in mm.

    ``hinge_grow_m`` grows the hinge profile radially and up into the rectangular
    part (a clean tool for cutting the hinge out)."""
    mf = _manifold()
    M, X = mf.Manifold, mf.CrossSection
    mm = 1e3
    L, lw = d.length_m * mm, d.lw_m * mm
    ri, ro, c, g = d.inner_radius_m * mm, d.outer_radius_m * mm, d.clearance_m * mm, d.gap_m * mm
    ha, depth, rise = _tool_extents_mm(d)

    def rect(u0, u1, v0, v1):
        return X.square((u1 - u0, v1 - v0)).translate((u0, v0))

    def disc(r):
        return X.circle(r, segments)

    gr = hinge_grow_m * mm
    block = M.cube((lw, L, lw)).translate((-lw / 2, 0.0, -lw / 2))
    hole = disc(ri)
    hinge = (disc(ro + gr) - disc(max(ri - gr, 1e-3))) ^ rect(-ro - 1.0, ro + 1.0, -gr, ro + 1.0)
    pocket = rect(-(ro + c), ro + c, 0.0, depth) - disc(ro)
    # gap: (t, s) ∈ [0, rise] × [−g/2, g/2] → (p, z) = (t cos φc + s sin φc, −t sin φc + s cos φc)
    gap = rect(0.0, rise, -g / 2, g / 2).rotate(-math.degrees(d.phi_c_rad))
    return Features(design=d, block=block, hole=hole, hinge=hinge, pocket=pocket, gap=gap, half_axis_mm=ha)


def hinge_solid(d: CCMDesign, grow_m: float = 0.0, segments: int = CIRCLE_SEGMENTS):
    """The hinge (lower half ring) as a manifold3d solid in metres.

    With ``grow_m`` = 0 it is the hinge ∩ block (the hinge body of the solid);
    ``grow_m`` > 0 grows it radially and up into the rectangular part by that much
    and leaves it long (a clean cutting tool for removing the hinge).
    """
    f = build_features(d, segments=segments, hinge_grow_m=grow_m)
    h = f.prism(f.hinge)
    if grow_m == 0.0:
        h = h ^ f.block
    return h.scale((1e-3, 1e-3, 1e-3))


@dataclass(frozen=True, eq=False)
class Solid:
    """A built CCM: the manifold3d solid (metres, block frame) and its measures.

    volume_m3 and mass_kg (Delrin, 1420 kg/m³) are from manifold; ``trimesh`` is a
    trimesh view of the same triangles; ``watertight`` is trimesh's check (each
    edge shared by exactly two faces, consistent winding).
    """

    design: CCMDesign
    manifold: object
    volume_m3: float
    length_m: float
    bodies: int

    @property
    def mass_kg(self) -> float:
        return self.volume_m3 * DELRIN_DENSITY_KG_M3

    @property
    def hinge(self):
        """The hinge (lower half ring) body of this solid, manifold3d, metres."""
        return hinge_solid(self.design)

    @property
    def gap_faces(self) -> tuple["GapFace", "GapFace"]:
        """(root side, tip side) planes of the contact gap, see :func:`gap_faces`."""
        return gap_faces(self.design)

    @cached_property
    def vertices_m(self) -> np.ndarray:
        mesh = self.manifold.to_mesh64() if hasattr(self.manifold, "to_mesh64") else self.manifold.to_mesh()
        object.__setattr__(self, "_faces", np.asarray(mesh.tri_verts, dtype=np.int64))
        return np.asarray(mesh.vert_properties, dtype=float)[:, :3]

    @property
    def faces(self) -> np.ndarray:
        self.vertices_m
        return self._faces

    @cached_property
    def trimesh(self):
        import trimesh
        return trimesh.Trimesh(vertices=self.vertices_m, faces=self.faces, process=False)

    @property
    def watertight(self) -> bool:
        return bool(self.trimesh.is_watertight and self.trimesh.is_winding_consistent)

    def export_bytes(self, fmt: str) -> bytes:
        """The solid as .stl or .3mf (millimetres, for printing) or .glb (metres, glTF's unit)."""
        fmt = fmt.lower() if fmt.startswith(".") else "." + fmt.lower()
        check_choice("format", fmt, EXPORT_FORMATS)
        import trimesh
        scale = 1.0 if fmt == ".glb" else 1e3
        m = trimesh.Trimesh(vertices=self.vertices_m * scale, faces=self.faces, process=False)
        data = m.export(file_type=fmt[1:])
        return data if isinstance(data, bytes) else data.encode()

    def export(self, path: str | os.PathLike) -> Path:
        """Write the solid to ``path`` (.stl/.3mf/.glb, see :meth:`export_bytes`) atomically.

        The folder must exist; the path must not be a folder. Returns the path.
        """
        p = Path(path)
        suffix = p.suffix.lower()
        if suffix not in EXPORT_FORMATS:
            raise ValueError(f"export file {str(p)!r} has extension {suffix or '(none)'!r}; "
                             f"allowed: {list(EXPORT_FORMATS)}")
        if p.is_dir():
            raise ValueError(f"export file {str(p)!r} is a folder; a file name is required")
        if not p.parent.is_dir():
            raise ValueError(f"export folder {str(p.parent)!r} does not exist")
        data = self.export_bytes(suffix)
        atomic_write_bytes(p, data)
        return p


def split_without_hinge(solid: "Solid", grow_m: float = 0.05e-3) -> list:
    """Bodies (manifold3d, metres) left when the hinge, grown by ``grow_m``, is cut out
    of the solid; numerical slivers under 1e-12 m³ (0.001 mm³) are dropped. A valid
    CCM gives exactly two: the root part and the tip part.

    Computed as block − prism(hole ∪ gap ∪ pocket ∪ grown hinge), which equals
    solid − grown hinge but needs one boolean against the 12-triangle block."""
    f = build_features(solid.design, hinge_grow_m=grow_m)
    rest = f.block - f.prism(f.hole + f.gap + f.pocket + f.hinge)
    return [p.scale((1e-3, 1e-3, 1e-3)) for p in rest.decompose() if p.volume() > 1e-3]


def end_regions_m(d: CCMDesign) -> tuple[float, float]:
    """Depths (m) of the solid end regions beside the root and the tip face that hold the
    spars (§5.2: eq. 5.1's constant "ensures a hole can be drilled into both the root and
    tip"): from each end face to END_MARGIN_M short of the nearest cut (hole, gap,
    pocket over the whole section). The spar bores and the end taper occupy them."""
    f = build_features(d)
    bb = np.asarray((f.cutter() ^ f.block).bounding_box())
    L = d.length_m
    return float(bb[1] * 1e-3 - END_MARGIN_M), float(L - bb[4] * 1e-3 - END_MARGIN_M)


def _as_made_mm(d: CCMDesign, solid_mm):
    """Apply the spar bores and the end taper (mm manifold in, mm manifold out)."""
    mf = _manifold()
    M, X = mf.Manifold, mf.CrossSection
    mm = 1e3
    L, lw = d.length_m * mm, d.lw_m * mm
    t0, t1 = (v * mm for v in end_regions_m(d))
    if d.end_side_m is not None and d.end_side_m < d.lw_m:
        s = d.end_side_m * mm
        # frustums along +z (side s → lw), turned so z → y (rotation −90° about x)
        root = X.square((s, s), center=True).extrude(t0, scale_top=(lw / s, lw / s)).rotate((-90.0, 0.0, 0.0))
        tip = (X.square((lw, lw), center=True).extrude(t1, scale_top=(s / lw, s / lw))
               .rotate((-90.0, 0.0, 0.0)).translate((0.0, L - t1, 0.0)))
        mid = M.cube((lw, L - t0 - t1 + 2e-3, lw)).translate((-lw / 2, t0 - 1e-3, -lw / 2))
        solid_mm = solid_mm ^ (root + mid + tip)
    if d.bore_diameter_m > 0.0:
        r = 0.5 * d.bore_diameter_m * mm
        bore = M.cylinder(t0 + 1.0, r, r, CIRCLE_SEGMENTS).rotate((-90.0, 0.0, 0.0)).translate((0.0, -1.0, 0.0))
        bore = bore + M.cylinder(t1 + 1.0, r, r, CIRCLE_SEGMENTS).rotate((-90.0, 0.0, 0.0)).translate((0.0, L - t1, 0.0))
        solid_mm = solid_mm - bore
    return solid_mm


def _invalid(d: CCMDesign, reason: str) -> ValueError:
    p = d.to_deg_mm()
    desc = (f"{d.kind} phi_c={p['phi_c_deg']:.4g} deg, phi_j={p['phi_j_deg']:.4g} deg, "
            f"theta_a={p['theta_a_deg']:.4g} deg, rc={p['rc_mm']:.4g} mm, rt={p['rt_mm']:.4g} mm")
    return ValueError(f"invalid CCM design ({desc}): {reason}")


def _end_faces(solid: "Solid") -> tuple[int, int, float, float]:
    """(vertices on the root face, on the tip face, lowest and highest y of the others) of a
    built solid (m). The extreme y of the cut region is at one of the solid's vertices: every
    vertex not on an end face comes from a cut (the block has only 8 corners)."""
    y = solid.vertices_m[:, 1]
    tol = 1e-7
    on_root, on_tip = np.abs(y) <= tol, np.abs(y - solid.length_m) <= tol
    inner = y[~(on_root | on_tip)]
    if inner.size == 0:
        return int(on_root.sum()), int(on_tip.sum()), solid.length_m / 2, solid.length_m / 2
    return int(on_root.sum()), int(on_tip.sum()), float(inner.min()), float(inner.max())


def end_margin_m(d: CCMDesign, segments: int = CIRCLE_SEGMENTS) -> float:
    """The smaller distance (m) from the cuts to the root face (y = 0) or the tip face (y = L) of
    the plain solid of ``d`` (bores and taper aside): the quantity the validity rule of
    :func:`build_solid` requires to be ≥ END_MARGIN_M (SPEC §3). 0 when a cut reaches an end face.
    A cheap study constraint (a few ms: one manifold3d build, no check)."""
    import dataclasses
    plain_d = dataclasses.replace(d, bore_diameter_m=0.0, end_side_m=None) if d.as_made else d
    s = build_solid(plain_d, check=False, segments=segments)
    on_root, on_tip, ymin, ymax = _end_faces(s)
    if on_root > 4 or on_tip > 4:
        return 0.0
    return max(0.0, min(ymin, s.length_m - ymax))


def build_solid(d: CCMDesign, check: bool = True, segments: int = CIRCLE_SEGMENTS) -> Solid:
    """Build the CCM solid of a design (manifold3d), applying the validity rule.

    With ``check`` (default) a design whose cuts come within 2 mm (END_MARGIN_M)
    of the root or tip face, or whose hinge is not the only material path from
    root to tip, raises ValueError with the reason.
    """
    if not isinstance(d, CCMDesign):
        raise ValueError(f"design must be a CCMDesign, got {type(d).__name__}")
    if d.as_made:
        import dataclasses
        plain = build_solid(dataclasses.replace(d, bore_diameter_m=0.0, end_side_m=None), check, segments)
        made = _as_made_mm(d, plain.manifold.scale((1e3, 1e3, 1e3))).scale((1e-3, 1e-3, 1e-3))
        return Solid(design=d, manifold=made, volume_m3=float(made.volume()), length_m=plain.length_m,
                     bodies=len(made.decompose()))
    f = build_features(d, segments=segments)
    cutter = f.cutter()
    solid_mm = f.block - cutter
    L = d.length_m
    if solid_mm.is_empty():
        raise _invalid(d, "the cuts remove the whole block")
    bodies = len(solid_mm.decompose())
    solid = solid_mm.scale((1e-3, 1e-3, 1e-3))
    out = Solid(design=d, manifold=solid, volume_m3=float(solid.volume()), length_m=L, bodies=bodies)
    if check:
        on_root, on_tip, ymin, ymax = _end_faces(out)
        if on_root > 4 or on_tip > 4:
            raise _invalid(d, f"the features cut the {'root' if on_root > 4 else 'tip'} face; "
                              f"at least {END_MARGIN_M * 1e3:g} mm of margin is required")
        if ymin < END_MARGIN_M - 1e-9:
            raise _invalid(d, f"the features come within {ymin * 1e3:.3g} mm of the root face (y = 0); "
                              f"at least {END_MARGIN_M * 1e3:g} mm is required")
        if ymax > L - END_MARGIN_M + 1e-9:
            raise _invalid(d, f"the features come within {(L - ymax) * 1e3:.3g} mm of the tip face (y = L); "
                              f"at least {END_MARGIN_M * 1e3:g} mm is required")
        if bodies != 1:
            raise _invalid(d, f"the solid falls apart into {bodies} bodies; the features cut through a face "
                              "where they must not")
        big = split_without_hinge(out)
        if len(big) != 2:
            raise _invalid(d, f"without the hinge the solid has {len(big)} bodies, not 2 (root and tip); "
                              "the features join root and tip other than through the hinge")
        ends = sorted((float(np.asarray(p.bounding_box())[1]), float(np.asarray(p.bounding_box())[4])) for p in big)
        if not (ends[0][0] < 1e-9 and ends[1][1] > L - 1e-9 and ends[0][1] < L - 1e-9 and ends[1][0] > 1e-9):
            raise _invalid(d, "without the hinge the two bodies are not one at the root and one at the tip")
    return out


# --- presets ------------------------------------------------------------------

#: FSCM474A as made (§5.6.1): spar bores of the leading-edge spar's Ø3.96 mm (SPEC §2) in both
#: ends, and the end taper whose end-face side is fitted ONCE to the 7.4 g it weighed
#: (docs/decisions.md "CCM readings (issue 15)"; no other design was made, so no held-out mass)
AS_MADE_BORE_MM = 3.96
AS_MADE_END_SIDE_MM = 7.32

DESIGN_PRESETS: dict[str, CCMDesign] = {
    "btscm456a": CCMDesign.from_deg_mm("btscm", 84.3, 121.2, 3.4, 4.0, name="BTSCM456A"),
    "btscm354b": CCMDesign.from_deg_mm("btscm", 74.2, 116.6, 3.5, 3.2, name="BTSCM354B"),
    "fscm474a": CCMDesign.from_deg_mm("fscm", 66.0, 105.0, 3.6, 3.6, theta_a_deg=120.0, name="FSCM474A",
                                      bore_mm=AS_MADE_BORE_MM, end_side_mm=AS_MADE_END_SIDE_MM),
    "fscm145b": CCMDesign.from_deg_mm("fscm", 98.0, 99.0, 3.8, 2.9, theta_a_deg=132.0, name="FSCM145B"),
}


def plain(d: CCMDesign) -> CCMDesign:
    """The design without spar bores and end taper (the geometry of the §2.3/§5.3 FE)."""
    import dataclasses
    return dataclasses.replace(d, bore_diameter_m=0.0, end_side_m=None) if d.as_made else d


def design_preset(name: str) -> CCMDesign:
    """One of the four reference designs of SPEC §3 (btscm456a, btscm354b, fscm474a, fscm145b).

    fscm474a is the part as made (spar bores and end taper, §5.6.1); the other three were
    never made and are the optimisation geometry. :func:`plain` strips the as-made features."""
    key = str(name).lower()
    check_choice("preset", key, tuple(DESIGN_PRESETS))
    return DESIGN_PRESETS[key]
