"""``workbench fit RECORDING --rig RIG.json`` — calibrate the DSNM to a recording (SPEC §9).

Reads the recording (.c3d / .csv) and the rig (schema rig/1) and calls
:func:`solvers.identify.fit` (the app calls the same function): the cycles
averaged, the DSNM built from the rig and driven by the recording's own driver,
the chosen parameters (default: Es, beta_s without a CCM; ks, ka, phi_sc, beta_c
with one) tuned by GA + local polish on eq. 3.34, the driver re-corrected at the
tuned parameters.
JSON: rmse_pct_before, rmse_pct_after, params, driver_rmse_deg, cycles (+ details).
"""
from __future__ import annotations

import argparse
from pathlib import Path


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
    """The command's JSON (:meth:`solvers.identify.Fit.summary`)."""
    from solvers.identify import fit
    from solvers.io import atomic_write_json
    from solvers.kinematics import read_recording, read_rig

    rig = read_rig(args.rig)
    if rig.kind != "benchtop":         # before reading the recording: name what is supported
        raise ValueError(f"rig kind = {rig.kind!r}: fit calibrates benchtop recordings; free-flight analysis "
                         "is `workbench flight RECORDING --rig RIG.json`")
    rec = read_recording(args.recording)
    names = None if not args.params else [s.strip() for s in args.params.split(",") if s.strip()]
    try:
        f = fit(rec, rig, params=names, pop=args.pop, generations=args.generations, polish=args.polish,
                seed=args.seed, rigid=args.rigid, max_cycles=args.max_cycles,
                driver_correction=not args.no_driver_correction, driver_rounds=args.driver_rounds,
                name=Path(args.recording).name, progress=progress)
    except ValueError as e:            # name the CLI option the way the user typed it
        msg = str(e)
        for opt in ("pop", "generations", "polish", "max_cycles", "driver_rounds"):
            if msg.startswith(opt + " "):
                msg = "--" + opt.replace("_", "-") + msg[len(opt):]
        raise ValueError(msg) from None
    out = f.summary()
    if args.report:
        atomic_write_json(args.report, out)
    return out
