"""DSNM speed benchmark (issue 4): ratios measured in one run on the same machine.

1. Configuration 1 (LES with GA10-41 and 3R joints, DS with collar; 12 moving links), 10 cycles:
   this DSNM on a tolerance ladder (the loosest rtol whose tip stays within 0.1 mm of a converged
   reference, rtol 1e-9, sampled at the same instants), its wall and CPU time, peak memory, and
   the ratio to the dissertation's ~60 s per run (Table 6.3); then the same model in Exudyn
   (solvers/dsnm/exudyn_model.py, spatial builder: generalized-α, fixed step, the largest step of
   a ladder that keeps the tip within 0.1 mm of the same reference) and the ratio DSNM/Exudyn.
2. Benchtop CSA-40 with 3R spar joints (9 links / 21 DOF): the same, against the planar Exudyn
   builder.
3. Load terms on CSA-40 + 3R (drag, CJ friction, cubic stiffness): compiled (KernelTerms) against the
   same terms as Python callables (``--terms-only`` runs just this).
4. The same with a recording's Fourier-series driver (issue 16): the compiled BDF against the Python
   path and against LSODA with the compiled right-hand side (``--fourier-only`` runs just this).

Run: ``OPENBLAS_NUM_THREADS=1 python benchmarks/dsnm.py`` (``--quick`` for 3 cycles; ``--no-exudyn``
skips the Exudyn runs, which take many minutes: its springs are Python user functions;
``--exudyn-cycles=N`` runs the Exudyn comparison, DSNM re-timed, over N cycles instead).
CPU time is time.process_time() of this process (numba and Exudyn run in it, single-threaded).
"""
from __future__ import annotations

import os
import resource
import sys
import time

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
os.environ.setdefault("OMP_NUM_THREADS", "1")
os.environ.setdefault("NUMBA_NUM_THREADS", "1")
sys.path.insert(0, os.path.dirname(os.path.dirname(os.path.abspath(__file__))))

import numpy as np  # noqa: E402
from scipy.interpolate import interp1d  # noqa: E402

from geometry.wing import layout_preset  # noqa: E402
from solvers.dsnm import build_model, simulate  # noqa: E402

DISSERTATION_S = 60.0
TOL_M = 1e-4
_print = print


def print(*a, **k):  # noqa: A001 - flush each line (progress visible when redirected)
    _print(*a, **k, flush=True)


def _timed(fn):
    w0, c0 = time.perf_counter(), time.process_time()
    out = fn()
    return out, time.perf_counter() - w0, time.process_time() - c0


def _tip(tr, reach):
    return tr.markers([reach])[:, 0, :]


def _ours_at_accuracy(lay, cycles, ref_tip, reach):
    """The loosest rtol of a ladder whose tip is within TOL_M of the reference at every sample."""
    rows = []
    for rtol in (1e-3, 3e-4, 1e-4, 3e-5):
        tr, w, c = _timed(lambda: simulate(lay, cycles=cycles, rtol=rtol, atol=rtol * 3e-2))
        e = float(np.max(np.linalg.norm(_tip(tr, reach) - ref_tip, axis=1)))
        rows.append((rtol, w, c, e))
        print(f"  DSNM   : rtol {rtol:.0e}  wall {w:6.2f} s  cpu {c:6.2f} s  max tip error {1e3 * e:.4f} mm")
        if e < TOL_M:
            return tr, rows[-1]
    return tr, rows[-1]


def _exudyn_at_accuracy(model, cycles, ref, ref_tip, reach, steps):
    from solvers.dsnm.exudyn_model import simulate_exudyn
    T = 1 / model.frequency_hz
    best = None
    for step in steps:
        (te, pe), w, c = _timed(lambda: simulate_exudyn(model, cycles * T, step=step, stations_m=[reach]))
        # Exudyn's samples (every step) interpolated to the reference instants: O(step²·a) ≈ 1e-6 m
        e = float(np.max(np.linalg.norm(interp1d(te, pe[:, 0, :], axis=0)(np.clip(ref.t_s, te[0], te[-1])) - ref_tip, axis=1)))
        print(f"  Exudyn : step {step:.0e} s  wall {w:7.2f} s  cpu {c:7.2f} s  max tip error {1e3 * e:.4f} mm")
        best = (step, w, c, e)
        if e < TOL_M:
            return best
    print(f"  Exudyn did not reach {1e3 * TOL_M:.1f} mm on the step ladder; the ratio uses its finest step")
    return best


def _section(name, cycles, exudyn, steps, spar_flex=True, exudyn_cycles=None):
    lay = layout_preset(name)
    reach = lay.les_reach_m
    ref, w_ref, c_ref = _timed(lambda: simulate(lay, cycles=cycles, spar_flex=spar_flex, rtol=1e-9, atol=1e-11))
    ref_tip = _tip(ref, reach)
    print(f"[{name}, {ref.n_links} links / {ref.dof} DOF, {cycles} cycles; reference rtol 1e-9: cpu {c_ref:.1f} s]")
    ours, (rt, w, c, e) = _ours_at_accuracy(lay, cycles, ref_tip, reach)
    rss = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024
    print(f"  -> DSNM at <= {1e3 * TOL_M:.1f} mm: rtol {rt:.0e}, wall {w:.2f} s, cpu {c:.2f} s "
          f"(max |Phi| {ours.max_constraint_error:.1e}); peak RSS of the process so far {rss:.0f} MB")
    print(f"  RATIO DSNM/dissertation (~{DISSERTATION_S:.0f} s per run, Table 6.3): {w / DISSERTATION_S:.4f}"
          f"   (cpu {c / DISSERTATION_S:.4f})")
    if name == "configuration-1":
        print(f"  target <= 2 s wall: {'met' if w <= 2.0 else 'NOT met'} (wall {w:.2f} s, cpu {c:.2f} s); "
              f"memory < 300 MB: {'met' if rss < 300 else 'NOT met'}; load average now "
              f"{os.getloadavg()[0]:.1f} on {os.cpu_count()} cores")
    if exudyn:
        try:
            import exudyn  # noqa: F401
        except ImportError:
            print("  Exudyn not installed (pip install exudyn); ratio skipped")
            return
        if exudyn_cycles is not None and exudyn_cycles != cycles:
            # the same comparison over fewer cycles (fixed-step cost is linear in the cycles)
            print(f"  [Exudyn comparison over {exudyn_cycles} cycles: DSNM re-timed on the same span]")
            return _section(name, exudyn_cycles, exudyn, steps, spar_flex)
        best = _exudyn_at_accuracy(build_model(lay, spar_flex=spar_flex), cycles, ref, ref_tip, reach, steps)
        print(f"  RATIO DSNM/Exudyn (same model, both <= {1e3 * TOL_M:.1f} mm): wall {w / best[1]:.4f}   "
              f"cpu {c / best[2]:.4f}   (load average {os.getloadavg()[0]:.1f})")


def _benchtop_exudyn_best(cycles: int) -> None:
    """Deliverable 6 of issue 15: Exudyn at its best on the benchtop (CSA-40 + 3R, 9 links; the CJ's
    contact angle moved to −3° so the bilinear branch is exercised, as in the Exudyn tests).

    Exudyn settings: planar builder, 3R joints as C++ torsional spring-dampers (constant k, β·k), the
    bilinear CJ law and the driver offset as symbolic user functions (C++, no Python per step),
    generalized-α at the largest fixed step of a ladder that keeps every marker within TOL_M of the
    converged reference, with and without modified Newton. Also the same model with Python user
    functions (the previous builder). Reported: CPU s per cycle and the marker accuracy reached."""
    import math
    from dataclasses import replace
    from solvers.dsnm.exudyn_model import simulate_exudyn

    lay = layout_preset("csa-40")
    p0 = lay.placements[0]
    lay = replace(lay, placements=(replace(p0, cj=replace(p0.cj, phi_sc_rad=math.radians(-3.0))),))
    st = [s for _, s in lay.markers]
    model = build_model(lay)
    T = 1 / model.frequency_hz
    ref, _, c_ref = _timed(lambda: simulate(lay, cycles=cycles, rtol=1e-9, atol=1e-11))
    ref_m = ref.markers(st)
    print(f"[benchtop csa-40 + 3R, phi_sc -3 deg, {model.n_links} links / {model.dof} DOF, {len(st)} markers, "
          f"{cycles} cycles; reference rtol 1e-9 cpu {c_ref:.2f} s]")

    def err_ours(tr):
        return float(np.max(np.linalg.norm(tr.markers(st) - ref_m, axis=2)))

    ours = None
    for rtol in (1e-3, 3e-4, 1e-4, 3e-5):
        tr, w, c = _timed(lambda: simulate(lay, cycles=cycles, rtol=rtol, atol=rtol * 3e-2))
        e = err_ours(tr)
        print(f"  DSNM   : rtol {rtol:.0e}  cpu {c / cycles:6.3f} s/cycle  max marker error {1e3 * e:.4f} mm")
        ours = (rtol, c / cycles, e)
        if e < TOL_M:
            break
    best = {}
    for label, kw in (("Exudyn Python user functions", {}), ("Exudyn native (C++ springs, symbolic CJ)",
                                                             {"native": True}),
                      ("Exudyn native + modified Newton", {"native": True, "modified_newton": True})):
        for step in (1.6e-3, 1.2e-3, 8e-4, 6e-4, 5e-4, 4e-4, 2e-4):
            (te, pe), w, c = _timed(lambda: simulate_exudyn(model, cycles * T, step=step, stations_m=st, **kw))
            pi = interp1d(te, pe, axis=0)(np.clip(ref.t_s, te[0], te[-1]))
            e = float(np.max(np.linalg.norm(pi - ref_m, axis=2)))
            ok = e < TOL_M
            print(f"  {label:42s}: step {step:.1e} s  cpu {c / cycles:6.3f} s/cycle  max marker error "
                  f"{1e3 * e:.4f} mm{'' if ok else '  (beyond ' + str(1e3 * TOL_M) + ' mm)'}")
            if ok:
                best[label] = (step, c / cycles, e)
                break
    print(f"  -> DSNM at <= {1e3 * TOL_M:.1f} mm: rtol {ours[0]:.0e}, {ours[1]:.3f} s CPU per cycle "
          f"({1e3 * ours[2]:.3f} mm)")
    for label, (step, cpc, e) in best.items():
        print(f"  -> {label}: step {step:.1e} s, {cpc:.3f} s CPU per cycle ({1e3 * e:.3f} mm); "
              f"RATIO DSNM/this CPU {ours[1] / cpc:.3f}")


def _terms_section(cycles: int) -> None:
    """Load terms (spar drag Cd 2, CJ friction 8 mN·m, cubic stiffness) on CSA-40 with 3R joints: the
    compiled KernelTerms path against the same terms as Python callables, same model, same rtol."""
    from solvers.dsnm.terms import CJTorqueTerm, SparDragTerm

    lay = layout_preset("csa-40")

    def run(python: bool):
        m = build_model(lay, spar_flex=True)
        for t in (SparDragTerm.for_model(m, 2.0), CJTorqueTerm.at_ccm(m, tf=0.008, c3=5.0)):
            m.add_term((lambda term: (lambda *a: term(*a)))(t) if python else t)
        return simulate(m, cycles=cycles, rtol=1e-6, atol=1e-8)

    run(False)   # compile
    fast, w_c, c_c = _timed(lambda: run(False))
    slow, w_p, c_p = _timed(lambda: run(True))
    d = float(np.max(np.abs(fast.markers([lay.les_reach_m]) - slow.markers([lay.les_reach_m]))))
    print(f"[csa-40 + 3R, drag + friction + cubic CJ terms, {cycles} cycles, rtol 1e-6]")
    print(f"  compiled terms: wall {w_c:.2f} s cpu {c_c:.2f} s; Python terms: wall {w_p:.2f} s cpu {c_p:.2f} s; "
          f"tip difference {1e6 * d:.2f} um")
    print(f"  RATIO compiled/Python load terms: wall {w_c / w_p:.4f}   cpu {c_c / c_p:.4f}")


def _fourier_section(cycles: int) -> None:
    """A recording's driver (a 3-harmonic Fourier series) with drag, CJ friction + cubic stiffness on
    CSA-40 with 3R joints (issue 16): the compiled BDF (driver and terms in machine code) against the
    Python path (driver and terms as Python callables, scipy's BDF) and against LSODA with the compiled
    right-hand side (what calibration and diagnosis ran before), same model, same rtol."""
    from solvers.dsnm.simulate import _compilable
    from solvers.dsnm.terms import CJTorqueTerm, SparDragTerm
    from solvers.kinematics.cycles import FourierSeries

    lay = layout_preset("csa-40")
    f0 = lay.driver.frequency_hz
    drv = FourierSeries(f0, np.array([0.0, lay.driver.amplitude_rad, 0.04, 0.01]), np.array([0.0, 0.05, 0.02, 0.0]))

    def run(mode: str):
        m = build_model(lay, spar_flex=True, driver=drv.as_driver(), frequency_hz=f0)
        for t in (SparDragTerm.for_model(m, 2.0), CJTorqueTerm.at_ccm(m, tf=0.008, c3=5.0)):
            m.add_term((lambda term: (lambda *a: term(*a)))(t) if mode == "python" else t)
        if mode == "python":
            m.driver = lambda t, d=drv: d.triple(t)
        assert _compilable(m) is (mode != "python")
        return simulate(m, cycles=cycles, rtol=1e-6, atol=1e-8, method="LSODA" if mode == "lsoda" else "BDF")

    run("compiled")   # compile
    fast, w_c, c_c = _timed(lambda: run("compiled"))
    slow, w_p, c_p = _timed(lambda: run("python"))
    lsoda, w_l, c_l = _timed(lambda: run("lsoda"))
    tip = [lay.les_reach_m]
    d = float(np.max(np.abs(fast.markers(tip) - slow.markers(tip))))
    dl = float(np.max(np.abs(fast.markers(tip) - lsoda.markers(tip))))
    print(f"[csa-40 + 3R, Fourier driver + drag + friction + cubic CJ terms, {cycles} cycles, rtol 1e-6]")
    print(f"  compiled BDF: cpu {c_c:.2f} s; Python driver+terms (scipy BDF): cpu {c_p:.2f} s; "
          f"LSODA + compiled rhs: cpu {c_l:.2f} s; tip difference {1e6 * d:.2f} / {1e6 * dl:.2f} um")
    print(f"  RATIO compiled/Python Fourier driver: wall {w_c / w_p:.4f}   cpu {c_c / c_p:.4f}")
    print(f"  RATIO compiled BDF/LSODA (compiled rhs): wall {w_c / w_l:.4f}   cpu {c_c / c_l:.4f}")


def main(cycles: int = 10, exudyn: bool = True, exudyn_cycles: int | None = None) -> None:
    # warm the compiled kernels (numba cache) so compile time stays out of the measurement
    simulate(layout_preset("configuration-1"), cycles=1)
    # Config 1: at 4e-4 s Exudyn's tip is already 0.17 mm off after one cycle, so its ladder starts at 2e-4 s
    _section("configuration-1", cycles, exudyn, (2e-4, 1e-4), exudyn_cycles=exudyn_cycles)
    _section("csa-40", cycles, exudyn, (4e-4, 2e-4, 1e-4, 5e-5), exudyn_cycles=exudyn_cycles)
    if exudyn:
        _benchtop_exudyn_best(min(cycles, 3))
    _terms_section(min(cycles, 4))
    _fourier_section(min(cycles, 4))


if __name__ == "__main__":
    if "--benchtop-exudyn-only" in sys.argv:
        simulate(layout_preset("csa-40"), cycles=1)
        _benchtop_exudyn_best(1 if "--quick" in sys.argv else 3)
        raise SystemExit(0)
    if "--terms-only" in sys.argv:
        simulate(layout_preset("csa-40"), cycles=1)
        _terms_section(4)
        _fourier_section(4)
        raise SystemExit(0)
    if "--fourier-only" in sys.argv:
        simulate(layout_preset("csa-40"), cycles=1)
        _fourier_section(4)
        raise SystemExit(0)
    ec = next((int(a.split("=", 1)[1]) for a in sys.argv if a.startswith("--exudyn-cycles=")), None)
    main(3 if "--quick" in sys.argv else 10, exudyn="--no-exudyn" not in sys.argv, exudyn_cycles=ec)
