"""Benchmark: the wing FE model against the DSNM on the same layouts and cycles (one run, one machine).

1. Benchtop LES with one CCM (CSA-40, default): wing-FE CPU time, the DSNM's, their ratio, and the
   ratio to the dissertation's COMSOL model (314 min, Table 6.3).
2. The full wing with the diagonal spar and the LES–DS collar (FSCM474A at lL 42 %, §6.4.2 layout):
   the same, plus the LES-alone wing FE (the model §6.4.2 ran) for the cost of the DS.

    python benchmarks/wingfe.py [--cycles 6] [--preset csa-40] [--skip-full]
"""
from __future__ import annotations

import argparse
import os
import sys
import time

sys.path.insert(0, os.path.join(os.path.dirname(__file__), ".."))

from geometry.wing import layout_preset  # noqa: E402
from solvers.wingfe import WingFEOptions, compare_with_dsnm, simulate  # noqa: E402


def _timed(fn):
    t0 = time.process_time()
    out = fn()
    return out, time.process_time() - t0


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--cycles", type=int, default=6)
    ap.add_argument("--preset", default="csa-40")
    ap.add_argument("--skip-full", action="store_true", help="skip the full wing with the DS")
    a = ap.parse_args()
    lay = layout_preset(a.preset)
    simulate(lay, cycles=1)  # compile the numba kernels outside the timing
    r, fe_s = _timed(lambda: simulate(lay, cycles=a.cycles, options=WingFEOptions()))
    c, d_s = _timed(lambda: compare_with_dsnm(lay, cycles=a.cycles, fe_result=r))
    print(f"layout {a.preset}, {a.cycles} cycles, {r.dof} free DOF, {r.stats['steps']} steps "
          f"({r.stats['rejected']} rejected), {r.stats['newton_iterations']} Newton iterations")
    print(f"wing FE      : {fe_s:8.2f} CPU s   (target <= 60 s)")
    print(f"DSNM (same)  : {d_s:8.2f} CPU s")
    print(f"ratio FE/DSNM: {fe_s / d_s:8.2f}   (dissertation: 314 min / 1.5 min = 209)")
    print(f"ratio COMSOL/FE: {314 * 60 / fe_s:8.0f}   (314 min COMSOL, Table 6.3)")
    print(f"tip marker RMS FE vs DSNM: {c.tip_marker_rmse_pct:.3f} % of R; "
          f"CCM bending RMS: {c.cj_bending_rmse_deg:.3f} deg")
    if a.skip_full:
        return
    from workbench.commands.wingfe import layout_for
    full = layout_for("fscm474a")
    rf, f_s = _timed(lambda: simulate(full, cycles=a.cycles))
    rl, l_s = _timed(lambda: simulate(full, cycles=a.cycles, options=WingFEOptions(ds="none")))
    cf, df_s = _timed(lambda: compare_with_dsnm(full, cycles=a.cycles, fe_result=rf))
    print(f"full wing fscm474a (LES + DS + collar), {a.cycles} cycles, {rf.dof} free DOF, {rf.stats['steps']} steps")
    print(f"wing FE with DS : {f_s:8.2f} CPU s;  LES alone: {l_s:8.2f} CPU s;  ratio DS/LES alone: {f_s / l_s:6.2f}")
    print(f"DSNM (same wing): {df_s:8.2f} CPU s;  ratio FE/DSNM: {f_s / df_s:8.2f}")
    print(f"tip marker RMS FE vs DSNM: {cf.tip_marker_rmse_pct:.3f} % of R; CCM bending RMS: "
          f"{cf.cj_bending_rmse_deg:.3f} deg")


if __name__ == "__main__":
    main()
