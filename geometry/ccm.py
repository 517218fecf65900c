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

Named features (each a manifold3d solid; cutting tools are extended past the
section's circumscribed circle, radius lw/√2, so the topology holds at every ϑa):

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
import tempfile
from dataclasses import dataclass, field, replace
from functools import cached_property
from pathlib import Path
from typing import Optional

import numpy as np

from .validate import check_choice, check_finite

__all__ = ["CCMDesign", "Solid", "GapFace", "JointFrame", "DELRIN_DENSITY_KG_M3", "DESIGN_PRESETS",
           "design_preset", "build_solid", "ccm_length_m", "joint_frame", "gap_faces", "build_features",
           "hinge_solid", "split_without_hinge", "BOUNDS_DEG_MM", "END_MARGIN_M", "EXPORT_FORMATS"]

DELRIN_DENSITY_KG_M3 = 1420.0  # App. C
END_MARGIN_M = 2.0e-3  # features must stay this far from the root and tip faces (SPEC §3)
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
    Bounds: Table 5.1 / SPEC §3; constraints eq. 2.5/5.3 (Rc − Rt/2 ≥ 1 mm,
    Rc + Rt/2 ≤ 6 mm). NaN and infinities are refused.
    """

    kind: str
    phi_c_rad: float
    phi_j_rad: float
    rc_m: float
    rt_m: float
    theta_a_rad: float = 0.0
    gap_m: float = 0.75e-3
    clearance_m: Optional[float] = None
    lw_m: float = 12.7e-3
    lh_m: float = 6.0e-3
    name: str = ""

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

    # --- constructors and views at the edges ---------------------------
    @classmethod
    def from_deg_mm(cls, kind: str, phi_c_deg: float, phi_j_deg: float, rc_mm: float, rt_mm: float,
                    theta_a_deg: Optional[float] = None, gap_mm: float = 0.75, clearance_mm: Optional[float] = None,
                    lw_mm: float = 12.7, lh_mm: float = 6.0, name: str = "") -> "CCMDesign":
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
                   lw_m=num("lw", lw_mm) * 1e-3, lh_m=num("lh", lh_mm) * 1e-3, name=name)

    def to_deg_mm(self) -> dict:
        """Parameters in degrees and millimetres (the CLI's ``params``)."""
        d = dict(kind=self.kind, phi_c_deg=math.degrees(self.phi_c_rad), phi_j_deg=math.degrees(self.phi_j_rad),
                 theta_a_deg=math.degrees(self.theta_a_rad), rc_mm=self.rc_m * 1e3, rt_mm=self.rt_m * 1e3,
                 gap_mm=self.gap_m * 1e3, clearance_mm=self.clearance_m * 1e3, lw_mm=self.lw_m * 1e3,
                 lh_mm=self.lh_m * 1e3)
        return {k: (round(v, 9) if isinstance(v, float) else v) for k, v in d.items()}

    def to_dict(self) -> dict:
        """JSON-ready dict in SI units (session files)."""
        return dict(kind=self.kind, phi_c_rad=self.phi_c_rad, phi_j_rad=self.phi_j_rad, rc_m=self.rc_m,
                    rt_m=self.rt_m, theta_a_rad=self.theta_a_rad, gap_m=self.gap_m, clearance_m=self.clearance_m,
                    lw_m=self.lw_m, lh_m=self.lh_m, name=self.name)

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


@dataclass(frozen=True)
class Features:
    """The named features of a design (manifold3d solids in millimetres, block frame)."""

    block: object
    hole: object
    hinge: object
    pocket: object
    gap: object

    def cutter(self):
        return self.hole + self.gap + self.pocket


def build_features(d: CCMDesign, segments: int = CIRCLE_SEGMENTS) -> Features:
    """Build the named features (see module docstring) with manifold3d, in mm."""
    M = _manifold().Manifold
    mm = 1e3
    L, lw = d.length_m * mm, d.lw_m * mm
    ri, ro, c, g = d.inner_radius_m * mm, d.outer_radius_m * mm, d.clearance_m * mm, d.gap_m * mm
    ha, depth, rise = _tool_extents_mm(d)
    T = _frame_matrix_mm(d)

    def along_a(r):  # cylinder about the J x axis (the hinge axis), centred
        return M.cylinder(2 * ha, r, circular_segments=segments, center=True).rotate((0.0, 90.0, 0.0))

    def box(x0, x1, y0, y1, z0, z1):
        return M.cube((x1 - x0, y1 - y0, z1 - z0)).translate((x0, y0, z0))

    block = box(-lw / 2, lw / 2, 0.0, L, -lw / 2, lw / 2)
    hole_j = along_a(ri)
    outer_j = along_a(ro)
    lower_j = box(-ha, ha, -ro - 1.0, ro + 1.0, 0.0, ro + 1.0)
    hinge_j = (outer_j - hole_j) ^ lower_j
    pocket_j = box(-ha, ha, -(ro + c), ro + c, 0.0, depth) - outer_j
    # gap slab: J coords (a, p, z) = (s_a, t cos φc + s sin φc, −t sin φc + s cos φc), t ∈ [0, rise]
    cphi, sphi = math.cos(d.phi_c_rad), math.sin(d.phi_c_rad)
    slab = box(-ha, ha, 0.0, rise, -g / 2, g / 2)  # (a, t, s)
    to_j = np.array([[1.0, 0.0, 0.0, 0.0], [0.0, cphi, sphi, 0.0], [0.0, -sphi, cphi, 0.0]])
    gap_j = slab.transform(to_j)
    tb = lambda m: m.transform(T)  # noqa: E731
    hinge = tb(hinge_j) ^ block
    return Features(block=block, hole=tb(hole_j), hinge=hinge, pocket=tb(pocket_j), gap=tb(gap_j))


def hinge_solid(d: CCMDesign, grow_m: float = 0.0, segments: int = CIRCLE_SEGMENTS):
    """The hinge (lower half ring) ∩ block as a manifold3d solid in metres.

    ``grow_m`` > 0 grows it radially and up into the rectangular part by that
    much, which makes a clean cutting tool for removing the hinge from the solid.
    """
    M = _manifold().Manifold
    mm = 1e3
    ha, _, _ = _tool_extents_mm(d)
    gr = grow_m * mm
    ri, ro = d.inner_radius_m * mm - gr, d.outer_radius_m * mm + gr
    cyl = lambda r: M.cylinder(2 * ha, r, circular_segments=segments, center=True).rotate((0.0, 90.0, 0.0))  # noqa
    lower = M.cube((2 * ha, 2 * ro + 2, ro + 1 + gr)).translate((-ha, -ro - 1, -gr))
    h = ((cyl(ro) - cyl(ri)) ^ lower).transform(_frame_matrix_mm(d))
    L, lw = d.length_m * mm, d.lw_m * mm
    block = M.cube((lw, L, lw)).translate((-lw / 2, 0.0, -lw / 2))
    return (h ^ block).scale((1e-3, 1e-3, 1e-3))


# --- the solid -------------------------------------------------------------------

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
        # atomic write (geometry may not import solvers.io; same temp-and-rename scheme)
        fd, tmp = tempfile.mkstemp(prefix=f".{p.name}.", suffix=".tmp", dir=p.parent)
        try:
            with os.fdopen(fd, "wb") as fh:
                fh.write(data)
                fh.flush()
                os.fsync(fh.fileno())
            os.replace(tmp, p)
        except BaseException:
            if os.path.exists(tmp):
                os.unlink(tmp)
            raise
        return p


def split_without_hinge(solid: "Solid", grow_m: float = 0.05e-3) -> list:
    """Bodies (manifold3d, metres) left when the hinge, grown by ``grow_m``, is cut out
    of the solid; numerical slivers under 1e-12 m³ (0.001 mm³) are dropped. A valid
    CCM gives exactly two: the root part and the tip part."""
    d = solid.design
    mm = solid.manifold.scale((1e3, 1e3, 1e3))
    tool = hinge_solid(d, grow_m=grow_m).scale((1e3, 1e3, 1e3))
    return [p.scale((1e-3, 1e-3, 1e-3)) for p in (mm - tool).decompose() if p.volume() > 1e-3]


def _invalid(d: CCMDesign, reason: str) -> ValueError:
    p = d.to_deg_mm()
    desc = (f"{d.kind} phi_c={p['phi_c_deg']:.4g} deg, phi_j={p['phi_j_deg']:.4g} deg, "
            f"theta_a={p['theta_a_deg']:.4g} deg, rc={p['rc_mm']:.4g} mm, rt={p['rt_mm']:.4g} mm")
    return ValueError(f"invalid CCM design ({desc}): {reason}")


def build_solid(d: CCMDesign, check: bool = True, segments: int = CIRCLE_SEGMENTS) -> Solid:
    """Build the CCM solid of a design (manifold3d), applying the validity rule.

    With ``check`` (default) a design whose cuts come within 2 mm (END_MARGIN_M)
    of the root or tip face, or whose hinge is not the only material path from
    root to tip, raises ValueError with the reason.
    """
    if not isinstance(d, CCMDesign):
        raise ValueError(f"design must be a CCMDesign, got {type(d).__name__}")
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
        # the extreme y of the cut region is at one of the solid's vertices: every
        # vertex not on an end face comes from a cut (the block has only 8 corners)
        y = out.vertices_m[:, 1]
        tol = 1e-7
        on_root, on_tip = np.abs(y) <= tol, np.abs(y - L) <= tol
        if on_root.sum() > 4 or on_tip.sum() > 4:
            raise _invalid(d, f"the features cut the {'root' if on_root.sum() > 4 else 'tip'} face; "
                              f"at least {END_MARGIN_M * 1e3:g} mm of margin is required")
        inner = y[~(on_root | on_tip)]
        ymin, ymax = float(inner.min()), float(inner.max())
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

DESIGN_PRESETS: dict[str, CCMDesign] = {
    "btscm456a": CCMDesign.from_deg_mm("btscm", 84.3, 121.2, 3.4, 4.0, name="BTSCM456A"),
    "btscm354b": CCMDesign.from_deg_mm("btscm", 74.2, 116.6, 3.5, 3.2, name="BTSCM354B"),
    "fscm474a": CCMDesign.from_deg_mm("fscm", 66.0, 105.0, 3.6, 3.6, theta_a_deg=120.0, name="FSCM474A"),
    "fscm145b": CCMDesign.from_deg_mm("fscm", 98.0, 99.0, 3.8, 2.9, theta_a_deg=132.0, name="FSCM145B"),
}


def design_preset(name: str) -> CCMDesign:
    """One of the four reference designs of SPEC §3 (btscm456a, btscm354b, fscm474a, fscm145b)."""
    key = str(name).lower()
    check_choice("preset", key, tuple(DESIGN_PRESETS))
    return DESIGN_PRESETS[key]
