"""Insight from a study archive (§2.6, §4.4, §5.5, §6.5).

* ``apof`` — the Aggregated Pareto-Optimal Front: the non-dominated set of every
  unique, unpenalised design ever evaluated (Table 2.3: 3000 → 2171 → 468).
* ``funnel`` — declared filters applied step by step with the count left after each
  (Tables 2.3 and 4.4).
* ``forests`` — random forests (scikit-learn, 100 trees) per objective: out-of-bag
  error against the number of trees and the per-objective variable importance
  (Fig. 2.21–2.22).
* ``matrix_plot_data`` — the columns of a scatter-matrix of variables and objectives.
* ``sensitivity`` — backward-difference sensitivity around a design (eq. 6.1):
  ∂y/∂x ≈ [y(x) − y(x − Δx)] / Δx with Δx = δ·x (relative) or a given step.
* ``select_designs`` — the §2.6 / §5.5 choice of designs from the APOF: declared filters,
  sets by band (sweep, stress cutoff), each member run in the other stroke, the member
  with the largest stroke ratio (ζUD, ψ ratio) chosen per set; ``SELECTION_2_6`` /
  ``SELECTION_5_5`` carry the dissertation's bounds and the designs it chose.
* ``hypervolume_history`` — hypervolume of the unpenalised front against the count of
  expensive evaluations (for comparing plain and surrogate-assisted runs).

Records are archive records (``solvers.optimize.archive``); objective vectors are the
composed F (all minimised, eq. 2.6/4.4/5.4).
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, Callable, Mapping, Sequence

import numpy as np

__all__ = ["nondominated_mask", "unique_unpenalised", "apof_indices", "apof", "FunnelStep", "funnel",
           "ForestReport", "forests", "matrix_plot_data", "sensitivity", "hypervolume_history", "SelectionSpec", "Selection",
           "select_designs", "SELECTION_2_6", "SELECTION_5_5"]


def nondominated_mask(F: np.ndarray) -> np.ndarray:
    """Rows of F (minimised) that no other row dominates (a ≤ b everywhere, < somewhere).

    Equal rows do not dominate each other, so ties are all kept. O(n²) in blocks.
    """
    F = np.asarray(F, float)
    n = len(F)
    keep = np.ones(n, bool)
    if n == 0:
        return keep
    block = max(1, 4_000_000 // max(1, n * F.shape[1]))
    for s in range(0, n, block):
        B = F[s:s + block]                                    # candidates
        le = np.all(F[None, :, :] <= B[:, None, :], axis=2)   # F_j <= B_i everywhere
        lt = np.any(F[None, :, :] < B[:, None, :], axis=2)
        keep[s:s + block] = ~np.any(le & lt, axis=1)
    return keep


def _inputs(rec: Mapping, names: Sequence[str] | None = None) -> np.ndarray:
    names = list(rec["inputs"]) if names is None else names
    return np.array([rec["inputs"][k] for k in names], float)


def unique_unpenalised(records: Sequence[Mapping], tol: float = 0.0, lower=None, upper=None,
                       penalised_too: bool = False) -> list[int]:
    """Indices of the first record of every unique design evaluated ``ok`` (and, unless
    ``penalised_too``, with penalty Ω = 0). Designs within ``tol·(upper − lower)`` per
    variable count as the same; ``duplicate`` records never add a design."""
    out: list[int] = []
    kept: list[np.ndarray] = []
    span = None
    for i, r in enumerate(records):
        if r.get("status") != "ok" or r.get("F") is None:
            continue
        if not penalised_too and (r.get("penalty") or 0.0) > 0.0:
            continue
        x = _inputs(r)
        if span is None:
            span = (np.asarray(upper, float) - np.asarray(lower, float)) if lower is not None else np.ones_like(x)
        t = tol * span
        if kept and np.any(np.all(np.abs(np.array(kept) - x) <= t, axis=1)):
            continue
        kept.append(x)
        out.append(i)
    return out


def apof_indices(records: Sequence[Mapping], tol: float = 0.0, lower=None, upper=None) -> list[int]:
    """Indices (into ``records``) of the Aggregated Pareto-Optimal Front."""
    idx = unique_unpenalised(records, tol, lower, upper)
    if not idx:
        return []
    F = np.array([records[i]["F"] for i in idx], float)
    m = nondominated_mask(F)
    return [i for i, k in zip(idx, m) if k]


def apof(records: Sequence[Mapping], tol: float = 0.0, lower=None, upper=None) -> list[Mapping]:
    """The APOF records themselves."""
    return [records[i] for i in apof_indices(records, tol, lower, upper)]


@dataclass(frozen=True)
class FunnelStep:
    """One funnel step: ``field`` (an input or output name) kept within [low, high] (None = open)."""

    field: str
    low: float | None = None
    high: float | None = None
    label: str = ""


def _value(rec: Mapping, name: str) -> float:
    if name in rec["inputs"]:
        return float(rec["inputs"][name])
    if rec.get("outputs") and name in rec["outputs"]:
        return float(rec["outputs"][name])
    raise ValueError(f"funnel field = {name!r} is neither an input nor an output; inputs are "
                     f"{list(rec['inputs'])}, outputs {list((rec.get('outputs') or {}))}")


def funnel(records: Sequence[Mapping], steps: Sequence[FunnelStep | Mapping], tol: float = 0.0,
           lower=None, upper=None) -> tuple[list[dict], list[Mapping]]:
    """Table 2.3 / 4.4: all designs → unique unpenalised → APOF → each declared filter.

    Returns (rows [{step, criteria, remaining}], surviving records).
    """
    rows = [{"step": 1, "criteria": "All designs generated", "remaining": len(records)}]
    uu = unique_unpenalised(records, tol, lower, upper)
    rows.append({"step": 2, "criteria": "Unique, non-penalised designs", "remaining": len(uu)})
    cur = [records[i] for i in apof_indices(records, tol, lower, upper)]
    rows.append({"step": 3, "criteria": "Aggregated Pareto-optimal front", "remaining": len(cur)})
    for k, st in enumerate(steps, start=4):
        if isinstance(st, Mapping):
            st = FunnelStep(st["field"], st.get("low"), st.get("high"), st.get("label", ""))
        lo = -math.inf if st.low is None else st.low
        hi = math.inf if st.high is None else st.high
        cur = [r for r in cur if lo <= _value(r, st.field) <= hi]
        crit = st.label or f"{'' if st.low is None else f'{st.low:g} ≤ '}{st.field}{'' if st.high is None else f' ≤ {st.high:g}'}"
        rows.append({"step": k, "criteria": crit, "remaining": len(cur)})
    return rows, cur


@dataclass(frozen=True)
class ForestReport:
    """Per objective: OOB error (1 − OOB R²) vs trees, and importance per variable (sums to 1)."""

    variables: tuple[str, ...]
    objectives: tuple[str, ...]
    n_trees: tuple[int, ...]
    oob_error: dict                     # objective -> list over n_trees
    importance: dict                    # objective -> {variable: importance}

    def ranking(self, objective: str) -> list[str]:
        imp = self.importance[objective]
        return sorted(imp, key=lambda k: -imp[k])


def forests(records: Sequence[Mapping], objectives: Sequence[str], n_trees: int = 100,
            tree_steps: Sequence[int] | None = None, seed: int = 0) -> ForestReport:
    """Random forests of each output in ``objectives`` on the inputs of ``records``.

    Impurity-based importance (scikit-learn ``feature_importances_``); OOB error is
    1 − OOB R² at each forest size in ``tree_steps`` (grown with warm start).
    """
    from sklearn.ensemble import RandomForestRegressor
    recs = [r for r in records if r.get("outputs")]
    if len(recs) < 5:
        raise ValueError(f"records = {len(recs)} designs with outputs; at least 5 are needed for a forest")
    names = list(recs[0]["inputs"])
    X = np.array([_inputs(r, names) for r in recs])
    steps = list(tree_steps or [k for k in (5, 10, 20, 30, 40, 50, 60, 70, 80, 90, 100) if k <= n_trees])
    if steps[-1] != n_trees:
        steps.append(n_trees)
    oob, imp = {}, {}
    for name in objectives:
        y = np.array([_value(r, name) for r in recs])
        rf = RandomForestRegressor(n_estimators=steps[0], oob_score=True, bootstrap=True, warm_start=True,
                                   random_state=seed, n_jobs=1)
        errs = []
        import warnings
        for k in steps:
            rf.set_params(n_estimators=k)
            with warnings.catch_warnings():
                warnings.simplefilter("ignore")
                rf.fit(X, y)
            errs.append(float(1.0 - rf.oob_score_))
        oob[name] = errs
        imp[name] = {v: float(w) for v, w in zip(names, rf.feature_importances_)}
    return ForestReport(tuple(names), tuple(objectives), tuple(steps), oob, imp)


def matrix_plot_data(records: Sequence[Mapping], outputs: Sequence[str]) -> dict:
    """Columns for a scatter matrix: {"columns": [names], "values": [[...] per record], "ids": [...]}."""
    recs = [r for r in records if r.get("outputs")]
    if not recs:
        return {"columns": [], "values": [], "ids": []}
    names = list(recs[0]["inputs"]) + list(outputs)
    vals = [[_value(r, n) for n in names] for r in recs]
    return {"columns": names, "values": vals, "ids": [r.get("id") for r in recs]}


def sensitivity(model: Callable[[Mapping[str, float]], Mapping[str, float]], x_opt: Mapping[str, float],
                delta: float | Mapping[str, float] = 0.05, absolute: Mapping[str, float] | None = None) -> dict:
    """Backward-difference sensitivity (eq. 6.1) of every output of ``model`` around ``x_opt``.

    For each variable x_i: Δx_i = δ·x_i (``delta`` relative; a mapping gives δ per
    variable, negative δ steps the other way) or ``absolute[x_i]``;
    ∂y/∂x_i ≈ [y(x) − y(x − Δx_i)] / Δx_i. Returns {variable: {output: dy/dx}} with
    units output-unit per variable-unit.
    """
    y0 = model(dict(x_opt))
    out: dict = {}
    for k, v in x_opt.items():
        if absolute is not None and k in absolute:
            dx = float(absolute[k])
        else:
            d = float(delta[k]) if isinstance(delta, Mapping) else float(delta)
            dx = d * float(v)
        if dx == 0:
            raise ValueError(f"sensitivity step for {k} is 0 (value {v!r}); give an absolute step")
        xp = dict(x_opt)
        xp[k] = float(v) - dx
        y1 = model(xp)
        out[k] = {o: (float(y0[o]) - float(y1[o])) / dx for o in y0}
    return out


def hypervolume_history(records: Sequence[Mapping], ref_point: Sequence[float], every: int = 1) -> list[tuple[int, float]]:
    """[(expensive evaluations so far, hypervolume of the unpenalised non-dominated set)]."""
    from pymoo.indicators.hv import HV
    hv = HV(ref_point=np.asarray(ref_point, float))
    pts: list[list[float]] = []
    out = []
    n = 0
    for r in records:
        if r.get("status") not in ("ok", "failed"):
            continue
        n += 1
        if r["status"] == "ok" and (r.get("penalty") or 0.0) <= 0.0:
            pts.append(r["F"])
        if n % every == 0:
            P = np.array(pts, float) if pts else np.zeros((0, len(ref_point)))
            if len(P):
                P = P[nondominated_mask(P)]
            out.append((n, float(hv(P)) if len(P) else 0.0))
    return out


# --------------------------------------------------------------------------- §2.6 / §5.5 selection
@dataclass(frozen=True)
class SelectionSpec:
    """How designs are chosen from an APOF (§2.6, §5.5.1).

    filters: funnel steps applied to the APOF (outputs of the study's own stroke);
    sets: name → funnel steps of that set (applied after ``filters``); ratio: (output of
    the study stroke, output of the other stroke) — a member's score is
    ``sign·own[ratio[0]] / |other[ratio[1]]|`` (sign +1 or −1, so the score of the
    reference designs is positive) and the member with the largest score is chosen;
    other_case: the other stroke's name; reference: set name → (design name, the seed's
    ratio or None where the text gives none, its :func:`geometry.ccm.design_preset` key,
    i.e. Table 2.4 / 5.3) quoted for the comparison table.
    """

    filters: tuple
    sets: Mapping[str, tuple]
    ratio: tuple[str, str]
    sign: float
    other_case: str
    ratio_name: str
    reference: Mapping[str, tuple]


#: §2.6 / Table 2.3–2.4 (BTSCM, upstroke study): 7.5° ≤ φtip ≤ 15°, θtip ≤ −1°, Set A
#: 50–60 % and Set B 70–75 % of the cutoff stress; ζUD = φtip,up / |φtip,down|, the largest
#: chosen: BTSCM456A (ζUD 1.24) and BTSCM354B (1.86).
SELECTION_2_6 = SelectionSpec(
    filters=(FunnelStep("phi_tip_deg", 7.5, 15.0, "7.5° ≤ φtip ≤ 15°"), FunnelStep("theta_tip_deg", None, -1.0, "θtip ≤ −1°")),
    sets={"A": (FunnelStep("stress_ratio", 0.50, 0.60, "Set A: 50% ≤ σvM ≤ 60%"),),
          "B": (FunnelStep("stress_ratio", 0.70, 0.75, "Set B: 70% ≤ σvM ≤ 75%"),)},
    ratio=("phi_tip_deg", "phi_tip_deg"), sign=1.0, other_case="downstroke", ratio_name="ζUD",
    reference={"A": ("BTSCM456A", 1.24, "btscm456a"), "B": ("BTSCM354B", 1.86, "btscm354b")})

#: §5.5.1 / Table 5.3 (FSCM, downstroke study): forward sweep 2° ≤ −ψtip ≤ 6°; Set A
#: 2–2.5° with σvM ≤ 60 %, Set B 5–5.5° with σvM ≤ 75 %; the score is the downstroke forward
#: sweep over the upstroke sweep, ψtip / |ψtip,US| (sign −1: forward sweep is −ψ), the
#: largest chosen (our reading: the text names the ratio, not its sense): FSCM474A, FSCM145B.
SELECTION_5_5 = SelectionSpec(
    filters=(FunnelStep("psi_tip_deg", -6.0, -2.0, "2° ≤ −ψtip ≤ 6°"),),
    sets={"A": (FunnelStep("psi_tip_deg", -2.5, -2.0, "Set A: 2° ≤ −ψtip ≤ 2.5°"),
                FunnelStep("stress_ratio", None, 0.60, "Set A: σvM ≤ 60%")),
          "B": (FunnelStep("psi_tip_deg", -5.5, -5.0, "Set B: 5° ≤ −ψtip ≤ 5.5°"),
                FunnelStep("stress_ratio", None, 0.75, "Set B: σvM ≤ 75%"))},
    ratio=("psi_tip_deg", "psi_tip_deg"), sign=-1.0, other_case="upstroke", ratio_name="−ψ/|ψUS|",
    reference={"A": ("FSCM474A", None, "fscm474a"), "B": ("FSCM145B", None, "fscm145b")})


@dataclass
class Selection:
    """Result of :func:`select_designs`: funnel rows (step, criteria, remaining) down to the
    filtered APOF; per set its rows, members [(record, other outputs, score)] and the chosen
    member (None when the set is empty)."""

    rows: list
    sets: dict
    chosen: dict

    def table(self, spec: SelectionSpec, names: Sequence[str]) -> list[dict]:
        """Comparison rows, one a set: our chosen design and the dissertation's."""
        from geometry.ccm import design_preset
        out = []
        for k, ch in self.chosen.items():
            ref = spec.reference.get(k, ("", None, None))
            d = design_preset(ref[2]) if ref[2] else None
            rin = {} if d is None else {"phi_c_deg": math.degrees(d.phi_c_rad), "phi_j_deg": math.degrees(d.phi_j_rad),
                                        "theta_a_deg": math.degrees(d.theta_a_rad), "rc_mm": d.rc_m * 1e3,
                                        "rt_mm": d.rt_m * 1e3}
            row = {"set": k, "members": len(self.sets[k]["members"]), "ours": None, "score": None,
                   "reference": ref[0], "reference_score": ref[1],
                   "reference_inputs": {n: rin[n] for n in names if n in rin}}
            if ch is not None:
                rec, other, score = ch
                row.update(ours={n: float(rec["inputs"][n]) for n in names}, score=score,
                           own=dict(rec["outputs"]), other=dict(other))
            out.append(row)
        return out


def select_designs(records: Sequence[Mapping], spec: SelectionSpec,
                   other: Callable[[Mapping], Mapping[str, float]], tol: float = 0.0, lower=None,
                   upper=None) -> Selection:
    """§2.6 / §5.5.1 on an archive: APOF → ``spec.filters`` → each set → every member run in
    the other stroke by ``other(record)`` (its outputs, e.g. the FE family re-evaluated with
    ``case = spec.other_case``) → per set the member with the largest
    ``spec.sign·own / |other|`` ratio. Only ``ok`` records (confirmed, for a multi-fidelity
    study) take part, as in :func:`apof`."""
    rows, cur = funnel(records, spec.filters, tol, lower, upper)
    sets, chosen = {}, {}
    for name, steps in spec.sets.items():
        mem = list(cur)
        srows = []
        for st in steps:
            lo = -math.inf if st.low is None else st.low
            hi = math.inf if st.high is None else st.high
            mem = [r for r in mem if lo <= _value(r, st.field) <= hi]
            srows.append({"criteria": st.label or st.field, "remaining": len(mem)})
        scored = []
        for r in mem:
            o = other(r)
            den = abs(float(o[spec.ratio[1]]))
            score = spec.sign * float(r["outputs"][spec.ratio[0]]) / den if den > 0 else math.inf
            scored.append((r, dict(o), score))
        sets[name] = {"rows": srows, "members": scored}
        chosen[name] = max(scored, key=lambda t: t[2]) if scored else None
    return Selection(rows, sets, chosen)
