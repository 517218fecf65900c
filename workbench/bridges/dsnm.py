"""Wing dynamics: the DSNM and wing-FE jobs, their objectives as markdown, and DSNM runs prepared for playback."""
from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any, Optional

import numpy as np

from solvers.progress import Progress, report

from .common import _as_dict, _module, dsnm_module
from .wing import layout_from_dict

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


@dataclass(frozen=True)
class Animation:
    """A DSNM run prepared for playback (body frame, m; times s).

    t_s (F,): output times at a fixed step dt_s. pos_m (F, L, 3), wxyz (F, L, 4):
    pose of each drawn link (rod from link_segments_m[k][0] to [1] in that link's
    frame). phase (F,): "A".."D" (the last phase mark passed; SPEC §1).
    cycle_index (F,): cycle number from 0. loop_start/loop_end: frame range of
    the last (steady) cycle. cycle_frac (P,) with angle_series / tip_series
    {label: (P,)} over that cycle for the plots (deg, % of R).
    cj_marks: (link, offset in its frame) of each CJ (the joint between a spar's links);
    cj_placements: the layout placement index of each mark (when the layout was given).
    link_spar (L,): "les"/"ds" per link. les_edge_m / ds_edge_m (F, N, 3): points on the LES
    (wing root → LES–DS interface) and the DS (root → interface) that bound the membrane, None
    without a DS; tip_m (F, 3) the LES tip (trails, follow-tip camera); cj_angle_deg (F, C)
    the bending angle φ of each CJ (its spring's first coordinate, eq. 3.25), degrees.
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
    link_spar: tuple = ()
    les_edge_m: Optional[np.ndarray] = None
    ds_edge_m: Optional[np.ndarray] = None
    tip_m: Optional[np.ndarray] = None
    cj_placements: tuple = ()
    cj_angle_deg: Optional[np.ndarray] = None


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
        n = summary["cycles_run"]
        extra.append(f"{n} cycle{'' if n == 1 else 's'} run")
    if "steady" in summary:
        extra.append("steady" if summary["steady"] else "**not steady yet**")
    return "\n".join(rows) + ("\n\n" + ", ".join(extra) if extra else "")


_LINK_COLORS = {"les": ((35, 35, 35), (110, 110, 110)), "ds": ((60, 90, 160), (120, 150, 210))}


#: points per spar edge of the membrane
MEMBRANE_POINTS = 14


def _cj_placement_order(layout) -> tuple:
    """Placement indices in the DSNM's spring order (spar by spar, along each spar)."""
    if layout is None:
        return ()
    idx = {id(p): k for k, p in enumerate(layout.placements)}
    return tuple(idx[id(iv[3])] for sp in ("les", "ds") for iv in layout.cj_intervals(sp))


def animation_from_trajectory(traj, layout=None) -> Animation:
    """Prepare a ``solvers.dsnm.Trajectory`` for playback (pure data reshaping, no physics).

    ``layout`` (the run's WingLayout) adds the membrane edges (LES and DS up to the LES–DS
    interface, ``Trajectory.markers``) and which placement each CJ mark is."""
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
    spar_of = [str(x) for x in traj.link_spar]
    les_s0 = min(float(traj.link_s0_m[k]) for k in range(nl) if spar_of[k] == "les")
    les_s1 = max(float(traj.link_s1_m[k]) for k in range(nl) if spar_of[k] == "les")
    tip = traj.markers([les_s1], "les")[:, 0]
    les_edge = ds_edge = None
    if layout is not None and layout.ds is not None and "ds" in spar_of:
        ds_s0 = min(float(traj.link_s0_m[k]) for k in range(nl) if spar_of[k] == "ds")
        ds_s1 = max(float(traj.link_s1_m[k]) for k in range(nl) if spar_of[k] == "ds")
        to_if = float(np.linalg.norm(layout.interface_point - layout.ds_root))
        les_edge = traj.markers(np.linspace(les_s0, min(layout.interface_station_m, les_s1), MEMBRANE_POINTS), "les")
        ds_edge = traj.markers(np.linspace(ds_s0, min(to_if, ds_s1), MEMBRANE_POINTS), "ds")
    order = _cj_placement_order(layout)
    cj_cols = [j for j, k in enumerate(kinds) if k == "cj"]
    cj_phi = np.degrees(np.asarray(traj.q_rad)[:, cj_cols, 0]) if cj_cols else np.zeros((len(t), 0))
    top = traj.r_m[0, traj.tip_link]
    return Animation(t_s=t, dt_s=float(t[1] - t[0]), pos_m=np.asarray(traj.r_m, dtype=float), wxyz=wxyz,
                     link_segments_m=seg, link_colors=tuple(colors), phase=phase, cycle_index=cyc,
                     loop_start=lo, loop_end=hi, cycle_frac=frac, angle_series=angles, tip_series=tips,
                     label_pos_m=(float(top[0]), float(top[1]) * 0.6, -0.12), cj_marks=tuple(cj_marks),
                     link_spar=tuple(spar_of), les_edge_m=les_edge, ds_edge_m=ds_edge, tip_m=tip,
                     cj_placements=order if len(order) == len(cj_marks) else (), cj_angle_deg=cj_phi)


def rest_animation(layout) -> Animation:
    """The layout at driver angle 0 as a one-frame :class:`Animation` (the Wing tab draws it the
    way a run is drawn): one link per spar in its own frame (y along the spar, origin at the
    spar root: wing root for the LES, DS root for the DS), CJ marks at their centre stations."""
    from workbench.views.meshes import quat_y_to
    links = [("les", layout.wing_root, (1.0, 0.0, 0.0, 0.0), layout.les_reach_m)]
    if layout.ds is not None:
        links.append(("ds", layout.ds_root, quat_y_to(layout.ds_direction), layout.ds_reach_m))
    seg = np.array([[(0.0, 0.0, 0.0), (0.0, reach, 0.0)] for _, _, _, reach in links])
    order = _cj_placement_order(layout)
    marks = []
    for k in order:
        p = layout.placements[k]
        marks.append((0 if p.spar == "les" else 1, (0.0, p.center_frac * layout.reach_m(p.spar), 0.0)))
    les_edge = ds_edge = None
    if layout.ds is not None:
        to_if = float(np.linalg.norm(layout.interface_point - layout.ds_root))
        les_edge = np.array([[layout.les_point(s) for s in np.linspace(0, layout.interface_station_m,
                                                                        MEMBRANE_POINTS)]])
        ds_edge = np.array([[layout.ds_point(s) for s in np.linspace(0, to_if, MEMBRANE_POINTS)]])
    tip = layout.les_point(layout.les_reach_m)
    return Animation(t_s=np.zeros(1), dt_s=1.0, pos_m=np.array([[l[1] for l in links]], float),
                     wxyz=np.array([[l[2] for l in links]], float), link_segments_m=seg,
                     link_colors=tuple(_LINK_COLORS[l[0]][0] for l in links), phase=np.array(["A"]),
                     cycle_index=np.zeros(1, int), loop_start=0, loop_end=0, cycle_frac=np.zeros(1),
                     angle_series={}, tip_series={}, label_pos_m=(0.0, 0.3, -0.12), cj_marks=tuple(marks),
                     link_spar=tuple(l[0] for l in links), les_edge_m=les_edge, ds_edge_m=ds_edge,
                     tip_m=tip[None], cj_placements=order, cj_angle_deg=np.zeros((1, len(marks))))


def load_animation(npz_path: str | Path, layout=None) -> Animation:
    """Read a saved DSNM trajectory (npz, no pickle) and prepare it for playback (``layout``:
    the run's WingLayout, for the membrane and the CJ placements)."""
    dsnm = dsnm_module()
    if dsnm is None:
        raise ValueError("the DSNM solver (solvers.dsnm) is not available to read the saved run")
    return animation_from_trajectory(dsnm.Trajectory.load_npz(npz_path), layout)
