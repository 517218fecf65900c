"""Benchmark of design studies; prints ratios measured in this run.

1. Surrogate-assisted vs plain NSGA-II on the FSCM problem (``fscm_standin``: the cheap
   stand-in calibrated to FSCM474A — one real FE evaluation (``fscm_fe``) takes minutes
   here, so 3000 of them per seed would take days), same seeds, each seed's two runs
   normalised together: hypervolume reached against expensive evaluations. Target: the
   surrogate mode reaches plain NSGA-II's hypervolume at 3000 evaluations with at most
   1000. Reported per seed, then mean and worst over the seeds.
2. Process-pool speed-up on 2 workers vs serial on the same CPU-bound study
   (ZDT1 with ``busy_s`` of CPU per evaluation). Target ≥ 1.7× on 2 free cores; the
   CPU seconds of the process and its workers are printed too (wall times are inflated
   when other work shares the cores).

3. Dask scale-out (issue 17): the same CPU-bound study on a local Dask cluster of 2 and 4
   worker processes (one thread each) vs serial: the archive must equal the serial one
   (all but wall-clock fields) and the wall-clock speed-up is printed (on this 2-core
   machine 4 workers cannot beat 2; the figure is what the cluster path costs here).

Usage: ``python benchmarks/study.py [--plain-evals 3000] [--surrogate-evals 1000] [--seeds 1 2 3]
[--jobs 2] [--quick] [--dask-workers 2 4] [--dask-only]``
"""
from __future__ import annotations

import argparse
import json
import os
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from solvers.insight import hypervolume_history, nondominated_mask  # noqa: E402
from solvers.optimize import Study, parse_study, read_archive  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]


#: surrogate settings of the benchmark (see solvers/optimize/surrogate.py)
SURROGATE = {"model": "gp", "candidates": 2000, "evaluations_per_generation": 20, "exploration": 0.5,
             "local_fraction": 0.3}


def _cpu() -> float:
    import resource
    ch = resource.getrusage(resource.RUSAGE_CHILDREN)
    return time.process_time() + ch.ru_utime + ch.ru_stime


def _run(doc: dict, folder: Path, name: str, workers: int = 1) -> tuple[list[dict], float, float]:
    t0, c0 = time.perf_counter(), _cpu()
    Study(parse_study(doc), folder / f"{name}.jsonl", workers=workers).run()
    return read_archive(folder / f"{name}.jsonl").records, time.perf_counter() - t0, _cpu() - c0


def surrogate_vs_plain(plain_evals: int, sur_evals: int, folder: str | Path, seed: int = 1) -> dict:
    folder = Path(folder)
    base = json.loads((ROOT / "sessions" / "fscm.study.json").read_text())
    base["convergence"] = None
    base["seed"] = seed
    pop = base["budget"]["population"]
    plain = dict(base, budget={"population": pop, "generations": plain_evals // pop - 1})
    sur = dict(base, budget={"population": pop, "generations": 10_000, "max_evaluations": sur_evals},
               surrogate=SURROGATE)
    rp, tp, cp = _run(plain, folder, f"plain{seed}")
    rs, ts, cs = _run(sur, folder, f"surrogate{seed}")
    # common normalisation: ideal/nadir of the union of both unpenalised fronts
    F = np.array([r["F"] for r in rp + rs if r["status"] == "ok" and r["penalty"] == 0])
    F = F[nondominated_mask(F)]
    lo, hi = F.min(axis=0), F.max(axis=0)
    scale = np.where(hi > lo, hi - lo, 1.0)

    def normalised(recs):
        out = []
        for r in recs:
            if r.get("F") is not None:
                r = dict(r, F=list((np.array(r["F"]) - lo) / scale))
            out.append(r)
        return out

    ref = [1.1] * F.shape[1]
    def history(recs, every):
        h = hypervolume_history(recs, ref, every=every)
        n = sum(1 for r in recs if r["status"] in ("ok", "failed"))
        if not h or h[-1][0] != n:                      # always end at the last evaluation
            h += hypervolume_history(recs, ref, every=n)
        return h

    hp = history(normalised(rp), 50)
    hs = history(normalised(rs), 10)
    target = hp[-1][1]
    reached = next((n for n, h in hs if h >= target), None)
    return {"seed": seed, "plain_evaluations": hp[-1][0], "plain_hv": target, "plain_seconds": tp, "plain_cpu_s": cp,
            "surrogate_evaluations": hs[-1][0], "surrogate_hv": hs[-1][1], "surrogate_seconds": ts,
            "surrogate_cpu_s": cs, "surrogate_evals_to_reach_plain_hv": reached,
            "evaluation_ratio_plain_over_surrogate": (hp[-1][0] / reached) if reached else None,
            "plain_hv_at": {n: h for n, h in hp if n % 500 == 0},
            "surrogate_hv_at": {n: h for n, h in hs if n % 100 == 0}}


def pool_speedup(busy_s: float, n_evals: int, folder: Path) -> dict:
    pop = n_evals // 2
    doc = {"schema": "study/1", "name": "speed", "family": "zdt1", "family_params": {"busy_s": busy_s},
           "variables": [{"name": f"x{i}", "lower": 0, "upper": 1} for i in range(1, 4)],
           "objectives": [{"output": "f1"}, {"output": "f2"}], "budget": {"population": pop, "generations": 1},
           "convergence": None, "seed": 1}
    load0 = os.getloadavg()[0]
    _, t1, c1 = _run(doc, folder, "serial", workers=1)
    r2, t2, c2 = _run(doc, folder, "pool", workers=2)
    return {"evaluations": len(r2), "busy_s_per_evaluation": busy_s, "serial_s": t1, "pool2_s": t2,
            "serial_cpu_s": c1, "pool2_cpu_s": c2, "speedup_pool2_over_serial": t1 / t2,
            "cpu_count": os.cpu_count(), "load_average_1min_before": load0,
            "load_average_1min": os.getloadavg()[0]}


def dask_speedup(busy_s: float, n_evals: int, folder: Path, workers: list[int]) -> list[dict]:
    """Serial vs a LocalCluster of n workers on the CPU-bound ZDT1 study: speed-up and identity."""
    import distributed
    from tests._study_util import strip_times
    pop = n_evals // 2
    doc = {"schema": "study/1", "name": "speed", "family": "zdt1", "family_params": {"busy_s": busy_s},
           "variables": [{"name": f"x{i}", "lower": 0, "upper": 1} for i in range(1, 4)],
           "objectives": [{"output": "f1"}, {"output": "f2"}], "budget": {"population": pop, "generations": 1},
           "convergence": None, "seed": 1}
    ref, t1, _ = _run(doc, folder, "dask-serial", workers=1)
    out = []
    for n in workers:
        with distributed.LocalCluster(n_workers=n, threads_per_worker=1, processes=True,
                                      dashboard_address=None) as cl:
            t0 = time.perf_counter()
            Study(parse_study(doc), folder / f"dask{n}.jsonl", dask=cl.scheduler_address).run()
            tn = time.perf_counter() - t0
        recs = read_archive(folder / f"dask{n}.jsonl").records
        out.append({"workers": n, "serial_s": t1, "dask_s": tn, "speedup": t1 / tn,
                    "identical_archive": strip_times(recs) == strip_times(ref), "evaluations": len(recs)})
    return out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--plain-evals", type=int, default=3000)
    ap.add_argument("--surrogate-evals", type=int, default=1000)
    ap.add_argument("--seeds", type=int, nargs="+", default=[1, 2, 3])
    ap.add_argument("--jobs", type=int, default=2, help="seeds run side by side (each run serial)")
    ap.add_argument("--busy-s", type=float, default=0.25)
    ap.add_argument("--pool-evals", type=int, default=40)
    ap.add_argument("--skip-pool", action="store_true")
    ap.add_argument("--quick", action="store_true", help="small sizes (smoke run)")
    ap.add_argument("--dask-workers", type=int, nargs="*", default=[2, 4])
    ap.add_argument("--dask-only", action="store_true", help="only the Dask scale-out part")
    a = ap.parse_args()
    if a.quick:
        a.plain_evals, a.surrogate_evals, a.pool_evals, a.busy_s, a.seeds = 1000, 300, 16, 0.1, a.seeds[:1]
    with tempfile.TemporaryDirectory() as d:
        d = Path(d)
        if a.dask_workers:
            for r in dask_speedup(a.busy_s, a.pool_evals, d, a.dask_workers):
                print(f"dask LocalCluster {r['workers']} workers: {r['dask_s']:.2f} s vs serial {r['serial_s']:.2f} s "
                      f"-> speed-up {r['speedup']:.2f}x; archive identical to serial: {r['identical_archive']} "
                      f"({r['evaluations']} records; load average {os.getloadavg()[0]:.1f})", flush=True)
        if a.dask_only:
            return
        sp = None
        if not a.skip_pool:
            sp = pool_speedup(a.busy_s, a.pool_evals, d)
            print(f"process pool: serial {sp['serial_s']:.2f} s ({sp['serial_cpu_s']:.2f} s CPU), 2 workers "
                  f"{sp['pool2_s']:.2f} s ({sp['pool2_cpu_s']:.2f} s CPU incl. workers) -> speed-up "
                  f"{sp['speedup_pool2_over_serial']:.2f}x (target >= 1.7x on 2 free cores; load average "
                  f"{sp['load_average_1min_before']:.1f} before, {sp['load_average_1min']:.1f} after)", flush=True)
        from concurrent.futures import ProcessPoolExecutor
        import multiprocessing
        with ProcessPoolExecutor(max_workers=max(1, a.jobs), mp_context=multiprocessing.get_context("spawn")) as ex:
            res = list(ex.map(surrogate_vs_plain, [a.plain_evals] * len(a.seeds), [a.surrogate_evals] * len(a.seeds),
                              [str(d)] * len(a.seeds), a.seeds))
        for sv in res:
            reached = sv["surrogate_evals_to_reach_plain_hv"]
            print(f"seed {sv['seed']}: hypervolume (normalised) plain NSGA-II {sv['plain_hv']:.4f} after "
                  f"{sv['plain_evaluations']} evaluations; surrogate {sv['surrogate_hv']:.4f} after "
                  f"{sv['surrogate_evaluations']} ({sv['surrogate_cpu_s']:.0f} s CPU); "
                  + (f"reached plain's with {reached} -> {sv['evaluation_ratio_plain_over_surrogate']:.2f}x fewer"
                     if reached else "did NOT reach plain's within its budget"), flush=True)
        gap = [sv["surrogate_hv"] - sv["plain_hv"] for sv in res]
        need = [sv["surrogate_evals_to_reach_plain_hv"] for sv in res]
        print(f"over seeds {a.seeds}: surrogate HV at {a.surrogate_evals} minus plain HV at {a.plain_evals}: "
              f"mean {np.mean(gap):+.4f}, worst {min(gap):+.4f}; evaluations the surrogate needed to reach "
              f"plain's HV: {need} (target: all <= {a.surrogate_evals}, ratio >= 3x); load average now "
              f"{os.getloadavg()[0]:.1f}")
        print(json.dumps({"pool": sp, "surrogate": res}, indent=1, default=float))


if __name__ == "__main__":
    main()
