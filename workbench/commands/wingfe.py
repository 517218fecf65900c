"""`workbench wingfe` — run the dynamic wing FE model (SPEC §9; dissertation Ch. 6).

    workbench wingfe (SESSION | --preset P) [--cycles N] [--refine K] [--ds collar|none] [--compare-dsnm] [--json]

SESSION is a session JSON whose "wing" key holds a WingLayout (schema wing/1).
Presets: the wing layout presets (solid, ga10-41, csa-40, …) and fscm474a (the
FSCM474A CJ at lL = 42 % in the LES, §6.4.2). A full wing runs with its diagonal spar and
LES–DS collar unless ``--ds none`` (the LES alone, as §6.4.2's FEA). JSON: objectives (as dsnm),
markers_rmse_vs_dsnm_pct (with --compare-dsnm), dof, cycles_run, steady,
eps_ss_mm, ccm_phi_range_deg, stats, seconds.
"""
from __future__ import annotations

import math
import time

from solvers.progress import Progress

PRESET_EXTRA = ("fscm474a",)


def add_arguments(p) -> None:
    src = p.add_mutually_exclusive_group(required=True)
    src.add_argument("session", nargs="?", help="session JSON file with a 'wing' layout")
    src.add_argument("--preset", help="wing layout preset (e.g. solid, csa-40, ga10-41, fscm474a)")
    p.add_argument("--cycles", type=int, default=6, help="flapping cycles to run (default 6)")
    p.add_argument("--refine", type=int, default=3, help="elements per 3R interval (default 3; 1 = the §6.3.1 mesh)")
    p.add_argument("--steps-per-cycle", type=int, default=100, help="largest time step = period / this")
    p.add_argument("--ds", choices=("collar", "none"), default="collar",
                   help="full wing: model the diagonal spar and its LES–DS collar (default) or the LES alone")
    p.add_argument("--compare-dsnm", action="store_true", help="also run the DSNM and report marker RMSE")


def layout_for(preset: str | None = None, session: str | None = None):
    """The WingLayout named by a preset or held by a session file."""
    from geometry.wing import WingLayout, layout_preset
    if session:
        from solvers.io import read_json
        data = read_json(session)
        if not isinstance(data, dict) or "wing" not in data:
            raise ValueError(f"session {session!r} has no 'wing' layout")
        return WingLayout.from_dict(data["wing"])
    key = str(preset).lower()
    if key == "fscm474a":
        from solvers.wingfe.sensitivity import fscm_maker
        from dataclasses import replace
        return replace(fscm_maker()({"ll_pct": 42.0}), name="fscm474a")
    return layout_preset(key)


def run(args, progress: Progress) -> dict:
    from solvers.wingfe import WingFEOptions, compare_with_dsnm, simulate

    t0 = time.perf_counter()
    lay = layout_for(args.preset, args.session)
    opt = WingFEOptions(refine=args.refine, steps_per_cycle=args.steps_per_cycle, ds=getattr(args, "ds", "collar"))
    if int(args.cycles) != args.cycles or not 1 <= args.cycles <= 1000:
        raise ValueError(f"--cycles = {args.cycles} must be an integer in [1, 1000]")
    r = simulate(lay, cycles=args.cycles, options=opt, progress=progress)
    out = {
        "objectives": r.objectives, "dof": r.dof, "cycles_run": r.cycles_run, "steady": r.steady,
        "eps_ss_mm": [1e3 * e for e in r.eps_ss_m], "stats": r.stats, "layout": lay.name,
        "diagonal_spar": bool(r.model is not None and r.model.ds_nodes),
    }
    if r.joint_angles_rad.shape[1]:
        sl = r.cycle_slice(-1)
        out["ccm_phi_range_deg"] = {n: [math.degrees(float(r.joint_angles_rad[sl, j, 0].min())),
                                        math.degrees(float(r.joint_angles_rad[sl, j, 0].max()))]
                                    for j, n in enumerate(r.joint_names)}
    if args.compare_dsnm:
        c = compare_with_dsnm(lay, cycles=args.cycles, options=opt, fe_result=r)
        out["markers_rmse_vs_dsnm_pct"] = {"tip": c.tip_marker_rmse_pct, "all": c.markers_rmse_pct,
                                           "tip_label": c.tip_label}
        if c.note:
            out["markers_rmse_vs_dsnm_pct"]["note"] = c.note
        out["dsnm"] = {"objectives": c.objectives_dsnm, "seconds": c.seconds_dsnm,
                       "cj_bending_rmse_deg": c.cj_bending_rmse_deg}
    out["seconds"] = time.perf_counter() - t0
    return out
