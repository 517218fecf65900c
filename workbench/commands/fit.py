"""``workbench fit RECORDING --rig RIG.json`` — calibrate the DSNM to a recording (SPEC §9).

Reads the recording (.c3d / .csv) and the rig (schema rig/1), averages the
cycles, builds the DSNM from the rig driven by the recording's own driver, and
tunes the chosen parameters (default: Es, beta_s without a CCM; ks, ka, phi_sc,
beta_c with one) by GA + local polish, minimising eq. 3.34, with the driver
re-corrected at the tuned parameters (``solvers.calibrate.calibrate_dsnm``).
JSON: rmse_pct_before, rmse_pct_after, params, driver_rmse_deg, cycles (+ details).
"""
from __future__ import annotations

import argparse
import math
from pathlib import Path

from geometry.validate import check_range

_UNITS = {"Es": ("Pa", 1.0), "beta_s": ("s", 1.0), "ks": ("N·m/rad", 1.0), "ka": ("", 1.0),
          "phi_sc": ("deg", math.degrees(1.0)), "beta_c": ("s", 1.0)}


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("recording", help="recording file (.c3d, Nexus Trajectories .csv or long .csv)")
    p.add_argument("--rig", required=True, help="rig description (JSON, schema rig/1)")
    p.add_argument("--params", default=None,
                   help="comma-separated parameters to tune (Es,beta_s,ks,ka,phi_sc,beta_c); default by rig")
    p.add_argument("--pop", type=int, default=12, help="GA population size (default 12)")
    p.add_argument("--generations", type=int, default=6, help="GA generations (default 6)")
    p.add_argument("--polish", type=int, default=40, help="max model runs for the local polish (0 = none)")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--rigid", action="store_true", help="rigid spar (no 3R equivalent joints)")
    p.add_argument("--max-cycles", type=int, default=10,
                   help="max DSNM cycles per GA run to reach steady state (the polish runs up to max(this, 24))")
    p.add_argument("--no-driver-correction", action="store_true",
                   help="drive the model with the recorded driver as is (no spar-bending correction)")
    p.add_argument("--driver-rounds", type=int, default=1,
                   help="rounds of GA/polish, the driver re-corrected at the tuned parameters before each "
                        "further round (default 1: the polish corrects the driver at every point anyway)")
    p.add_argument("--report", default=None, help="also write the full FitReport summary to this JSON file")


def run(args: argparse.Namespace, progress) -> dict:
    """The command's JSON (FitReport.summary() plus display units, frequency and file name)."""
    return fit_recording(args, progress)[0]


def fit_recording(args: argparse.Namespace, progress) -> tuple:
    """Calibrate as the command does; returns (JSON dict, FitReport, CycleAverage) for callers that
    also plot the fit (the app's Recordings tab)."""
    from geometry.wing import layout_from_rig
    from solvers.calibrate import calibrate_dsnm, default_param_specs
    from solvers.io import atomic_write_json
    from solvers.kinematics import cycle_average_for_rig, read_recording, read_rig

    rig = read_rig(args.rig)
    if rig.kind != "benchtop":
        raise ValueError(f"rig kind = {rig.kind!r}: fit calibrates benchtop recordings; free-flight analysis "
                         "is in solvers.kinematics.freeflight")
    rec = read_recording(args.recording)
    check_range("--pop", args.pop, 4, 1000)
    check_range("--generations", args.generations, 1, 1000)
    check_range("--polish", args.polish, 0, 10000)
    check_range("--max-cycles", args.max_cycles, 3, 200)
    rounds = int(check_range("--driver-rounds", getattr(args, "driver_rounds", 1), 1, 10))  # callers may omit it
    ca = cycle_average_for_rig(rec, rig)
    names = None if not args.params else [s.strip() for s in args.params.split(",") if s.strip()]
    specs = default_param_specs(rig, names)
    layout = layout_from_rig(rig.to_dict())
    fixed = {}
    if rig.spar_beta_s is not None and "beta_s" not in [s.name for s in specs]:
        fixed["beta_s"] = rig.spar_beta_s          # the rig's spar damping, when it is not being tuned
    rep = calibrate_dsnm(layout, ca, specs, fixed=fixed, spar_flex=not args.rigid, max_cycles=args.max_cycles,
                         correct_driver=not args.no_driver_correction,
                         driver_rounds=rounds if args.polish > 0 else 1,
                         pop_size=args.pop, generations=args.generations, polish=args.polish > 0,
                         polish_evals=args.polish, seed=args.seed, progress=progress)
    out = rep.summary()
    out["params_display"] = {k: {"value": v * _UNITS.get(k, ("", 1.0))[1], "unit": _UNITS.get(k, ("", 1.0))[0]}
                             for k, v in rep.params.items()}
    out["frequency_hz"] = ca.frequency_hz
    out["recording"] = str(Path(args.recording).name)
    if args.report:
        atomic_write_json(args.report, out)
    return out, rep, ca
