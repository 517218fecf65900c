"""Surrogate-assisted pre-screening (beyond the dissertation).

Each generation NSGA-II makes many candidate offspring (``candidates``, 10–50× the
batch), and a share of them are local moves around the evaluated front. Models of
every model output the objectives and penalties use, fitted to the archive every
generation (Gaussian processes with a Matérn-5/2 ARD kernel, or random forests),
predict them; F is composed from the predicted mean outputs exactly as for real
results (so penalty cutoffs act sharply) and made optimistic by ``exploration``·σ_F
(an uncertainty bonus). The batch of ``evaluations_per_generation`` designs is chosen
greedily by predicted hypervolume improvement over the evaluated unpenalised front
(Monte-Carlo estimate in the front's normalised box, each pick "believed" before the
next, so the batch spreads out); candidates with no predicted improvement are ranked
by how far the front dominates them (additive ε). Everything is deterministic for a
seed and generation (streams from ``(seed, generation, stage)``, fixed kernel start,
no optimiser restarts), so a resumed study equals an uninterrupted one.
"""
from __future__ import annotations

import warnings

import numpy as np

__all__ = ["fit_models", "predict", "predict_mean_std", "prescreen", "local_candidates", "greedy_hvi"]

#: at most this many archive designs train a GP (2/3 the best by non-dominated rank, 1/3 the most recent)
MAX_TRAIN = 250
#: Monte-Carlo points for the hypervolume-improvement estimate
HV_SAMPLES = 40_000
#: the sampled box starts at this normalised value (< 0: moving the front's ideal point counts too)
BOX_LOW = -0.1
#: default uncertainty bonus β in F_opt = F(μ) − β·σ_F
EXPLORATION = 1.0
#: default share of candidates made by local moves around the evaluated front
LOCAL_FRACTION = 0.3
#: standard deviation of a local move, as a fraction of (upper − lower)
LOCAL_STEP = 0.03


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


def predict_mean_std(models: list, X: np.ndarray, kind: str = "gp") -> tuple[np.ndarray, np.ndarray]:
    """Predicted mean and standard deviation of every output (forest: spread of the trees)."""
    mus, sds = [], []
    for m in models:
        if kind == "gp":
            mu, sd = m.predict(X, return_std=True)
        else:
            per_tree = np.array([t.predict(X) for t in m.estimators_])
            mu, sd = per_tree.mean(axis=0), per_tree.std(axis=0)
        mus.append(mu)
        sds.append(sd)
    return np.column_stack(mus), np.column_stack(sds)


def predict(models: list, X: np.ndarray, kind: str = "gp") -> np.ndarray:
    """Predicted values (GP: lower confidence bound μ − σ, optimistic where unexplored)."""
    mu, sd = predict_mean_std(models, X, kind)
    return mu - sd if kind == "gp" else mu


def local_candidates(front_X: np.ndarray, n: int, rng: np.random.Generator, step: float = LOCAL_STEP) -> np.ndarray:
    """n local moves in the unit box: a random front design plus a Gaussian step (σ = step) in
    one to all variables, clipped to [0, 1]."""
    if n <= 0 or not len(front_X):
        return np.zeros((0, front_X.shape[1] if front_X.ndim == 2 else 0))
    base = front_X[rng.integers(0, len(front_X), n)]
    d = base.shape[1]
    mask = rng.random((n, d)) < rng.uniform(1.0 / d, 1.0, n)[:, None]
    mask[np.arange(n), rng.integers(0, d, n)] = True
    return np.clip(base + mask * rng.normal(0.0, step, (n, d)), 0.0, 1.0)


def _dominates_samples(P: np.ndarray, S: np.ndarray, chunk: int = 256) -> np.ndarray:
    """Boolean (len(P), len(S)): point p weakly dominates sample s (p ≤ s in every objective)."""
    out = np.empty((len(P), len(S)), bool)
    for i in range(0, len(P), chunk):
        out[i:i + chunk] = np.all(P[i:i + chunk, None, :] <= S[None, :, :], axis=2)
    return out


def greedy_hvi(front: np.ndarray, Fopt: np.ndarray, eligible: np.ndarray, n: int,
               rng: np.random.Generator, n_samples: int = HV_SAMPLES) -> list[int]:
    """Indices of ``n`` rows of Fopt chosen greedily by hypervolume improvement over ``front``.

    Both are normalised by the front's ideal/nadir; the reference point is 1.1 in every
    normalised objective (as the benchmark's). The hypervolume improvement is the share
    of uniform samples of [BOX_LOW, 1.1]^m that the row dominates and nothing chosen so far
    (front or earlier picks) does. Rows not ``eligible`` or with no improvement are
    ranked afterwards by ε = max over front of min_k (F_k − p_k) (how deeply dominated).
    """
    m = Fopt.shape[1]
    if len(front):
        lo, hi = front.min(axis=0), front.max(axis=0)
    else:
        lo, hi = Fopt.min(axis=0), Fopt.max(axis=0)
    scale = np.where(hi > lo, hi - lo, 1.0)
    C = (Fopt - lo) / scale
    Pn = (front - lo) / scale
    S = BOX_LOW + rng.random((n_samples, m)) * (1.1 - BOX_LOW)
    if len(Pn):
        alive = ~_dominates_samples(Pn, S).any(axis=0)
        S = S[alive]
    idx = np.flatnonzero(eligible)
    D = _dominates_samples(C[idx], S) if len(idx) and len(S) else np.zeros((len(idx), 0), bool)
    alive = np.ones(D.shape[1], bool)
    chosen: list[int] = []
    taken = np.zeros(len(idx), bool)
    while len(chosen) < n and len(idx):
        score = D[:, alive].sum(axis=1) if alive.any() else np.zeros(len(idx), int)
        score[taken] = -1
        k = int(np.argmax(score))
        if score[k] <= 0:
            break
        chosen.append(int(idx[k]))
        taken[k] = True
        alive &= ~D[k]
    if len(chosen) < n:
        rest = np.setdiff1d(np.arange(len(C)), chosen)
        if len(Pn):
            eps = np.max(np.min(C[rest, None, :] - Pn[None, :, :], axis=2), axis=1)
        else:
            eps = np.zeros(len(rest))
        eps = eps + np.where(eligible[rest], 0.0, 1e6)        # predicted penalised last
        chosen += [int(i) for i in rest[np.argsort(eps, kind="stable")][:n - len(chosen)]]
    return chosen


def _training_set(study, ok: list[dict]) -> list[dict]:
    if len(ok) <= MAX_TRAIN:
        return ok
    from pymoo.util.nds.non_dominated_sorting import NonDominatedSorting
    F = np.array([r["F"] for r in ok], float)
    rank = np.empty(len(ok), int)
    for i, fr in enumerate(NonDominatedSorting().do(F)):
        rank[np.asarray(fr, int)] = i
    best = set(np.lexsort((-np.arange(len(ok)), rank))[:(2 * MAX_TRAIN) // 3].tolist())
    recent = [i for i in range(len(ok) - 1, -1, -1) if i not in best][:MAX_TRAIN - len(best)]
    return [ok[i] for i in sorted(best | set(recent))]


def prescreen(study, candidates: np.ndarray, n: int, gen: int) -> np.ndarray:
    """Pick ``n`` designs for expensive evaluation from ``candidates`` plus local moves around
    the evaluated front (never designs already evaluated; constraints exact); see the module
    docstring. Returns them in a deterministic order."""
    from .objectives import compose
    spec = study.spec
    sur = spec.surrogate
    kind = sur["model"]
    beta = float(sur.get("exploration", EXPLORATION))
    local_frac = float(sur.get("local_fraction", LOCAL_FRACTION))
    span = study.xu - study.xl
    ok = [r for r in study.records if r["status"] in ("ok", "screened") and r.get("outputs")]
    front_recs = [r for r in ok if (r.get("penalty") or 0.0) <= 0.0]
    front = np.array([r["F"] for r in front_recs], float).reshape(-1, len(spec.objectives))
    if len(front):
        from solvers.insight import nondominated_mask
        nd = nondominated_mask(front)
        front_recs = [r for r, k in zip(front_recs, nd) if k]
        front = front[nd]
    rng = study._rng(gen, 3)
    n_local = int(round(local_frac * len(candidates)))
    if n_local and front_recs:
        FX = (np.array([[r["inputs"][k] for k in study.names] for r in front_recs], float) - study.xl) / span
        candidates = np.vstack([candidates[:len(candidates) - n_local],
                                study.xl + span * local_candidates(FX, n_local, rng)])
    keep = [i for i, x in enumerate(candidates) if study._find_known(x) is None]
    cand = candidates[keep] if keep else candidates
    cand = np.unique(cand, axis=0)
    feas = np.array([not np.any(study.constraint_values(x) > 0) for x in cand]) if len(cand) else np.zeros(0, bool)
    if feas.any():
        cand = cand[feas]
    if len(cand) <= n or not ok:
        return cand[:n]
    train = _training_set(study, ok)
    names = list(dict.fromkeys([o.output for o in spec.objectives] + [p.output for p in spec.penalties]))
    Xt = (np.array([[r["inputs"][k] for k in study.names] for r in train], float) - study.xl) / span
    Yt = np.array([[r["outputs"][k] for k in names] for r in train], float)
    models = fit_models(Xt, Yt, kind, spec.seed)
    mu, sd = predict_mean_std(models, (cand - study.xl) / span, kind)
    col = {k: j for j, k in enumerate(names)}
    Fm = np.empty((len(cand), len(spec.objectives)))
    pen = np.empty(len(cand))
    for i, y in enumerate(mu):
        Fm[i], pen[i] = compose(dict(zip(names, y)), spec.objectives, spec.penalties)
    sF = np.column_stack([abs(o.scaling) * sd[:, col[o.output]] for o in spec.objectives])
    Fopt = Fm - beta * sF
    chosen = greedy_hvi(front, Fopt, pen <= 0.0, n, rng)
    return cand[np.asarray(chosen, int)]
