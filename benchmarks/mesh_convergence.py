"""Mesh convergence of the CCM FE (dissertation Fig. 2.9).

Meshes a reference design at a series of element sizes, runs the upstroke and
downstroke cases and prints DOF, tip bending angle and peak von Mises stress
(the two quantities of Fig. 2.9) and their change relative to the finest mesh,
plus the wall and CPU time of each run (the cost side of Fig. 2.9). Level
"default" is geometry.mesh's default sizing (graded since session 9: 5 mm cap far from the
ring and gap, Rt/3.25 hinge, 1 mm gap); the other levels are uniform caps. ``--reference``
adds the 0.6 mm ring and gap mesh (≈ 100 k DOF, ≈ 200 s CPU) that the graded default was
chosen against (docs/decisions.md, issue 17 session 9).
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

#: (global, hinge, gap) element sizes in mm, coarse to fine; None = the default sizing
LEVELS = ((5.0, 2.5, 2.5), (4.0, 2.0, 2.0), (3.0, 1.5, 1.5), None, (2.0, 1.2, 1.0), (1.6, 1.0, 0.8))
#: the converged reference of the graded default (issue 17, session 9): 0.6 mm ring and gap faces
REFERENCE = (2.4, 0.6, 0.6)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--preset", default="btscm456a")
    ap.add_argument("--steps", type=int, default=6)
    ap.add_argument("--levels", type=int, default=len(LEVELS))
    ap.add_argument("--reference", action="store_true", help="add the 0.6 mm ring and gap level (2.4 mm cap)")
    a = ap.parse_args()
    rows = []
    for lev in LEVELS[:a.levels] + ((REFERENCE,) if a.reference else ()):
        sizes = {} if lev is None else dict(zip(("size_m", "hinge_size_m", "gap_size_m"), (v * 1e-3 for v in lev)))
        label = "default" if lev is None else f"{lev[0]:.1f}/{lev[1]:.1f}/{lev[2]:.1f}"
        mesh = mesh_ccm(design_preset(a.preset), **sizes)
        t0, c0 = time.perf_counter(), time.process_time()
        r = FESolver(mesh, delrin()).run(standard_cases(n_steps=a.steps))
        dt, dc = time.perf_counter() - t0, time.process_time() - c0
        up, dn = (math.degrees(r.cases[k].tip_rad[0]) for k in ("upstroke", "downstroke"))
        svm = max(r.cases[k].peak_von_mises_pa for k in ("upstroke", "downstroke")) / 1e6
        rows.append((label, r.dofs, up, dn, svm, r.cases["upstroke"].converged and r.cases["downstroke"].converged))
        print(f"sizes {label:>13s} mm  {r.dofs:7d} DOF  phi_up {up:8.3f} deg  phi_down {dn:8.3f} deg  "
              f"peak vM {svm:7.2f} MPa  {dt:7.1f} s wall {dc:7.1f} s CPU", flush=True)
    rows.sort(key=lambda row: row[1])
    ref = rows[-1]
    print("relative to the finest mesh:")
    for label, dofs, up, dn, svm, ok in rows:
        print(f"  {label:>13s} {dofs:7d} DOF  up {100 * (up / ref[2] - 1):+7.2f} %  down {100 * (dn / ref[3] - 1):+7.2f} %"
              f"  peak vM {100 * (svm / ref[4] - 1):+7.2f} %  converged={ok}")


if __name__ == "__main__":
    main()
