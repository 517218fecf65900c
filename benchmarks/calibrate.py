"""Benchmark: five-parameter calibration on a 10-cycle benchtop recording (issue 7, "Speed").

    python benchmarks/calibrate.py [--pop 8] [--generations 3] [--polish 24] [--rounds 1]

A synthetic CSA-40 benchtop recording (DSNM with known Es, βs, ks, ka, φsc; 0.9 mm
noise, 400 Hz, dropouts, jitter) is calibrated over those five parameters by
``calibrate_dsnm`` (GA on loosely integrated DSNM runs, polish on tightly integrated
ones, each polish evaluation two DSNM runs: the driver corrected at its own parameters, then
the run; ``--rounds`` − 1 further polishes with the driver re-centred at the tuned parameters).
Prints the evaluations used (GA / polish / driver runs), wall and CPU time, the
mean time per evaluation, one plain DSNM run (default settings, same model) timed
in the same run, and their ratio — the calibration's overhead per model run
(cycle averaging, eq. 3.34, the optimiser) and the effect of the calibration
integration settings. Target: ≤ 10 min on 2 cores (the dissertation's MATLAB GA
ran for hours). Wall times on a loaded machine are inflated: the CPU time of
this (single-threaded) process is printed too.
"""
from __future__ import annotations

import argparse
import math
import os
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import numpy as np  # noqa: E402

from geometry.wing import layout_preset  # noqa: E402
from solvers.identify import Parameter, calibrate_dsnm  # noqa: E402
from solvers.identify.synthetic import default_driver, synthetic_benchtop  # noqa: E402
from solvers.dsnm import simulate  # noqa: E402
from solvers.kinematics.cycles import cycle_average  # noqa: E402


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--pop", type=int, default=8)
    ap.add_argument("--generations", type=int, default=3)
    ap.add_argument("--polish", type=int, default=24)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--rounds", type=int, default=1, help="driver rounds of calibrate_dsnm")
    a = ap.parse_args(argv)
    lay = layout_preset("csa-40")
    E0 = lay.les.modulus_pa
    truth = {"Es": 0.85 * E0, "beta_s": 8e-4, "ks": 2.3, "ka": 3.2, "phi_sc": math.radians(-3.0)}
    drv = default_driver(4.2)
    syn = synthetic_benchtop(lay, truth, driver=drv, n_cycles=10, seed=11)
    t_syn = syn.recording.n_frames
    cj = lay.placements[0]
    ca = cycle_average(syn.recording, ("WR", lay.markers[1][0]), dict(lay.markers), reference_length_m=0.5,
                       ccm_center_m=cj.center_frac * lay.les_reach_m, ccm_length_m=cj.cj.length_m)
    specs = [Parameter("Es", 0.5 * E0, 1.5 * E0, E0), Parameter("beta_s", 1e-5, 1e-2, 1e-3, log=True),
             Parameter("ks", 0.6, 5.0, 1.7, log=True), Parameter("ka", 1.0, 8.0, 3.88),
             Parameter("phi_sc", math.radians(-10), math.radians(-1), math.radians(-5))]
    t0, c0 = time.perf_counter(), time.process_time()
    simulate(lay, params=truth, driver=drv.as_driver(), frequency_hz=drv.frequency_hz)
    t_one, c_one = time.perf_counter() - t0, time.process_time() - c0
    t0, c0 = time.perf_counter(), time.process_time()
    rep = calibrate_dsnm(lay, ca, specs, driver_rounds=a.rounds, pop_size=a.pop, generations=a.generations,
                         polish_evals=a.polish, seed=a.seed,
                         progress=lambda f, m: print(f"\r{100 * f:5.1f}% {m[:60]:<60}", end="", file=sys.stderr))
    wall, cpu = time.perf_counter() - t0, time.process_time() - c0
    print(file=sys.stderr)
    n_ga = sum(1 for p, _ in rep.history if p.get("_stage") == "global")
    n_po = sum(1 for p, _ in rep.history if p.get("_stage") == "polish")
    per, cper = wall / rep.evaluations, cpu / rep.evaluations
    print(f"recording: {ca.n_cycles} cycles, {t_syn} frames at 400 Hz, {len(ca.labels)} markers")
    print(f"evaluations: {rep.evaluations} ({n_ga} GA, {n_po} polish, {rep.evaluations - n_ga - n_po} driver "
          f"corrections; {a.rounds} driver rounds)")
    print(f"calibration wall time: {wall:.1f} s, CPU time {cpu:.1f} s  (target <= 600 s)")
    print(f"time per evaluation: {per:.2f} s wall, {cper:.2f} s CPU; one DSNM run at default settings: "
          f"{t_one:.2f} s wall, {c_one:.2f} s CPU; ratio per-evaluation / DSNM run = {per / t_one:.2f} (wall), "
          f"{cper / c_one:.2f} (CPU)")
    print(f"RMSE: nominal {rep.rmse_pct_before:.3f} % -> tuned {rep.rmse_pct_after:.3f} % "
          f"(noise floor {rep.noise_floor_pct:.3f} %)")
    for k, v in rep.params.items():
        tv = truth[k]
        shown = (math.degrees(v), math.degrees(tv), "deg") if k == "phi_sc" else (v, tv, "")
        print(f"  {k:7s} tuned {shown[0]:.4g} truth {shown[1]:.4g} {shown[2]}  "
              f"({100 * (v / tv - 1):+.1f} %)")
    return 0 if np.isfinite(rep.rmse_pct_after) else 1


if __name__ == "__main__":
    raise SystemExit(main())
