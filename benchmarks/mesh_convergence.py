"""Mesh convergence of the CCM FE (dissertation Fig. 2.9).

Meshes a reference design at a series of element sizes, runs the upstroke and
downstroke cases and prints DOF, tip bending angle and its change relative to
the finest mesh, plus the time of each run (the cost side of Fig. 2.9).
Run: ``python benchmarks/mesh_convergence.py [--preset btscm456a] [--steps 6]``.
"""
from __future__ import annotations

import argparse
import math
import os
import sys
import time

sys.path.insert(0, os.path.join(os.path.dirname(__file__), ".."))
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

from geometry.ccm import design_preset  # noqa: E402
from geometry.mesh import mesh_ccm  # noqa: E402
from solvers.fe.material import delrin  # noqa: E402
from solvers.fe.solver import FESolver, standard_cases  # noqa: E402

#: (global, hinge, gap) element sizes in mm, coarse to fine
LEVELS = ((5.0, 2.5, 2.5), (4.0, 2.0, 2.0), (3.0, 1.5, 1.5), (2.0, 1.2, 1.0), (1.6, 1.0, 0.8))


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--preset", default="btscm456a")
    ap.add_argument("--steps", type=int, default=6)
    ap.add_argument("--levels", type=int, default=len(LEVELS))
    a = ap.parse_args()
    rows = []
    for h, hh, hg in LEVELS[:a.levels]:
        mesh = mesh_ccm(design_preset(a.preset), size_m=h * 1e-3, hinge_size_m=hh * 1e-3, gap_size_m=hg * 1e-3)
        t0 = time.perf_counter()
        r = FESolver(mesh, delrin()).run(standard_cases(n_steps=a.steps))
        dt = time.perf_counter() - t0
        up, dn = (math.degrees(r.cases[k].tip_rad[0]) for k in ("upstroke", "downstroke"))
        rows.append((h, r.dofs, up, dn, dt, r.cases["upstroke"].converged and r.cases["downstroke"].converged))
        print(f"size {h:4.1f} mm  {r.dofs:7d} DOF  phi_up {up:8.3f} deg  phi_down {dn:8.3f} deg  {dt:7.1f} s", flush=True)
    ref = rows[-1]
    print("relative to the finest mesh:")
    for h, dofs, up, dn, dt, ok in rows:
        print(f"  {dofs:7d} DOF  up {100 * (up / ref[2] - 1):+7.2f} %  down {100 * (dn / ref[3] - 1):+7.2f} %"
              f"  converged={ok}")


if __name__ == "__main__":
    main()
