"""Insight: APOF = brute-force non-dominated filter (property test with ties and
duplicates), funnels, forests, eq. 6.1 sensitivity, hypervolume history."""
import math

import numpy as np
import pytest
from hypothesis import given, settings, strategies as st

from solvers.insight import (FunnelStep, apof_indices, forests, funnel, hypervolume_history, matrix_plot_data,
                             nondominated_mask, sensitivity, unique_unpenalised)

_val = st.integers(0, 4).map(float)          # few values → many ties


@st.composite
def archives(draw):
    n = draw(st.integers(0, 40))
    n_obj = draw(st.integers(1, 3))
    recs = []
    for i in range(n):
        if recs and draw(st.booleans()) and draw(st.booleans()):
            src = recs[draw(st.integers(0, len(recs) - 1))]           # a repeated design
            status = draw(st.sampled_from(["ok", "duplicate"])) if src["status"] == "ok" else src["status"]
            recs.append({**src, "id": i, "status": status})
            continue
        status = draw(st.sampled_from(["ok", "ok", "ok", "failed", "infeasible"]))
        x = {"a": draw(_val), "b": draw(_val)}
        F = [draw(_val) for _ in range(n_obj)] if status == "ok" else None
        pen = draw(st.sampled_from([0.0, 0.0, 0.0, 0.5])) if status == "ok" else None
        recs.append({"id": i, "inputs": x, "status": status, "F": F, "penalty": pen,
                     "outputs": {"y": 1.0} if F else None})
    return recs


def brute_apof(recs):
    """Slow reference: first ok unpenalised record of each unique input, then pairwise domination."""
    seen, cand = set(), []
    for i, r in enumerate(recs):
        if r["status"] != "ok" or r["penalty"] > 0:
            continue
        key = tuple(r["inputs"].values())
        if key in seen:
            continue
        seen.add(key)
        cand.append(i)
    out = []
    for i in cand:
        dominated = False
        for j in cand:
            a, b = recs[j]["F"], recs[i]["F"]
            if all(x <= y for x, y in zip(a, b)) and any(x < y for x, y in zip(a, b)):
                dominated = True
                break
        if not dominated:
            out.append(i)
    return out


@settings(max_examples=300, deadline=None)
@given(archives())
def test_apof_equals_brute_force(recs):
    assert apof_indices(recs) == brute_apof(recs)


def test_nondominated_keeps_ties_and_drops_dominated():
    F = np.array([[1, 2], [1, 2], [2, 1], [2, 2], [0, 3], [3, 3]], float)
    assert nondominated_mask(F).tolist() == [True, True, True, False, True, False]


def _rec(i, x, y, pen=0.0):
    return {"id": i, "inputs": x, "status": "ok", "F": [y["f1"], y["f2"]], "penalty": pen, "outputs": y}


def test_funnel_counts_each_step():
    recs = [_rec(0, {"a": 0.0}, {"f1": 1.0, "f2": 5.0}),
            _rec(1, {"a": 0.0}, {"f1": 1.0, "f2": 5.0}),            # repeat
            _rec(2, {"a": 1.0}, {"f1": 2.0, "f2": 4.0}),
            _rec(3, {"a": 2.0}, {"f1": 3.0, "f2": 3.0}, pen=0.3),   # penalised
            _rec(4, {"a": 3.0}, {"f1": 4.0, "f2": 4.5}),            # dominated by 2
            _rec(5, {"a": 4.0}, {"f1": 5.0, "f2": 1.0})]
    rows, left = funnel(recs, [FunnelStep("f1", low=1.5), {"field": "a", "high": 2.0, "label": "a ≤ 2"}])
    assert [r["remaining"] for r in rows] == [6, 4, 3, 2, 1]
    assert rows[-1]["criteria"] == "a ≤ 2" and [r["id"] for r in left] == [2]
    with pytest.raises(ValueError, match="neither an input nor an output"):
        funnel(recs, [FunnelStep("nope", 0, 1)])


def test_forest_importance_and_oob_error():
    rng = np.random.default_rng(3)
    X = rng.uniform(size=(300, 3))
    recs = [{"inputs": {"k_phiphi": a, "k_psiphi": b, "noise": c},
             "outputs": {"y": 4 * math.sin(3 * a) + 0.3 * b, "z": b ** 2}} for a, b, c in X]
    rep = forests(recs, ["y", "z"], n_trees=100, seed=0)
    assert rep.ranking("y")[0] == "k_phiphi" and rep.ranking("z")[0] == "k_psiphi"
    assert sum(rep.importance["y"].values()) == pytest.approx(1.0)
    assert rep.n_trees[-1] == 100
    e = rep.oob_error["y"]
    assert e[-1] < e[0] and e[-1] < 0.1           # more trees, lower out-of-bag error; a good fit
    m = matrix_plot_data(recs[:5], ["y"])
    assert m["columns"] == ["k_phiphi", "k_psiphi", "noise", "y"] and len(m["values"]) == 5


def test_backward_difference_sensitivity_eq_6_1():
    model = lambda x: {"y": x["a"] ** 2 * x["b"], "w": 3.0 * x["b"]}
    s = sensitivity(model, {"a": 2.0, "b": 5.0}, delta=0.1)
    # (y(x) − y((1−δ)x)) / (δx): a: (20 − 1.8²·5)/0.2 = 19 ; exact 2ab = 20, backward error −a·δ·b
    assert s["a"]["y"] == pytest.approx((20 - 1.8 ** 2 * 5) / 0.2)
    assert s["b"]["y"] == pytest.approx(4.0) and s["b"]["w"] == pytest.approx(3.0) and s["a"]["w"] == 0
    s = sensitivity(model, {"a": 2.0, "b": 5.0}, absolute={"a": 1e-6})
    assert s["a"]["y"] == pytest.approx(20.0, rel=1e-5)
    with pytest.raises(ValueError, match="step for a is 0"):
        sensitivity(model, {"a": 0.0, "b": 1.0})


def test_hypervolume_history_monotone_and_exact():
    recs = [_rec(0, {"a": 0}, {"f1": 0.5, "f2": 0.5}), {"id": 1, "inputs": {"a": 1}, "status": "failed", "F": None},
            _rec(2, {"a": 2}, {"f1": 0.0, "f2": 0.9}), _rec(3, {"a": 3}, {"f1": 0.1, "f2": 0.1}, pen=1.0)]
    h = hypervolume_history(recs, [1.0, 1.0])
    assert [n for n, _ in h] == [1, 2, 3, 4]
    assert h[0][1] == pytest.approx(0.25) and h[1][1] == pytest.approx(0.25)
    assert h[2][1] == pytest.approx(0.25 + 0.5 * 0.1)        # the penalised point never counts
    assert h[3][1] == h[2][1]
