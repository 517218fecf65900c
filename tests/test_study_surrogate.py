"""Surrogate-assisted mode: for the same expensive evaluations it reaches a higher
hypervolume than plain NSGA-II, and it never sends an already-evaluated design."""
import numpy as np

from solvers.insight import hypervolume_history
from solvers.optimize import Study, parse_study, read_archive
from tests._study_util import zdt1_doc


def _hv(tmp_path, name, **extra):
    doc = zdt1_doc(pop=20, seed=4, archive=f"{name}.jsonl", **extra)
    Study(parse_study(doc), tmp_path / f"{name}.jsonl", workers=1).run()
    recs = read_archive(tmp_path / f"{name}.jsonl").records
    return recs, dict(hypervolume_history(recs, [1.1, 1.1]))


def test_surrogate_beats_plain_at_equal_expensive_evaluations(tmp_path):
    _, plain = _hv(tmp_path, "plain", budget={"population": 20, "generations": 2})          # 60 evaluations
    recs, sur = _hv(tmp_path, "sur", budget={"population": 20, "generations": 50, "max_evaluations": 60},
                    surrogate={"model": "gp", "candidates": 300, "evaluations_per_generation": 5})
    n = max(plain)
    assert max(sur) == n == 60
    assert sur[n] > plain[n] + 0.05
    X = np.array([list(r["inputs"].values()) for r in recs if r["status"] == "ok"])
    assert len(np.unique(X, axis=0)) == len(X)
