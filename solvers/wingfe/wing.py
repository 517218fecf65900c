"""Wing FE models from a :class:`geometry.wing.WingLayout` and their simulation (Ch. 6).

The LES is a chain of co-rotational Euler–Bernoulli beams (§6.3.1) with nodes at
the 3R pseudo-rigid-body stations (12.5, 47.1, 86.4 % of each flexible segment,
optionally subdivided), carried at its root by the rigid shoulder whose rotation
about the body x axis through the wing root is the driver angle φDr(t). Each
CCM is two near-rigid bricks (its root and tip parts, §6.3.1) meeting at the
CCM centre in a joint super-element (:mod:`solvers.wingfe.joint`); its mass is
split half to each brick, as for a CJ (SPEC §5). Rayleigh damping is
stiffness-proportional only (βs, §6.4.1), gravity +z on every mass. On a full
layout the diagonal spar (Ø1.8 mm, 510 mm, Table 6.1–6.2) is a second beam
chain pinned at the DS root (zero displacement, free rotation, §6.3.1) and tied
to the LES at the LES–DS interface (433 mm) by the DSNM's collar (the interface
point slides along the DS; the DS z stays normal to two LES-fixed vectors), in
penalty form; ``WingFEOptions(ds="none")`` runs the LES alone as §6.4.2's FEA did.

Outputs mirror the DSNM's: fixed-step samples, phases A–D, tip relative to
root (eq. 3.25 angles, x offset), markers at any LES station, CCM joint angles,
objectives f1–f4 of eq. 4.5 over the last cycle, the steady-state error eq. 3.31.
"""
from __future__ import annotations

import math
import time
from dataclasses import dataclass, field
from typing import Mapping

import numpy as np
from scipy.interpolate import CubicHermiteSpline

from geometry.joint import CompliantJoint
from geometry.validate import check_choice, check_positive, check_range
from geometry.wing import WingLayout
from solvers.progress import Progress, report
from .beam import BeamSection, circular_section
from .integrate import GenAlpha, StepHistory, integrate
from .joint import BilinearLaw
from .model import Structure
from .rotation import expm, joint_angles

__all__ = ["WingFEOptions", "WingFEModel", "WingFEResult", "build_wing", "simulate", "objectives_eq45",
           "DEFAULT_BETA_S", "PRB_FRACTIONS"]

#: Tuned spar Rayleigh (stiffness) coefficient βs (s), Table 3.4 (GA column), used by §6.4.1.
DEFAULT_BETA_S = 6.8e-4
#: Node stations of a flexible segment (fractions), the 3R joint locations (Table 3.1).
PRB_FRACTIONS = (0.0, 0.125, 0.471, 0.864, 1.0)
#: CCM bricks: bending stiffness multiple of the spar's (near-rigid, §6.3.1).
BRICK_STIFFNESS_SCALE = 100.0


@dataclass(frozen=True)
class WingFEOptions:
    """Model and integrator choices.

    refine: elements per 3R interval (1 = the §6.3.1 mesh, 4 elements per segment;
    default 3: f1 within ~1.5 % of a 5× mesh, where the §6.3.1 mesh is ~14 % high);
    lumped: lumped (True) or consistent translational mass; beta_s: spar Rayleigh
    coefficient (s); es_rel: spar modulus multiplier; rho_inf: generalised-α
    spectral radius; steps_per_cycle: largest step = period / this;
    samples_per_cycle: output grid; atol_m / atol_rad: local error tolerances;
    ds: "collar" models the diagonal spar of a full layout (beams pinned at the DS root,
    §6.3.1) and its LES–DS collar, "none" the LES alone (as §6.4.2's FEA of FSCM474A did);
    collar_k_n_per_m / collar_k_nm_per_rad: collar penalty stiffnesses (N/m on the
    interface point's distance from the DS line, N·m/rad on the DS-normal alignment;
    0 rad stiffness = a sliding point-on-line joint only).
    """

    refine: int = 3
    lumped: bool = True
    beta_s: float = DEFAULT_BETA_S
    es_rel: float = 1.0
    rho_inf: float = 0.8
    steps_per_cycle: int = 100
    samples_per_cycle: int = 200
    atol_m: float = 5e-5
    atol_rad: float = 5e-4
    ds: str = "collar"
    collar_k_n_per_m: float = 1.0e4
    collar_k_nm_per_rad: float = 50.0

    def __post_init__(self) -> None:
        check_choice("ds", self.ds, ("collar", "none"))
        check_positive("collar_k_n_per_m", self.collar_k_n_per_m, "N/m")
        check_positive("collar_k_nm_per_rad", self.collar_k_nm_per_rad, "N·m/rad", allow_zero=True)
        if int(self.refine) != self.refine or not 1 <= self.refine <= 20:
            raise ValueError(f"refine = {self.refine!r} must be an integer in [1, 20]")
        check_positive("beta_s", self.beta_s, "s", allow_zero=True)
        check_range("es_rel", self.es_rel, 0.05, 20.0, "")
        check_range("rho_inf", self.rho_inf, 0.0, 1.0, "")
        if int(self.steps_per_cycle) != self.steps_per_cycle or not 20 <= self.steps_per_cycle <= 100000:
            raise ValueError(f"steps_per_cycle = {self.steps_per_cycle!r} must be an integer in [20, 100000]")
        if int(self.samples_per_cycle) != self.samples_per_cycle or not 20 <= self.samples_per_cycle <= 100000:
            raise ValueError(f"samples_per_cycle = {self.samples_per_cycle!r} must be an integer in [20, 100000]")
        check_positive("atol_m", self.atol_m, "m")
        check_positive("atol_rad", self.atol_rad, "rad")


@dataclass
class WingFEModel:
    """An assembled wing FE model: the structure plus where things are.

    stations_m: LES station of every LES node (m from the wing root); elements:
    (element index, s0, s1) along the LES; root_node, tip_node; joints:
    (inner node, outer node, centre station m, name) per CCM; ds_nodes,
    ds_elements: the same for the DS (stations from the DS root), empty without it.
    """

    layout: WingLayout
    structure: Structure
    stations_m: np.ndarray
    elements: list
    root_node: int
    tip_node: int
    joints: list
    options: WingFEOptions
    ds_nodes: list = field(default_factory=list)
    ds_elements: list = field(default_factory=list)

    @property
    def dof(self) -> int:
        """Free unknowns."""
        return int(self.structure.free.size)

    def point(self, q: np.ndarray, station_m: float) -> np.ndarray:
        """Position (m) of the LES axis at a station, for a state q (ndof,) or history (nt, ndof)."""
        for e, s0, s1 in self.elements:
            if s0 - 1e-12 <= station_m <= s1 + 1e-12:
                return self.structure.point_on_element(q, e, (station_m - s0) / (s1 - s0))
        if station_m < self.stations_m[0]:  # on the rigid shoulder
            s = self.structure
            q = np.asarray(q)
            x = s.X[self.root_node] + q[..., s.dof[self.root_node, :3]]
            R = expm(q[..., s.dof[self.root_node, 3:]])
            return x + R[..., :, 1] * (station_m - self.stations_m[0])
        raise ValueError(f"station {station_m:.4g} m is not on the LES (0 … {self.stations_m[-1]:.4g} m)")


def _brick_inertia(m_half: float, length_m: float) -> float:
    """Rotary inertia (kg·m²) given to each node of a half-brick: its half mass as a
    block of the sleeve section (lw = 12.7 mm) and ``length_m``, about its own centre,
    shared by the two nodes; floored so a massless point joint keeps M regular."""
    lw = 0.0127
    return max(0.5 * m_half * (length_m ** 2 + lw ** 2) / 12.0, 1e-9)


def _segment_stations(a: float, b: float, refine: int) -> list[float]:
    pts = []
    for f0, f1 in zip(PRB_FRACTIONS[:-1], PRB_FRACTIONS[1:]):
        for k in range(refine):
            pts.append(a + (b - a) * (f0 + (f1 - f0) * k / refine))
    pts.append(b)
    return pts


def _rod_section(sp, opt: "WingFEOptions") -> BeamSection:
    rod = circular_section(sp.diameter_m, sp.modulus_pa * opt.es_rel, sp.density_kg_m3, beta_s=opt.beta_s)
    return BeamSection(rod.ea_n, sp.shear_modulus_pa * sp.polar_moment_m4, rod.ei2_nm2, rod.ei3_nm2,
                       rod.mass_per_m, rod.rot_inertia_per_m, opt.beta_s)


def _brick_section(rod: BeamSection, opt: "WingFEOptions") -> BeamSection:
    k = BRICK_STIFFNESS_SCALE
    return BeamSection(rod.ea_n * k, rod.gj_nm2 * k, rod.ei2_nm2 * k, rod.ei3_nm2 * k, 0.0, 0.0, opt.beta_s)


def spar_frame(axis, up=(0.0, 0.0, 1.0)) -> np.ndarray:
    """Spar frame S (columns x, y, z): y along the spar, z the part of ``up`` normal to it,
    x = y × z (LES at rest: the body axes; DS: the DSNM's DS link frame)."""
    y = np.asarray(axis, float) / np.linalg.norm(axis)
    z = np.asarray(up, float) - (np.asarray(up, float) @ y) * y
    z /= np.linalg.norm(z)
    return np.column_stack([np.cross(y, z), y, z])


def build_wing(layout: WingLayout, options: WingFEOptions = WingFEOptions(),
               laws: Mapping[int, object] | None = None) -> WingFEModel:
    """Assemble a layout (benchtop or full wing) as a wing FE model.

    The LES always; on a full layout with ``options.ds`` = "collar" also the DS
    (pinned at its root, §6.3.1) and the LES–DS collar at the interface (§6.4.2;
    the DSNM's collar manifold by penalty). laws: optional joint law per placement
    index (default: the CJ's bilinear law, eq. 3.26); e.g. a
    :class:`~solvers.wingfe.joint.CurveLaw` from FE curves.
    """
    if not isinstance(layout, WingLayout):
        raise ValueError(f"build_wing needs a WingLayout, got {type(layout).__name__}")
    if layout.body_mode != "clamped":
        raise ValueError("wing FE: body_mode = 'free' is not supported; the body is clamped (§6.3.1)")
    opt = options
    with_ds = layout.kind == "full" and opt.ds == "collar"
    if not with_ds and any(p.spar == "ds" for p in layout.placements):
        raise ValueError("wing FE: the layout has a CJ on the diagonal spar but options.ds = 'none'; "
                         "use ds='collar' to model the DS")
    s = Structure(gravity=layout.gravity_m_s2, lumped=opt.lumped)
    pl_index = {id(p): i for i, p in enumerate(layout.placements)}
    stations, joints = [], []

    def chain(spar: str, base: np.ndarray, d: np.ndarray, S: np.ndarray, extra_stations=()):
        """Nodes and beams of one spar; returns (node list, element list, {station: node})."""
        rod = _rod_section(layout.les if spar == "les" else layout.ds, opt)
        brick = _brick_section(rod, opt)
        nodes, elements, at = [], [], {}

        def new_node(st, share=None):
            n = s.add_node(base + st * d, share_translation_with=share)
            stations.append(st)
            nodes.append(n)
            at.setdefault(round(st, 9), n)
            return n

        def beam(n1, n2, sec):
            e = s.add_beam(n1, n2, sec, up=S[:, 2])
            elements.append((e, stations[n1], stations[n2]))

        rod0, reach = layout.spar_rod_start_m(spar), layout.reach_m(spar)
        iv = layout.cj_intervals(spar)
        cur = new_node(rod0)
        edges = [rod0]
        for a, c, b, p in iv:
            edges += [a, b]
        edges.append(reach)
        for k in range(len(iv) + 1):
            sa, sb = edges[2 * k], edges[2 * k + 1]
            if sb - sa > 1e-9:
                pts = _segment_stations(sa, sb, opt.refine)[1:]
                for x in extra_stations:  # e.g. the DS node at the LES–DS interface
                    if sa + 1e-6 < x < sb - 1e-6 and min(abs(x - y) for y in pts) > 1e-6:
                        pts = sorted(pts + [x])
                for st in pts:
                    n = new_node(st)
                    beam(cur, n, rod)
                    cur = n
            if k < len(iv):
                a, c, b, p = iv[k]
                cj: CompliantJoint = p.cj
                m_half = cj.mass_kg / 2
                if c - a > 1e-9:
                    n = new_node(c)
                    beam(cur, n, brick)
                    J = _brick_inertia(m_half, c - a)
                    s.add_mass(cur, m_half / 2, J)
                    s.add_mass(n, m_half / 2, J)
                    cur = n
                inner = cur
                outer = new_node(c, share=inner)
                idx = pl_index[id(p)]
                law = (laws or {}).get(idx, BilinearLaw(cj))
                s.add_joint(inner, outer, law, S)
                joints.append((inner, outer, c, cj.name or f"cj{idx}"))
                cur = outer
                if b - c > 1e-9:
                    n = new_node(b)
                    beam(cur, n, brick)
                    J = _brick_inertia(m_half, b - c)
                    s.add_mass(cur, m_half / 2, J)
                    s.add_mass(n, m_half / 2, J)
                    cur = n
                else:
                    s.add_mass(inner, 0.0, _brick_inertia(m_half, 0.0))
                    s.add_mass(cur, m_half, _brick_inertia(m_half, 0.0))
        return nodes, elements, at

    wr = layout.wing_root
    d = layout.les_direction
    S = spar_frame(d)
    extra = (layout.interface_station_m,) if with_ds else ()
    les_nodes, elements, _ = chain("les", wr, d, S, extra)
    root, tip = les_nodes[0], les_nodes[-1]
    ds_nodes, ds_elements = [], []
    if with_ds:
        dd = layout.ds_direction
        Sd = spar_frame(dd, S[:, 2])
        s_int = float(np.linalg.norm(layout.interface_point - layout.ds_root))
        ds_nodes, ds_elements, _ = chain("ds", layout.ds_root, dd, Sd, (s_int,))
        s.pin(ds_nodes[0])
        s.grounded.update(ds_nodes)
        def node_at(nodes, st, what):
            k = int(np.argmin([abs(stations[n] - st) for n in nodes]))
            if abs(stations[nodes[k]] - st) > 1e-6:
                raise ValueError(f"wing FE: the LES–DS interface ({what} station {st * 1e3:.1f} mm) lies inside a CJ; "
                                 "the collar needs spar rod there (move the CJ or use ds='none')")
            return nodes[k]
        ln = node_at(les_nodes, layout.interface_station_m, "LES")
        dn = node_at(ds_nodes, s_int, "DS")
        s.add_collar(ln, dn, dd, Sd[:, 2], opt.collar_k_n_per_m, opt.collar_k_nm_per_rad, opt.beta_s)
        s.initial_hook = _ds_initial_hook(s, ln, ds_nodes[0], ds_nodes)
    drv = layout.driver
    s.set_driver(lambda t: tuple(float(x) for x in drv(t)), pivot=wr, axis=(1.0, 0.0, 0.0))
    s.carry(root)
    s.finalize()
    les_st = np.array([stations[n] for n in les_nodes])
    return WingFEModel(layout, s, les_st, elements, root, tip, joints, opt, ds_nodes, ds_elements)


def _ds_initial_hook(s: Structure, les_node: int, ds_root: int, ds_nodes: list):
    """Initial DS velocity: a rigid rotation Ω about the DS root that moves the interface point
    normal to the DS as the rigidly flapping LES moves it (Ω ⟂ DS axis), so the collar starts
    without an impulse (the DSNM projects its initial velocities onto the constraints alike)."""
    def hook(q, v, t):
        X = s.X
        p, dp = X[les_node] + q[s.dof[les_node, :3]], v[s.dof[les_node, :3]]
        r0 = X[ds_root]
        rv = p - r0
        ln = np.linalg.norm(rv)
        e = rv / ln
        vperp = dp - (dp @ e) * e
        Om = np.cross(e, vperp) / ln
        for n in ds_nodes:
            v[s.dof[n, :3]] = np.cross(Om, X[n] + q[s.dof[n, :3]] - r0)
            v[s.dof[n, 3:]] = Om
        return q, v
    return hook


@dataclass(frozen=True)
class WingFEResult:
    """Output of :func:`simulate` (SI; times from phase A of the first cycle).

    t_s (nt,); driver_rad (nt,); tip_angles_rad (nt, 3) tip relative to root
    (eq. 3.25); x_tip_m (nt,) tip − root along the root frame's x; node_xyz_m
    (nt, nn, 3); joint_angles_rad (nt, nj, 3) per CCM; markers_m label → (nt, 3);
    phase_times_s (ncycles, 4) A, B, C, D; eps_ss_m per cycle (eq. 3.31);
    objectives (eq. 4.5); stats: steps, rejected, newton iterations, tangents.
    """

    t_s: np.ndarray
    driver_rad: np.ndarray
    tip_angles_rad: np.ndarray
    x_tip_m: np.ndarray
    node_xyz_m: np.ndarray
    joint_angles_rad: np.ndarray
    joint_names: tuple
    markers_m: dict
    phase_times_s: np.ndarray
    eps_ss_m: np.ndarray
    objectives: dict
    cycles_run: int
    steady: bool
    dof: int
    seconds: float
    stats: dict = field(default_factory=dict)
    half_span_m: float = 0.518
    q_out: np.ndarray | None = None
    model: "WingFEModel | None" = None

    def points(self, stations_m) -> np.ndarray:
        """Positions (nt, n, 3) (m) of the LES axis at any stations (m from the wing root)."""
        if self.q_out is None or self.model is None:
            raise ValueError("this result carries no states (q_out) or model")
        st = np.atleast_1d(np.asarray(stations_m, float))
        return np.stack([self.model.point(self.q_out, x) for x in st], axis=1)

    @property
    def samples_per_cycle(self) -> int:
        T = self.phase_times_s[1, 0] - self.phase_times_s[0, 0] if len(self.phase_times_s) > 1 else None
        return int(round((T or (self.t_s[-1] - self.t_s[0])) / (self.t_s[1] - self.t_s[0])))

    def cycle_slice(self, k: int = -1) -> slice:
        n = (len(self.t_s) - 1) // self.cycles_run
        k = self.cycles_run + k if k < 0 else k
        return slice(k * n, (k + 1) * n + 1)


def objectives_eq45(t: np.ndarray, ang: np.ndarray, x: np.ndarray, phases: np.ndarray,
                    half_span_m: float) -> dict:
    """f1–f4 of eq. 4.5 over one cycle sampled on [tA, tA + T] (same definitions as the DSNM's).

    f1, f2: mean |φ|, |θ| (deg); f3: mean |x| from MDS to the next UDT; f4: max x
    from UDT to MDS (% of the half span).
    """
    T = t[-1] - t[0]
    f1 = np.trapezoid(np.abs(ang[:, 0]), t) / T
    f2 = np.trapezoid(np.abs(ang[:, 1]), t) / T
    tA, tB, tC, tD = phases
    tt = np.concatenate([t, t[1:] + T])
    xx = np.concatenate([x, x[1:]])
    m3 = (tt >= tC - 1e-12) & (tt <= tB + T + 1e-12)
    f3 = np.trapezoid(np.abs(xx[m3]), tt[m3]) / (tt[m3][-1] - tt[m3][0])
    m4 = (t >= tB - 1e-12) & (t <= tC + 1e-12)
    f4 = float(np.max(x[m4]))
    return {"phi_tip_deg": math.degrees(f1), "theta_tip_deg": math.degrees(f2),
            "x_tip_us_pct": 100 * f3 / half_span_m, "x_tip_ds_pct": 100 * f4 / half_span_m}


def simulate(layout_or_model, cycles: int = 6, options: WingFEOptions | None = None,
             laws: Mapping[int, object] | None = None, progress: Progress | None = None,
             steady_tol_m: float = 5e-4) -> WingFEResult:
    """Run the wing FE model for ``cycles`` flapping cycles from rest in the rigid pose.

    layout_or_model: a WingLayout (built with ``options``/``laws``) or a WingFEModel.
    Objectives are taken over the last cycle; ``steady`` applies eq. 3.31 (< 0.5 mm)
    to the last two cycles.
    """
    from solvers.dsnm.simulate import phase_times, steady_state_error

    t_start = time.perf_counter()
    if isinstance(layout_or_model, WingFEModel):
        model = layout_or_model
    else:
        model = build_wing(layout_or_model, options or WingFEOptions(), laws)
    if int(cycles) != cycles or not 1 <= cycles <= 1000:
        raise ValueError(f"cycles = {cycles!r} must be an integer in [1, 1000]")
    cycles = int(cycles)
    opt = model.options
    lay = model.layout
    s = model.structure
    T = lay.driver.period_s
    ga = GenAlpha(rho_inf=opt.rho_inf, h_max_s=T / opt.steps_per_cycle, atol_m=opt.atol_m,
                  atol_rad=opt.atol_rad, newton_tol=1e-6)
    hist: StepHistory = integrate(s, cycles * T, opts=ga, progress=progress)
    n = opt.samples_per_cycle
    tout = np.linspace(0.0, cycles * T, cycles * n + 1)
    # drop repeated times (tiny steps) before the Hermite interpolation
    keep = np.concatenate([[True], np.diff(hist.t) > 1e-12])
    sp = CubicHermiteSpline(hist.t[keep], hist.q[keep], hist.v[keep], axis=0)
    Q = sp(tout)
    nn = len(s.X)
    xyz = s.X[None, :, :] + Q[:, s.dof[:, :3]]
    Rn = expm(Q[:, s.dof[:, 3:]])  # (nt, nn, 3, 3)
    Sf = spar_frame(lay.les_direction)
    Fr = Rn[:, model.root_node] @ Sf
    Ft = Rn[:, model.tip_node] @ Sf
    ang = joint_angles(np.swapaxes(Fr, -1, -2) @ Ft)
    xt = np.einsum("ti,ti->t", xyz[:, model.tip_node] - xyz[:, model.root_node], Fr[:, :, 0])
    ja = np.zeros((len(tout), len(model.joints), 3))
    for j, (a, b, c, name) in enumerate(model.joints):
        jt = s.joints[j]
        ja[:, j] = joint_angles(np.swapaxes(Rn[:, a] @ jt.S, -1, -2) @ (Rn[:, b] @ jt.S))
    markers = {}
    for label, st in lay.markers:
        markers[label] = model.point(Q, st)
    drv = np.array([float(lay.driver(x)[0]) for x in tout])
    phases = np.array([phase_times(lay.driver, k * T, T) for k in range(cycles)])
    eps = np.array([steady_state_error(xyz[(k - 1) * n:k * n + 1], xyz[k * n:(k + 1) * n + 1],
                                       tout[:n + 1]) for k in range(1, cycles)])
    sl = slice((cycles - 1) * n, cycles * n + 1)
    obj = objectives_eq45(tout[sl], ang[sl], xt[sl], phases[-1], lay.half_span_m)
    report(progress, 1.0, "done")
    return WingFEResult(
        t_s=tout, driver_rad=drv, tip_angles_rad=ang, x_tip_m=xt, node_xyz_m=xyz, joint_angles_rad=ja,
        joint_names=tuple(j[3] for j in model.joints), markers_m=markers, phase_times_s=phases,
        eps_ss_m=eps, objectives=obj, cycles_run=cycles, steady=bool(len(eps) and eps[-1] < steady_tol_m),
        dof=model.dof, seconds=time.perf_counter() - t_start,
        stats={"steps": int(len(hist.t) - 1), "rejected": hist.rejected,
               "newton_iterations": hist.newton_iterations, "tangents": hist.tangents},
        half_span_m=lay.half_span_m, q_out=Q, model=model)
