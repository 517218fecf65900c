"""DSNM speed benchmark (issue 4): ratios measured in one run on the same machine.

1. Benchtop CSA-40 with 3R spar joints (9 links / 21 DOF), 10 cycles: this DSNM vs the same
   model in Exudyn (generalized-α, fixed step chosen as the largest of a ladder that keeps
   the tip within 0.1 mm of a converged reference), each at ≤ 0.1 mm tip accuracy.
2. Configuration 1 (LES with GA10-41 and 3R joints, DS with collar; 13 links), 10 cycles:
   wall time, tip accuracy vs a converged reference, peak memory, and the ratio to the
   dissertation's ~60 s per run (Table 6.3).

Run: ``OPENBLAS_NUM_THREADS=1 python benchmarks/dsnm.py`` (``--quick`` for 3 cycles).
"""
from __future__ import annotations

import os
import resource
import sys
import time

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
os.environ.setdefault("OMP_NUM_THREADS", "1")
sys.path.insert(0, os.path.dirname(os.path.dirname(os.path.abspath(__file__))))

import numpy as np  # noqa: E402
from scipy.interpolate import interp1d  # noqa: E402

from geometry.wing import layout_preset  # noqa: E402
from solvers.dsnm import build_model, simulate  # noqa: E402

DISSERTATION_S = 60.0
_print = print


def print(*a, **k):  # noqa: A001 - flush each line (progress visible when redirected)
    _print(*a, **k, flush=True)


def _timed(fn):
    w0, c0 = time.perf_counter(), time.process_time()
    out = fn()
    return out, time.perf_counter() - w0, time.process_time() - c0


def _tip(tr, reach):
    return tr.markers([reach])[:, 0, :]


def _ours_at_accuracy(lay, cycles, ref, ref_tip, reach, tol=1e-4):
    """Run the DSNM on a tolerance ladder; return the first run within ``tol`` (m) of the reference tip."""
    for rtol in (3e-4, 1e-4, 3e-5, 1e-5):
        tr, w, c = _timed(lambda: simulate(lay, cycles=cycles, rtol=rtol, atol=rtol * 3e-2))
        e = np.max(np.linalg.norm(interp1d(tr.t_s, _tip(tr, reach), axis=0)(ref.t_s) - ref_tip, axis=1))
        if e < tol:
            break
    return tr, w, c, e, rtol


def main(cycles: int = 10) -> None:
    # warm the compiled kernels (numba cache) so compile time stays out of the measurement
    simulate(layout_preset("csa-40"), cycles=1, spar_flex=False)

    # ---- 1. benchtop vs Exudyn --------------------------------------------------------
    lay = layout_preset("csa-40")
    reach = lay.les_reach_m
    T = 1 / lay.driver.frequency_hz
    ref = simulate(lay, cycles=cycles, method="BDF", rtol=1e-8, atol=1e-10, samples_per_cycle=400)
    ref_tip = _tip(ref, reach)
    ours, w_ours, c_ours, e_ours, rt = _ours_at_accuracy(lay, cycles, ref, ref_tip, reach)
    print(f"[benchtop csa-40, {ours.n_links} links / {ours.dof} DOF, {cycles} cycles]")
    print(f"  DSNM   : rtol {rt:.0e}  wall {w_ours:6.2f} s  cpu {c_ours:6.2f} s  max tip error {1e3 * e_ours:.4f} mm")
    try:
        from solvers.dsnm.exudyn_model import simulate_exudyn
        m = build_model(lay)
        best = None
        for step in (4e-4, 2e-4, 1e-4, 5e-5):
            (te, pe), w_ex, c_ex = _timed(lambda: simulate_exudyn(m, cycles * T, step=step, stations_m=[reach]))
            e_ex = np.max(np.linalg.norm(pe[:, 0, :] - interp1d(ref.t_s, ref_tip, axis=0)(np.clip(te, 0, ref.t_s[-1])),
                                         axis=1))
            print(f"  Exudyn : step {step:.0e} s  wall {w_ex:6.2f} s  cpu {c_ex:6.2f} s  max tip error {1e3 * e_ex:.4f} mm")
            if e_ex < 1e-4:
                best = (step, w_ex, c_ex)
                break
        if best is None:
            print("  Exudyn did not reach 0.1 mm on the step ladder; ratio uses its finest step")
            best = (step, w_ex, c_ex)
        print(f"  RATIO DSNM/Exudyn (wall, same model, <=0.1 mm): {w_ours / best[1]:.3f}   (cpu {c_ours / best[2]:.3f})")
    except ImportError:
        print("  Exudyn not installed (pip install exudyn); ratio skipped")

    # ---- 2. Configuration 1 -----------------------------------------------------------
    lay = layout_preset("configuration-1")
    reach = lay.les_reach_m
    ref = simulate(lay, cycles=cycles, method="BDF", rtol=1e-7, atol=1e-9)
    ref_tip = _tip(ref, reach)
    rss0 = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
    ours, w_ours, c_ours, e_ours, rt = _ours_at_accuracy(lay, cycles, ref, ref_tip, reach)
    rss1 = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
    print(f"[configuration-1 (GA10-41 + DS collar), {ours.n_links} links / {ours.dof} DOF, {cycles} cycles]")
    print(f"  DSNM   : rtol {rt:.0e}  wall {w_ours:6.2f} s  cpu {c_ours:6.2f} s  max tip error {1e3 * e_ours:.4f} mm  "
          f"max |Phi| {ours.max_constraint_error:.2e}")
    print(f"  peak RSS of the process: {rss1 / 1024:.0f} MB (grew {max(rss1 - rss0, 0) / 1024:.0f} MB in this run)")
    print(f"  RATIO DSNM/dissertation (~{DISSERTATION_S:.0f} s per run, Table 6.3): {w_ours / DISSERTATION_S:.3f}"
          f"   (cpu {c_ours / DISSERTATION_S:.3f})")
    print(f"  target 2 s wall: {'met' if w_ours <= 2.0 else 'NOT met'} (cpu {c_ours:.2f} s); "
          f"load average now {os.getloadavg()[0]:.1f} on {os.cpu_count()} cores")


if __name__ == "__main__":
    main(3 if "--quick" in sys.argv else 10)
