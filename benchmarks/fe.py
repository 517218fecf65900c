"""Benchmark: native CCM FE vs CalculiX on the same mesh and loads (issue 3).

FSCM474A, upstroke and downstroke cases (SPEC §4), ≥ 8 increments each, the
default mesh (or --mesh coarse|uniform|fine; uniform = the 2.4 mm default before issue 17 session 9). Prints the DOF count, both wall times,
their ratio (native / CalculiX, measured in this run) and the tip rotations
of both engines. Wall times on a shared machine are inflated by its load, so
the CPU seconds of each engine are printed too (native: this process; CalculiX:
its child processes) with the 1-minute load average.
The native engine is timed twice in one process: the first run includes loading the
compiled (numba-cached) kernels, the second (a new FESolver on the same mesh) is the
cost of one design inside a study, where the process is reused; the ratio uses the
first (cold) run. The linear solver in use (CHOLMOD or SuperLU) is printed, and per stroke
the Newton iterations, the contact nodes at the end and the warm CPU seconds.
Run: ``python benchmarks/fe.py [--preset btscm456a] [--mesh coarse] [--steps 8] [--no-ccx]``.
"""
from __future__ import annotations

import argparse
import math
import os
import resource
import sys
import time

sys.path.insert(0, os.path.join(os.path.dirname(__file__), ".."))
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

from geometry.ccm import design_preset  # noqa: E402
from geometry.mesh import mesh_ccm  # noqa: E402
from solvers.fe.calculix import ccx_available, run_calculix  # noqa: E402
from solvers.fe.material import delrin_linear, delrin  # noqa: E402
from solvers.fe import solver as fe_solver  # noqa: E402
from solvers.fe.solver import FESolver, standard_cases  # noqa: E402

#: "uniform" is the default mesh before issue 17 session 9 (2.4 mm cap, Rt/3 ring), for the ratio
SIZES = {"coarse": dict(size_m=4e-3, hinge_size_m=2e-3, gap_size_m=2e-3), "default": {},
         "uniform": dict(size_m=2.4e-3, hinge_size_m=None),
         "fine": dict(size_m=1.2e-3, hinge_size_m=0.8e-3, gap_size_m=0.5e-3)}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--preset", default="fscm474a")
    ap.add_argument("--mesh", choices=tuple(SIZES), default="default")
    ap.add_argument("--steps", type=int, default=8)
    ap.add_argument("--material", choices=("delrin", "delrin_linear"), default="delrin_linear",
                    help="delrin_linear (default) is the one law both engines share exactly")
    ap.add_argument("--no-ccx", action="store_true", help="native only (no ratio)")
    a = ap.parse_args()
    design = design_preset(a.preset)
    sizes = dict(SIZES[a.mesh])
    if "hinge_size_m" in sizes and sizes["hinge_size_m"] is None:
        sizes["hinge_size_m"] = design.rt_m / 3.0
    mesh = mesh_ccm(design, **sizes)
    mat = delrin_linear() if a.material == "delrin_linear" else delrin()
    cases = standard_cases(n_steps=max(8, a.steps))
    t0, c0 = time.perf_counter(), time.process_time()
    solver = FESolver(mesh, mat)
    nat = solver.run(cases)
    t_nat, c_nat = time.perf_counter() - t0, time.process_time() - c0
    c1 = time.process_time()
    warm = FESolver(mesh, mat)
    c_case = {}
    for c in cases:                                    # CPU per stroke of the warm (in-study) design
        c2 = time.process_time()
        warm.run_case(c)
        c_case[c.name] = time.process_time() - c2
    c_warm = time.process_time() - c1
    lin = "CHOLMOD (scikit-sparse)" if fe_solver._cholmod is not None else "SuperLU (scikit-sparse not installed)"
    print(f"{a.preset} mesh={a.mesh}: {mesh.n_elements} C3D10 elements, {nat.dofs} DOF (reduced), "
          f"{3 * mesh.n_nodes} nodal DOF; both cases, {max(8, a.steps)} ramp increments each")
    print(f"native   : {t_nat:8.1f} s wall, {c_nat:8.1f} s CPU cold, {c_warm:6.1f} s CPU warm (load average "
          f"{os.getloadavg()[0]:.2f}; {lin}: {solver.n_factor} factorisations, {solver.n_iterative} "
          f"GMRES solves, {solver.n_gmres_iter} GMRES iterations, "
          f"{sum(st.iterations for c in nat.cases.values() for st in c.steps if 'reused' not in st.note)} Newton iterations)")
    for c in nat.cases.values():
        print(f"  {c.name:10s} tip (deg) {[round(math.degrees(v), 3) for v in c.tip_rad]} {c.status}; "
              f"{sum(st.iterations for st in c.steps)} Newton iterations, contact nodes {c.contact_nodes}, "
              f"{c_case[c.name]:.1f} s CPU warm")
    print(f"one design, both strokes: {c_warm:.1f} s CPU warm (issue 17 target <= 10 s)")
    if a.no_ccx or ccx_available() is None:
        print("CalculiX not run (--no-ccx)" if a.no_ccx else "CalculiX not on PATH: no ratio")
        return
    t0, ch0 = time.perf_counter(), resource.getrusage(resource.RUSAGE_CHILDREN)
    ccx = run_calculix(mesh, cases, mat)
    t_ccx = time.perf_counter() - t0
    ch1 = resource.getrusage(resource.RUSAGE_CHILDREN)
    c_ccx = (ch1.ru_utime + ch1.ru_stime) - (ch0.ru_utime + ch0.ru_stime)
    print(f"calculix : {t_ccx:8.1f} s wall, {c_ccx:8.1f} s CPU  (load average {os.getloadavg()[0]:.2f})")
    for c in ccx.cases.values():
        print(f"  {c.name:10s} tip (deg) {[round(math.degrees(v), 3) for v in c.tip_rad]} {c.status[:80]}")
    print(f"ratio native/calculix = {t_nat / t_ccx:.2f} wall, {c_nat / max(c_ccx, 1e-9):.2f} CPU "
          f"(issue 3 target <= 1.0, issue 17 goal <= 0.06; {nat.dofs} DOF)")


if __name__ == "__main__":
    main()
