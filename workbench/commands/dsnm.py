"""`workbench dsnm (SESSION | --preset P) [--cycles N] [--out FILE.npz]` (SPEC §9).

Runs the Dynamic Spar Numerical Model on a wing layout: a session JSON whose
"wing" key holds ``WingLayout.to_dict()``, or a layout preset. Without
``--cycles`` the steady-state rule of eq. 3.31 decides how many cycles to run.
"""
from __future__ import annotations

import argparse
from pathlib import Path

from geometry.wing import LAYOUT_PRESETS, WingLayout, layout_preset
from solvers.io import read_json

#: Reference-CCM names of SPEC §9 that need the FE → CJ chain first (not a wing layout).
_CCM_ONLY = ("btscm456a", "btscm354b", "fscm474a", "fscm145b")


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("session", nargs="?", help="session JSON with a 'wing' entry (WingLayout.to_dict())")
    p.add_argument("--preset", help=f"wing layout preset: {', '.join(LAYOUT_PRESETS)}")
    p.add_argument("--cycles", type=int, default=None, help="flapping cycles (default: steady-state rule)")
    p.add_argument("--out", help="write the trajectory to FILE.npz")
    p.add_argument("--rigid-spar", action="store_true", help="no 3R equivalent spar joints")
    p.add_argument("--max-cycles", type=int, default=41, help="cap for the steady-state rule (default 41)")
    p.add_argument("--wall-time", type=float, default=None, help="wall-time cap (s)")


def load_layout(args) -> WingLayout:
    if (args.session is None) == (args.preset is None):
        raise ValueError("dsnm: give exactly one of SESSION or --preset")
    if args.preset is not None:
        if args.preset.lower() in _CCM_ONLY:
            raise ValueError(f"--preset {args.preset!r} names a CCM design, not a wing layout; "
                             f"run `workbench cj` for its joint, or choose one of {list(LAYOUT_PRESETS)}")
        return layout_preset(args.preset)
    data = read_json(args.session)
    if not isinstance(data, dict) or "wing" not in data:
        raise ValueError(f"session {args.session!r} has no 'wing' entry (a WingLayout dict)")
    return WingLayout.from_dict(data["wing"])


def run(args, progress) -> dict:
    from solvers.dsnm import simulate

    layout = load_layout(args)
    if args.cycles is not None and not 1 <= args.cycles <= 10000:
        raise ValueError(f"--cycles = {args.cycles} must be in [1, 10000]")
    if args.out is not None and Path(args.out).suffix.lower() != ".npz":
        raise ValueError(f"--out {args.out!r} must end in .npz")
    if not 5 <= args.max_cycles <= 1001:
        raise ValueError(f"--max-cycles = {args.max_cycles} must be in [5, 1001]")
    tr = simulate(layout, cycles=args.cycles, spar_flex=not args.rigid_spar, max_cycles=args.max_cycles,
                  wall_time_s=args.wall_time, progress=progress)
    out = {
        "objectives": tr.objectives(), "links": tr.n_links, "dof": tr.dof, "cycles_run": tr.cycles_run,
        "steady": tr.steady, "max_constraint_error": tr.max_constraint_error,
        "eps_ss_mm": float(tr.eps_ss_m[-1] * 1e3) if len(tr.eps_ss_m) else None,
        "seconds": tr.seconds, "layout": layout.name or "session",
    }
    if args.out is not None:
        out["out"] = str(tr.save_npz(args.out))
    return out
