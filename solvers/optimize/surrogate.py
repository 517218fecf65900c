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
    """Predicted values (GP: lower confidence bound μ − σ, optimistic where unexplored)."""
    cols = []
    for m in models:
        if kind == "gp":
            mu, sd = m.predict(X, return_std=True)
            cols.append(mu - sd)
        else:
            cols.append(m.predict(X))
    return np.column_stack(cols)


def prescreen(study, candidates: np.ndarray, n: int, gen: int) -> np.ndarray:
    """Pick ``n`` of ``candidates`` for expensive evaluation (never ones already evaluated).

    The models predict the model *outputs* that the objectives and penalties use; F is
    composed from the predictions exactly as for real results (so the penalty cutoffs
    act sharply). Candidates are ranked together with the evaluated unpenalised front
    (real F): first those no evaluated design dominates, then by crowding distance in
    their front — promising and spread out.
    """
    from pymoo.util.nds.non_dominated_sorting import NonDominatedSorting
    from .objectives import compose
    from .spread import crowding_distance
    spec = study.spec
    kind = spec.surrogate["model"]
    keep = [i for i, x in enumerate(candidates) if study._find_known(x) is None]
    cand = candidates[keep] if keep else candidates
    feas = np.array([not np.any(study.constraint_values(x) > 0) for x in cand]) if len(cand) else np.zeros(0, bool)
    if feas.any():
        cand = cand[feas]
    if len(cand) <= n:
        return cand
    ok = [r for r in study.records if r["status"] == "ok" and r.get("outputs")]
    ok = ok[-MAX_TRAIN:]
    names = list(dict.fromkeys([o.output for o in spec.objectives] + [p.output for p in spec.penalties]))
    span = study.xu - study.xl
    Xt = (np.array([[r["inputs"][k] for k in study.names] for r in ok], float) - study.xl) / span
    Yt = np.array([[r["outputs"][k] for k in names] for r in ok], float)
    models = fit_models(Xt, Yt, kind, spec.seed)
    Yp = predict(models, (cand - study.xl) / span, kind)
    Fp = np.array([compose(dict(zip(names, y)), spec.objectives, spec.penalties)[0] for y in Yp])
    front = np.array([r["F"] for r in ok if (r.get("penalty") or 0.0) <= 0.0], float).reshape(-1, Fp.shape[1])
    U = np.vstack([front, Fp])
    fronts = NonDominatedSorting().do(U)
    order: list[int] = []
    nf = len(front)
    for fr in fronts:
        fr = np.asarray(fr, int)
        cd = crowding_distance(U[fr]) if len(fr) > 2 else np.full(len(fr), np.inf)
        cands = [(-(cd[k]), int(i) - nf) for k, i in enumerate(fr) if i >= nf]
        cands.sort()
        order += [j for _, j in cands]
        if len(order) >= n:
            break
    return cand[np.sort(np.asarray(order[:n], int))]
