"""Budgeted confirmation of a multi-fidelity study (issue 17): the screened APOF is confirmed
in order of crowding distance up to ``confirm.budget``; only confirmed designs are reported,
and the result says how many screened-front designs stay unconfirmed.

The crowding distance is recomputed here from its definition (Deb et al. 2002: per
objective, the normalised gap between a point's two neighbours, infinite at the ends)
rather than with the library the study uses."""
import math

import numpy as np

from solvers.insight import apof, nondominated_mask
from solvers.optimize import Study, parse_study, read_archive
from tests._study_util import zdt1_doc


def _crowding(F: np.ndarray) -> np.ndarray:
    n, m = F.shape
    d = np.zeros(n)
    for j in range(m):
        o = np.argsort(F[:, j], kind="stable")
        span = F[o[-1], j] - F[o[0], j]
        d[o[0]] = d[o[-1]] = np.inf
        if span > 0:
            d[o[1:-1]] += (F[o[2:], j] - F[o[:-2], j]) / span
    return d


def _screened_front(recs):
    scr = [r for r in recs if r["status"] == "screened" and (r.get("penalty") or 0) <= 0]
    uniq = {}
    for r in scr:                                     # duplicate_tolerance 1e-9: exact inputs
        uniq.setdefault(tuple(r["inputs"].values()), r)
    scr = list(uniq.values())
    F = np.array([r["F"] for r in scr], float)
    return [r for r, k in zip(scr, nondominated_mask(F)) if k]


def test_budgeted_confirmation_takes_the_least_crowded_front_designs_and_reports_the_rest(tmp_path):
    budget = 5
    doc = zdt1_doc(pop=12, gens=3, seed=4, family_params={"f2_bias": 0.4},
                   confirm={"family_params": {"f2_bias": 0.0}, "budget": budget})
    res = Study(parse_study(doc), tmp_path / "z.archive.jsonl", workers=1).run()
    recs = read_archive(tmp_path / "z.archive.jsonl").records
    front = _screened_front(recs)
    assert len(front) > budget + 2                    # the budget binds
    confirmed = [r for r in recs if r.get("fidelity") == "confirm"]
    assert len(confirmed) == budget == res.confirmed
    assert res.unconfirmed == len(front) - budget
    # the confirmed ones are the budget largest crowding distances of the screened front
    cd = _crowding(np.array([r["F"] for r in front], float))
    ranked = sorted(range(len(front)), key=lambda i: (-cd[i], front[i]["id"]))
    assert {r["screened_id"] for r in confirmed} == {front[i]["id"] for i in ranked[:budget]}
    assert sum(np.isinf(cd)) >= 2                     # both ends of the front are among them
    # each is the exact model's result; the reported APOF is the non-dominated confirmed set
    for r in confirmed:
        x = [r["inputs"][f"x{i + 1}"] for i in range(3)]
        g = 1 + 9 * (x[1] + x[2]) / 2
        assert math.isclose(r["outputs"]["f2"], g * (1 - math.sqrt(x[0] / g)), rel_tol=0, abs_tol=1e-12)
    rep = apof(recs)
    Fc = np.array([r["F"] for r in confirmed], float)
    assert res.apof_size == len(rep) == int(nondominated_mask(Fc).sum())
    assert all(r.get("fidelity") == "confirm" for r in rep)
    assert any(f"{len(front) - budget} unconfirmed" in m for m in res.messages)
    # a resume with a larger budget confirms only the next designs in the same order
    doc2 = dict(doc, confirm={"family_params": {"f2_bias": 0.0}, "budget": budget + 3})
    res2 = Study(parse_study(doc2), tmp_path / "z.archive.jsonl", workers=1).run(resume=True)
    recs2 = read_archive(tmp_path / "z.archive.jsonl").records
    conf2 = [r for r in recs2 if r.get("fidelity") == "confirm"]
    assert len(conf2) == budget + 3 == res2.confirmed and res2.unconfirmed == len(front) - budget - 3
    assert {r["screened_id"] for r in conf2} == {front[i]["id"] for i in ranked[:budget + 3]}
