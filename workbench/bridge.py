"""The app's only door to ``geometry`` and ``solvers`` (no viser here; importable headless).

Holds the conversions between GUI units (deg, mm, g, %) and the SI value
classes, the live solid build used by the designer, and the background job
functions (top-level so a job process can import them by name). Everything
physical is computed by the owning packages; nothing here models physics.
"""
from __future__ import annotations

import importlib
import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Optional

import numpy as np

from solvers.progress import Progress, report

DEFAULT_DESIGN_PRESET = "fscm474a"
DEFAULT_WING_PRESET = "ga10-41"


def _module(name: str):
    """Import ``name`` or return None when that part of the project is not in this build."""
    try:
        return importlib.import_module(name)
    except ModuleNotFoundError as e:
        if e.name is not None and name.startswith(e.name):
            return None
        raise


def ccm_module():
    return _module("geometry.ccm")


def wing_module():
    return _module("geometry.wing")


def dsnm_module():
    return _module("solvers.dsnm")


# ----------------------------------------------------------------------------- CCM designs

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


# ----------------------------------------------------------------------------- wing layouts

def layout_presets() -> tuple[str, ...]:
    m = wing_module()
    return tuple(sorted(m.LAYOUT_PRESETS)) if m is not None else ()


def default_wing_dict() -> Optional[dict]:
    m = wing_module()
    if m is None:
        return None
    return m.layout_preset(DEFAULT_WING_PRESET).to_dict()


def layout_from_dict(d: dict):
    return wing_module().WingLayout.from_dict(d)


# ----------------------------------------------------------------------------- jobs

def run_dsnm_job(wing: dict, cycles: int, out_path: str, *, progress: Progress | None = None) -> dict:
    """Job: simulate the wing with the DSNM, save the Trajectory to ``out_path`` (npz), return a summary.

    Raises when the run diverges (non-finite states) so the job ends FAILED with that text.
    """
    dsnm = dsnm_module()
    if dsnm is None:
        raise RuntimeError("the DSNM solver (solvers.dsnm) is not available in this build")
    layout = layout_from_dict(wing)
    traj = dsnm.simulate(layout, cycles=int(cycles), progress=progress)
    report(progress, 0.99, "saving trajectory")
    traj.save_npz(out_path)
    obj = traj.objectives()
    return {"objectives": {k: float(v) for k, v in _as_dict(obj).items()},
            "cycles_run": int(traj.cycles_run), "steady": bool(traj.steady), "links": int(traj.n_links),
            "dof": int(traj.dof), "max_constraint_error": float(traj.max_constraint_error),
            "seconds": float(traj.seconds)}


def wingfe_available() -> bool:
    """True when the dynamic wing FE model (solvers.wingfe) is in this build."""
    return _module("solvers.wingfe") is not None


def run_wingfe_job(wing: dict, cycles: int, *, progress: Progress | None = None) -> dict:
    """Job: run the dynamic wing FE model (beams + CCM joint, dissertation Ch. 6) on the wing.

    Returns the same summary keys as :func:`run_dsnm_job` (objectives of eq. 4.5,
    cycles_run, steady, dof, seconds) so the panel can show both side by side.
    """
    wingfe = _module("solvers.wingfe")
    if wingfe is None:
        raise RuntimeError("the wing FE model (solvers.wingfe) is not available in this build")
    layout = layout_from_dict(wing)
    r = wingfe.simulate(layout, cycles=int(cycles), progress=progress)
    return {"objectives": {k: float(v) for k, v in dict(r.objectives).items()},
            "cycles_run": int(r.cycles_run), "steady": bool(r.steady), "dof": int(r.dof),
            "seconds": float(r.seconds)}


def wing_digest(wing: dict) -> str:
    """SHA-256 of a WingLayout dict (canonical JSON): tells whether a stored result is this wing's."""
    import hashlib
    import json
    return hashlib.sha256(json.dumps(wing, sort_keys=True, separators=(",", ":")).encode()).hexdigest()


def comparison_markdown(dsnm: Optional[dict], wingfe: dict) -> str:
    """Objectives (eq. 4.5) of the wing FE next to the last DSNM run's, as markdown (Table 6.3 style)."""
    a = (dsnm or {}).get("objectives", {})
    b = wingfe.get("objectives", {})
    rows = ["| | objective | DSNM | wing FE |", "|---|---|---|---|"]
    for key, (f, what, unit) in OBJECTIVE_LABELS.items():
        if b.get(key) is None:
            continue
        da = f"{a[key]:.3f} {unit}" if a.get(key) is not None else "–"
        rows.append(f"| {f} | {what} | {da} | {b[key]:.3f} {unit} |")
    tail = f"\n\nwing FE: {wingfe.get('cycles_run', '?')} cycles, {wingfe.get('dof', '?')} DOF, " \
           f"{wingfe.get('seconds', float('nan')):.1f} s" + ("" if wingfe.get("steady") else ", **not steady yet**")
    return "\n".join(rows) + tail


def _as_dict(obj: Any) -> dict:
    if isinstance(obj, dict):
        return obj
    if hasattr(obj, "to_dict"):
        return obj.to_dict()
    from dataclasses import asdict
    return asdict(obj)


def cj_job_available() -> bool:
    """True when the FE can turn a CCM design into a CompliantJoint (solvers.fe.cj)."""
    m = _module("solvers.fe.cj")
    return m is not None and hasattr(m, "cj_from_response")


def fe_available() -> bool:
    return _module("solvers.fe.solver") is not None and _module("geometry.mesh") is not None


#: mesh densities of the FE tab: name → (size, hinge size, gap size) in mm (None: geometry.mesh default)
FE_MESHES = {"coarse": (4.0, 2.0, 2.0), "default": (None, None, None), "fine": (1.2, 0.8, 0.5)}


def _fe_mesh(design, mesh: str):
    from geometry.mesh import mesh_ccm
    s = FE_MESHES[mesh]
    kw = {k: v * 1e-3 for k, v in zip(("size_m", "hinge_size_m", "gap_size_m"), s) if v is not None}
    return mesh_ccm(design, **kw)


def run_fe_job(design: dict, case: str, mesh: str = "default", steps: int = 10, *,
               progress: Progress | None = None) -> dict:
    """Job: mesh the design (geometry.mesh) and run the CCM FE (solvers.fe.solve_ccm) for
    "upstroke", "downstroke" or "both" (0.635 N·m bending, 0.1 N·m sweep; SPEC §5).

    Returns the ``workbench fe`` JSON plus display data: points_m (n, 3), surface faces
    (f, 3), and per case displacement_m (n, 3) and nodal_von_mises_pa (n,).
    """
    from solvers.fe.mesh import boundary_faces
    from solvers.fe.solver import solve_ccm, standard_cases
    d = ccm_module().CCMDesign.from_dict(design)
    report(progress, 0.0, "meshing the CCM")
    m = _fe_mesh(d, mesh)
    resp = solve_ccm(m, standard_cases(0.635, 0.1, int(steps), which=case), progress=progress)
    out = resp.to_json()
    out["points_m"] = np.asarray(resp.points_m, float)
    out["faces"] = np.asarray(boundary_faces(np.asarray(resp.tets))[:, :3], np.int64)   # corner triangles of the P2 faces
    out["fields"] = {n: {"displacement_m": np.asarray(c.displacement_m, float),
                         "nodal_von_mises_pa": np.asarray(c.nodal_von_mises_pa, float)} for n, c in resp.cases.items()}
    return out


def cj_from_design_job(design: dict, mesh: str = "default", steps: int = 10, *,
                       progress: Progress | None = None) -> dict:
    """Job: FE of the design's CCM (bending ±, twist, sweep) → CompliantJoint dict
    (solvers.fe.cj.cj_from_response; the same cases as ``workbench cj``)."""
    return cj_job(design, mesh, steps, progress=progress)["joint"]


def cj_job(design: dict, mesh: str = "default", steps: int = 10, *, progress: Progress | None = None) -> dict:
    """Job: "make compliant joint" — the CCM FE of the design (bending ±0.635 N·m, twist, sweep
    0.1 N·m; ``standard_cases(which="all")``) and ``solvers.fe.cj.cj_from_response`` on it.

    Returns joint (CompliantJoint.to_dict), fit (bilinear eq. 3.26: k_nm_per_rad, ka_rel,
    phi_sc_rad, r2), theta_per_phi / psi_per_phi (eq. 5.9 slopes), and the response the CJ came
    from: cases {name: {curve (n, 4) [moment N·m, φ, θ, ψ rad], moments_nm (n, 3), rotations_rad
    (n, 3), converged}}, mass_kg, inertia_kg_m2, length_m; and mesh, steps.
    """
    from solvers.fe.cj import cj_from_response
    from solvers.fe.solver import FESolver, standard_cases
    d = ccm_module().CCMDesign.from_dict(design)
    report(progress, 0.0, "meshing the CCM")
    m = _fe_mesh(d, mesh)
    cases = [c for c in standard_cases(0.635, 0.1, int(steps), which="all")
             if c.name in ("bend_pos", "bend_neg", "twist", "sweep")]
    resp = FESolver(m).run(cases, progress)
    ex = cj_from_response(resp, length_m=d.length_m, beta_s=0.0014)
    f = ex.fit
    return {"joint": ex.joint.to_dict(),
            "fit": {"k_nm_per_rad": float(f.k_nm_per_rad), "ka_rel": float(f.ka_rel),
                    "phi_sc_rad": float(f.phi_sc_rad), "r2": float(f.r2)},
            "theta_per_phi": float(ex.theta_per_phi), "psi_per_phi": float(ex.psi_per_phi),
            "response": {"cases": {n: {"name": n, "curve": np.asarray(c.curve, float),
                                       "moments_nm": np.asarray(c.moments_nm, float),
                                       "rotations_rad": np.asarray(c.rotations_rad, float),
                                       "converged": bool(c.converged)} for n, c in resp.cases.items()},
                         "mass_kg": float(resp.mass_kg), "inertia_kg_m2": np.asarray(resp.inertia_kg_m2, float),
                         "length_m": float(d.length_m)},
            "mesh": mesh, "steps": int(steps)}


# ----------------------------------------------------------------------------- animation

@dataclass(frozen=True)
class Animation:
    """A DSNM run prepared for playback (body frame, m; times s).

    t_s (F,): output times at a fixed step dt_s. pos_m (F, L, 3), wxyz (F, L, 4):
    pose of each drawn link (rod from link_segments_m[k][0] to [1] in that link's
    frame). phase (F,): "A".."D" (the last phase mark passed; SPEC §1).
    cycle_index (F,): cycle number from 0. loop_start/loop_end: frame range of
    the last (steady) cycle. cycle_frac (P,) with angle_series / tip_series
    {label: (P,)} over that cycle for the plots (deg, % of R).
    """

    t_s: np.ndarray
    dt_s: float
    pos_m: np.ndarray
    wxyz: np.ndarray
    link_segments_m: np.ndarray
    link_colors: tuple
    phase: np.ndarray
    cycle_index: np.ndarray
    loop_start: int
    loop_end: int
    cycle_frac: np.ndarray
    angle_series: dict
    tip_series: dict
    label_pos_m: tuple
    cj_marks: tuple = ()


OBJECTIVE_LABELS = {
    "phi_tip_deg": ("f1", "mean \\|φtip − φroot\\|", "°"),
    "theta_tip_deg": ("f2", "mean \\|θtip − θroot\\|", "°"),
    "x_tip_us_pct": ("f3", "mean \\|xtip − xroot\\|, MDS→UDT", "% R"),
    "x_tip_ds_pct": ("f4", "max (xtip − xroot), UDT→MDS", "% R"),
}


def objectives_markdown(summary: dict, anim: Optional[Animation] = None) -> str:
    """The objectives table (eq. 4.5) of a run summary, as markdown."""
    obj = summary.get("objectives", {})
    rows = ["| | objective | value |", "|---|---|---|"]
    for key, (f, what, unit) in OBJECTIVE_LABELS.items():
        if key in obj and obj[key] is not None:
            rows.append(f"| {f} | {what} | {obj[key]:.3f} {unit} |")
    extra = []
    if "cycles_run" in summary:
        extra.append(f"{summary['cycles_run']} cycles run")
    if "steady" in summary:
        extra.append("steady" if summary["steady"] else "**not steady yet**")
    return "\n".join(rows) + ("\n\n" + ", ".join(extra) if extra else "")


_LINK_COLORS = {"les": ((35, 35, 35), (110, 110, 110)), "ds": ((60, 90, 160), (120, 150, 210))}


def animation_from_trajectory(traj) -> Animation:
    """Prepare a ``solvers.dsnm.Trajectory`` for playback (pure data reshaping, no physics)."""
    t = np.asarray(traj.t_s, dtype=float)
    nl = int(traj.r_m.shape[1])                                 # moving links (n_links also counts the body)
    p = np.asarray(traj.p, dtype=float)
    wxyz = p / np.linalg.norm(p, axis=-1, keepdims=True)        # Euler parameters e0..e3 = w, x, y, z
    seg = np.zeros((nl, 2, 3))
    colors = []
    for k in range(nl):
        cm = float(traj.link_cm_station_m[k])
        seg[k, 0, 1] = float(traj.link_s0_m[k]) - cm               # link frame: y along the spar
        seg[k, 1, 1] = float(traj.link_s1_m[k]) - cm
        spar = str(traj.link_spar[k])
        colors.append(_LINK_COLORS.get(spar, _LINK_COLORS["les"])[k % 2])
    T = 1.0 / float(traj.frequency_hz)
    cyc = np.clip(np.floor((t - t[0]) / T + 1e-9).astype(int), 0, len(traj.phase_times_s) - 1)
    phase = np.empty(len(t), dtype="<U1")
    for i, (ti, k) in enumerate(zip(t, cyc)):
        marks = traj.phase_times_s[k]
        j = int(np.searchsorted(marks, ti + 1e-12, side="right")) - 1
        phase[i] = "ABCD"[max(0, j)]
    sl = traj.cycle_slice(-1)
    idx = np.arange(len(t))[sl]
    lo, hi = int(idx[0]), int(idx[-1])
    frac = (t[lo:hi + 1] - t[lo]) / T
    angles: dict = {}
    kinds = list(traj.spring_kinds)
    for j, name in enumerate(traj.spring_names):
        if kinds[j] == "cj":
            for a, sym in enumerate("φθψ"):
                angles[f"{name} {sym}"] = np.degrees(traj.q_rad[lo:hi + 1, j, a])
    ang, x = traj.tip_relative()
    if not angles:
        for a, sym in enumerate("φθψ"):
            angles[f"tip−root {sym}"] = np.degrees(ang[lo:hi + 1, a])
    R = float(traj.half_span_m)
    tipz = traj.r_m[lo:hi + 1, traj.tip_link, 2]
    tips = {"x tip−root": 100.0 * x[lo:hi + 1] / R, "z tip (about its mean)": 100.0 * (tipz - tipz.mean()) / R}
    # CJ markers: spring j of a spar joins that spar's links j and j+1 (springs listed spar by spar,
    # in link order); the marker rides on the outer link at its inboard end.
    cj_marks = []
    spars = list(dict.fromkeys(str(x) for x in traj.link_spar))
    j = 0
    for sp in spars:
        links = [k for k in range(nl) if str(traj.link_spar[k]) == sp]
        for a in range(len(links) - 1):
            if j < len(kinds) and kinds[j] == "cj":
                outer = links[a + 1]
                cj_marks.append((outer, (0.0, float(traj.link_s0_m[outer] - traj.link_cm_station_m[outer]), 0.0)))
            j += 1
    top = traj.r_m[0, traj.tip_link]
    return Animation(t_s=t, dt_s=float(t[1] - t[0]), pos_m=np.asarray(traj.r_m, dtype=float), wxyz=wxyz,
                     link_segments_m=seg, link_colors=tuple(colors), phase=phase, cycle_index=cyc,
                     loop_start=lo, loop_end=hi, cycle_frac=frac, angle_series=angles, tip_series=tips,
                     label_pos_m=(float(top[0]), float(top[1]) * 0.6, -0.12), cj_marks=tuple(cj_marks))


def load_animation(npz_path: str | Path) -> Animation:
    """Read a saved DSNM trajectory (npz, no pickle) and prepare it for playback."""
    dsnm = dsnm_module()
    if dsnm is None:
        raise ValueError("the DSNM solver (solvers.dsnm) is not available to read the saved run")
    return animation_from_trajectory(dsnm.Trajectory.load_npz(npz_path))


# ----------------------------------------------------------------------------- studies (issue 10)

def optimize_module():
    return _module("solvers.optimize")


def study_files(folder: str | Path) -> tuple[str, ...]:
    """Study file names (``*.study.json``) in ``folder``, sorted."""
    return tuple(sorted(p.name for p in Path(folder).glob("*.study.json") if p.is_file()))


def study_doc_with(doc: dict, *, population: int | None = None, generations: int | None = None,
                   archive: str | None = None, family: str | None = None, variables: list | None = None,
                   objectives: list | None = None, name: str | None = None) -> dict:
    """A study file dict with the GUI's edits applied, validated by ``solvers.optimize.parse_study``
    (raises ValueError naming the field)."""
    d = json_copy(doc)
    if name is not None:
        d["name"] = name
    if family is not None:
        d["family"] = family
    if variables is not None:
        d["variables"] = variables
    if objectives is not None:
        d["objectives"] = objectives
    if population is not None or generations is not None:
        b = dict(d.get("budget", {}))
        if population is not None:
            b["population"] = int(population)
        if generations is not None:
            b["generations"] = int(generations)
        d["budget"] = b
    if archive is not None:
        d["archive"] = archive
    optimize_module().parse_study(d, where="study (from the GUI)")
    return d


_TERM = None


def parse_linear_constraints(text: str) -> list:
    """Linear constraints typed one per line as ``-1 rc_mm + 0.5*rt_mm <= -1`` → the study
    file's ``constraints.linear`` list ({coefficients: {var: c}, upper}). Raises ValueError
    naming the line."""
    import re
    global _TERM
    if _TERM is None:
        _TERM = re.compile(r"([+-]?)((?:\d+\.?\d*|\.\d+)(?:[eE][+-]?\d+)?)?\*?([A-Za-z_]\w*)")
    out = []
    for k, line in enumerate((text or "").splitlines(), 1):
        s = line.replace(" ", "").replace("\u2212", "-").replace("≤", "<=")
        if not s:
            continue
        if s.count("<=") != 1:
            raise ValueError(f"linear constraint line {k} = {line.strip()!r}: write it as  a*x + b*y <= c")
        lhs, rhs = s.split("<=")
        try:
            upper = float(rhs)
        except ValueError:
            raise ValueError(f"linear constraint line {k}: right-hand side {rhs!r} is not a number") from None
        pos, coef = 0, {}
        for m in _TERM.finditer(lhs):
            if m.start() != pos or (pos > 0 and not m.group(1)):
                break
            c = float(m.group(2)) if m.group(2) else 1.0
            coef[m.group(3)] = coef.get(m.group(3), 0.0) + (-c if m.group(1) == "-" else c)
            pos = m.end()
        if pos != len(lhs) or not coef:
            raise ValueError(f"linear constraint line {k} = {line.strip()!r}: the left side must be terms like "
                             f"-1*rc_mm + 0.5*rt_mm")
        out.append({"coefficients": coef, "upper": upper})
    return out


def linear_constraints_text(linear: list) -> str:
    """Inverse of :func:`parse_linear_constraints` (exact: floats by repr)."""
    rows = []
    for c in linear or []:
        terms = " + ".join(f"{float(v)!r}*{k}" for k, v in c["coefficients"].items()).replace("+ -", "- ")
        rows.append(f"{terms} <= {float(c['upper'])!r}")
    return "\n".join(rows)


def study_doc_from_form(form: dict, template: Optional[dict] = None) -> dict:
    """The study file dict of the Study tab's builder, validated by ``solvers.optimize.parse_study``.

    form: name, family, family_params (dict), variables [(name, lower, upper)], objectives
    [{output, scaling, duality, cutoff (None: ∞), weight}], penalties [{output, scaling,
    cutoff}], nonlinear [family constraint names], linear (text, :func:`parse_linear_constraints`),
    population, generations, max_evaluations (None), seed, stall_generations, spread_tolerance
    (None: no convergence rule), archive (None: NAME.archive.jsonl). Fields the builder does not
    show (description, operators, surrogate, duplicate_tolerance) come from ``template``.
    """
    t = dict(template or {})
    name = str(form["name"]).strip()
    d: dict = {"schema": "study/1", "name": name}
    if t.get("description"):
        d["description"] = t["description"]
    d["family"] = form["family"]
    if form.get("family_params"):
        d["family_params"] = dict(form["family_params"])
    d["variables"] = [{"name": n, "lower": float(lo), "upper": float(hi)} for n, lo, hi in form["variables"]]
    d["objectives"] = [dict(o) for o in form["objectives"]]
    if form.get("penalties"):
        d["penalties"] = [dict(p) for p in form["penalties"]]
    cons = {}
    lin = parse_linear_constraints(form.get("linear", ""))
    if lin:
        cons["linear"] = lin
    if form.get("nonlinear"):
        cons["nonlinear"] = list(form["nonlinear"])
    if cons:
        d["constraints"] = cons
    b = {"population": int(form["population"]), "generations": int(form["generations"])}
    if form.get("max_evaluations") is not None:
        b["max_evaluations"] = int(form["max_evaluations"])
    d["budget"] = b
    d["convergence"] = (None if form.get("spread_tolerance") is None else
                        {"stall_generations": int(form["stall_generations"]),
                         "spread_tolerance": float(form["spread_tolerance"])})
    for k in ("duplicate_tolerance", "operators", "surrogate"):
        if k in t:
            d[k] = json_copy(t[k])
    d["seed"] = int(form["seed"])
    d["archive"] = form.get("archive") or f"{name or 'study'}.archive.jsonl"
    optimize_module().parse_study(d, where="study (built in the GUI)")
    return d


def study_template(folder: str | Path, family: str, current: Optional[dict] = None) -> Optional[dict]:
    """A study to pre-fill the builder for ``family``: the current study if it is of that
    family, else the first study file of that family in ``folder``, else None."""
    if current is not None and current.get("family") == family:
        return current
    from solvers.io import read_json
    for n in study_files(folder):
        try:
            doc = read_json(Path(folder) / n)
        except (ValueError, OSError):
            continue
        if isinstance(doc, dict) and doc.get("family") == family:
            return doc
    return None


def json_copy(obj: Any) -> Any:
    import json
    return json.loads(json.dumps(obj))


def run_study_job(study_path: str, resume: bool, workers: int | None, dask: str | None, *,
                  progress: Progress | None = None) -> dict:
    """Job: run (or resume) a study file; returns ``StudyResult.to_dict()``.

    Killing the job's process is the pause: the archive and checkpoint written per
    generation stay, and ``resume=True`` continues from them (solvers.optimize).
    """
    report(progress, 0.0, "resuming the study" if resume else "starting the study")
    res = optimize_module().run_study_file(study_path, resume=resume, workers=workers, dask=dask,
                                           progress=progress)
    return res.to_dict()


@dataclass(frozen=True)
class StudyState:
    """What the Study panel shows of an archive (read from disk; any process may be writing it).

    generation: highest generation with a record (−1: none); evaluations: model calls
    (ok + failed); cache_hits: duplicate records (reused, not evaluated); infeasible;
    failed; spread: last front-spread Δ of the checkpoint (eq. B.1; None before two
    generations); hypervolume of the unpenalised non-dominated F (composed objectives)
    against ``ref_point`` (None: fewer than one such point); records: the intact records.
    """

    generation: int
    evaluations: int
    cache_hits: int
    infeasible: int
    failed: int
    spread: Optional[float]
    stop_reason: Optional[str]
    hypervolume: Optional[float]
    ref_point: Optional[tuple]
    records: tuple
    problems: str = ""


def read_study_state(archive_path: str | Path, ref_point: Optional[tuple] = None) -> StudyState:
    """Read an archive (+ its checkpoint) into a :class:`StudyState`.

    ``ref_point``: hypervolume reference in F space; None → 1.1 × the per-objective
    maximum of the unpenalised F seen so far (decision: the nadir grows with the study,
    so compare hypervolumes only at a fixed ref_point, which the panel keeps once set).
    """
    from solvers.io import read_json
    from solvers.optimize.archive import read_archive
    p = Path(archive_path)
    if not p.exists():
        return StudyState(-1, 0, 0, 0, 0, None, None, None, ref_point, ())
    c = read_archive(p)
    recs = c.records
    st = {s: 0 for s in ("ok", "failed", "duplicate", "infeasible")}
    for r in recs:
        st[r["status"]] = st.get(r["status"], 0) + 1
    gen = max((int(r["gen"]) for r in recs), default=-1)
    spread = stop = None
    cp = p.with_name(p.name + ".checkpoint.json")
    if cp.exists():
        try:
            ck = read_json(cp)
            hist = ck.get("spread_history") or []
            spread = float(hist[-1]) if hist else None
            stop = ck.get("stop_reason")
        except (ValueError, OSError):
            pass
    F = np.array([r["F"] for r in recs if r["status"] == "ok" and r.get("F") is not None
                  and (r.get("penalty") or 0.0) <= 0.0], dtype=float)
    hv = None
    if len(F):
        from solvers.insight import nondominated_mask
        if ref_point is None:
            hi = F.max(axis=0)
            ref_point = tuple(float(v + 0.1 * abs(v) + 1e-12) for v in hi)
        P = F[nondominated_mask(F)]
        P = P[np.all(P < np.asarray(ref_point), axis=1)]
        if len(P):
            from pymoo.indicators.hv import HV
            hv = float(HV(ref_point=np.asarray(ref_point, float))(P))
        else:
            hv = 0.0
    return StudyState(gen, st["ok"] + st["failed"], st["duplicate"], st["infeasible"], st["failed"], spread, stop,
                      hv, ref_point, tuple(recs), c.message())


def apof_records(records, spec) -> list:
    """The aggregated Pareto-optimal front (solvers.insight.apof) of a study's records."""
    from solvers.insight import apof
    xl = np.array([v.lower for v in spec.variables])
    xu = np.array([v.upper for v in spec.variables])
    return list(apof(list(records), spec.duplicate_tolerance, xl, xu))


def study_design_kind(family: str) -> str:
    """"ccm" (a CCM design: its solid can be shown), "dsnm" (a wing: its kinematics animate) or "other"."""
    if family.startswith("dsnm"):
        return "dsnm"
    if family.startswith(("btscm", "fscm")):
        return "ccm"
    return "other"


def ccm_design_of_record(family: str, params: dict, inputs: dict) -> dict:
    """The CCMDesign dict of a CCM-study record (inputs in deg/mm; gap/clearance from the
    inputs, else the family parameters, else the default design's)."""
    kind = "fscm" if family.startswith("fscm") else "btscm"
    base_kind, base = design_to_ui(default_design_dict())
    v = dict(base)
    for k in ("phi_c_deg", "phi_j_deg", "theta_a_deg", "rc_mm", "rt_mm", "gap_mm", "clearance_mm"):
        if k in inputs:
            v[k] = float(inputs[k])
        elif k in params:
            v[k] = float(params[k])
    if "gap_mm" in inputs or "gap_mm" in params:
        v.setdefault("clearance_mm", v["gap_mm"])
    return design_from_ui(kind, v).to_dict()


def dsnm_layout_of_record(params: dict, inputs: dict) -> dict:
    """The WingLayout dict of a DSNM-study record (solvers.optimize.dsnm_family.layout_for)."""
    from solvers.optimize.dsnm_family import layout_for
    return layout_for(inputs, params).to_dict()


# ----------------------------------------------------------------------------- recordings (issue 10)

def kinematics_module():
    return _module("solvers.kinematics")


def recording_files(folder: str | Path) -> tuple[str, ...]:
    """Recording files (.c3d, .csv) in ``folder``, sorted."""
    return tuple(sorted(p.name for p in Path(folder).iterdir() if p.is_file() and p.suffix.lower() in (".c3d", ".csv")))


def rig_files(folder: str | Path) -> tuple[str, ...]:
    """JSON files in ``folder`` whose schema is rig/1 (read as JSON only, never executed)."""
    import json
    out = []
    for p in sorted(Path(folder).glob("*.json")):
        try:
            if p.stat().st_size < 2_000_000 and json.loads(p.read_text()).get("schema") == "rig/1":
                out.append(p.name)
        except (ValueError, OSError, AttributeError):
            continue
    return tuple(out)


@dataclass(frozen=True)
class RecordingView:
    """A loaded recording for display: times (s), labels, positions (F, M, 3) m (rig frame),
    marker distances along the spar (m) and the cycle facts of its rig."""

    times_s: np.ndarray
    labels: tuple
    positions_m: np.ndarray
    frequency_hz: float
    cycles: int
    noise_floor_pct: float
    rig_kind: str


def load_recording_view(recording: str | Path, rig: str | Path) -> RecordingView:
    """Read a recording (.c3d/.csv) and rig (rig/1) with solvers.kinematics and average its cycles."""
    k = kinematics_module()
    if k is None:
        raise ValueError("the recordings module (solvers.kinematics) is not available in this build")
    rg = k.read_rig(rig)
    rec = k.read_recording(recording)
    ca = k.cycle_average_for_rig(rec, rg)
    return RecordingView(np.asarray(rec.times_s, float), tuple(rec.labels), np.asarray(rec.positions_m, float),
                         float(ca.frequency_hz), int(len(ca.periods_s)), float(getattr(ca, "noise_floor_pct", np.nan)),
                         str(rg.kind))


def run_fit_job(recording: str, rig: str, pop: int, generations: int, polish: int, max_cycles: int, *,
                progress: Progress | None = None) -> dict:
    """Job: calibrate the DSNM to the recording (exactly the ``workbench fit`` command's path)."""
    import argparse
    from workbench.commands import fit
    report(progress, 0.0, "reading the recording and averaging its cycles")
    args = argparse.Namespace(recording=recording, rig=rig, params=None, pop=int(pop), generations=int(generations),
                              polish=int(polish), seed=0, rigid=False, max_cycles=int(max_cycles),
                              no_driver_correction=False, report=None)
    out, rep, ca = fit.fit_recording(args, progress)
    out["overlay"] = fit_overlay(rep, ca)
    return out


def fit_overlay(rep, ca) -> dict:
    """Plot data of a ``solvers.calibrate.FitReport`` on its CycleAverage ``ca`` (no computation
    beyond selecting): tau (K,), labels (M,), recorded_m / model_m (K, M, 3) [m] relative to the
    root marker (as eq. 3.34 compares them), phase (K,) the segment 'A-B'…'D-A' of each τ
    (``ca.phase_of``), phase_tau {A..D: τ}, and the report's per-phase / per-marker RMSE [%]."""
    ov = rep.overlay
    tau = np.asarray(ov["tau"], float)
    return {"tau": tau, "labels": list(ov["labels"]), "recorded_m": np.asarray(ov["recorded_m"], float),
            "model_m": np.asarray(ov["model_m"], float), "phase": [str(p) for p in ca.phase_of(tau)],
            "phase_tau": {k: float(v) for k, v in dict(ov["phase_tau"]).items()},
            "rmse_pct_per_phase": {k: float(v) for k, v in rep.rmse_pct_per_phase.items()},
            "rmse_pct_per_marker": {k: float(v) for k, v in rep.rmse_pct_per_marker.items()}}


def diagnosis_candidates(text: str) -> Optional[list]:
    """The candidate effects typed in the GUI (comma-separated names of
    ``solvers.discrepancy.effects.REGISTRY``; empty → None, all). Raises ValueError naming the
    unknown name and the allowed ones."""
    names = [t.strip() for t in (text or "").split(",") if t.strip()]
    if not names:
        return None
    from solvers.discrepancy.effects import REGISTRY
    bad = [n for n in names if n not in REGISTRY]
    if bad:
        raise ValueError(f"candidate effects = {bad[0]!r} is not a known effect; allowed: {', '.join(REGISTRY)}")
    return names


def run_diagnosis_job(recording: str, rig: str, candidates: Optional[list] = None, *,
                      progress: Progress | None = None) -> dict:
    """Job: diagnose the recording (solvers.discrepancy.diagnose); returns to_dict(), the note and
    the overlay arrays (recorded mean and the model without / with the found effects)."""
    from solvers.discrepancy import diagnose
    k = kinematics_module()
    report(progress, 0.0, "reading the recording")
    d = diagnose(k.read_recording(recording), k.read_rig(rig), candidates=candidates, progress=progress)
    out = d.to_dict()
    out["note"] = d.note()
    out["overlay"] = {key: (np.asarray(v) if isinstance(v, np.ndarray) else v) for key, v in d.overlay.items()}
    return out


# ----------------------------------------------------------------------------- insight (issue 10)

def forests_job(records: list, objectives: list, n_trees: int = 100, *, progress: Progress | None = None) -> dict:
    """Job: random-forest importance and out-of-bag error per objective (solvers.insight.forests)."""
    from solvers.insight import forests
    report(progress, 0.0, f"growing forests on {len(records)} designs")
    rep = forests(records, objectives, n_trees=int(n_trees))
    return {"variables": list(rep.variables), "objectives": list(rep.objectives), "n_trees": list(rep.n_trees),
            "oob_error": {k: list(v) for k, v in rep.oob_error.items()},
            "importance": {k: dict(v) for k, v in rep.importance.items()}}


def _family_outputs(family: str, params: dict, inputs: dict) -> dict:
    res = optimize_module().evaluate_design(family, params, inputs)
    if res["status"] != "ok":
        raise ValueError(f"the model failed at {inputs}: {res['error']}")
    return res["outputs"]


def sensitivity_steps(inputs: dict, bounds: dict, delta: float) -> dict:
    """Step Δx per variable for eq. 6.1: δ·x (backward) when x ≠ 0 and x − δ·x stays within
    the variable's bounds; otherwise δ·(upper − lower), taken backward if that stays in
    bounds and forward (negative step) if not — a design on a bound (x = 0 often) still
    gets a derivative from inside the design space. Returns {variable: Δx}."""
    out = {}
    for k, v in inputs.items():
        lo, hi = bounds[k]
        dx = delta * v
        if dx == 0 or not (lo <= v - dx <= hi):
            dx = delta * (hi - lo)
            if not (lo <= v - dx <= hi):
                dx = -dx
        out[k] = float(dx)
    return out


def sensitivity_job(family: str, params: dict, inputs: dict, delta: float = 0.05, bounds: Optional[dict] = None, *,
                    progress: Progress | None = None) -> dict:
    """Job: backward-difference sensitivity (eq. 6.1) of every output around ``inputs``
    (solvers.insight.sensitivity; one model run per variable plus one); steps from
    :func:`sensitivity_steps` when ``bounds`` {name: (lo, hi)} are given."""
    from solvers.insight import sensitivity
    n = len(inputs) + 1
    calls = [0]

    def model(x):
        report(progress, calls[0] / n, f"model run {calls[0] + 1} of {n}")
        calls[0] += 1
        return _family_outputs(family, params, x)

    absolute = sensitivity_steps(inputs, bounds, float(delta)) if bounds is not None else None
    return sensitivity(model, dict(inputs), delta=float(delta), absolute=absolute)
