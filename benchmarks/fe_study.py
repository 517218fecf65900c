"""Benchmark: the BTSCM design study on the real FE (issue 17), multi-fidelity.

Runs ``sessions/btscm-fe.study.json`` (coarse-mesh screening pre-screened by the GP
surrogate, confirmation of the screened APOF on the default mesh) with the budget given
here, in a fresh folder with a fresh evaluation cache, and prints the wall time, the CPU
seconds of this process and its workers, the FE-run counts (screening, confirmation)
and the confirmed APOF size. ``--confirm-budget N`` confirms at most N designs of the
screened APOF, in order of crowding distance on it (``confirm.budget`` of the study file,
:meth:`solvers.optimize.Study.confirmation_order`); the reported APOF is the non-dominated
set of the confirmed designs only, and the screened-front designs left unconfirmed are
counted in the output. The wall time of each phase (search, confirmation) is printed. With ``--compare`` it then runs plain NSGA-II on the coarse
mesh with ``--plain-factor`` times as many FE runs and prints both hypervolumes
(normalised together over the union of both screened fronts; reference point 1.1), the
ratio and both run counts. Issue 17 targets: population 40 × ≥ 10 generations in
≤ 60 min wall on 2 cores; surrogate ≥ 98 % of plain's hypervolume at 3× the runs.

With ``--select btscm|fscm`` it instead does the §2.6 / §5.5.1 selection
(:func:`solvers.insight.select_designs`, ``SELECTION_2_6`` / ``SELECTION_5_5``) on the APOF
of an archive (``--archive``, with its study file ``--study``) or, without one, of a small
plain coarse-mesh FE study run here (``--pop`` × ``--gens``, no surrogate, no confirmation:
every record is a coarse-mesh ``ok`` result, so it is a coarse-mesh APOF, said in the
output); each set member is run in the other stroke with the same family parameters, and
the sets, the stroke ratios and the chosen designs are printed next to BTSCM456A/354B
(Table 2.4, ζUD 1.24 / 1.86) or FSCM474A/145B (Table 5.3).

Usage: ``python benchmarks/fe_study.py [--pop 40] [--gens 10] [--per-gen 25] [--workers 2]
[--confirm-budget 60] [--keep DIR] [--compare] [--plain-factor 3]
[--select btscm|fscm [--archive A --study S]]``. The issue-17 measurement (idle machine):
``python benchmarks/fe_study.py --pop 40 --gens 10 --per-gen 25 --workers 2 --confirm-budget 60``.
"""
from __future__ import annotations

import argparse
import json
import os
import resource
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

from solvers.insight import nondominated_mask  # noqa: E402
from solvers.optimize import Study, parse_study, read_archive  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]


def _cpu() -> float:
    me, ch = resource.getrusage(resource.RUSAGE_SELF), resource.getrusage(resource.RUSAGE_CHILDREN)
    return me.ru_utime + me.ru_stime + ch.ru_utime + ch.ru_stime


def _run(doc: dict, folder: Path, workers: int, phases: dict | None = None):
    t0, c0 = time.perf_counter(), _cpu()

    def progress(frac, msg):                      # the moment the confirmation phase starts
        if phases is not None and msg.startswith("confirming") and "confirm_start" not in phases:
            phases["confirm_start"] = time.perf_counter() - t0
    res = Study(parse_study(doc), folder / doc["archive"], workers=workers).run(progress=progress)
    return res, time.perf_counter() - t0, _cpu() - c0, read_archive(folder / doc["archive"]).records


def _front(records, status: str) -> np.ndarray:
    F = np.array([r["F"] for r in records if r["status"] == status and (r.get("penalty") or 0) <= 0], float)
    return F[nondominated_mask(F)] if len(F) else F


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--pop", type=int, default=40)
    ap.add_argument("--gens", type=int, default=10)
    ap.add_argument("--per-gen", type=int, default=25, help="FE runs a generation chosen by the surrogate")
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--confirm-budget", type=int, default=None,
                    help="confirm at most this many screened-APOF designs, in crowding-distance order (default: all)")
    ap.add_argument("--keep", help="run in this folder (kept) instead of a temporary one")
    ap.add_argument("--compare", action="store_true")
    ap.add_argument("--plain-factor", type=float, default=3.0)
    ap.add_argument("--select", choices=("btscm", "fscm"), help="the §2.6 / §5.5.1 selection (see above)")
    ap.add_argument("--archive", help="with --select: an existing archive (default: run a small study)")
    ap.add_argument("--study", help="with --archive: its study file")
    a = ap.parse_args()
    if a.select:
        return select(a)
    base = json.loads((ROOT / "sessions" / "btscm-fe.study.json").read_text())
    if a.confirm_budget is not None and a.confirm_budget < 0:
        raise SystemExit(f"--confirm-budget = {a.confirm_budget} is not allowed; give a count >= 0")
    doc = dict(base, budget={"population": a.pop, "generations": a.gens}, convergence=None,
               surrogate=dict(base["surrogate"], evaluations_per_generation=a.per_gen),
               confirm=dict(base["confirm"], budget=a.confirm_budget))
    if a.keep:
        Path(a.keep).mkdir(parents=True, exist_ok=True)
    with (tempfile.TemporaryDirectory() if not a.keep else _Keep(a.keep)) as tmp:
        tmp = Path(tmp)
        phases: dict = {}
        res, wall, cpu, recs = _run(doc, tmp, a.workers, phases)
        n_scr = sum(1 for r in recs if r["status"] == "screened" or
                    (r["status"] == "failed" and r.get("fidelity") != "confirm"))
        n_conf = sum(1 for r in recs if r.get("fidelity") == "confirm")
        print(f"BTSCM FE study, population {a.pop} x {res.generations} generations, {a.per_gen} FE runs a "
              f"generation after the initial population, {a.workers} worker(s):")
        print(f"  wall {wall / 60:.1f} min, CPU {cpu / 60:.1f} min (this process + workers; load average "
              f"{os.getloadavg()[0]:.1f})")
        t_conf = phases.get("confirm_start", wall)
        n_bad = sum(1 for r in recs if r.get("fidelity") == "confirm" and r["status"] != "ok")
        print(f"  search {t_conf / 60:.1f} min wall, confirmation {(wall - t_conf) / 60:.1f} min wall")
        print(f"  FE runs: {n_scr} coarse-mesh screening + {n_conf} default-mesh confirmation = {n_scr + n_conf}; "
              f"screened APOF {res.confirmed + res.unconfirmed} designs, {res.confirmed} confirmed "
              f"(budget {'all' if a.confirm_budget is None else a.confirm_budget}, crowding-distance order; "
              f"{n_bad} of them failed at the default mesh), {res.unconfirmed} unconfirmed and not reported; "
              f"reported (confirmed) APOF {res.apof_size} designs")
        for m in res.messages:
            print("  " + m)
        if not a.compare:
            return
        n_plain = int(round(a.plain_factor * n_scr))
        plain = dict(doc, name="btscm-fe-plain", archive="plain.archive.jsonl", surrogate=None, confirm=None,
                     budget={"population": a.pop, "generations": 10 ** 6, "max_evaluations": n_plain})
        pres, pwall, pcpu, precs = _run(plain, tmp, a.workers)
        fs, fp = _front(recs, "screened"), _front(precs, "ok")
        both = np.vstack([fs, fp])
        lo, hi = both.min(axis=0), both.max(axis=0)
        from pymoo.indicators.hv import HV
        hv = HV(ref_point=np.full(both.shape[1], 1.1))
        norm = lambda F: (F - lo) / np.where(hi > lo, hi - lo, 1.0)  # noqa: E731
        h_s, h_p = float(hv(norm(fs))), float(hv(norm(fp)))
        print(f"coarse mesh: surrogate-assisted HV {h_s:.4f} with {n_scr} FE runs; plain NSGA-II HV {h_p:.4f} "
              f"with {pres.evaluations} FE runs ({pwall / 60:.1f} min wall); ratio {h_s / h_p:.3f} "
              f"(target >= 0.98)")


class _Keep:
    def __init__(self, path):
        self.path = path

    def __enter__(self):
        return self.path

    def __exit__(self, *exc):
        return None


def select(a) -> None:
    """--select: the §2.6 / §5.5.1 selection table (see the module docstring)."""
    from solvers.insight import SELECTION_2_6, SELECTION_5_5, select_designs
    from solvers.optimize.families.base import evaluate_design
    spec_sel = SELECTION_2_6 if a.select == "btscm" else SELECTION_5_5
    if a.archive:
        doc = json.loads(Path(a.study).read_text())
        recs, n_fe, cpu, what = read_archive(a.archive).records, None, 0.0, f"archive {a.archive}"
    else:
        base = json.loads((ROOT / "sessions" / f"{a.select}-fe.study.json").read_text())
        doc = dict(base, budget={"population": a.pop, "generations": a.gens}, convergence=None, surrogate=None,
                   confirm=None, cache=None, archive="select.archive.jsonl")
        tmp = Path(tempfile.mkdtemp())
        res, wall, cpu, recs = _run(doc, tmp, a.workers)
        n_fe = sum(1 for r in recs if r["status"] in ("ok", "failed"))
        what = (f"a plain coarse-mesh study run here (population {a.pop} x {res.generations} generations, {n_fe} FE "
                f"runs, {cpu / 60:.1f} min CPU): a coarse-mesh APOF, not the dissertation's 3000-design one")
    params = dict(doc["family_params"])
    other_params = dict(params, case=spec_sel.other_case)
    c0 = _cpu()
    n_other = [0]

    def other(rec):
        n_other[0] += 1
        p = other_params
        if rec.get("fidelity") == "confirm" and doc.get("confirm"):
            p = dict(other_params, **doc["confirm"]["family_params"])
        out = evaluate_design(doc["family"], p, rec["inputs"])
        if out["status"] != "ok":
            raise RuntimeError(f"{spec_sel.other_case} run failed for {rec['inputs']}: {out['error']}")
        return out["outputs"]
    sel = select_designs(recs, spec_sel, other)
    names = [v["name"] for v in doc["variables"]]
    print(f"§{'2.6' if a.select == 'btscm' else '5.5.1'} selection on {what}; {n_other[0]} {spec_sel.other_case} "
          f"FE runs for the set members ({(_cpu() - c0) / 60:.1f} min CPU)")
    for r in sel.rows:
        print(f"  {r['step']:2d}  {r['criteria']:34s} {r['remaining']:5d}")
    for k, st in sel.sets.items():
        print("  " + "; ".join(f"{r['criteria']}: {r['remaining']}" for r in st["rows"]))
    print(f"  {'set':3s} {'members':>7s}  {'chosen (ours)':48s} {spec_sel.ratio_name:>9s}   dissertation")
    for row in sel.table(spec_sel, names):
        ours = ("none (empty set)" if row["ours"] is None else
                ", ".join(f"{n}={v:.4g}" for n, v in row["ours"].items()))
        sc = "—" if row["score"] is None else f"{row['score']:.3f}"
        ref = ", ".join(f"{n}={v:.4g}" for n, v in row["reference_inputs"].items())
        rs = "" if row["reference_score"] is None else f", {spec_sel.ratio_name} {row['reference_score']}"
        print(f"  {row['set']:3s} {row['members']:7d}  {ours:48s} {sc:>9s}   {row['reference']} ({ref}{rs})")


if __name__ == "__main__":
    main()
