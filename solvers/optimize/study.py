"""A design study: NSGA-II (pymoo operators) with the GAIT features of App. B.

* initial population: evenly spaced values per variable, each column permuted;
* every design goes to the append-only archive (``archive.py``) with inputs,
  outputs, status, time and seed; a design within ``duplicate_tolerance`` of one
  already evaluated reuses its result (status ``duplicate``); designs breaking a
  linear or nonlinear constraint are recorded ``infeasible`` and never evaluated;
  failed evaluations are recorded (``failed``) and made infeasible, never fatal;
* a checkpoint per generation (atomic JSON) and ``resume``: the generation being
  evaluated when a run died is rebuilt exactly (every random stream is derived from
  (seed, generation, stage)), records already in the archive are taken from it, so
  nothing is evaluated twice and the result equals an uninterrupted run;
* stops by the spread rule (eq. B.10–B.16), by generation count or by evaluations;
* optional surrogate-assisted mode: many offspring are pre-screened on Gaussian-
  process (or forest) models of the archive, and only the most promising reach the
  expensive model.
"""
from __future__ import annotations

import math
import time
import types
from dataclasses import dataclass, field
from datetime import datetime, timezone
from pathlib import Path
from typing import Any

import numpy as np

from solvers.io import atomic_write_json, read_json
from solvers.progress import Progress, report

from .archive import ArchiveWriter, read_archive
from .cache import EvalCache, cache_key
from .families import get_family
from .objectives import compose
from .parallel import Executor, make_executor
from .spec import StudySpec, load_study
from .spread import front_spread, rank1_mask, spread_converged

__all__ = ["Study", "StudyResult", "initial_population", "run_study_file", "FAILED_F"]

#: objective value given to failed/infeasible designs (they are also infeasible, CV > 0)
FAILED_F = 1e12


def initial_population(lower: np.ndarray, upper: np.ndarray, n: int, rng: np.random.Generator) -> np.ndarray:
    """n designs: per variable n evenly spaced values from lower to upper, each column permuted (GAIT)."""
    lower, upper = np.asarray(lower, float), np.asarray(upper, float)
    t = np.linspace(0.0, 1.0, n)
    X = lower + (upper - lower) * t[:, None]
    for j in range(X.shape[1]):
        X[:, j] = X[rng.permutation(n), j]
    return X


@dataclass(frozen=True)
class StudyResult:
    """Summary of a run. ``evaluations`` = model calls (ok + failed); ``designs`` = all records."""

    evaluations: int
    designs: int
    unique: int
    apof_size: int
    generations: int
    stop_reason: str
    archive: str
    seconds: float
    corrupt_lines: int = 0
    spread_history: tuple[float, ...] = ()
    messages: tuple[str, ...] = ()
    #: multi-fidelity: designs of the screened APOF confirmed, and those left unconfirmed
    #: (over the confirmation budget; never on the reported APOF); None without ``confirm``
    confirmed: int | None = None
    unconfirmed: int | None = None

    def to_dict(self) -> dict:
        return {"evaluations": self.evaluations, "designs": self.designs, "unique": self.unique,
                "apof_size": self.apof_size, "generations": self.generations, "stop_reason": self.stop_reason,
                "archive": self.archive, "seconds": self.seconds, "corrupt_lines": self.corrupt_lines,
                "spread_history": list(self.spread_history), "messages": list(self.messages),
                "confirmed": self.confirmed, "unconfirmed": self.unconfirmed}


def _enc(v):
    if v is None:
        return None
    v = float(v)
    return "inf" if v == math.inf else "-inf" if v == -math.inf else "nan" if v != v else v


def _jnum(a) -> Any:
    """inf/nan/None-safe JSON encoding of a 1-D or 2-D sequence (inf → "inf", None → null)."""
    return [[_enc(v) for v in row] if isinstance(row, (list, tuple, np.ndarray)) else _enc(row) for row in a]


def _dec(v):
    return None if v is None else {"inf": math.inf, "-inf": -math.inf, "nan": math.nan}.get(v, v) \
        if isinstance(v, str) else float(v)


def _unjnum(a) -> np.ndarray:
    return np.array([[_dec(v) for v in row] if isinstance(row, list) else _dec(row) for row in a], float)


class Study:
    """One study: a spec, its archive file, and where evaluations run.

    ``Study(spec, archive_path, workers=None, dask=None)``; ``run(resume=False,
    progress=None) -> StudyResult``. ``workers=None`` means a local process pool
    with one process per CPU; ``workers=1`` serial; ``dask="tcp://..."`` a cluster.
    """

    def __init__(self, spec: StudySpec, archive_path: str | Path, workers: int | None = None,
                 dask: str | None = None, cache_path: str | Path | None = None):
        self.spec = spec
        self.archive_path = Path(archive_path)
        if cache_path is None and spec.cache:
            from solvers.io import confined_path
            cache_path = confined_path(self.archive_path.parent, spec.cache)
        #: evaluation cache file shared by studies (None: no cache)
        self.cache_path = None if cache_path is None else Path(cache_path)
        self.cache: EvalCache | None = None
        self.checkpoint_path = self.archive_path.with_name(self.archive_path.name + ".checkpoint.json")
        self.workers, self.dask = workers, dask
        self.family = get_family(spec.family)
        self.xl = np.array([v.lower for v in spec.variables])
        self.xu = np.array([v.upper for v in spec.variables])
        self.names = spec.names
        self._problem = None

    # ------------------------------------------------------------------ pieces
    def header(self) -> dict:
        return {"type": "header", "schema": "archive/1", "study": self.spec.name, "family": self.spec.family,
                "variables": self.names, "objectives": [o.output for o in self.spec.objectives],
                "seed": self.spec.seed}

    def inputs_of(self, x: np.ndarray) -> dict[str, float]:
        return {n: float(v) for n, v in zip(self.names, x)}

    def constraint_values(self, x: np.ndarray) -> np.ndarray:
        """Linear (Σ a·x − b) and nonlinear family constraints g(x); feasible where all ≤ 0."""
        inp = self.inputs_of(x)
        g = [sum(c * inp[k] for k, c in lc.coefficients) - lc.upper for lc in self.spec.linear]
        g += [float(self.family.constraints[n](inp, self.spec.family_params)) for n in self.spec.nonlinear]
        return np.array(g, float)

    @property
    def n_constr(self) -> int:
        return len(self.spec.linear) + len(self.spec.nonlinear) + 1   # +1: "model failed"

    def problem(self):
        if self._problem is None:
            from pymoo.core.problem import Problem
            self._problem = Problem(n_var=len(self.names), n_obj=len(self.spec.objectives),
                                    n_ieq_constr=self.n_constr, xl=self.xl, xu=self.xu)
        return self._problem

    def _G_of(self, rec: dict, x: np.ndarray) -> np.ndarray:
        g = self.constraint_values(x)
        failed = 1.0 if rec["status"] == "failed" else 0.0
        return np.concatenate([g, [failed]])

    def _F_of(self, rec: dict) -> np.ndarray:
        if rec.get("F") is not None:
            return np.array(rec["F"], float)
        return np.full(len(self.spec.objectives), FAILED_F)

    # ------------------------------------------------------------ the archive
    def _load_archive(self):
        contents = read_archive(self.archive_path)
        if contents.header is not None:
            h = contents.header
            mine = self.header()
            for k in ("family", "variables", "objectives", "seed"):
                if h.get(k) != mine[k]:
                    raise ValueError(f"archive {str(self.archive_path)!r} belongs to another study: "
                                     f"{k} = {h.get(k)!r}, this study has {mine[k]!r}")
        self.records = contents.records
        self.slot_index = {(r["gen"], r["slot"]): r for r in self.records if r.get("fidelity") != "confirm"}
        self.confirmed = {tuple(r["inputs"][n] for n in self.names): r for r in self.records
                          if r.get("fidelity") == "confirm"}
        self.by_id = {r["id"]: r for r in self.records}
        known = [r for r in self.records if r["status"] in ("ok", "failed", "screened")
                 and r.get("fidelity") != "confirm"]
        self.known_ids = [r["id"] for r in known]
        self.known_X = np.array([[r["inputs"][n] for n in self.names] for r in known], float).reshape(-1, len(self.names))
        self.next_id = max((r["id"] for r in self.records), default=-1) + 1
        return contents

    def _find_known(self, x: np.ndarray) -> int | None:
        """Id of the earliest evaluated record within tolerance of x (None if none)."""
        if not len(self.known_X):
            return None
        tol = self.spec.duplicate_tolerance * (self.xu - self.xl)
        hit = np.all(np.abs(self.known_X - x) <= tol, axis=1)
        if not hit.any():
            return None
        return min(self.known_ids[i] for i in np.flatnonzero(hit))

    def _add_known(self, rec: dict) -> None:
        x = np.array([rec["inputs"][n] for n in self.names], float)
        self.known_X = np.vstack([self.known_X, x[None, :]])
        self.known_ids.append(rec["id"])

    def evaluations(self) -> int:
        """Model runs recorded (ok, failed, screened; cached results included)."""
        return sum(1 for r in self.records if r["status"] in ("ok", "failed", "screened"))

    def evaluate_batch(self, gen: int, X: np.ndarray, executor: Executor, writer: ArchiveWriter,
                       confirm: bool = False, screened_ids: list[int] | None = None):
        """Evaluate the designs X of generation ``gen`` (slot = row); returns (F, G).

        Records already in the archive for (gen, slot) are reused (resume); designs
        are checked against constraints and earlier designs before any model call.
        In a multi-fidelity study the results are archived ``screened``; ``confirm``
        runs X with the confirmation parameters instead (no reuse of screened results)
        and archives them ``ok`` with ``fidelity`` "confirm" and ``screened_id``.
        """
        params = self.params(confirm)
        plan: list[tuple] = []
        to_eval: list[dict] = []
        batch_X: list[np.ndarray] = []
        batch_slot: list[int] = []
        tol = self.spec.duplicate_tolerance * (self.xu - self.xl)
        for i, x in enumerate(X):
            old = self.confirmed.get(tuple(float(v) for v in x)) if confirm else self.slot_index.get((gen, i))
            if old is not None and confirm:
                plan.append(("reuse", old))
                continue
            if old is not None:
                xo = np.array([old["inputs"][n] for n in self.names])
                if not np.array_equal(xo, x):
                    raise ValueError(f"archive record gen {gen} slot {i} holds a different design than this run "
                                     f"makes; the archive does not belong to this study file and seed")
                plan.append(("reuse", old))
                continue
            g = self.constraint_values(x)
            if g.size and np.any(g > 0):
                plan.append(("infeasible", g))
                continue
            src = None if confirm else self._find_known(x)
            if src is not None:
                plan.append(("dup_id", src))
                continue
            j = next((k for k, bx in zip(batch_slot, batch_X) if np.all(np.abs(bx - x) <= tol)), None)
            if j is not None:
                plan.append(("dup_slot", j))
                continue
            plan.append(("eval", len(to_eval)))
            to_eval.append(self.inputs_of(x))
            batch_X.append(x)
            batch_slot.append(i)
        results = self._cached_map(executor, to_eval, params)
        res_cache: dict[int, dict] = {}
        next_res = 0
        slot_rec: dict[int, dict] = {}
        F = np.empty((len(X), len(self.spec.objectives)))
        G = np.empty((len(X), self.n_constr))
        for i, (kind, what) in enumerate(plan):
            x = X[i]
            if kind == "reuse":
                rec = what
            else:
                rec = {"type": "eval", "id": self.next_id, "gen": gen, "slot": i, "inputs": self.inputs_of(x),
                       "outputs": None, "F": None, "penalty": None, "cv": 0.0, "status": "ok", "source": None,
                       "error": None, "time_s": 0.0, "finished_utc": None, "seed": self.spec.seed}
                if kind == "infeasible":
                    rec.update(status="infeasible", cv=float(np.sum(np.maximum(what, 0.0))),
                               error="breaks a linear/nonlinear constraint; not evaluated")
                elif kind in ("dup_id", "dup_slot"):
                    src = self.by_id[what] if kind == "dup_id" else slot_rec[what]
                    rec.update(status="duplicate", source=src["id"], outputs=src["outputs"], F=src["F"],
                               penalty=src["penalty"], error=src["error"])
                    if src["status"] == "failed":
                        rec.update(F=None)
                else:
                    while next_res <= what:
                        res_cache[next_res] = next(results)
                        next_res += 1
                    res = res_cache.pop(what)
                    rec.update(status=res["status"], outputs=res["outputs"], error=res["error"], time_s=res["time_s"])
                    if res.get("cached"):
                        rec["cached"] = True        # from the evaluation cache, not evaluated again
                    if confirm:
                        rec.update(fidelity="confirm", screened_id=screened_ids[i])
                    elif self.spec.confirm and rec["status"] == "ok":
                        rec["status"] = "screened"  # low fidelity: steers the search, never reported
                    if res["status"] == "ok":
                        try:
                            Fv, om = compose(res["outputs"], self.spec.objectives, self.spec.penalties)
                            rec.update(F=[float(v) for v in Fv], penalty=float(om))
                        except ValueError as e:
                            rec.update(status="failed", outputs=res["outputs"], error=str(e))
                rec["finished_utc"] = datetime.now(timezone.utc).isoformat(timespec="seconds")
                writer.append(rec)
                self.records.append(rec)
                if confirm:
                    self.confirmed[tuple(float(v) for v in x)] = rec
                else:
                    self.slot_index[(gen, i)] = rec
                self.by_id[rec["id"]] = rec
                self.next_id += 1
                if rec["status"] in ("ok", "failed"):
                    self._add_known(rec)
            slot_rec[i] = rec
            F[i] = self._F_of(rec)
            gi = self._G_of(rec if rec["status"] != "duplicate" else
                            {"status": "failed" if rec["F"] is None else "ok"}, x)
            G[i] = gi
        return F, G

    def params(self, confirm: bool = False) -> dict:
        """Family parameters of the search, or (``confirm``) of the confirmation runs."""
        p = dict(self.spec.family_params)
        if confirm:
            p.update(self.spec.confirm["family_params"])
        return p

    def confirmation_order(self) -> list[dict]:
        """The screened APOF (unique, unpenalised, non-dominated ``screened`` records) in the
        order confirmation takes it: decreasing crowding distance on that front (NSGA-II's
        crowding, pymoo's ``calc_crowding_distance``: the extremes of every objective first),
        ties by archive id. A budgeted confirmation runs a prefix of this list, so the
        confirmed designs spread over the whole front instead of crowding one end of it."""
        from pymoo.operators.survival.rank_and_crowding.metrics import calc_crowding_distance
        from solvers.insight import nondominated_mask
        scr = [r for r in self.records if r["status"] == "screened" and (r.get("penalty") or 0.0) <= 0.0]
        seen, cand = [], []
        tol = self.spec.duplicate_tolerance * (self.xu - self.xl)
        for r in scr:
            x = np.array([r["inputs"][n] for n in self.names], float)
            if any(np.all(np.abs(x - y) <= tol) for y in seen):
                continue
            seen.append(x)
            cand.append(r)
        if not cand:
            return []
        F = np.array([r["F"] for r in cand], float)
        nd = nondominated_mask(F)
        cand = [r for r, k in zip(cand, nd) if k]
        cd = np.asarray(calc_crowding_distance(F[nd]), float)
        return [cand[i] for i in sorted(range(len(cand)), key=lambda i: (-cd[i], cand[i]["id"]))]

    def _confirm(self, gen: int, executor: Executor, writer: ArchiveWriter) -> tuple[int, int]:
        """Run the screened APOF at the confirmation fidelity (generation ``gen``, archived
        ``ok``), at most ``confirm.budget`` designs in :meth:`confirmation_order`; returns
        (designs confirmed, run now or found in the archive; size of the screened APOF)."""
        order = self.confirmation_order()
        budget = self.spec.confirm.get("budget")
        take = order if budget is None else order[:int(budget)]
        if take:
            X = np.array([[r["inputs"][n] for n in self.names] for r in take], float)
            self.evaluate_batch(gen, X, executor, writer, confirm=True, screened_ids=[r["id"] for r in take])
        return len(take), len(order)

    def _cached_map(self, executor: Executor, to_eval: list[dict], params: dict | None = None):
        """Results of ``to_eval`` in order: from the evaluation cache where it has them, the
        rest from the executor (each written to the cache the moment it finishes)."""
        fam = self.spec.family
        params = self.spec.family_params if params is None else params
        if self.cache is None:
            yield from executor.map(fam, params, to_eval)
            return
        version = self.family.model_version()
        keys = [cache_key(fam, version, params, x) for x in to_eval]
        got = [self.cache.get(k) for k in keys]
        send = [i for i, g in enumerate(got) if g is None]
        cache = self.cache

        def store(j, res):
            i = send[j]
            cache.put(keys[i], fam, version, params, to_eval[i], res)
        stream = executor.map(fam, params, [to_eval[i] for i in send], on_result=store)
        for g in got:
            if g is None:
                yield next(stream)
            else:
                yield dict(g, cached=True)

    # --------------------------------------------------------------- NSGA-II
    def _rng(self, gen: int, stage: int) -> np.random.Generator:
        return np.random.default_rng([self.spec.seed, gen, stage])

    def _pop(self, X, F, G, rank=None, crowding=None):
        from pymoo.core.population import Population
        pop = Population.new(X=np.asarray(X, float), F=np.asarray(F, float), G=np.asarray(G, float))
        if rank is not None:
            for ind, r, c in zip(pop, rank, crowding):
                ind.set("rank", None if r is None else int(r))
                ind.set("crowding", None if c is None else float(c))
        return pop

    def _survive(self, pop, n: int, gen: int):
        from pymoo.operators.survival.rank_and_crowding import RankAndCrowding
        return RankAndCrowding().do(self.problem(), pop, n_survive=n, random_state=self._rng(gen, 1))

    def _mate(self, pop, n: int, rng: np.random.Generator):
        from pymoo.algorithms.moo.nsga2 import binary_tournament
        from pymoo.core.duplicate import DefaultDuplicateElimination
        from pymoo.core.mating import Mating
        from pymoo.operators.crossover.sbx import SBX
        from pymoo.operators.mutation.pm import PM
        from pymoo.operators.selection.tournament import TournamentSelection
        s = self.spec
        mating = Mating(TournamentSelection(func_comp=binary_tournament),
                        SBX(eta=s.crossover_eta, prob=s.crossover_prob), PM(eta=s.mutation_eta),
                        eliminate_duplicates=DefaultDuplicateElimination())
        alg = types.SimpleNamespace(tournament_type="comp_by_dom_and_crowding", random_state=rng)
        off = mating.do(self.problem(), pop, n, algorithm=alg, random_state=rng)
        return np.asarray(off.get("X"), float)

    def _offspring(self, pop, gen: int) -> np.ndarray:
        rng = self._rng(gen, 0)
        if not self.spec.surrogate:
            return self._mate(pop, self.spec.population, rng)
        from .surrogate import prescreen
        cand = self._mate(pop, self.spec.surrogate["candidates"], rng)
        return prescreen(self, cand, self.spec.surrogate["evaluations_per_generation"], gen)

    # ---------------------------------------------------------------- running
    def _save_checkpoint(self, gen, pop, spread_hist, extremes, stop) -> None:
        atomic_write_json(self.checkpoint_path, {
            "schema": "checkpoint/1", "generation": gen, "X": _jnum(pop.get("X")), "F": _jnum(pop.get("F")),
            "G": _jnum(pop.get("G")), "rank": [None if ind.get("rank") is None else int(ind.get("rank")) for ind in pop],
            "crowding": [_enc(ind.get("crowding")) for ind in pop], "spread_history": list(spread_hist),
            "extremes": None if extremes is None else _jnum(extremes), "stop_reason": stop,
            "records": len(self.records)})

    def _load_checkpoint(self):
        c = read_json(self.checkpoint_path)
        if not isinstance(c, dict) or c.get("schema") != "checkpoint/1":
            raise ValueError(f"checkpoint {str(self.checkpoint_path)!r} is not a checkpoint/1 file")
        try:
            pop = self._pop(_unjnum(c["X"]), _unjnum(c["F"]), _unjnum(c["G"]), c["rank"],
                            [_dec(v) for v in c["crowding"]])
            ext = None if c["extremes"] is None else _unjnum(c["extremes"])
            # the stop is re-decided with the (possibly enlarged) budget of the study file
            return int(c["generation"]), pop, [float(v) for v in c["spread_history"]], ext, None
        except (KeyError, TypeError, ValueError) as e:
            raise ValueError(f"checkpoint {str(self.checkpoint_path)!r} is damaged ({e}); "
                             f"delete it to restart from the archive") from None

    def _extremes(self, pop):
        cv = pop.get("CV").ravel()
        m = rank1_mask(pop.get("F"), cv)
        return front_spread(pop.get("F")[m], None)[1] if np.any(cv[m] <= 0) else None

    def _stop(self, gen: int, hist: list[float]) -> str | None:
        s = self.spec
        if s.spread_tolerance is not None and spread_converged(hist, s.stall_generations, s.spread_tolerance):
            return "spread"
        if gen >= s.generations:
            return "generations"
        if s.max_evaluations is not None and self.evaluations() >= s.max_evaluations:
            return "evaluations"
        return None

    def run(self, resume: bool = False, progress: Progress | None = None) -> StudyResult:
        """Run (or resume) the study; returns a summary. Raises ValueError if an archive
        exists and ``resume`` is False (existing work is never overwritten)."""
        t0 = time.perf_counter()
        if not resume and (self.archive_path.exists() or self.checkpoint_path.exists()):
            raise ValueError(f"archive {str(self.archive_path)!r} already exists; pass resume (--resume) to "
                             f"continue it, or choose another archive name")
        contents = self._load_archive()
        messages = [contents.message()] if contents.problems else []
        s = self.spec
        confirmed = unconfirmed = None
        gen, pop, hist, ext, stop = -1, None, [], None, None
        if resume and self.checkpoint_path.exists():
            gen, pop, hist, ext, stop = self._load_checkpoint()
        if self.cache_path is not None:
            self.cache = EvalCache(self.cache_path)
        with ArchiveWriter(self.archive_path, self.header(), contents.ends_with_newline) as writer, \
                make_executor(self.workers, self.dask) as ex, (self.cache or _Null()):
            if pop is None:
                X0 = initial_population(self.xl, self.xu, s.population, self._rng(0, 2))
                F, G = self.evaluate_batch(0, X0, ex, writer)
                pop = self._survive(self._pop(X0, F, G), s.population, 0)
                gen = 0
                ext = self._extremes(pop)
                writer.sync()
                self._save_checkpoint(gen, pop, hist, ext, None)
            from pymoo.core.population import Population
            while stop is None and (stop := self._stop(gen, hist)) is None:
                g = gen + 1
                report(progress, g / max(1, s.generations), f"generation {g}: {self.evaluations()} evaluations")
                Xo = self._offspring(pop, g)
                F, G = self.evaluate_batch(g, Xo, ex, writer)
                merged = Population.merge(pop, self._pop(Xo, F, G))
                pop = self._survive(merged, s.population, g)
                cv = pop.get("CV").ravel()
                Fp = pop.get("F")
                m = rank1_mask(Fp, cv)
                if np.any(cv[m] <= 0):
                    sg, ext = front_spread(Fp[m], ext)
                    hist.append(sg)
                gen = g
                writer.sync()
                self._save_checkpoint(gen, pop, hist, ext, None)
            if s.confirm:
                report(progress, 0.99, "confirming the screened APOF")
                n_conf, n_front = self._confirm(gen + 1, ex, writer)
                budget = self.spec.confirm.get("budget")
                confirmed, unconfirmed = n_conf, n_front - n_conf
                at = ", ".join(f"{k} = {'family default' if v is None else v}"
                               for k, v in self.spec.confirm["family_params"].items())
                messages.append(f"{n_conf} of {n_front} screened APOF designs confirmed at "
                                f"{at or 'the family defaults'} (generation {gen + 1}"
                                + ("" if budget is None else f"; budget {budget}, in crowding-distance order")
                                + f"); {unconfirmed} unconfirmed, not reported as Pareto-optimal")
            self._save_checkpoint(gen, pop, hist, ext, stop)
            if self.cache is not None:
                messages.append(f"evaluation cache {self.cache_path.name}: {self.cache.hits} results reused, "
                                f"{self.cache.stored} stored")
        from solvers.insight import apof_indices, unique_unpenalised
        uniq = unique_unpenalised(self.records, s.duplicate_tolerance, self.xl, self.xu, penalised_too=True)
        ap = apof_indices(self.records, s.duplicate_tolerance, self.xl, self.xu)
        report(progress, 1.0, f"done: {stop}")
        return StudyResult(evaluations=self.evaluations(), designs=len(self.records), unique=len(uniq),
                           apof_size=len(ap), generations=gen, stop_reason=stop, archive=str(self.archive_path),
                           seconds=time.perf_counter() - t0, corrupt_lines=len(contents.problems),
                           spread_history=tuple(hist), messages=tuple(messages), confirmed=confirmed,
                           unconfirmed=unconfirmed)


class _Null:
    def __enter__(self):
        return self

    def __exit__(self, *exc):
        return None


def run_study_file(path: str | Path, resume: bool = False, workers: int | None = None, dask: str | None = None,
                   progress: Progress | None = None) -> StudyResult:
    """Load a study file and run (or resume) it."""
    spec, archive = load_study(path)
    return Study(spec, archive, workers=workers, dask=dask).run(resume=resume, progress=progress)
