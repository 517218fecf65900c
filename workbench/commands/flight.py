"""``workbench flight RECORDING [RECORDING ...] --rig RIG.json`` — free-flight analysis (SPEC §7, §9).

Calls :func:`solvers.kinematics.flight.flight_report` (the app's Recordings tab calls the same
function): the tether test's free-flight windows (eq. 5.12), per-cycle body attitude (φ, θ, ψ) and CM
path, flapping frequency, advance ratios (eq. 5.20–5.21), C3 + C4 per cycle and per wing marker
(eq. 5.25–5.26) with 95 % intervals and the worst-case bounds of eq. 5.22 / 5.24, a summary per
configuration; with several recordings, the differences against the first with Welch 95 % intervals.
JSON: {"recordings": [{name, windows, cycles, frequency_hz, summary, uncertainty_worst_case, warnings,
...}], "comparison": null | {"configurations", "comparisons": [{reference, configuration, differences}]}}.
"""
from __future__ import annotations

import argparse
from pathlib import Path


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("recordings", nargs="+", metavar="RECORDING",
                   help="free-flight recording(s) (.c3d, Nexus .csv or long .csv); several = configurations")
    p.add_argument("--rig", action="append", required=True,
                   help="rig description (JSON, rig/1, kind free_flight); once for all or once per recording")
    p.add_argument("--names", default=None, help="comma-separated configuration names (default: file stems)")
    p.add_argument("--replicates", type=int, default=30,
                   help="bootstrap replicates for the 95 %% intervals (default 30; 0 = none)")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--marker-accuracy-mm", type=float, default=None,
                   help="marker noise per axis [mm] (default: from the body markers' rigid-fit residual)")
    p.add_argument("--series", action="store_true", help="include the per-frame series in the JSON")
    p.add_argument("--report", default=None, help="also write the JSON to this file")


def run(args: argparse.Namespace, progress) -> dict:
    from solvers.io import atomic_write_json
    from solvers.kinematics import read_recording, read_rig
    from solvers.kinematics.flight import flight_report

    rigs = [read_rig(r) for r in args.rig]
    for path, rig in zip(args.rig, rigs):
        if rig.kind != "free_flight":
            raise ValueError(f"rig {Path(path).name!r}: kind = {rig.kind!r}; `workbench flight` needs kind "
                             "'free_flight' (benchtop recordings go to `workbench fit`)")
    recs = []
    for p in args.recordings:
        if not Path(p).is_file():
            raise ValueError(f"RECORDING {p!r}: no such file")
        recs.append(read_recording(p))
    names = [s.strip() for s in args.names.split(",")] if args.names else [Path(p).stem for p in args.recordings]
    if args.replicates < 0:
        raise ValueError(f"--replicates = {args.replicates}; expected an integer ≥ 0")
    eps = None
    if args.marker_accuracy_mm is not None:
        if not args.marker_accuracy_mm >= 0:
            raise ValueError(f"--marker-accuracy-mm = {args.marker_accuracy_mm}; expected a number ≥ 0 (mm)")
        eps = args.marker_accuracy_mm * 1e-3
    _, rep = flight_report(recs, rigs, names, series=args.series, replicates=args.replicates, seed=args.seed,
                           marker_accuracy_m=eps, progress=progress)
    if args.report:
        atomic_write_json(args.report, rep)
    return rep
