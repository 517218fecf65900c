"""Surrogate-assisted pre-screening (beyond the dissertation).

Each generation NSGA-II makes many candidate offspring; models of every objective
fitted to the archive (Gaussian processes with a Matérn-5/2 kernel, or random forests)
predict them, and only the ``n`` most promising (rank and crowding on the predicted
objectives, constraints exact) are sent to the expensive model. A GP's prediction is
taken as the lower confidence bound μ − σ so unexplored regions stay attractive.
Everything is deterministic for a seed (fixed kernel start, no optimiser restarts).
"""
from __future__ import annotations

import warnings

import numpy as np

__all__ = ["fit_models", "predict", "prescreen"]

#: at most this many archive designs train a GP (the most recent ones)
MAX_TRAIN = 400


def fit_models(X: np.ndarray, Y: np.ndarray, kind: str = "gp", seed: int = 0) -> list:
    """One model per column of Y on X (already scaled to [0, 1])."""
    models = []
    for j in range(Y.shape[1]):
        if kind == "forest":
            from sklearn.ensemble import RandomForestRegressor
            m = RandomForestRegressor(n_estimators=100, random_state=seed, n_jobs=1, min_samples_leaf=2)
        else:
            from sklearn.gaussian_process import GaussianProcessRegressor
            from sklearn.gaussian_process.kernels import ConstantKernel, Matern, WhiteKernel
            k = ConstantKernel(1.0, (1e-3, 1e3)) * Matern(length_scale=np.full(X.shape[1], 0.5),
                                                          length_scale_bounds=(1e-2, 1e2), nu=2.5) \
                + WhiteKernel(1e-6, (1e-10, 1e-1))
            m = GaussianProcessRegressor(kernel=k, normalize_y=True, n_restarts_optimizer=0, random_state=seed)
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            m.fit(X, Y[:, j])
        models.append(m)
    return models


def predict(models: list, X: np.ndarray, kind: str = "gp") -> np.ndarray:
    """Predicted objectives (GP: lower confidence bound μ − σ)."""
    cols = []
    for m in models:
        if kind == "gp":
            mu, sd = m.predict(X, return_std=True)
            cols.append(mu - sd)
        else:
            cols.append(m.predict(X))
    return np.column_stack(cols)


def prescreen(study, candidates: np.ndarray, n: int, gen: int) -> np.ndarray:
    """Pick ``n`` of ``candidates`` for expensive evaluation (never ones already evaluated)."""
    from pymoo.operators.survival.rank_and_crowding import RankAndCrowding
    spec = study.spec
    kind = spec.surrogate["model"]
    # candidates not already in the archive (their results would be reused anyway)
    keep = [i for i, x in enumerate(candidates) if study._find_known(x) is None]
    cand = candidates[keep] if keep else candidates
    if len(cand) <= n:
        return cand
    ok = [r for r in study.records if r["status"] == "ok" and r.get("F") is not None]
    ok = ok[-MAX_TRAIN:]
    span = study.xu - study.xl
    Xt = np.array([[r["inputs"][k] for k in study.names] for r in ok], float)
    Xt = (Xt - study.xl) / span
    Yt = np.array([r["F"] for r in ok], float)
    models = fit_models(Xt, Yt, kind, spec.seed)
    Fp = predict(models, (cand - study.xl) / span, kind)
    G = np.array([np.concatenate([study.constraint_values(x), [0.0]]) for x in cand])
    pop = study._pop(cand, Fp, G)
    idx = RankAndCrowding().do(study.problem(), pop, n_survive=n, random_state=study._rng(gen, 3),
                               return_indices=True)
    return cand[np.sort(np.asarray(idx, int))]
