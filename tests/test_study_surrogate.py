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


def _exact_hvi(front, c, ref):
    from pymoo.indicators.hv import HV
    hv = HV(ref_point=ref)
    return hv(np.vstack([front, c])) - hv(front)


def test_greedy_batch_follows_exact_hypervolume_improvement():
    """The Monte-Carlo hypervolume improvement picks what exact HV (pymoo) would: each greedy
    pick is within 5 % of the best exact improvement over the front plus earlier picks."""
    from solvers.optimize.surrogate import greedy_hvi
    rng = np.random.default_rng(3)
    t = np.linspace(0, 1, 8)
    front = np.column_stack([t, 1 - np.sqrt(t), (1 - t) ** 2])     # 3 objectives, each spans [0, 1]
    C = rng.random((60, 3)) * 0.9 + 0.05
    picks = greedy_hvi(front, C, np.ones(len(C), bool), 3, np.random.default_rng(0), n_samples=200_000)
    ref = np.full(3, 1.1)
    have = front.copy()
    for p in picks:
        gains = np.array([_exact_hvi(have, c, ref) for c in C])
        assert gains.max() > 0
        assert gains[p] >= 0.95 * gains.max()
        have = np.vstack([have, C[p]])
    # candidates not eligible (predicted penalised) come last
    elig = np.ones(len(C), bool)
    best = int(np.argmax([_exact_hvi(front, c, ref) for c in C]))
    elig[best] = False
    assert best not in greedy_hvi(front, C, elig, 3, np.random.default_rng(0), n_samples=50_000)


def test_local_moves_stay_in_the_box_and_near_the_front():
    from solvers.optimize.surrogate import local_candidates
    FX = np.array([[0.3, 0.6, 0.5], [0.2, 0.8, 0.7]])
    L = local_candidates(FX, 500, np.random.default_rng(1), step=0.03)
    assert L.shape == (500, 3) and L.min() >= 0 and L.max() <= 1
    assert local_candidates(np.array([[0.0, 1.0]]), 200, np.random.default_rng(2)).min() >= 0
    d = np.min(np.abs(L[:, None, :] - FX[None]).max(axis=2), axis=1)
    assert np.all(d < 0.2) and np.mean(d > 0) > 0.99
