"""`workbench diagnose RECORDING --rig RIG.json` (SPEC §9): find the physics a calibrated model misses.

JSON: findings [{effect, evidence, where, params, rmse_pct_before, rmse_pct_after, delta_bic, ...}],
noise_floor_pct, unexplained, plus the engineer's note and detail (see solvers.identify.Diagnosis).
The computation is :func:`solvers.identify.diagnose`, which the app calls too.
"""
from __future__ import annotations

import argparse
from pathlib import Path

from solvers.progress import Progress

__all__ = ["add_arguments", "run", "smallest_effect_arg"]


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("recording", help="benchtop recording (.c3d, Nexus .csv or long .csv)")
    parser.add_argument("--rig", required=True, help="rig description (JSON, schema rig/1)")
    parser.add_argument("--candidates", default=None,
                        help="comma-separated effect names to consider (default: every candidate of the rig's model)")
    parser.add_argument("--overlay", action="store_true", help="include overlay arrays (τ, recorded mean, models)")
    parser.add_argument("--no-structural", action="store_true",
                        help="only the named effects (no candidates generated from the model's structure)")
    parser.add_argument("--cpu-budget", type=float, default=None, metavar="SECONDS",
                        help="cost bound of the search in CPU seconds: when spent, it stops with the effects "
                             "accepted so far and says so (default: none; every DSNM run has its own cap)")
    parser.add_argument("--smallest-effect", default=None, metavar="FRACTION|off",
                        help="smallest effect of interest: an effect that pays is reported only if switching it off "
                             "changes the prediction by at least FRACTION of the single-sample scatter in some "
                             "marker/axis/twentieth of the cycle (default 0.1; 'off': statistics alone, no "
                             "tolerances either)")
    parser.add_argument("--tolerance", action="append", default=[], metavar="PARAM=VALUE",
                        help="a declared tolerance of an effect parameter in SI units (repeatable), e.g. "
                             "camera_yaw_rad=0.0017; the declared ones (camera alignment 0.05°) hold otherwise")


def smallest_effect_arg(fraction: str | None, tolerances: list[str]):
    """``--smallest-effect`` / ``--tolerance`` → the ``smallest_effect`` of :func:`solvers.identify.diagnose`
    (checked there: ValueError naming the field, the value and what is allowed)."""
    from solvers.identify import SmallestEffect

    if fraction is not None and fraction.strip().lower() == "off":
        if tolerances:
            raise ValueError("--tolerance with --smallest-effect off: the rule is off; drop one of them")
        return None
    if fraction is None:
        f = SmallestEffect().noise_fraction
    else:
        try:
            f = float(fraction)
        except ValueError:
            raise ValueError(f"--smallest-effect {fraction!r}: allowed a number in [0, 10] or 'off'") from None
    tol = {}
    for t in tolerances:
        name, sep, val = t.partition("=")
        try:
            tol[name.strip()] = float(val)
        except ValueError:
            sep = ""
        if not sep or not name.strip():
            raise ValueError(f"--tolerance {t!r}: allowed PARAM=VALUE (a parameter name and a number in SI units)")
    return SmallestEffect(noise_fraction=f, tolerances=tol)


def run(args: argparse.Namespace, progress: Progress | None = None) -> dict:
    from solvers.identify import diagnose
    from solvers.kinematics import read_recording, read_rig

    rec_path = Path(args.recording)
    if not rec_path.is_file():
        raise ValueError(f"RECORDING {str(rec_path)!r} is not a file")
    rig_path = Path(args.rig)
    if not rig_path.is_file():
        raise ValueError(f"--rig {str(rig_path)!r} is not a file")
    rig = read_rig(rig_path)
    rec = read_recording(rec_path)
    cands = None
    if args.candidates:
        cands = [c.strip() for c in args.candidates.split(",") if c.strip()]   # checked against the model's
    budget = getattr(args, "cpu_budget", None)
    if budget is not None and not (budget > 0 and budget < float("inf")):
        raise ValueError(f"--cpu-budget {budget!r}: must be a finite number of CPU seconds > 0")
    d = diagnose(rec, rig, candidates=cands, structural=not getattr(args, "no_structural", False), progress=progress,
                 cpu_budget_s=budget, smallest_effect=smallest_effect_arg(getattr(args, "smallest_effect", None),
                                                                          getattr(args, "tolerance", None) or []))
    out = d.to_dict()
    if args.overlay:
        out["overlay"] = {k: (v.tolist() if hasattr(v, "tolist") else v) for k, v in d.overlay.items()}
    return out
