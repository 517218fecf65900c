"""Benchmark of design studies; prints ratios measured in this run.

1. Surrogate-assisted vs plain NSGA-II on the FSCM problem (``fscm_standin``: the cheap
   stand-in calibrated to FSCM474A, since the FE family is not wired in yet), same seed:
   hypervolume reached against expensive evaluations. Target: the surrogate mode reaches
   plain NSGA-II's hypervolume at 3000 evaluations with at most 1000.
2. Process-pool speed-up on 2 workers vs serial on the same CPU-bound study
   (ZDT1 with ``busy_s`` of CPU per evaluation). Target ≥ 1.7× on 2 free cores.

Usage: ``python benchmarks/study.py [--plain-evals 3000] [--surrogate-evals 1000] [--quick]``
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


def _run(doc: dict, folder: Path, name: str, workers: int = 1) -> tuple[list[dict], float]:
    t0 = time.perf_counter()
    Study(parse_study(doc), folder / f"{name}.jsonl", workers=workers).run()
    return read_archive(folder / f"{name}.jsonl").records, time.perf_counter() - t0


def surrogate_vs_plain(plain_evals: int, sur_evals: int, folder: Path) -> dict:
    base = json.loads((ROOT / "sessions" / "fscm.study.json").read_text())
    base["convergence"] = None
    pop = base["budget"]["population"]
    plain = dict(base, budget={"population": pop, "generations": plain_evals // pop - 1})
    sur = dict(base, budget={"population": pop, "generations": 10_000, "max_evaluations": sur_evals},
               surrogate={"model": "gp", "candidates": 1000, "evaluations_per_generation": 20})
    rp, tp = _run(plain, folder, "plain")
    rs, ts = _run(sur, folder, "surrogate")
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
    hp = hypervolume_history(normalised(rp), ref, every=50)
    hs = hypervolume_history(normalised(rs), ref, every=10)
    target = hp[-1][1]
    reached = next((n for n, h in hs if h >= target), None)
    return {"plain_evaluations": hp[-1][0], "plain_hv": target, "plain_seconds": tp,
            "surrogate_evaluations": hs[-1][0], "surrogate_hv": hs[-1][1], "surrogate_seconds": ts,
            "surrogate_evals_to_reach_plain_hv": reached,
            "evaluation_ratio_plain_over_surrogate": (hp[-1][0] / reached) if reached else None,
            "plain_hv_at": {n: h for n, h in hp if n in (500, 1000, 2000, 3000)},
            "surrogate_hv_at": {n: h for n, h in hs if n in (200, 500, 1000)}}


def pool_speedup(busy_s: float, n_evals: int, folder: Path) -> dict:
    pop = n_evals // 2
    doc = {"schema": "study/1", "name": "speed", "family": "zdt1", "family_params": {"busy_s": busy_s},
           "variables": [{"name": f"x{i}", "lower": 0, "upper": 1} for i in range(1, 4)],
           "objectives": [{"output": "f1"}, {"output": "f2"}], "budget": {"population": pop, "generations": 1},
           "convergence": None, "seed": 1}
    _, t1 = _run(doc, folder, "serial", workers=1)
    r2, t2 = _run(doc, folder, "pool", workers=2)
    return {"evaluations": len(r2), "busy_s_per_evaluation": busy_s, "serial_s": t1, "pool2_s": t2,
            "speedup_pool2_over_serial": t1 / t2, "cpu_count": os.cpu_count(),
            "load_average_1min": os.getloadavg()[0]}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--plain-evals", type=int, default=3000)
    ap.add_argument("--surrogate-evals", type=int, default=1000)
    ap.add_argument("--busy-s", type=float, default=0.25)
    ap.add_argument("--pool-evals", type=int, default=40)
    ap.add_argument("--quick", action="store_true", help="small sizes (smoke run)")
    a = ap.parse_args()
    if a.quick:
        a.plain_evals, a.surrogate_evals, a.pool_evals, a.busy_s = 1000, 300, 16, 0.1
    with tempfile.TemporaryDirectory() as d:
        d = Path(d)
        sp = pool_speedup(a.busy_s, a.pool_evals, d)
        print(f"process pool: serial {sp['serial_s']:.2f} s, 2 workers {sp['pool2_s']:.2f} s -> "
              f"speed-up {sp['speedup_pool2_over_serial']:.2f}x (target >= 1.7x on 2 free cores; "
              f"load average now {sp['load_average_1min']:.1f})")
        sv = surrogate_vs_plain(a.plain_evals, a.surrogate_evals, d)
        reached = sv["surrogate_evals_to_reach_plain_hv"]
        print(f"hypervolume (normalised): plain NSGA-II {sv['plain_hv']:.4f} after {sv['plain_evaluations']} "
              f"evaluations; surrogate {sv['surrogate_hv']:.4f} after {sv['surrogate_evaluations']}")
        if reached:
            print(f"surrogate mode reached plain's hypervolume with {reached} evaluations -> "
                  f"ratio {sv['evaluation_ratio_plain_over_surrogate']:.2f}x fewer (target >= 3x)")
        else:
            print("surrogate mode did NOT reach plain's hypervolume within its budget")
        print(json.dumps({"pool": sp, "surrogate": sv}, indent=1, default=float))


if __name__ == "__main__":
    main()
