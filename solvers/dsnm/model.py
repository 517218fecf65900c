"""DSNM model: rigid links, constraints and spring joints built from a WingLayout (§3.2–3.3).

:func:`build_model` turns a :class:`geometry.wing.WingLayout` into a
:class:`Model`: the links (mass, principal inertia, joint positions in link
coordinates, eq. 3.1–3.5), the constraint set of eq. 3.6 (driver = spherical +
parallel-1 + prescribed angle at the wing root; spherical joint compatibility
between links; the LES–DS collar of two dot-1 and one dot-2 constraints; the
DS root spherical joint; symmetric flight for a free body) and the joint
springs (CJs, eq. 3.26–3.29; 3R equivalent joints, eq. 3.28 and Table 3.1).

Link frames (§3.2.2): origin at the link CM, y along the spar toward its tip,
x forward (LES) / in the wing plane (DS), z = x × y. The clamped body is the
inertial frame (the body's 6 clamp constraints are counted in the reported
sizes, so ``links``/``dof`` match Table 4.2's counting).

Extension points: :meth:`Model.add_term` registers an extra load law (aero
drag, friction, base compliance, nonlinear springs...) without touching the
core; the driver angle can be any twice-differentiable callable
``t -> (φ, φ̇, φ̈)``; tunable parameters are reachable by name through
``build_model(layout, params={...})`` (see :data:`PARAMETER_NAMES`).
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field, replace
from typing import Callable, Mapping, Protocol, Sequence

import numpy as np

from geometry.joint import CompliantJoint
from geometry.wing import CJ_SLEEVE_WIDTH_M, CJPlacement, Spar, WingLayout
from geometry.validate import check_finite, check_positive, check_range

from .terms.base import KernelTerms  # the compiled load terms live with the terms (solvers/dsnm/terms)

__all__ = ["Model", "KernelTerms", "LinkInfo", "SpringInfo", "build_model", "LoadTerm", "PARAMETER_NAMES",
           "PRB_3R_FRACTIONS", "PRB_3R_COEFFS", "DriverFn"]

#: Table 3.1: 3R Pseudo-Rigid-Body joint positions (fraction of the segment) and coefficients.
PRB_3R_FRACTIONS = (0.125, 0.471, 0.864)
PRB_3R_COEFFS = (3.25, 2.84, 2.95)
#: Default spar structural damping βs (s), Table 3.4 (GA-tuned solid spar).
DEFAULT_BETA_S = 6.8e-4

#: Names accepted in ``params`` (SI units): Es_rel scales the spar modulus (1 = nominal),
#: Es sets it (Pa); beta_s spar damping (s); ks kφφ (N·m/rad), ka ka,φφ (relative),
#: phi_sc (rad), beta_c CJ damping (s) — for every CJ, or one CJ with prefix "cj<i>.".
PARAMETER_NAMES = ("Es", "Es_rel", "beta_s", "ks", "ka", "phi_sc", "beta_c")

DriverFn = Callable[[float], tuple[float, float, float]]


class LoadTerm(Protocol):
    """An extra force/torque law: ``term(t, r, A, v, w, q, qd) -> (F, T)``.

    Inputs: time (s); link CM positions r (nb×3, m), rotations A (nb×3×3, local →
    inertial), CM velocities v (nb×3, m/s), inertial angular velocities w (nb×3,
    rad/s), spring-joint angles q and rates qd (ns×3, rad, rad/s; order of
    ``Model.springs``). Returns inertial forces at the link CMs F (nb×3, N) and
    inertial torques T (nb×3, N·m), or None for no load.
    """

    def __call__(self, t: float, r: np.ndarray, A: np.ndarray, v: np.ndarray, w: np.ndarray,
                 q: np.ndarray, qd: np.ndarray): ...


@dataclass(frozen=True)
class LinkInfo:
    """A rigid link: spar ("les"/"ds"), station interval [s0, s1] (m), mass (kg),
    principal inertia (kg·m², link axes), CM station (m), initial CM (m) and rotation."""

    name: str
    spar: str
    s0_m: float
    s1_m: float
    mass_kg: float
    inertia_kg_m2: tuple[float, float, float]
    cm_station_m: float


@dataclass(frozen=True)
class SpringInfo:
    """A spring joint between links ``inner`` and ``outer`` (indices; −1 = body)."""

    name: str
    kind: str          # "cj" or "3r"
    spar: str
    station_m: float
    inner: int
    outer: int
    cj: CompliantJoint | None


@dataclass
class Model:
    """An assembled DSNM model (arrays for the compiled kernel plus named descriptions).

    Not frozen: it owns its registered load terms. All arrays SI.
    """

    layout: WingLayout
    links: list[LinkInfo]
    springs: list[SpringInfo]
    mass: np.ndarray            # (nb,)
    inertia: np.ndarray         # (nb, 3)
    grav: np.ndarray            # (3,), or (4 + 6H,) with a periodic part (kernel._gravity_at)
    cint: np.ndarray            # (nc, 3) int64
    cdat: np.ndarray            # (nc, 12)
    cnames: list[str]
    nrows: int
    sint: np.ndarray            # (ns, 2)
    sK: np.ndarray              # (ns, 3, 3)
    sKa: np.ndarray             # (ns, 3, 3)  Ka ∘ Ks
    sphisc: np.ndarray          # (ns,) 0 = no contact
    sqsc: np.ndarray            # (ns, 3)
    sbeta: np.ndarray           # (ns,)
    sR0: np.ndarray             # (ns, 3, 3) rest relative rotation
    y0: np.ndarray              # initial state (13 nb)
    driver: DriverFn
    frequency_hz: float
    root_link: int
    tip_link: int
    wing_root: np.ndarray
    body_constraints: int       # clamp/symmetric-flight rows of the body (counted in sizes)
    body_clamped: bool = True
    terms: list = field(default_factory=list)
    row_names: list[str] = field(default_factory=list)
    kterms: KernelTerms = field(default_factory=KernelTerms.empty)
    compiled_terms: list = field(default_factory=list)

    @property
    def nb(self) -> int:
        return len(self.links)

    @property
    def n_links(self) -> int:
        """Links including the body (Table 4.2 counting)."""
        return self.nb + (1 if self.body_clamped else 0)

    @property
    def n_constraints(self) -> int:
        return self.nrows + self.body_constraints

    @property
    def dof(self) -> int:
        """6·links − constraints (all constraints here are independent)."""
        return 6 * self.n_links - self.n_constraints

    @property
    def n_states(self) -> int:
        return 13 * self.n_links

    def add_term(self, term: LoadTerm) -> "Model":
        """Register an extra load law (see :class:`LoadTerm`); returns self. A term with a
        ``kernel_terms()`` method returning :class:`KernelTerms` is evaluated in the compiled
        kernel instead (kept in ``compiled_terms``; its Python call stays the reference)."""
        if not callable(term):
            raise ValueError(f"load term {term!r} must be callable (t, r, A, v, w, q, qd) -> (F, T)")
        kt = getattr(term, "kernel_terms", None)
        if kt is not None:
            k = kt()
            if not isinstance(k, KernelTerms):
                raise ValueError(f"load term {term!r}: kernel_terms() must return KernelTerms, got {type(k).__name__}")
            self.kterms = self.kterms.merged(k)
            self.compiled_terms.append(term)
        else:
            self.terms.append(term)
        return self

    def spring_index(self, name: str) -> int:
        for k, s in enumerate(self.springs):
            if s.name == name:
                return k
        raise ValueError(f"spring joint {name!r} not in model; have {[s.name for s in self.springs]}")

    def link_at(self, spar: str, station_m: float) -> int:
        """Index of the link holding a spar station (m)."""
        best = None
        for k, L in enumerate(self.links):
            if L.spar == spar and L.s0_m - 1e-12 <= station_m <= L.s1_m + 1e-12:
                best = k
                if station_m < L.s1_m - 1e-12:
                    return k
        if best is None:
            raise ValueError(f"station {station_m:.4g} m is not on the {spar.upper()} of this model")
        return best

    def station_offset(self, link: int, spar: str, station_m: float) -> np.ndarray:
        """Local position s′ (m) of a spar-axis station in link coordinates."""
        return np.array([0.0, station_m - self.links[link].cm_station_m, 0.0])

    def cj_springs(self) -> list[int]:
        return [k for k, s in enumerate(self.springs) if s.kind == "cj"]


# ---- mass properties --------------------------------------------------------------------

def _rod_piece(spar: Spar, a: float, b: float):
    L = b - a
    m = spar.mass_per_length_kg_m * L
    rr = spar.diameter_m / 2
    return m, 0.5 * (a + b), m * (rr * rr / 4 + L * L / 12), m * rr * rr / 2


def _prism_piece(mass: float, a: float, b: float, w: float = CJ_SLEEVE_WIDTH_M):
    L = b - a
    return mass, 0.5 * (a + b), mass * (w * w + L * L) / 12, mass * (2 * w * w) / 12


def _combine(pieces):
    """pieces: (m, s_cm, I_transverse_own, I_axial_own) → (m, s_cm, I_transverse, I_axial)."""
    m = sum(p[0] for p in pieces)
    if m <= 0:
        raise ValueError("a link has no mass; check the layout (zero-length spar segment without a CJ)")
    s = sum(p[0] * p[1] for p in pieces) / m
    It = sum(p[2] + p[0] * (p[1] - s) ** 2 for p in pieces)
    Ia = sum(p[3] for p in pieces)
    return m, s, It, Ia


def _frame(g: np.ndarray, zref: np.ndarray) -> np.ndarray:
    """Rotation [f g h] with y = g, z the part of zref normal to g."""
    g = g / np.linalg.norm(g)
    h = zref - np.dot(zref, g) * g
    h /= np.linalg.norm(h)
    f = np.cross(g, h)
    return np.column_stack([f, g, h])


def _quat(A: np.ndarray) -> np.ndarray:
    """Euler parameters from a rotation matrix (Shepperd)."""
    tr = np.trace(A)
    cands = [tr, A[0, 0], A[1, 1], A[2, 2]]
    k = int(np.argmax(cands))
    if k == 0:
        e0 = 0.5 * math.sqrt(1 + tr)
        e = np.array([A[2, 1] - A[1, 2], A[0, 2] - A[2, 0], A[1, 0] - A[0, 1]]) / (4 * e0)
        q = np.array([e0, *e])
    else:
        i = k - 1
        j, l = (i + 1) % 3, (i + 2) % 3
        ei = 0.5 * math.sqrt(1 + 2 * A[i, i] - tr)
        q = np.zeros(4)
        q[1 + i] = ei
        q[0] = (A[l, j] - A[j, l]) / (4 * ei)
        q[1 + j] = (A[j, i] + A[i, j]) / (4 * ei)
        q[1 + l] = (A[l, i] + A[i, l]) / (4 * ei)
    return q / np.linalg.norm(q)


def _rx(phi: float) -> np.ndarray:
    c, s = math.cos(phi), math.sin(phi)
    return np.array([[1, 0, 0], [0, c, -s], [0, s, c]], dtype=float)


# ---- parameter overrides ----------------------------------------------------------------

def _apply_params(layout: WingLayout, params: Mapping | None, beta_s: float) -> tuple[WingLayout, float]:
    if not params:
        return layout, beta_s
    pl = list(layout.placements)
    les, ds = layout.les, layout.ds
    for key, val in params.items():
        target = None
        name = key
        if key.startswith("cj") and "." in key:
            head, name = key.split(".", 1)
            try:
                target = int(head[2:])
            except ValueError:
                raise ValueError(f"parameter {key!r}: expected 'cj<index>.<name>'") from None
            if not 0 <= target < len(pl):
                raise ValueError(f"parameter {key!r}: CJ index {target} out of range [0, {len(pl) - 1}]")
        if name not in PARAMETER_NAMES:
            raise ValueError(f"parameter {key!r} is unknown; allowed: {list(PARAMETER_NAMES)} (optionally 'cj<i>.' prefixed)")
        val = check_finite(key, val)
        if name in ("Es", "Es_rel"):
            E = val if name == "Es" else val * layout.les.modulus_pa
            check_range(key, E, 1e8, 1e12, "Pa" if name == "Es" else "")
            Eds = val if name == "Es" else (val * ds.modulus_pa if ds is not None else None)
            les = replace(les, modulus_pa=E)
            if ds is not None:
                ds = replace(ds, modulus_pa=Eds)
            continue
        if name == "beta_s":
            beta_s = check_positive(key, val, "s", allow_zero=True)
            continue
        idx = range(len(pl)) if target is None else [target]
        for k in idx:
            cj = pl[k].cj
            if name == "ks":
                ks = cj.ks_nm_per_rad.copy()
                ks[0, 0] = check_positive(key, val, "N·m/rad")
                cj = replace(cj, ks_nm_per_rad=ks)
            elif name == "ka":
                ka = cj.ka_rel.copy()
                ka[0, 0] = val
                cj = replace(cj, ka_rel=ka)
            elif name == "phi_sc":
                cj = replace(cj, phi_sc_rad=val)
            elif name == "beta_c":
                cj = replace(cj, beta_s=val)
            pl[k] = replace(pl[k], cj=cj)
    return replace(layout, les=les, ds=ds, placements=tuple(pl)), beta_s


# ---- builder ----------------------------------------------------------------------------

def _spar_plan(layout: WingLayout, spar: str, flex: bool, beta_s: float):
    """Joint stations, spring definitions and mass pieces along one spar."""
    sp = layout.les if spar == "les" else layout.ds
    reach = layout.reach_m(spar)
    rod0 = layout.spar_rod_start_m(spar)
    iv = layout.cj_intervals(spar)
    joints = []   # (station, kind, data)
    # flexible segments between consecutive CJs / ends (§3.3.2; Ch. 4: rigid between two CJs); a
    # "root" placement (clamp compliance) moves the start of the flexible spar to its outer end
    ccm_iv = [x for x in iv if x[3].kind == "cj"]
    root_iv = [x for x in iv if x[3].kind == "root"]
    flex0 = max([b for a, c, b, p in root_iv], default=rod0)
    if ccm_iv and root_iv and flex0 > ccm_iv[0][0]:
        raise ValueError(f"{spar}: a 'root' placement (ends at {flex0:.4f} m) must lie inboard of every CJ "
                         f"(first starts at {ccm_iv[0][0]:.4f} m)")
    edges = [flex0] + [x for a, c, b, p in ccm_iv for x in (a, b)] + [reach]
    ncj = len(ccm_iv)
    for k in range(ncj + 1):
        s_a, s_b = edges[2 * k], edges[2 * k + 1]
        between_cjs = 0 < k < ncj
        Ls = s_b - s_a
        if flex and not between_cjs and Ls > 1e-3:
            for frac, coef in zip(PRB_3R_FRACTIONS, PRB_3R_COEFFS):
                Kb = coef * sp.ei_nm2 / Ls
                Kt = 3.0 * sp.gj_nm2 / Ls
                K = np.diag([Kb, Kt, Kb])
                joints.append((s_a + frac * Ls, "3r", (K, beta_s)))
    for a, c, b, p in iv:
        joints.append((c, "cj", p))
    joints.sort(key=lambda j: j[0])
    pieces = []   # (a, b, kind, data)
    # rod pieces: rod0..reach minus CJ intervals
    cur = rod0
    for a, c, b, p in iv:
        if a > cur + 1e-12:
            pieces.append((cur, a, "rod", sp))
        h = p.cj.mass_kg / 2
        pieces.append((a, c, "prism", h))
        pieces.append((c, b, "prism", h))
        cur = b
    if reach > cur + 1e-12:
        pieces.append((cur, reach, "rod", sp))
    if spar == "les" and layout.shoulder_mass_kg > 0 and layout.shoulder_length_m > 0:
        pieces.append((0.0, layout.shoulder_length_m, "point", layout.shoulder_mass_kg))
    for sp_name, st, m in getattr(layout, "point_masses", ()):
        if sp_name == spar and m > 0:
            pieces.append((st, st, "mass", m))
    return joints, pieces, reach


def _link_mass(pieces, s0, s1, spar_name, last: bool = False):
    """Mass, CM station, transverse and axial inertia of the link [s0, s1] (m, kg, kg·m²); a point
    mass ("mass" piece at station a, on the spar axis) belongs to the link with s0 ≤ a < s1 (the last
    link also takes a = s1, the tip)."""
    parts = []
    for a, b, kind, d in pieces:
        if kind == "mass":
            if s0 - 1e-12 <= a < s1 - 1e-12 or (last and abs(a - s1) <= 1e-12):
                parts.append((d, a, 0.0, 0.0))
            continue
        lo, hi = max(a, s0), min(b, s1)
        if hi - lo <= 1e-12:
            continue
        if kind == "rod":
            parts.append(_rod_piece(d, lo, hi))
        elif kind == "prism":
            frac = (hi - lo) / (b - a) if b > a else 1.0
            parts.append(_prism_piece(d * frac, lo, hi))
        else:  # point mass at the piece centre (shoulder)
            sc = 0.5 * (a + b)
            if s0 <= sc <= s1:
                parts.append((d, sc, 0.0, 0.0))
    if not parts:
        raise ValueError(f"{spar_name} link [{s0 * 1e3:.1f}, {s1 * 1e3:.1f}] mm has no mass")
    m, s, It, Ia = _combine(parts)
    # floor on inertia so massless-axis links stay solvable (point masses only)
    It = max(It, m * 1e-8)
    Ia = max(Ia, m * 1e-8)
    return m, s, It, Ia


def build_model(layout: WingLayout, *, params: Mapping | None = None, spar_flex: bool = True,
                beta_s: float = DEFAULT_BETA_S, driver: DriverFn | None = None,
                frequency_hz: float | None = None, collar: str = "sliding") -> Model:
    """Assemble the DSNM model of a wing layout.

    layout: the wing; params: named overrides (:data:`PARAMETER_NAMES`);
    spar_flex: add 3R equivalent joints (eq. 3.28) in each flexible spar segment
    (False = rigid spars, only CJs flex); beta_s: spar damping βs (s);
    driver: custom φDr(t) callable returning (φ, φ̇, φ̈) in rad (default: the
    layout's sinusoid); frequency_hz: cycle frequency for a custom driver
    (default: the layout driver's). collar: "sliding" (default, 4 rows: the DS tip link may slide
    along its axis through the interface and turn about its z axis) or "pinned" (5 rows: the
    interface point fixed on the DS tip link, only the turn about DS z free; the count Tables 3.2
    and 4.2 imply, docs/decisions.md "DSNM readings (issue 15)").
    """
    if collar not in ("sliding", "pinned"):
        raise ValueError(f"collar = {collar!r}; allowed: 'sliding', 'pinned'")
    layout, beta_s = _apply_params(layout, params, beta_s)
    check_positive("beta_s", beta_s, "s", allow_zero=True)
    drv = driver if driver is not None else layout.driver
    if driver is not None and not callable(driver):
        raise ValueError("driver must be callable t -> (phi, phidot, phiddot)")
    freq = float(frequency_hz) if frequency_hz is not None else layout.driver.frequency_hz
    check_range("frequency_hz", freq, 0.01, 1000.0, "Hz")
    phi0, dphi0, _ = (float(x) for x in drv(0.0))
    for nm, x in (("phi_dr(0)", phi0), ("dphi_dr(0)", dphi0)):
        check_finite(nm, x)

    links: list[LinkInfo] = []
    rot0: list[np.ndarray] = []
    pos0: list[np.ndarray] = []
    springs: list[SpringInfo] = []
    spring_arr = []
    cons = []      # (type, i, j, data12, name, nrows)
    wr = layout.wing_root
    R_les = _rx(phi0)                      # LES link frame at t=0 (body x, rotated y, z)
    free = layout.body_mode == "free"
    B = -1                                 # the body: ground when clamped, link 0 when free
    if free:
        # symmetric flight (§3.3.1): one wing of a mirrored pair carries half the body and tail
        mb = 0.5 * (layout.body_mass_kg + layout.tail_mass_kg)
        Ib = tuple(0.5 * x for x in layout.body_inertia_kg_m2)
        links.append(LinkInfo("body", "body", 0.0, 0.0, mb, Ib, 0.0))
        rot0.append(np.eye(3))
        pos0.append(np.zeros(3))
        B = 0
        ex_, ey_, ez_ = np.eye(3)
        cons.append((4, B, -1, np.r_[ey_, np.zeros(3), 0.0, np.zeros(5)], "symmetric flight (body y = 0)", 1))
        cons.append((1, -1, B, np.r_[ey_, ex_, np.zeros(6)], "symmetric flight (g_I·f_body)", 1))
        cons.append((1, -1, B, np.r_[ey_, ez_, np.zeros(6)], "symmetric flight (g_I·h_body)", 1))

    spar_links: dict[str, list[int]] = {}
    for spar in (["les"] + (["ds"] if layout.kind == "full" else [])):
        joints, pieces, reach = _spar_plan(layout, spar, spar_flex, beta_s)
        stations = [0.0] + [j[0] for j in joints] + [reach]
        if spar == "les":
            base = wr
            Rl = R_les
            axis = Rl[:, 1]
        else:
            base = layout.ds_root
            ip = wr + R_les @ (layout.interface_point - wr)
            ip_ds = ip
            axis = (ip - base) / np.linalg.norm(ip - base)
            # DS z: the part of the LES link z normal to the DS axis (so the collar holds at t=0)
            Rl = _frame(axis, R_les[:, 2])
        idx = []
        for k in range(len(stations) - 1):
            s0, s1 = stations[k], stations[k + 1]
            m, s_cm, It, Ia = _link_mass(pieces, s0, s1, spar.upper(), last=k == len(stations) - 2)
            links.append(LinkInfo(f"{spar}{k}", spar, s0, s1, m, (It, Ia, It), s_cm))
            rot0.append(Rl)
            pos0.append(base + s_cm * axis)
            idx.append(len(links) - 1)
        spar_links[spar] = idx
        # joints between consecutive links; a 3R joint is named by its count among the spar's 3R joints
        # (not its index among all joints), so adding a CJ or a mount joint does not rename the others
        n3r = 0
        for k, (st, kind, data) in enumerate(joints):
            i, j = idx[k], idx[k + 1]
            si = np.array([0, st - links[i].cm_station_m, 0.0])
            sj = np.array([0, st - links[j].cm_station_m, 0.0])
            cons.append((0, i, j, np.r_[si, sj, np.zeros(6)], f"spherical {spar}@{st * 1e3:.1f}mm", 3))
            if kind == "3r":
                K, bs = data
                springs.append(SpringInfo(f"3r-{spar}-{n3r}", "3r", spar, st, i, j, None))
                n3r += 1
                spring_arr.append((i, j, K, np.zeros((3, 3)), 0.0, np.zeros(3), bs))
            else:
                p: CJPlacement = data
                cj = p.cj
                K = np.array(cj.ks_nm_per_rad, dtype=float)
                KaK = np.array(cj.ka_rel) * K
                qsc = np.zeros(3)
                qsc[0] = cj.phi_sc_rad
                if cj.q_sc_rad is not None:
                    qsc[1:] = cj.q_sc_rad
                else:
                    # θ, ψ at contact from the static coupling under pure bending: Ks q = (M, 0, 0)
                    try:
                        qsc[1:] = np.linalg.solve(K[1:, 1:], -K[1:, 0] * cj.phi_sc_rad)
                    except np.linalg.LinAlgError:
                        qsc[1:] = 0.0
                nm = cj.name or f"cj-{spar}"
                springs.append(SpringInfo(nm, "cj", spar, st, i, j, cj))
                spring_arr.append((i, j, K, KaK, cj.phi_sc_rad, qsc, cj.beta_s))
        # root joint
        r0 = idx[0]
        if spar == "les":
            s_root = np.array([0, -links[r0].cm_station_m, 0.0])
            cons.append((0, B, r0, np.r_[wr, s_root, np.zeros(6)], "driver spherical (wing root)", 3))
            ex, ey, ez = np.eye(3)
            cons.append((1, B, r0, np.r_[ex, ey, np.zeros(6)], "driver parallel-1 (f_body·g_root)", 1))
            cons.append((1, B, r0, np.r_[ex, ez, np.zeros(6)], "driver parallel-1 (f_body·h_root)", 1))
            cons.append((3, B, r0, np.r_[np.zeros(3), ey, ey, ez], "driver angle (phi - phi_Dr)", 1))
        else:
            s_root = np.array([0, -links[r0].cm_station_m, 0.0])
            cons.append((0, B, r0, np.r_[layout.ds_root, s_root, np.zeros(6)], "DS root spherical", 3))

    if layout.kind == "full":
        # collar (eq. 3.6–3.7): DS tip link z ⟂ two LES-link vectors; intersection point in DS link plane
        dtip = spar_links["ds"][-1]
        lk = None
        for k in spar_links["les"]:
            if links[k].s0_m - 1e-12 <= layout.interface_station_m <= links[k].s1_m + 1e-12:
                lk = k
                break
        Rd, Rlk = rot0[dtip], rot0[lk]
        n_loc = np.array([0, 0, 1.0])                 # DS link z
        a1 = Rlk.T @ Rd[:, 0]                          # LES-link-fixed copies of DS x and y at t=0
        a2 = Rlk.T @ Rd[:, 1]
        cons.append((1, dtip, lk, np.r_[n_loc, a1, np.zeros(6)], "collar dot-1 (h_DS·a1_LES)", 1))
        cons.append((1, dtip, lk, np.r_[n_loc, a2, np.zeros(6)], "collar dot-1 (h_DS·a2_LES)", 1))
        s_int = np.array([0, layout.interface_station_m - links[lk].cm_station_m, 0.0])
        if len(spar_links["ds"]) > 1:
            # (a single rigid DS link is already fixed by its root, the dot-1s and the in-plane row)
            cons.append((2, dtip, lk, np.r_[n_loc, np.zeros(3), s_int, np.zeros(3)], "collar dot-2 (h_DS·d_ij)", 1))
        # in-plane: the interface point stays on the DS tip link's axis (f_DS·d_ij = 0); without it the
        # whole DS swings freely about its root in the wing plane (a zero-stiffness mode; decisions.md)
        cons.append((2, dtip, lk, np.r_[np.array([1.0, 0, 0]), np.zeros(3), s_int, np.zeros(3)],
                     "collar dot-2 in-plane (f_DS·d_ij)", 1))
        if collar == "pinned":
            # the interface point also fixed along the DS tip link axis (g_DS·d_ij = 0 with the
            # DS-side point at the DS station of the interface): no sliding through the collar
            s_ds = float(np.linalg.norm(ip_ds - layout.ds_root)) - links[dtip].cm_station_m
            cons.append((2, dtip, lk, np.r_[np.array([0, 1.0, 0]), np.array([0, s_ds, 0.0]), s_int, np.zeros(3)],
                         "collar dot-2 axial (g_DS·d_ij, pinned)", 1))

    nb = len(links)
    cint = np.array([[c[0], c[1], c[2]] for c in cons], dtype=np.int64)
    cdat = np.array([c[3] for c in cons], dtype=float)
    nrows = sum(c[5] for c in cons)
    row_names = [c[4] + (f"[{k}]" if c[5] > 1 else "") for c in cons for k in range(c[5])]
    ns = len(spring_arr)
    sint = np.array([[s[0], s[1]] for s in spring_arr], dtype=np.int64).reshape(ns, 2)
    sK = np.array([s[2] for s in spring_arr], dtype=float).reshape(ns, 3, 3)
    sKa = np.array([s[3] for s in spring_arr], dtype=float).reshape(ns, 3, 3)
    sphisc = np.array([s[4] for s in spring_arr], dtype=float)
    sqsc = np.array([s[5] for s in spring_arr], dtype=float).reshape(ns, 3)
    sbeta = np.array([s[6] for s in spring_arr], dtype=float)
    sR0 = np.array([rot0[s[0]].T @ rot0[s[1]] if s[0] >= 0 else rot0[s[1]] for s in spring_arr],
                   dtype=float).reshape(ns, 3, 3)

    mass = np.array([L.mass_kg for L in links])
    inertia = np.array([L.inertia_kg_m2 for L in links])
    # initial state: rigid rotation of the LES about the wing-root x axis at φ̇Dr(0); DS at rest,
    # then projected onto the velocity constraints (minimum kinetic-energy correction).
    y0 = np.zeros(13 * nb)
    for k in range(nb):
        y0[3 * k:3 * k + 3] = pos0[k]
        y0[3 * nb + 4 * k:3 * nb + 4 * k + 4] = _quat(rot0[k])
        if links[k].spar == "les":
            wI = np.array([dphi0, 0.0, 0.0])
            y0[7 * nb + 3 * k:7 * nb + 3 * k + 3] = np.cross(wI, pos0[k] - wr)
            y0[10 * nb + 3 * k:10 * nb + 3 * k + 3] = rot0[k].T @ wI
    model = Model(layout=layout, links=links, springs=springs, mass=mass, inertia=inertia,
                  grav=np.array(layout.gravity_m_s2, dtype=float), cint=cint, cdat=cdat,
                  cnames=[c[4] for c in cons], nrows=nrows, sint=sint, sK=sK, sKa=sKa, sphisc=sphisc,
                  sqsc=sqsc, sbeta=sbeta, sR0=sR0, y0=y0, driver=drv, frequency_hz=freq,
                  root_link=spar_links["les"][0], tip_link=spar_links["les"][-1], wing_root=wr,
                  body_constraints=0 if free else 6, body_clamped=not free, row_names=row_names)
    model.y0 = project_velocities(model, model.y0, 0.0)
    return model


def project_velocities(model: Model, y: np.ndarray, t: float) -> np.ndarray:
    """Correct velocities so that Φ̇ = 0 (mass-weighted least change)."""
    from .kernel import _constraints  # compiled
    phi, dphi, ddphi = (float(x) for x in model.driver(t))
    nb = model.nb
    C, gam, Phi, dPhi, *_ = _constraints(y, nb, model.cint, model.cdat, model.nrows, phi, dphi, ddphi)
    minv = np.c_[np.repeat(1 / model.mass[:, None], 3, 1), 1 / model.inertia].reshape(-1)
    CM = C * minv
    lam = np.linalg.solve(CM @ C.T, dPhi)
    dv = -minv * (C.T @ lam)           # columns [ṙ_i, ω′_i]
    y = y.copy()
    for k in range(nb):
        y[7 * nb + 3 * k:7 * nb + 3 * k + 3] += dv[6 * k:6 * k + 3]
        y[10 * nb + 3 * k:10 * nb + 3 * k + 3] += dv[6 * k + 3:6 * k + 6]
    return y
