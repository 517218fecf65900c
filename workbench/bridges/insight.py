"""Insight (solvers.insight): forest importances and the sensitivity (eq. 6.1) jobs."""
from __future__ import annotations

from typing import Optional

from solvers.progress import Progress, report

from .study import optimize_module

def forests_job(records: list, objectives: list, n_trees: int = 100, *, progress: Progress | None = None) -> dict:
    """Job: random-forest importance and out-of-bag error per objective (solvers.insight.forests)."""
    from solvers.insight import forests
    report(progress, 0.0, f"growing forests on {len(records)} designs")
    rep = forests(records, objectives, n_trees=int(n_trees))
    return {"variables": list(rep.variables), "objectives": list(rep.objectives), "n_trees": list(rep.n_trees),
            "oob_error": {k: list(v) for k, v in rep.oob_error.items()},
            "importance": {k: dict(v) for k, v in rep.importance.items()}}


def _family_outputs(family: str, params: dict, inputs: dict) -> dict:
    res = optimize_module().evaluate_design(family, params, inputs)
    if res["status"] != "ok":
        raise ValueError(f"the model failed at {inputs}: {res['error']}")
    return res["outputs"]


def sensitivity_steps(inputs: dict, bounds: dict, delta: float) -> dict:
    """Step Δx per variable for eq. 6.1: δ·x (backward) when x ≠ 0 and x − δ·x stays within
    the variable's bounds; otherwise δ·(upper − lower), taken backward if that stays in
    bounds and forward (negative step) if not — a design on a bound (x = 0 often) still
    gets a derivative from inside the design space. Returns {variable: Δx}."""
    out = {}
    for k, v in inputs.items():
        lo, hi = bounds[k]
        dx = delta * v
        if dx == 0 or not (lo <= v - dx <= hi):
            dx = delta * (hi - lo)
            if not (lo <= v - dx <= hi):
                dx = -dx
        out[k] = float(dx)
    return out


def sensitivity_job(family: str, params: dict, inputs: dict, delta: float = 0.05, bounds: Optional[dict] = None, *,
                    progress: Progress | None = None) -> dict:
    """Job: backward-difference sensitivity (eq. 6.1) of every output around ``inputs``
    (solvers.insight.sensitivity; one model run per variable plus one); steps from
    :func:`sensitivity_steps` when ``bounds`` {name: (lo, hi)} are given."""
    from solvers.insight import sensitivity
    n = len(inputs) + 1
    calls = [0]

    def model(x):
        report(progress, calls[0] / n, f"model run {calls[0] + 1} of {n}")
        calls[0] += 1
        return _family_outputs(family, params, x)

    absolute = sensitivity_steps(inputs, bounds, float(delta)) if bounds is not None else None
    return sensitivity(model, dict(inputs), delta=float(delta), absolute=absolute)
