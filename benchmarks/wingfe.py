"""Benchmark: wing FE model of the benchtop LES with one CCM (CSA-40), 6 cycles.

Prints the wing-FE wall time, the DSNM's on the same layout and cycles (same
run, same machine), their ratio, and the ratio to the dissertation's COMSOL
model (314 min, Table 6.3). Issue target: ≤ 60 s.

    python benchmarks/wingfe.py [--cycles 6] [--preset csa-40]
"""
from __future__ import annotations

import argparse
import os
import sys
import time

sys.path.insert(0, os.path.join(os.path.dirname(__file__), ".."))

from geometry.wing import layout_preset  # noqa: E402
from solvers.wingfe import WingFEOptions, compare_with_dsnm, simulate  # noqa: E402


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--cycles", type=int, default=6)
    ap.add_argument("--preset", default="csa-40")
    a = ap.parse_args()
    lay = layout_preset(a.preset)
    simulate(lay, cycles=1)  # compile the numba kernels outside the timing
    t0 = time.perf_counter()
    r = simulate(lay, cycles=a.cycles, options=WingFEOptions())
    fe_s = time.perf_counter() - t0
    c = compare_with_dsnm(lay, cycles=a.cycles, fe_result=r)
    print(f"layout {a.preset}, {a.cycles} cycles, {r.dof} free DOF, {r.stats['steps']} steps "
          f"({r.stats['rejected']} rejected), {r.stats['newton_iterations']} Newton iterations")
    print(f"wing FE      : {fe_s:8.2f} s   (target <= 60 s)")
    print(f"DSNM (same)  : {c.seconds_dsnm:8.2f} s")
    print(f"ratio FE/DSNM: {fe_s / c.seconds_dsnm:8.2f}   (dissertation: 314 min / 1.5 min = 209)")
    print(f"ratio COMSOL/FE: {314 * 60 / fe_s:8.0f}   (314 min COMSOL, Table 6.3)")
    print(f"tip marker RMS FE vs DSNM: {c.tip_marker_rmse_pct:.3f} % of R; "
          f"CCM bending RMS: {c.cj_bending_rmse_deg:.3f} deg")


if __name__ == "__main__":
    main()
